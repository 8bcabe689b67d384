// The Ipopt centring of the barrier method (backend "ipopt", MakeIpoptCentering): its early stop
// once the self-concordance bound on the Newton decrement is below the requested threshold (the
// bound is an upper bound of the true decrement), LastNewtonSystem, at most one Hessian
// evaluation per Ipopt solve (Ipopt runs chord steps on the Hessian the centring factorised),
// Ipopt options passed through (the log names the linear solver; the retired custom linear
// solver is refused), and the centre it reaches against the native Newton centring.
//
// Oracles are computed here independently of the code under test: the Newton decrement
// λ(x) = √(gᵀH⁻¹g), g = t·c + ∇φ(x), H = ∇²φ(x), by a dense LDLT of the barrier's Hessian.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"

namespace gyrosyn::solvers {
namespace {

// Wraps a barrier and counts its evaluations with and without a Hessian.
class CountingBarrier final : public LmiBarrier {
 public:
  explicit CountingBarrier(LmiBarrier* base) : base_(base) {}
  int num_vars() const override { return base_->num_vars(); }
  int num_blocks() const override { return base_->num_blocks(); }
  int block_dim(int j) const override { return base_->block_dim(j); }
  int barrier_parameter() const override { return base_->barrier_parameter(); }
  Eigen::MatrixXd BlockValue(int j, const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return base_->BlockValue(j, x);
  }
  bool Evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, double shift, double* value,
                Eigen::VectorXd* gradient, Eigen::MatrixXd* hessian) override {
    ++(hessian != nullptr ? hessian_evaluations : value_evaluations);
    return base_->Evaluate(x, shift, value, gradient, hessian);
  }
  using LmiBarrier::Evaluate;
  const Eigen::MatrixXd& inverse(int j) const override { return base_->inverse(j); }
  void Adjoint(const std::vector<Eigen::MatrixXd>& W, Eigen::VectorXd* out) const override {
    base_->Adjoint(W, out);
  }
  int hessian_evaluations = 0;
  int value_evaluations = 0;

 private:
  LmiBarrier* base_;
};

// Newton decrement, step −H⁻¹g and tangent H⁻¹c at x (false if x is outside the cone).
bool NewtonSystem(LmiBarrier& barrier, const Eigen::VectorXd& c, double t, const Eigen::VectorXd& x,
                  double* decrement, Eigen::VectorXd* step = nullptr,
                  Eigen::VectorXd* tangent = nullptr) {
  double phi = 0.0;
  Eigen::VectorXd g;
  Eigen::MatrixXd h;
  if (!barrier.Evaluate(x, 0.0, &phi, &g, &h)) return false;
  g += t * c;
  // Jacobi-equilibrated LDLT with iterative refinement: late on the path H is badly scaled.
  const Eigen::MatrixXd full = h.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd scale = full.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = scale.asDiagonal() * full * scale.asDiagonal();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(scaled);
  const auto solve = [&](const Eigen::VectorXd& rhs) {
    const Eigen::VectorXd b = scale.cwiseProduct(rhs);
    Eigen::VectorXd y = ldlt.solve(b);
    for (int k = 0; k < 3; ++k) y += ldlt.solve(b - scaled * y);
    return Eigen::VectorXd(scale.cwiseProduct(y));
  };
  const Eigen::VectorXd d = -solve(g);
  *decrement = std::sqrt(std::abs(g.dot(d)));
  if (step != nullptr) *step = d;
  if (tangent != nullptr) *tangent = solve(c);
  return true;
}

// An SDPLIB problem, a strictly feasible point x off the central path and a barrier parameter t
// for which centring x takes several Newton steps: x is the "newton" backend's answer at a loose
// tolerance (centred for t0 ≈ ν/gap), t = 30·t0.
struct Start {
  SdpProblem problem;
  Eigen::VectorXd x;
  double t = 0.0;
};

bool LoadStart(const std::string& name, Start* start) {
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s";
  if (!std::ifstream(path)) return false;
  start->problem = ReadSdpaFile(path);
  SdpOptions options;
  options.tolerance = 1e-3;
  const SdpResult r = MakeSdpSolver("newton")->Solve(start->problem, options);
  EXPECT_TRUE(r.status == SdpStatus::kOptimal) << r.BriefReport();
  start->x = r.x;
  const double nu = SdpLmiBarrier(start->problem).barrier_parameter();
  start->t = 30.0 * nu / (1e-3 * std::max(1.0, std::abs(r.objective)));
  return true;
}

// What kCentered promises (ipopt_tnlp_internal.h, the same rule as "newton"): λ ≤ tolerance, or
// after kStagnationSteps = 6 iterations λ < 0.9 (late on the path the computed decrement stops
// falling; λ < 1 still certifies the corrected dual).
void ExpectCentred(double lambda, double tolerance, int iterations) {
  if (iterations < 6) {
    EXPECT_LE(lambda, tolerance * (1.0 + 1e-6) + 1e-12) << iterations << " iterations";
  } else {
    EXPECT_LT(lambda, 0.9) << iterations << " iterations";
  }
}

double RelativeDifference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

TEST(IpoptCenteringTest, StopsOnceTheDecrementIsBelowTheTolerance) {
  Start s;
  if (!LoadStart("control2", &s)) FAIL() << "SDPLIB control2 missing (tests/data/sdplib)";
  SdpLmiBarrier base(s.problem);
  double lambda0 = 0.0;
  ASSERT_TRUE(NewtonSystem(base, s.problem.c, s.t, s.x, &lambda0));
  ASSERT_GT(lambda0, 1.0) << "the start must need centring";
  int previous_iterations = 0;
  for (const double tolerance : {0.8, 0.25, 1e-3, 1e-8}) {
    SCOPED_TRACE("tolerance " + std::to_string(tolerance));
    CountingBarrier barrier(&base);
    const auto centering = MakeIpoptCentering({}, false);
    Eigen::VectorXd x = s.x;
    const CenteringResult r =
        centering->Center(barrier, s.problem.c, s.t, tolerance, 100, &x, nullptr);
    ASSERT_EQ(r.status, CenteringResult::Status::kCentered) << r.message;
    EXPECT_EQ(r.backend_status, "User_Requested_Stop");  // stopped by the decrement test
    double lambda = 0.0;
    ASSERT_TRUE(NewtonSystem(base, s.problem.c, s.t, x, &lambda)) << "left the cone";
    // The reported decrement is the bound λ̃/(1 − r) ≥ λ, which the test stopped on.
    EXPECT_LE(lambda, r.decrement * (1.0 + 1e-6) + 1e-12);
    ExpectCentred(lambda, tolerance, r.iterations);
    EXPECT_GE(r.iterations, 1);
    EXPECT_GE(r.iterations, previous_iterations);  // a tighter tolerance never needs fewer
    previous_iterations = r.iterations;
    // Chord steps: a Hessian only at the start of each Ipopt solve (the start included), never
    // one per Ipopt iterate once the chord steps converge.
    EXPECT_LE(barrier.hessian_evaluations, r.iterations + 1);
  }
}

TEST(IpoptCenteringTest, CentredStartNeedsNoIteration) {
  Start s;
  if (!LoadStart("control2", &s)) FAIL() << "SDPLIB control2 missing (tests/data/sdplib)";
  SdpLmiBarrier barrier(s.problem);
  const auto centering = MakeIpoptCentering({}, false);
  Eigen::VectorXd x = s.x;
  ASSERT_EQ(centering->Center(barrier, s.problem.c, s.t, 1e-6, 100, &x, nullptr).status,
            CenteringResult::Status::kCentered);
  const Eigen::VectorXd centre = x;
  const CenteringResult again = centering->Center(barrier, s.problem.c, s.t, 0.5, 100, &x, nullptr);
  EXPECT_EQ(again.status, CenteringResult::Status::kCentered) << again.message;
  EXPECT_EQ(again.iterations, 0);
  EXPECT_EQ(x, centre);
}

TEST(IpoptCenteringTest, LastNewtonSystemIsTheFactorisedOne) {
  Start s;
  if (!LoadStart("control2", &s)) FAIL() << "SDPLIB control2 missing (tests/data/sdplib)";
  SdpLmiBarrier barrier(s.problem);
  const auto centering = MakeIpoptCentering({}, false);
  Eigen::VectorXd step, tangent;
  EXPECT_FALSE(centering->LastNewtonSystem(s.problem.c, &step, &tangent)) << "before any Center";
  // Centred after chord steps: the system of the Hessian at the last refresh point x0, with
  // the gradient at x: a descent direction for f and a direction that raises cᵀx, close to the
  // exact ones (x is within ‖x − x0‖_x0 < 0.5 of x0).
  Eigen::VectorXd x = s.x;
  const CenteringResult r = centering->Center(barrier, s.problem.c, s.t, 0.8, 100, &x, nullptr);
  ASSERT_EQ(r.status, CenteringResult::Status::kCentered) << r.message;
  ASSERT_TRUE(centering->LastNewtonSystem(s.problem.c, &step, &tangent));
  double lambda = 0.0;
  Eigen::VectorXd expected_step, expected_tangent;
  ASSERT_TRUE(
      NewtonSystem(barrier, s.problem.c, s.t, x, &lambda, &expected_step, &expected_tangent));
  EXPECT_GT(step.dot(expected_step), 0.0);
  EXPECT_GT(tangent.dot(s.problem.c), 0.0);
  EXPECT_LT(RelativeDifference(tangent, expected_tangent), 0.75);
  // Centred at the start (no Ipopt iteration): the exact system at x.
  const CenteringResult again = centering->Center(barrier, s.problem.c, s.t, 1.0, 100, &x, nullptr);
  ASSERT_EQ(again.status, CenteringResult::Status::kCentered) << again.message;
  ASSERT_EQ(again.iterations, 0);
  ASSERT_TRUE(centering->LastNewtonSystem(s.problem.c, &step, &tangent));
  EXPECT_LT(RelativeDifference(step, expected_step), 1e-6);
  EXPECT_LT(RelativeDifference(tangent, expected_tangent), 1e-6);
  // Not centred (iteration limit): no Newton system to offer.
  Eigen::VectorXd far = s.x;
  const CenteringResult limited =
      centering->Center(barrier, s.problem.c, 100.0 * s.t, 1e-8, 1, &far, nullptr);
  EXPECT_NE(limited.status, CenteringResult::Status::kCentered);
  EXPECT_FALSE(centering->LastNewtonSystem(s.problem.c, &step, &tangent));
}

TEST(IpoptCenteringTest, ReachesTheCentreOfTheNewtonCentring) {
  Start s;
  if (!LoadStart("control2", &s)) FAIL() << "SDPLIB control2 missing (tests/data/sdplib)";
  SdpLmiBarrier barrier(s.problem);
  // From a point close to the centre (λ ≤ 1e-2) every centring reaches λ ≤ 1e-5 in a few steps
  // (the Newton centring's stagnation rule would accept λ < 0.9 after six steps otherwise; at
  // this t, a decrement much below 1e-6 is beyond what the oracle's LDLT resolves).
  Eigen::VectorXd near = s.x;
  ASSERT_EQ(
      MakeNewtonCentering()->Center(barrier, s.problem.c, s.t, 1e-2, 100, &near, nullptr).status,
      CenteringResult::Status::kCentered);
  std::map<std::string, Eigen::VectorXd> centres;
  for (const std::string solver : {"ipopt", "ipopt-mumps", "newton"}) {
    SCOPED_TRACE(solver);
    std::unique_ptr<CenteringSolver> centering =
        solver == "newton"        ? MakeNewtonCentering()
        : solver == "ipopt-mumps" ? MakeIpoptCentering({{"linear_solver", "mumps"}}, false)
                                  : MakeIpoptCentering({}, false);
    Eigen::VectorXd x = near;
    const CenteringResult r = centering->Center(barrier, s.problem.c, s.t, 1e-5, 100, &x, nullptr);
    ASSERT_EQ(r.status, CenteringResult::Status::kCentered) << r.message;
    EXPECT_LT(r.iterations, 10);
    double lambda = 0.0;
    ASSERT_TRUE(NewtonSystem(barrier, s.problem.c, s.t, x, &lambda));
    EXPECT_LE(lambda, 1e-5 * (1.0 + 1e-3));
    centres[solver] = x;
  }
  // The centre is the unique minimiser of t·cᵀx + φ(x): every centring finds it.
  EXPECT_LT(RelativeDifference(centres["ipopt"], centres["newton"]), 1e-5)
      << RelativeDifference(centres["ipopt"], centres["newton"]);
  EXPECT_EQ(centres["ipopt"], centres["ipopt-mumps"]);  // mumps is Ipopt's default
}

// Ipopt options reach Ipopt (here its log file), and the log names the linear solver used.
TEST(IpoptCenteringTest, OptionsPassThroughAndNameTheLinearSolver) {
  Start s;
  if (!LoadStart("control1", &s)) FAIL() << "SDPLIB control1 missing (tests/data/sdplib)";
  SdpLmiBarrier barrier(s.problem);
  for (const std::string solver : {"", "mumps"}) {
    SCOPED_TRACE(solver);
    const std::string log =
        ::testing::TempDir() + "/ipopt_centering_" + (solver.empty() ? "default" : solver) + ".log";
    std::remove(log.c_str());
    std::map<std::string, std::string> options = {{"output_file", log}, {"file_print_level", "5"}};
    if (!solver.empty()) options["linear_solver"] = solver;
    {
      const auto centering = MakeIpoptCentering(options, false);
      Eigen::VectorXd x = s.x;
      EXPECT_EQ(centering->Center(barrier, s.problem.c, s.t, 0.5, 100, &x, nullptr).status,
                CenteringResult::Status::kCentered);
    }
    std::ifstream in(log);
    ASSERT_TRUE(in) << "Ipopt wrote no " << log;
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find("running with linear solver mumps"), std::string::npos)
        << text.str().substr(0, 400);
    // hessian_constant: Ipopt asks for the Hessian once per solve (every solve's statistics).
    const std::string key = "Number of Lagrangian Hessian evaluations";
    int solves = 0;
    for (size_t at = text.str().find(key); at != std::string::npos;
         at = text.str().find(key, at + 1)) {
      ++solves;
      const size_t equals = text.str().find('=', at);
      EXPECT_EQ(std::stoi(text.str().substr(equals + 1)), 1) << text.str().substr(at, 80);
    }
    EXPECT_GE(solves, 1) << text.str().substr(0, 2000);
    std::remove(log.c_str());
  }
  std::string error, linear_solver;
  EXPECT_TRUE(CheckIpoptOptions({}, &error, &linear_solver)) << error;
  EXPECT_EQ(linear_solver, "mumps");
  EXPECT_FALSE(CheckIpoptOptions({{"linear_solver", "custom"}}, &error));
  EXPECT_NE(error.find("public interface"), std::string::npos) << error;
  EXPECT_FALSE(CheckIpoptOptions({{"hessian_constant", "no"}}, &error));
  EXPECT_FALSE(CheckIpoptOptions({{"no_such_option", "1"}}, &error));
  EXPECT_NE(error.find("no_such_option"), std::string::npos) << error;
}

// The whole backend agrees with the newton backend.
TEST(IpoptCenteringTest, SdpSolveAgreesWithNewton) {
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/control2.dat-s";
  if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
  const SdpProblem problem = ReadSdpaFile(path);
  const SdpResult ipopt = MakeSdpSolver("ipopt")->Solve(problem);
  const SdpResult newton = MakeSdpSolver("newton")->Solve(problem);
  ASSERT_EQ(ipopt.status, SdpStatus::kOptimal) << ipopt.BriefReport();
  ASSERT_EQ(newton.status, SdpStatus::kOptimal) << newton.BriefReport();
  EXPECT_NEAR(ipopt.objective, 8.3, 1e-6 * 8.3);
  EXPECT_NEAR(ipopt.objective, newton.objective, 1e-7 * 8.3);
  EXPECT_EQ(ipopt.details.at("linear_solver"), "mumps");
  EXPECT_EQ(ipopt.details.at("ipopt_status"), ipopt.backend_status);
}

// One centring object serves barriers of different sizes in turn (phase I has m + 1 variables):
// Ipopt's problem is set up again whenever the barrier changes.
TEST(IpoptCenteringTest, AlternatesBetweenBarriersOfDifferentSize) {
  Start s;
  if (!LoadStart("control1", &s)) FAIL() << "SDPLIB control1 missing (tests/data/sdplib)";
  SdpLmiBarrier barrier(s.problem);
  // With the driver's box (phase I may be unbounded below without it).
  ShiftedLmiBarrier shifted(&barrier, s.x, 1e3 * (1.0 + s.x.lpNorm<Eigen::Infinity>()));
  const int m = barrier.num_vars();
  Eigen::VectorXd c1 = Eigen::VectorXd::Zero(m + 1);
  c1(m) = 1.0;
  const auto centering = MakeIpoptCentering({}, false);
  for (int round = 0; round < 2; ++round) {
    Eigen::VectorXd x = s.x;
    const CenteringResult r = centering->Center(barrier, s.problem.c, s.t, 0.5, 100, &x, nullptr);
    EXPECT_EQ(r.status, CenteringResult::Status::kCentered) << r.message;
    double lambda = 0.0;
    ASSERT_TRUE(NewtonSystem(barrier, s.problem.c, s.t, x, &lambda));
    ExpectCentred(lambda, 0.5, r.iterations);
    Eigen::VectorXd y(m + 1);
    y.head(m) = s.x;
    y(m) = 1.0;  // F(x) + I ≻ 0 since F(x) ≻ 0
    const CenteringResult p = centering->Center(shifted, c1, 1.0, 0.5, 100, &y, nullptr);
    EXPECT_EQ(p.status, CenteringResult::Status::kCentered) << p.message;
    ASSERT_TRUE(NewtonSystem(shifted, c1, 1.0, y, &lambda));
    ExpectCentred(lambda, 0.5, p.iterations);
  }
}

// Concurrent solves (sweeps, the job service) interleave their centrings under the process-wide
// Ipopt lock; each keeps its own Ipopt application, linear solver and factorisation, so every
// thread gets the serial answer bit for bit.
TEST(IpoptCenteringTest, ConcurrentSolvesGiveTheSerialAnswer) {
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/control2.dat-s";
  if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
  const SdpProblem problem = ReadSdpaFile(path);
  const SdpResult serial = MakeSdpSolver("ipopt")->Solve(problem);
  ASSERT_EQ(serial.status, SdpStatus::kOptimal) << serial.BriefReport();
  std::vector<SdpResult> results(4);
  std::vector<std::thread> threads;
  for (SdpResult& r : results) {
    threads.emplace_back([&problem, &r] { r = MakeSdpSolver("ipopt")->Solve(problem); });
  }
  for (std::thread& t : threads) t.join();
  for (const SdpResult& r : results) {
    EXPECT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
    EXPECT_EQ(r.objective, serial.objective);
    EXPECT_EQ(r.iterations, serial.iterations);
  }
}

// control6 and control7 (m = 496, 666) are not in sdplib_test (too slow there for both barrier
// backends); the ipopt backend must reach them too. Reference: CSDP's objective from
// tests/data/sdplib/README.md (SDPLIB's own values have 6 digits, and control7's 20.6251 is
// 1.3e-6 above what every solver finds). control6 may end kInaccurate: the driver refuses the
// Newton-corrected dual when its smallest eigenvalue is a rounding-level negative (−6e-15 with
// ‖Z‖ = 0.8), and then reports the plain S/t certificate's residual.
TEST(IpoptSdplibTest, LargeControlProblemsReachTheOptimum) {
  for (const auto& [name, optimum] : {std::pair<const char*, double>{"control6", 37.304413},
                                      std::pair<const char*, double>{"control7", 20.625073}}) {
    SCOPED_TRACE(name);
    const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/" + name + ".dat-s";
    if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
    const SdpProblem problem = ReadSdpaFile(path);
    const SdpResult r = MakeSdpSolver("ipopt")->Solve(problem);
    EXPECT_TRUE(r.status == SdpStatus::kOptimal || r.status == SdpStatus::kInaccurate)
        << r.BriefReport();
    EXPECT_LE(std::abs(r.objective - optimum), 1e-6 * optimum) << r.BriefReport();
    EXPECT_LE(r.duality_gap, 1e-6 * optimum) << r.BriefReport();
    for (int j = 0; j < problem.num_blocks(); ++j) {
      const Eigen::MatrixXd F = problem.BlockValue(j, r.x);
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(F, Eigen::EigenvaluesOnly)
                    .eigenvalues()(0),
                0.0)
          << "F_" << j << "(x) is not positive definite";
    }
  }
}

// Phase I by the primal-dual method (backend option phase1 = primal-dual, the default): its first
// strictly feasible iterate starts the barrier method, which reaches the same optimum as from its
// own phase I (phase1 = barrier) in fewer iterations; where that start leads to no optimum
// (hinf5) the barrier phase I runs as well and the better answer is kept, so nothing gets worse.
TEST(IpoptPhaseOneTest, APrimalDualStartReachesTheSameOptimumInFewerIterations) {
  const SdpProblem control = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/control5.dat-s");
  SdpOptions barrier_phase1;
  barrier_phase1.backend_options["phase1"] = "barrier";
  const SdpResult pd = MakeSdpSolver("ipopt")->Solve(control);
  const SdpResult own = MakeSdpSolver("ipopt")->Solve(control, barrier_phase1);
  ASSERT_EQ(pd.status, SdpStatus::kOptimal) << pd.BriefReport();
  ASSERT_EQ(own.status, SdpStatus::kOptimal) << own.BriefReport();
  EXPECT_LE(std::abs(pd.objective - own.objective), 1e-7 * own.objective);
  EXPECT_LT(pd.iterations, own.iterations);
  ASSERT_EQ(pd.details.count("phase1"), 1u);
  EXPECT_EQ(pd.details.at("phase1").rfind("primal-dual, ", 0), 0u) << pd.details.at("phase1");
  EXPECT_EQ(own.details.count("phase1"), 0u);
  for (int j = 0; j < control.num_blocks(); ++j) {
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(control.BlockValue(j, pd.x),
                                                             Eigen::EigenvaluesOnly)
                  .eigenvalues()(0),
              0.0);
  }

  const SdpProblem hinf = ReadSdpaFile(std::string(GYROSYN_SDPLIB_DIR) + "/hinf5.dat-s");
  const SdpResult h = MakeSdpSolver("ipopt")->Solve(hinf);
  const SdpResult h_own = MakeSdpSolver("ipopt")->Solve(hinf, barrier_phase1);
  ASSERT_TRUE(IsSolved(h.status)) << h.BriefReport();
  EXPECT_LE(h.objective, h_own.objective + 1e-9 * std::abs(h_own.objective)) << h.BriefReport();
  EXPECT_LE(h.errors.primal_infeasibility, 1e-5) << h.BriefReport();

  SdpOptions bad;
  bad.backend_options["phase1"] = "both";
  const SdpResult r = MakeSdpSolver("ipopt")->Solve(control, bad);
  EXPECT_EQ(r.status, SdpStatus::kInvalidProblem);
  EXPECT_NE(r.message.find("backend option phase1: must be primal-dual or barrier, got 'both'"),
            std::string::npos)
      << r.message;
}

}  // namespace
}  // namespace gyrosyn::solvers
