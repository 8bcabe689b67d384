// Rotor description (TOML) and its finite-element assembly (SPEC §2).
//
// Conventions (SPEC §2.1-2.5), SI units throughout:
//   per plane q_h = [h1 θh1 … hn θhn], q_v = [v1 θv1 … vn θvn] (2n DOFs each, n = nodes);
//   M q̈ + (C + G(p)) q̇ + K q = F u, q = [q_h; q_v], G(p) = p·[[0, −Jp], [Jp, 0]];
//   inputs u = [i_h,1 … i_h,nb, i_v,1 … i_v,nb] (A); outputs y = [y_h; y_v] (m).
// Bad input throws std::invalid_argument whose message names the file, key and rule.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>

namespace gyrosyn::model {

/// One lumped element (SPEC §2.1): a cylinder of length `length` (m) and radius `radius` (m).
struct ElementSpec {
  double length = 0.0;
  double radius = 0.0;
  std::optional<double> mass;  ///< kg; default ρ π r² l
};

/// Optional distributed shaft segment (consistent mass + gyroscopic matrices, SPEC §2.1).
///
/// How segments and lumped elements combine: the lumped elements 1..n0 come first (nodes at
/// their centres, joined by massless beams of length a_k). The segments then continue the node
/// chain from the LAST lumped node (shared node; its lumped mass stays there), each adding
/// `elements` nodes spaced `length / elements` apart; without lumped elements the first segment
/// starts at a new node at x = 0. Node numbers (bearings, sensors, unbalance) count this chain,
/// 1-based. Each segment element is a uniform Euler–Bernoulli beam of diameter d: stiffness of
/// SPEC §2.1 with EI = E π d⁴/64, consistent translational mass (ρA), consistent rotary inertia
/// ρI ∫N'ᵀN' and consistent polar inertia Jp = 2ρI ∫N'ᵀN' (enters G(p) like the lumped Jp).
struct ShaftSegmentSpec {
  double length = 0.0;                     ///< m, total length of the segment
  double diameter = 0.0;                   ///< m, outer diameter
  int elements = 1;                        ///< number of beam elements the segment is meshed into
  std::string theory = "euler-bernoulli";  ///< "euler-bernoulli" | "timoshenko"
};

/// Everything a rotor file says, validated but not yet assembled.
struct RotorSpec {
  std::string source = "<compiled-in mbc500>";  ///< file name, for messages
  std::string name = "rotor";
  double youngs_modulus = 0.0;  ///< Pa
  double density = 0.0;         ///< kg/m³
  double shear_modulus = 0.0;   ///< Pa, only for Timoshenko segments (0 = E / 2.6)
  double shaft_diameter = 0.0;  ///< m
  std::vector<ElementSpec> elements;
  std::vector<ShaftSegmentSpec> shaft_segments;  ///< appended after `elements` when given
  std::vector<int> bearing_elements;             ///< 1-based node numbers
  std::vector<int> sensor_elements;              ///< 1-based; empty = bearing_elements
  double force_constant = 0.0;                   ///< k_sf, N·m²/A²
  double bias_current = 0.0;                     ///< b, A
  double nominal_gap = 0.0;                      ///< G0, m
  double modal_damping = 0.0;                    ///< ζ
  double max_speed = 0.0;                        ///< p_max, rad/s
  double run_up_acceleration = 26.1;             ///< rad/s², [speed] acceleration
  int unbalance_element = 0;                     ///< 1-based; 0 = no unbalance
  double unbalance_magnitude = 0.0;              ///< U, kg·m
  double unbalance_phase = 0.0;                  ///< φ0, rad
};

/// Parses rotor TOML text. `source` is used in error messages ("file: key: rule").
RotorSpec ParseRotorSpec(std::string_view toml_text, const std::string& source);
/// Reads and parses a rotor file; throws std::invalid_argument naming the file on any error.
RotorSpec LoadRotorSpec(const std::string& path);
/// The compiled-in MBC500 stand-in (model/rotors/mbc500.toml, SPEC §3).
RotorSpec DefaultRotorSpec();
/// The heavy-disk variant (model/rotors/mbc500_heavy.toml, SPEC §3), also compiled in.
RotorSpec HeavyDiskRotorSpec();
/// TOML text of the two compiled-in rotors (e.g. to save next to results for provenance).
std::string_view DefaultRotorToml();
std::string_view HeavyDiskRotorToml();
/// `path` empty → DefaultRotorSpec(), otherwise LoadRotorSpec(path).
RotorSpec LoadRotorSpecOrDefault(const std::string& path);

/// AMB linearisation (SPEC §2.3).
struct BearingLinearisation {
  double ki = 0.0;                ///< current gain 4 k_sf b / G0², N/A
  double kx_h = 0.0;              ///< negative stiffness, horizontal, N/m
  double kx_v = 0.0;              ///< negative stiffness, vertical, N/m
  double steady_current_v = 0.0;  ///< I_v = m g / (nb ki), A
};

/// Assembled rotor (SPEC §2). Per-plane matrices are (2n×2n) and sparse so that fine meshes fit;
/// dense copies are cheap for the default rotor. The damping C is stored as the low-rank
/// factor form C = (M Φd) diag(c) (M Φd)ᵀ over the damped flexible modes Φd (2n×k).
struct RotorModel {
  RotorSpec spec;
  int nodes = 0;            ///< n
  int dofs_per_plane = 0;   ///< 2n
  double total_mass = 0.0;  ///< kg
  BearingLinearisation bearings;
  Eigen::SparseMatrix<double> M;   ///< mass, (2n×2n), same both planes
  Eigen::SparseMatrix<double> K0;  ///< shaft stiffness, (2n×2n)
  Eigen::SparseMatrix<double> Kh;  ///< K0 − AMB negative stiffness, horizontal
  Eigen::SparseMatrix<double> Kv;  ///< K0 − AMB negative stiffness, vertical
  Eigen::SparseMatrix<double> Jp;  ///< polar inertia / gyroscopic coupling, (2n×2n)
  Eigen::MatrixXd damping_modes;   ///< Φd (2n×k), mass-normalised flexible modes of (K0, M)
  Eigen::VectorXd damping_coeffs;  ///< 2 ζ ω_i for those modes (k)
  Eigen::MatrixXd F;               ///< (2n×nb) force input per plane: ki·e_j (N/A)
  Eigen::MatrixXd Cq;              ///< (ns×2n) sensor map per plane: e_jᵀ
  /// Ascending free–free ω of (K0, M), rad/s (rigid modes ≈ 0 included). All 2n modes for up to
  /// 200 nodes; the lowest 24 (sparse shift-invert solver) for finer meshes, and then only those
  /// flexible modes are damped.
  Eigen::VectorXd free_free;
  int unbalance_dof = -1;          ///< 0-based displacement DOF of the unbalance node, or −1
  Eigen::VectorXd node_positions;  ///< axial node positions x (n), m; node 1 at l_1 / 2

  int num_bearings() const { return static_cast<int>(F.cols()); }
  int num_sensors() const { return static_cast<int>(Cq.rows()); }
  /// Dense damping matrix C (2n×2n). Only for moderate meshes.
  Eigen::MatrixXd DampingDense() const;
};

/// Assembles M, K0, Kh, Kv, Jp, C, F, Cq. Throws std::invalid_argument for a non-physical rotor
/// (e.g. steady current I_v ≥ bias b), naming the source file and the rule.
RotorModel AssembleRotor(const RotorSpec& spec);

}  // namespace gyrosyn::model
