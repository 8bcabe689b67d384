// Gain-scheduled LQ synthesis from parameter-dependent LMIs (docs/synthesis.md#the-lmis). The LMIs
// themselves are built in lmi_structure.cpp as a structured LMI problem; here they are exported,
// solved and read back.
#include "gyrosyn/synthesis/gain_scheduling.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "gyrosyn/solvers/barrier.h"
#include "gyrosyn/solvers/solver_registry.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "lmi_structure.h"

namespace gyrosyn::synthesis {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// The one table of names per enum: ToString, Parse* and *Names read it.
constexpr std::pair<LyapunovStructure, const char*> kLyapunovNames[] = {
    {LyapunovStructure::kAffine, "affine"},
    {LyapunovStructure::kConstant, "constant"},
    {LyapunovStructure::kPaper, "paper"}};
constexpr std::pair<GammaMode, const char*> kGammaModeNames[] = {{GammaMode::kPhysical, "physical"},
                                                                 {GammaMode::kPaper, "paper"}};

template <typename Enum, size_t N>
std::string NameOf(const std::pair<Enum, const char*> (&table)[N], Enum value) {
  for (const auto& [v, name] : table) {
    if (v == value) return name;
  }
  return table[0].second;
}

template <typename Enum, size_t N>
std::vector<std::string> NamesOf(const std::pair<Enum, const char*> (&table)[N]) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.push_back(entry.second);
  return names;
}

template <typename Enum, size_t N>
Enum Parse(const std::pair<Enum, const char*> (&table)[N], const std::string& name,
           const std::string& what) {
  std::string expected;
  for (size_t i = 0; i < N; ++i) {
    if (name == table[i].second) return table[i].first;
    expected += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + table[i].second;
  }
  throw std::invalid_argument(what + ": unknown value '" + name + "' (expected " + expected + ")");
}

std::string Number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

std::string ToString(LyapunovStructure s) { return NameOf(kLyapunovNames, s); }
std::string ToString(GammaMode m) { return NameOf(kGammaModeNames, m); }
std::vector<std::string> LyapunovStructureNames() { return NamesOf(kLyapunovNames); }
std::vector<std::string> GammaModeNames() { return NamesOf(kGammaModeNames); }
LyapunovStructure ParseLyapunovStructure(const std::string& name) {
  return Parse(kLyapunovNames, name, "lyapunov");
}
GammaMode ParseGammaMode(const std::string& name) {
  return Parse(kGammaModeNames, name, "gamma_mode");
}

std::vector<FieldError> SynthesisOptions::Check() const {
  std::vector<FieldError> errors;
  if (grid_points < 2 || grid_points > kMaxGridPoints) {
    errors.push_back({"synthesis.grid_points", "must be an integer ≥ 2 (and ≤ " +
                                                   std::to_string(kMaxGridPoints) + "), got " +
                                                   std::to_string(grid_points)});
  }
  if (!(rate >= 0.0) || !std::isfinite(rate)) {
    errors.push_back({"synthesis.rate", "must be a finite number ≥ 0, got " + Number(rate)});
  }
  if (threads < 1 || threads > 256) {
    errors.push_back(
        {"synthesis.threads", "must be an integer in [1, 256], got " + std::to_string(threads)});
  }
  const std::pair<const char*, double> refs[] = {
      {"weights.displacement_ref", weights.displacement_ref},
      {"weights.velocity_ref", weights.velocity_ref},
      {"weights.current_ref", weights.current_ref},
      {"weights.sensor_noise", weights.sensor_noise}};
  for (const auto& [key, value] : refs) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      errors.push_back({key, "must be a finite number > 0, got " + Number(value)});
    }
  }
  if (solvers::FindSdpSolver(solver) == nullptr) {
    errors.push_back({"synthesis.solver", solvers::UnknownSdpSolverMessage(solver)});
  }
  if (!std::isfinite(lq_speed) || lq_speed < 0.0) {
    errors.push_back({"synthesis.lq_speed",
                      "must be a finite speed ≥ 0 (and ≤ p_max), got " + Number(lq_speed)});
  }
  for (double p : extra_speeds) {
    if (!std::isfinite(p) || p < 0.0) {
      errors.push_back({"synthesis.extra_speeds", Number(p) + " is not a speed ≥ 0"});
      break;
    }
  }
  return errors;
}

void SynthesisOptions::Validate() const {
  const std::vector<FieldError> errors = Check();
  if (!errors.empty()) throw std::invalid_argument(errors.front().ToString());
}

Eigen::MatrixXd LyapunovSolution::Gain(double p, double pmax) const {
  assert(pmax > 0.0);
  const double theta = p / pmax;
  MatrixXd X = X0;
  if (XP.size() != 0) X += theta * XP;
  MatrixXd Y = Y0;
  if (YP.size() != 0) Y += theta * YP;
  // K = Y X⁻¹ with X symmetric positive definite: K = (X⁻¹ Yᵀ)ᵀ.
  Eigen::LDLT<MatrixXd> ldlt(X);
  return ldlt.solve(Y.transpose()).transpose();
}

GainScheduledLmi BuildGainScheduledLmi(const model::LpvPlant& plant, const SynthesisOptions& opts) {
  const internal::GainScheduledStructure s =
      internal::BuildStructure(plant, opts, internal::SynthesisSpeeds(plant, opts));
  GainScheduledLmi out;
  std::ostringstream name;
  name << "gyrosyn gain-scheduled LMIs: n=" << s.n << " nu=" << s.nu << " nw=" << s.nw
       << " grid=" << s.speeds.size() << " lyapunov=" << ToString(opts.lyapunov)
       << " gamma_mode=" << ToString(opts.gamma_mode) << " rate=" << opts.rate;
  out.sdp = s.problem.ToSdp(name.str());
  out.speeds = s.speeds;
  out.scale = s.scale;
  out.Bw = s.Bw;
  out.n = s.n;
  out.nu = s.nu;
  out.nw = s.nw;
  return out;
}

namespace {

// Smallest eigenvalue of every block of `problem` at x (in the problem's scaled coordinates).
double MinBlockEigenvalue(const solvers::StructuredLmiProblem& problem, const VectorXd& x) {
  double lowest = std::numeric_limits<double>::infinity();
  for (int j = 0; j < static_cast<int>(problem.blocks().size()); ++j) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(problem.BlockValue(j, x), Eigen::EigenvaluesOnly);
    lowest = std::min(lowest, eig.eigenvalues()(0));
  }
  return lowest;
}

// A strictly feasible start from a previous solution, or false. Shrinks (X, Y) by α = 1/(1+ε)
// (LMI1 becomes α(L − αQ) with L linear and Q the quadratic part: strictly feasible when the old
// solution was feasible) and enlarges Z to (Z + δI)/α for LMI2.
bool WarmStart(const internal::GainScheduledStructure& s, const LyapunovSolution& previous,
               solvers::LmiBarrier* barrier, VectorXd* x) {
  VectorXd flat;
  if (!internal::FlattenSolution(s, previous, &flat)) return false;
  if (!flat.allFinite()) return false;
  double value = 0.0;
  for (double eps : {0.0, 1e-4, 1e-3, 1e-2, 1e-1}) {
    const double alpha = 1.0 / (1.0 + eps);
    LyapunovSolution trial = previous;
    trial.X0 *= alpha;
    if (trial.XP.size() != 0) trial.XP *= alpha;
    trial.Y0 *= alpha;
    trial.YP *= alpha;
    const double delta = eps * std::max(1e-12, previous.Z.trace() / previous.Z.rows());
    trial.Z = (previous.Z + delta * MatrixXd::Identity(s.nw, s.nw)) / alpha;
    if (!internal::FlattenSolution(s, trial, &flat)) return false;
    if (barrier->Evaluate(flat, &value)) {
      *x = flat;
      return true;
    }
  }
  return false;
}

}  // namespace

SynthesisResult SynthesiseGainScheduled(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                        const LyapunovSolution* warm_start) {
  const internal::GainScheduledStructure s =
      internal::BuildStructure(plant, opts, internal::SynthesisSpeeds(plant, opts));
  SynthesisResult result;
  result.speeds = s.speeds;

  solvers::StructuredLmiBarrier barrier(s.problem);
  VectorXd start;
  const bool warm = warm_start != nullptr && WarmStart(s, *warm_start, &barrier, &start);

  solvers::SdpOptions sdp_options;
  if (warm) sdp_options.warm_start = &start;
  sdp_options.progress = opts.progress;
  sdp_options.cancel = opts.cancel;
  sdp_options.threads = opts.threads;
  // Every backend by name from the solver registry, on the structured problem (native for
  // ipopt, newton, fast and fast-barrier; the external programs get its SDPA form).
  result.solver = solvers::MakeSdpSolver(opts.solver)->Solve(s.problem, sdp_options);
  std::string fallback_note;
  if (const auto it = result.solver.details.find("fallback"); it != result.solver.details.end()) {
    fallback_note = it->second;
  }

  const solvers::SdpResult& r = result.solver;
  const bool have_x = r.x.size() == s.problem.num_vars() && r.x.allFinite();
  if (have_x) {
    result.solution = internal::ExtractSolution(s, r.x);
    result.gamma = result.solution.Z.trace();
    for (double p : s.speeds) result.K.push_back(result.solution.Gain(p, plant.pmax));
  }
  std::ostringstream message;
  if (r.status == solvers::SdpStatus::kOptimal && have_x) {
    result.status = Status::Ok();
  } else if (r.status == solvers::SdpStatus::kInaccurate && have_x) {
    // Accept a reduced-accuracy solution only if it satisfies the LMIs at the grid points.
    const double lowest = MinBlockEigenvalue(s.problem, r.x);
    const bool accepted = lowest >= -1e-9;
    result.status = accepted ? Status::Ok() : Status::Failure(StatusCode::kSolverFailed, "");
    message << "solver status inaccurate; LMI minimum eigenvalue " << lowest
            << (accepted ? " (accepted)" : " (rejected)");
  } else {
    message << "solver " << r.backend << ": " << solvers::ToString(r.status);
    if (!r.backend_status.empty()) message << " (" << r.backend_status << ")";
    if (!r.message.empty()) message << ": " << r.message;
  }
  if (!fallback_note.empty()) message << (message.tellp() > 0 ? "; " : "") << fallback_note;
  if (warm_start != nullptr) {
    message << (message.tellp() > 0 ? "; " : "")
            << (warm ? "warm-started" : "warm start not strictly feasible, cold start");
  }
  if (r.status == solvers::SdpStatus::kCancelled) {
    result.status = Status::Failure(StatusCode::kCancelled, message.str());
  } else if (result.status.ok()) {
    result.note = message.str();
  } else {
    result.status = Status::Failure(StatusCode::kSolverFailed, message.str());
  }
  return result;
}

LmiCheck CheckLmis(const model::LpvPlant& plant, const SynthesisOptions& opts,
                   const LyapunovSolution& solution, double p) {
  // The LMIs at p in the scaled coordinates of the synthesis (a congruence of the plant-coordinate
  // LMIs, so the sign of the eigenvalues is the same; the values are better conditioned). The
  // full XP of the solution is used (affine layout), which for `constant` (XP = 0) and `paper`
  // (XP supported on positions) gives exactly the synthesised matrices.
  SynthesisOptions check = opts;
  check.lyapunov = opts.lyapunov == LyapunovStructure::kConstant ? LyapunovStructure::kConstant
                                                                 : LyapunovStructure::kAffine;
  check.extra_speeds.clear();
  if (!(p >= 0.0 && p <= plant.pmax)) {
    std::ostringstream msg;
    msg << "CheckLmis: speed " << p << " rad/s is outside [0, pmax = " << plant.pmax << "]";
    throw std::invalid_argument(msg.str());
  }
  const internal::GainScheduledStructure s = internal::BuildStructure(plant, check, {p});
  VectorXd x;
  if (!internal::FlattenSolution(s, solution, &x)) {
    throw std::invalid_argument(
        "CheckLmis: solution sizes do not match the plant (n = " + std::to_string(s.n) +
        ", nu = " + std::to_string(s.nu) + ", nw = " + std::to_string(s.nw) + ")");
  }
  LmiCheck out;
  out.lmi1_min_eig = std::numeric_limits<double>::infinity();
  out.lmi2_min_eig = std::numeric_limits<double>::infinity();
  const int blocks = static_cast<int>(s.problem.blocks().size());
  for (int j = 0; j < blocks; ++j) {
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(s.problem.BlockValue(j, x), Eigen::EigenvaluesOnly);
    const double lowest = eig.eigenvalues()(0);
    if (j == blocks - 1) {
      out.lmi2_min_eig = lowest;  // LMI2 is the last block of a speed
    } else {
      out.lmi1_min_eig = std::min(out.lmi1_min_eig, lowest);
    }
  }
  return out;
}

}  // namespace gyrosyn::synthesis
