// Verification of a gain-scheduled design (docs/synthesis.md#verification), always run and always
// reported:
//   (1) LMI1/LMI2 minimum eigenvalues (CheckLmis) on a dense grid of (grid_points − 1)·10 + 1
//       equally spaced speeds in [0, pmax] (the affine structure certifies grid points only);
//   (2) closed-loop eigenvalues of the reduced plant with the observer-based controller;
//   (3) the same on the FULL model — spillover of truncated modes can destabilise it, reported
//       loudly (full_stable = false and the speeds), never hidden; also for the LQ controller.
//
// Closed loop with a true plant (At(p), Bt, Ct) and the controller designed on (Ar(p), Br, Cr):
//   [ẋ ]   [ At(p)     Bt K           ] [x ]      u = K x̂,
//   [x̂'] = [ L Ct      Ar(p̂) + Br K − L Cr ] [x̂],  x̂' = Ar(p̂) x̂ + Br u + L (y − Cr x̂).
// The scheduled controller uses p̂ = p and K(p), L(p) interpolated from the table; the LQ
// controller is LTI (p̂ = lq.p, fixed K and L).
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/synthesis/gain_scheduling.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::synthesis {

/// Max Re of the full-model closed-loop eigenvalues per speed, GS and LQ (lq empty: none).
struct FullModelPoles {
  std::vector<double> speeds, gs_max_real, lq_max_real;
  /// Per speed: the values are the full model's (empty: all are). Elsewhere they are a
  /// verification model's (deployment.h, FullPoles::kGrid) and `error` is its measured error.
  std::vector<bool> exact;
  double error = 0.0;
};

struct VerificationOptions {
  int density = 10;  ///< dense grid = (grid_points − 1)·density + 1 speeds
  /// An LMI counts as violated where its minimum eigenvalue (CheckLmis, evaluated in the
  /// synthesis' well-conditioned scaled coordinates) is below −lmi_tolerance.
  double lmi_tolerance = 1e-8;
  /// Polled once per speed when set; when raised the scan / verification stops early and says
  /// `cancelled` (its numbers are then incomplete and must not be used).
  const std::atomic<bool>* cancel = nullptr;
  /// Threads the dense speeds of checks 2 and 3 are shared among (each speed alone, combined in
  /// speed order: the report is the same for any count).
  int threads = 1;
  /// Check 3 computed elsewhere: the deployment checks' nominal loops (NominalLoops,
  /// deployment.h) are the same closed-loop matrices, eigendecomposed there anyway. Used when
  /// its speeds are the dense speeds exactly; a NaN entry (QR failure there) is computed here.
  const FullModelPoles* full_poles = nullptr;
};

/// (grid_points − 1)·density + 1 equally spaced speeds in [0, pmax] (ends exact).
std::vector<double> DenseVerificationSpeeds(double pmax, int grid_points, int density = 10);

/// The observer-based closed-loop matrix above ((nt + nr) square).
Eigen::MatrixXd ObserverClosedLoop(const model::LpvPlant& truth, double p,
                                   const model::LpvPlant& design, double p_observer,
                                   const Eigen::MatrixXd& K, const Eigen::MatrixXd& L);

/// Dense LMI check (1): minimum eigenvalues at `speeds` and the speeds that violate.
struct LmiScan {
  std::vector<double> speeds;
  std::vector<double> lmi1_min_eig, lmi2_min_eig;
  double min_eig = 0.0;                  ///< min over speeds and both LMIs
  std::vector<double> violation_speeds;  ///< speeds with min eig below the threshold
  /// Local minima of the violating stretches: one representative speed per stretch.
  std::vector<double> violation_minima;
  bool cancelled = false;  ///< stopped by VerificationOptions::cancel; incomplete
  bool ok() const { return !cancelled && violation_speeds.empty(); }
};
LmiScan ScanLmis(const model::LpvPlant& plant, const SynthesisOptions& opts,
                 const LyapunovSolution& solution, const std::vector<double>& speeds,
                 const VerificationOptions& vopts = {});

struct SpeedVerification {
  double p = 0.0;
  double lmi1_min_eig = 0.0, lmi2_min_eig = 0.0;
  double reduced_max_real = 0.0;  ///< s⁻¹
  double full_max_real = 0.0;     ///< s⁻¹ (0 when no full model)
  double lq_full_max_real = 0.0;  ///< s⁻¹ (0 when no full model / no LQ controller)
};

struct VerificationReport {
  std::vector<SpeedVerification> points;
  double lmi_min_eig = 0.0;
  double reduced_max_real = 0.0;
  double full_max_real = 0.0;
  double lq_full_max_real = 0.0;
  bool lmi_ok = false;
  bool reduced_stable = false;
  bool full_checked = false;
  bool full_stable = false;
  bool lq_checked = false;
  bool lq_full_stable = false;
  /// Dense speeds whose check-3 values are the full model's own: all of them unless
  /// VerificationOptions::full_poles came from a verification model at some speeds
  /// (FullModelPoles::exact), whose measured error is full_poles_error.
  int full_exact_speeds = 0;
  double full_poles_error = 0.0;
  std::vector<double> lmi_violation_speeds;
  std::vector<double> reduced_unstable_speeds;
  std::vector<double> full_unstable_speeds;
  std::vector<double> lq_unstable_speeds;
  bool cancelled = false;  ///< stopped by VerificationOptions::cancel; incomplete, not passed
  /// (0) What the verdict relies on, as stored: K(p_k) = Y(p_k) X(p_k)⁻¹ at every table speed,
  /// γ = trace(Z) > 0, γ lower bound ≤ γ, and the LMIs at the synthesis grid points (where the
  /// solver enforced them). One line per broken rule; empty = consistent.
  std::vector<std::string> inconsistencies;
  bool consistent() const { return inconsistencies.empty(); }

  /// Everything passed that was checked (LMIs, reduced and full closed loop).
  bool passed() const {
    return !cancelled && consistent() && lmi_ok && reduced_stable && (!full_checked || full_stable);
  }
  /// Every closed loop checked is stable (the LMIs may still fail between grid points).
  bool stable() const { return !cancelled && reduced_stable && (!full_checked || full_stable); }
  /// "passed" (everything holds), "not_certified" (closed loops stable, but the gridded LMIs
  /// fail between grid points, so γ is guaranteed only for the synthesis grid; --certify
  /// refines the grid), "failed" (a closed loop is unstable, or a stored quantity is not what
  /// the solution gives: the table was altered or does not belong to its solution).
  std::string verdict() const;
  VerificationSummary Summary() const;
  /// Human-readable verdict; spillover is printed as a loud WARNING block.
  std::string Report() const;
};

/// The consistency check (0) alone (see VerificationReport::inconsistencies). Relative
/// tolerances: 1e-6 for K and γ (a JSON round trip keeps 17 digits), `vopts.lmi_tolerance` for
/// the LMIs at the grid points.
std::vector<std::string> CheckStoredQuantities(const GainTable& table,
                                               const VerificationOptions& vopts = {});

/// Runs (0)–(3) for `table` (its plant, options, Lyapunov solution, K/L schedule and LQ
/// controller). `full` may be null (then (3) is skipped and full_checked = false).
VerificationReport VerifyGainTable(const GainTable& table, const model::LpvPlant* full,
                                   const VerificationOptions& vopts = {});

/// --certify (docs/synthesis.md#verification): solve; where the dense LMI check finds violations
/// between grid points, add the worst speed of each violating stretch to
/// SynthesisOptions::extra_speeds and re-solve warm-started, until the check passes or `max_rounds`
/// re-solves were made.
struct CertifiedSynthesis {
  SynthesisResult result;    ///< the last solve
  SynthesisOptions options;  ///< with the added extra_speeds
  LmiScan scan;              ///< dense check of the last solution
  int rounds = 0;            ///< re-solves made (0 = the first solve passed)
  bool certified = false;    ///< dense check passed
  bool cancelled = false;    ///< vopts.cancel (or the solver's cancel flag) stopped it
  std::vector<double> added_speeds;
  double total_seconds = 0.0;  ///< solver time summed over all solves
  int total_iterations = 0;    ///< solver iterations summed over all solves
  std::string message;         ///< "certified after N refinement rounds" / "limit reached …"
};
/// `warm_start` (may be null) starts the first solve, as in SynthesiseGainScheduled.
CertifiedSynthesis SynthesiseCertified(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                       int max_rounds = 5, const VerificationOptions& vopts = {},
                                       const LyapunovSolution* warm_start = nullptr);

}  // namespace gyrosyn::synthesis
