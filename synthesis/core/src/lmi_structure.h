// Internal: the gain-scheduled LMIs of docs/synthesis.md#the-lmis as a structured LMI problem over
// the matrix variables (X0, XP, Y0, YP, Z), in scaled coordinates x̃ = T x. Not a public header.
//
// Scaled data: Ã(θ) = T (A0 + θ pmax A1) T⁻¹, B̃ = T B, Q̃h = Qh T⁻¹, B̃w = T Bw; the variables
// are X̃ = T X T, Ỹ = Y T (so K = Y X⁻¹ = Ỹ X̃⁻¹ T), Z = Dz Z̃ Dz with Dz the column norms of
// T Bw (objective γ = trace(Z) = Σ Dz_i² Z̃_ii). Every LMI is a congruence of the
// plant-coordinate one, so feasibility and γ do not depend on T or Dz.
//
// Variable order (= SdpProblem variable order): X0, XP, Y0, YP, Z. XP is absent for `constant`;
// for `paper` it is the r×r variable V with X̃P = Ẽ V Ẽᵀ, Ẽ = T E D⁻¹, where E (n×r) puts V on
// the (h,h), (h,v), (v,h), (v,v) modal-position blocks and D = diag(√(T_h,i T_v,i)) keeps V
// well scaled; XP11 = D⁻¹ V D⁻¹ in plant coordinates.
//
// Blocks, per synthesis speed θ_k in ascending order: LMI1 at θ̇ = −ν/pmax, LMI1 at θ̇ = +ν/pmax
// (one LMI1 only when the two coincide: `constant`, or ν = 0), then LMI2:
//   LMI1 = blkdiag(0, I, R⁻¹) + He([−Ã; Q̃h; 0] X̃(θ) E0ᵀ) + He([−B̃; 0; I] Ỹ(θ) E0ᵀ)
//          + He(½θ̇ E0 X̃P E0ᵀ),                                   E0 = [I; 0; 0],
//   LMI2 = [[0, (B̃w Dz⁻¹)ᵀ], [B̃w Dz⁻¹, 0]] + He(½ E_Z Z̃ E_Zᵀ) + He(½ E_X X̃(θ) E_Xᵀ).
// The strict LMIs (≻ 0) of docs/synthesis.md#the-lmis are posed as ⪰ 0; the barrier solvers return
// strictly interior points.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/solvers/structured_lmi.h"
#include "gyrosyn/synthesis/gain_scheduling.h"

namespace gyrosyn::synthesis::internal {

struct GainScheduledStructure {
  solvers::StructuredLmiProblem problem;
  LyapunovStructure structure = LyapunovStructure::kAffine;
  std::vector<double> speeds;  ///< p_k, rad/s, ascending
  double pmax = 0.0;
  Eigen::VectorXd scale;    ///< T diagonal
  Eigen::VectorXd z_scale;  ///< Dz diagonal: Z = Dz Z̃ Dz (column norms of T Bw)
  Eigen::MatrixXd Bw;       ///< (n×nw), plant coordinates
  int n = 0, nu = 0, nw = 0;
  int x0 = -1, xp = -1, y0 = -1, yp = -1, z = -1;   ///< variable indices (xp = −1: constant)
  Eigen::MatrixXd xp_embedding;                     ///< paper only: Ẽ (n×r)
  Eigen::VectorXd xp_d;                             ///< paper only: D diagonal (r)
  std::vector<int> xp_positions_h, xp_positions_v;  ///< paper only: state indices of ξ_h, ξ_v
};

/// Synthesis speeds of docs/synthesis.md#the-lmis: `grid_points` equally spaced in [0, pmax] plus
/// extra_speeds, sorted, duplicates (within 1e-12·pmax) removed.
std::vector<double> SynthesisSpeeds(const model::LpvPlant& plant, const SynthesisOptions& opts);

/// Validates plant and options (std::invalid_argument naming the field and rule) and builds the
/// structured LMIs at `speeds` (rad/s, each in [0, pmax]).
GainScheduledStructure BuildStructure(const model::LpvPlant& plant, const SynthesisOptions& opts,
                                      const std::vector<double>& speeds);

/// Decision variables in plant coordinates from the flat x of `s.problem`.
LyapunovSolution ExtractSolution(const GainScheduledStructure& s, const Eigen::VectorXd& x);

/// Flat scaled x of a plant-coordinate solution (XP projected onto the structure: ignored for
/// `constant`, its ξ_h×ξ_h block for `paper`). False when the sizes do not match.
bool FlattenSolution(const GainScheduledStructure& s, const LyapunovSolution& solution,
                     Eigen::VectorXd* x);

}  // namespace gyrosyn::synthesis::internal
