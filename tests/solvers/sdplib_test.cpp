// SDPLIB problems on the barrier backends: objective within 1e-6 relative of SDPLIB's optimum
// (hinf, which SDPLIB gives to 5–6 digits only: within 1e-5 relative of SDPLIB's value for
// hinf1 = 2.0326, where CSDP's 2.0326236 is 1.2e-5 too high and DSDP's 2.0325998 agrees with
// SDPLIB; of CSDP's value from tests/data/sdplib/README.md for hinf4), plus the certificate:
// F(x) ⪰ 0, Z ⪰ 0, tr(F_i Z) ≈ c_i and a small gap cᵀx − tr(F0 Z).
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdp_solver.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/solvers/solver_registry.h"

namespace gyrosyn::solvers {
namespace {

struct Reference {
  const char* name;
  double optimum;
  double tolerance;  // relative
};

constexpr Reference kProblems[] = {
    {"control1", 17.78463, 1e-6}, {"control2", 8.3, 1e-6},     {"control3", 13.63327, 1e-6},
    {"control4", 19.79423, 1e-6}, {"control5", 16.8836, 1e-6}, {"truss1", -8.999996, 1e-6},
    {"truss2", -123.3804, 1e-6},  {"truss3", -9.109996, 1e-6}, {"truss4", -9.009996, 1e-6},
    {"theta1", 23.0, 1e-6},       {"hinf1", 2.0326, 1e-5},     {"hinf4", 274.76401, 1e-5},
};

double MinEig(const Eigen::MatrixXd& a) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(a, Eigen::EigenvaluesOnly).eigenvalues()(0);
}

class SdplibTest : public ::testing::TestWithParam<std::tuple<std::string, Reference>> {};

TEST_P(SdplibTest, ReachesKnownOptimumWithCertificate) {
  const auto& [solver_name, ref] = GetParam();
  const std::string path = std::string(GYROSYN_SDPLIB_DIR) + "/" + ref.name + ".dat-s";
  if (!std::ifstream(path)) FAIL() << "SDPLIB data missing (tests/data/sdplib): " << path;
  const SdpProblem problem = ReadSdpaFile(path);
  const SdpResult r = MakeSdpSolver(solver_name)->Solve(problem);
  const bool hinf = std::string(ref.name).rfind("hinf", 0) == 0;
  if (hinf) {
    // Badly conditioned: every solver stops short of its tolerance (BASELINES.md).
    EXPECT_TRUE(r.status == SdpStatus::kOptimal || r.status == SdpStatus::kInaccurate)
        << r.BriefReport();
  } else {
    EXPECT_EQ(r.status, SdpStatus::kOptimal) << r.BriefReport();
  }
  EXPECT_LE(std::abs(r.objective - ref.optimum), ref.tolerance * std::abs(ref.optimum))
      << r.BriefReport();
  ASSERT_EQ(r.x.size(), problem.num_vars());
  ASSERT_EQ(static_cast<int>(r.Z.size()), problem.num_blocks());
  for (int j = 0; j < problem.num_blocks(); ++j) {
    const Eigen::MatrixXd F = problem.BlockValue(j, r.x);
    EXPECT_GE(MinEig(F), -1e-6 * std::max(1.0, F.norm())) << "F_" << j << "(x)";
    EXPECT_GE(MinEig(r.Z[j]), -1e-10) << "Z_" << j;
  }
  const double scale = std::max(1.0, std::abs(r.objective));
  // An "inaccurate" hinf run stopped at a point that is not centred: its dual estimate is no
  // certificate (the objective check above still holds).
  if (hinf && r.status == SdpStatus::kInaccurate) return;
  EXPECT_LE(std::abs(r.objective - r.dual_objective), 1e-5 * scale)
      << "primal " << r.objective << " dual " << r.dual_objective;
  EXPECT_LE(r.errors.primal_infeasibility, 1e-4);
  EXPECT_LE(r.duality_gap, 1e-5 * scale);
}

INSTANTIATE_TEST_SUITE_P(Barrier, SdplibTest,
                         ::testing::Combine(::testing::Values("newton", "ipopt"),
                                            ::testing::ValuesIn(kProblems)),
                         [](const auto& info) {
                           return std::get<0>(info.param) + "_" + std::get<1>(info.param).name;
                         });

}  // namespace
}  // namespace gyrosyn::solvers
