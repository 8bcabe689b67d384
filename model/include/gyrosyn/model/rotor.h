// Rotor description (TOML) and its finite-element assembly (docs/model.md, docs/rotors.md).
//
// Conventions, SI units throughout:
//   per plane q_h = [h1 θh1 … hn θhn], q_v = [v1 θv1 … vn θvn] (2n DOFs each, n = nodes,
//   θ = dw/dx in both planes);
//   M q̈ + (C + G(p)) q̇ + K q = F u, q = [q_h; q_v], G(p) = p·[[0, −Jp], [Jp, 0]];
//   K = [[Kh, Khv], [Kvh, Kv]], C = [[C_m + Ch, Chv], [Cvh, C_m + Cv]] (C_m modal damping, the
//   rest from passive supports; the off-diagonal blocks are the supports' cross coupling);
//   inputs u = [i_h,1 … i_h,nb, i_v,1 … i_v,nb] (A); outputs y = [y_h; y_v] (m).
// Under this G(p) the spin and the forward whirl turn from v towards h.
// Bad input throws std::invalid_argument whose message names the file, key and rule.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>

namespace gyrosyn::model {

/// One lumped element (docs/model.md): a cylinder of length `length` (m) and radius `radius` (m).
struct ElementSpec {
  double length = 0.0;
  double radius = 0.0;
  std::optional<double> mass;  ///< kg; default ρ π r² l
};

/// Optional distributed shaft segment (consistent mass + gyroscopic matrices, docs/rotors.md).
///
/// How segments and lumped elements combine: the lumped elements 1..n0 come first (nodes at
/// their centres, joined by massless beams of length a_k). The segments then continue the node
/// chain from the LAST lumped node (shared node; its lumped mass stays there), each adding
/// `elements` nodes spaced `length / elements` apart; without lumped elements the first segment
/// starts at a new node at x = 0. Node numbers (bearings, sensors, unbalance) count this chain,
/// 1-based. Each segment element is a uniform beam of diameter d, A = π d²/4, I = π d⁴/64:
///  - "euler-bernoulli": cubic Hermite stiffness (EI = E I), consistent translational mass (ρA),
///    consistent rotary inertia ρI ∫N'ᵀN' and consistent polar inertia Jp = 2ρI ∫N'ᵀN' (enters
///    G(p) like the lumped Jp);
///  - "timoshenko": the shear-deformable element of Nelson (1980) / Friedman & Kosmatka (1993) with
///    Φ = 12 E I / (κ G A L²) (element length L), G = [material] shear_modulus (default E / 2.6),
///    ν = E / (2G) − 1 and the shear coefficient of a solid circular section
///    κ = 6 (1 + ν) / (7 + 6ν) (Cowper 1966); Φ → 0 gives the Euler–Bernoulli element.
struct ShaftSegmentSpec {
  double length = 0.0;                     ///< m, total length of the segment
  double diameter = 0.0;                   ///< m, outer diameter
  int elements = 1;                        ///< number of beam elements the segment is meshed into
  std::string theory = "euler-bernoulli";  ///< "euler-bernoulli" | "timoshenko"
};

/// Rigid disk `[[disk]]` at a node (impeller, thrust disk, coupling hub, motor rotor, …).
/// Either given by its mass properties, or by its geometry (an annulus of width w, inner and outer
/// diameters d, D) with the material density (or its own `density`):
///   m = ρ π (D² − d²) w / 4,  I_p = m (D² + d²) / 8,  I_d = I_p / 2 + m w² / 12.
/// m adds to the displacement DOF of the node, I_d to its rotation DOF, I_p to Jp (G(p)).
struct DiskSpec {
  int node = 0;                    ///< 1-based node of the chain
  double mass = 0.0;               ///< m, kg
  double polar_inertia = 0.0;      ///< I_p, kg·m²
  double diametral_inertia = 0.0;  ///< I_d, kg·m² (about a diameter through the disk centre)
  /// Geometry the mass properties were computed from (all 0 when given as mass properties).
  double width = 0.0, inner_diameter = 0.0, outer_diameter = 0.0;  ///< m
};

/// Passive linear support `[[support]]` at a node (rolling-element or fluid bearing, seal,
/// squeeze-film damper, compliant touchdown mount, …): the force on the rotor is
///   [f_h; f_v] = −[[k_h, k_hv], [k_vh, k_v]] [h; v] − [[c_h, c_hv], [c_vh, c_v]] [ḣ; v̇]
/// at the node's displacement DOFs (no moment). Speed independent.
struct SupportSpec {
  int node = 0;                   ///< 1-based node of the chain
  double k_h = 0.0, k_v = 0.0;    ///< direct stiffness, N/m
  double c_h = 0.0, c_v = 0.0;    ///< direct damping, N·s/m
  double k_hv = 0.0, k_vh = 0.0;  ///< cross-coupled stiffness, N/m (k_hv: h-force from v)
  double c_hv = 0.0, c_vh = 0.0;  ///< cross-coupled damping, N·s/m
  bool cross_coupled() const { return k_hv != 0.0 || k_vh != 0.0 || c_hv != 0.0 || c_vh != 0.0; }
};

/// Everything a rotor file says, validated but not yet assembled.
// The largest chain a rotor file may describe (nodes = elements + 1 for shaft segments): a bound
// far above any rotordynamic model (a few hundred nodes) that keeps every count inside an int.
inline constexpr int kMaxRotorNodes = 100000;

struct RotorSpec {
  std::string source = "<compiled-in mbc500>";  ///< file name, for messages
  std::string name = "rotor";
  double youngs_modulus = 0.0;  ///< Pa
  double density = 0.0;         ///< kg/m³
  /// Pa, only for Timoshenko segments (0 = E / 2.6, i.e. ν = 0.3); ν = E / (2G) − 1.
  double shear_modulus = 0.0;
  double shaft_diameter = 0.0;  ///< m
  std::vector<ElementSpec> elements;
  std::vector<ShaftSegmentSpec> shaft_segments;  ///< appended after `elements` when given
  std::vector<DiskSpec> disks;                   ///< [[disk]], in file order
  std::vector<SupportSpec> supports;             ///< [[support]], in file order
  /// 1-based AMB node numbers; empty = no magnetic bearings (no [bearings] table): the rotor can
  /// be analysed (`gyrosyn model`) but not reduced or controlled.
  std::vector<int> bearing_elements;
  std::vector<int> sensor_elements;   ///< 1-based, any node; empty = bearing_elements
  double force_constant = 0.0;        ///< k_sf, N·m²/A²
  double bias_current = 0.0;          ///< b, A
  double nominal_gap = 0.0;           ///< G0, m
  double modal_damping = 0.0;         ///< ζ
  double max_speed = 0.0;             ///< p_max, rad/s
  double run_up_acceleration = 26.1;  ///< rad/s², [speed] acceleration
  int unbalance_element = 0;          ///< 1-based; 0 = no unbalance
  double unbalance_magnitude = 0.0;   ///< U, kg·m
  double unbalance_phase = 0.0;       ///< φ0, rad
};

/// Parses rotor TOML text. `source` is used in error messages ("file: key: rule").
RotorSpec ParseRotorSpec(std::string_view toml_text, const std::string& source);
/// Reads and parses a rotor file; throws std::invalid_argument naming the file on any error.
RotorSpec LoadRotorSpec(const std::string& path);
/// The compiled-in MBC500 stand-in (model/rotors/mbc500.toml, docs/rotors.md).
RotorSpec DefaultRotorSpec();
/// The heavy-disk variant (model/rotors/mbc500_heavy.toml, docs/rotors.md), also compiled in.
RotorSpec HeavyDiskRotorSpec();
/// TOML text of the two compiled-in rotors (e.g. to save next to results for provenance).
std::string_view DefaultRotorToml();
std::string_view HeavyDiskRotorToml();
/// `path` empty → DefaultRotorSpec(), otherwise LoadRotorSpec(path).
RotorSpec LoadRotorSpecOrDefault(const std::string& path);

/// AMB linearisation (docs/model.md). The AMBs carry the rotor's whole weight (passive supports
/// are linearised about an unloaded state).
struct BearingLinearisation {
  double ki = 0.0;                ///< current gain 4 k_sf b / G0², N/A
  double kx_h = 0.0;              ///< negative stiffness, horizontal, N/m
  double kx_v = 0.0;              ///< negative stiffness, vertical, N/m
  double steady_current_v = 0.0;  ///< I_v = m g / (nb ki), A
};

/// Matrices of the passive supports beyond the direct stiffness (which is part of Kh, Kv), per
/// plane (2n×2n), entries on displacement DOFs only. All empty-pattern when there are none.
struct SupportMatrices {
  Eigen::SparseMatrix<double> Ch, Cv;    ///< direct damping c_h, c_v
  Eigen::SparseMatrix<double> Khv, Kvh;  ///< cross stiffness: h-plane force from v, and back
  Eigen::SparseMatrix<double> Chv, Cvh;  ///< cross damping
  bool damped = false;                   ///< any c_h, c_v ≠ 0
  bool cross_coupled = false;            ///< any k_hv, k_vh, c_hv, c_vh ≠ 0
};

/// Assembled rotor (docs/model.md). Per-plane matrices are (2n×2n) and sparse so that fine meshes
/// fit; dense copies are cheap for the default rotor. The damping C is stored as the low-rank
/// factor form C = (M Φd) diag(c) (M Φd)ᵀ over the damped flexible modes Φd (2n×k).
struct RotorModel {
  RotorSpec spec;
  int nodes = 0;            ///< n
  int dofs_per_plane = 0;   ///< 2n
  double total_mass = 0.0;  ///< kg
  BearingLinearisation bearings;
  Eigen::SparseMatrix<double> M;   ///< mass, (2n×2n), same both planes
  Eigen::SparseMatrix<double> K0;  ///< shaft stiffness, (2n×2n)
  Eigen::SparseMatrix<double> Kh;  ///< K0 − AMB negative stiffness + supports' k_h, horizontal
  Eigen::SparseMatrix<double> Kv;  ///< K0 − AMB negative stiffness + supports' k_v, vertical
  SupportMatrices supports;        ///< support damping and cross coupling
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
  bool has_magnetic_bearings() const { return num_bearings() > 0; }
  int num_sensors() const { return static_cast<int>(Cq.rows()); }
  /// Dense damping matrix C (2n×2n). Only for moderate meshes.
  Eigen::MatrixXd DampingDense() const;
};

/// Assembles M, K0, Kh, Kv, Jp, C, supports, F, Cq. Throws std::invalid_argument for a
/// non-physical rotor (e.g. steady current I_v ≥ bias b), naming the source file and the rule.
RotorModel AssembleRotor(const RotorSpec& spec);

/// Throws std::invalid_argument "SOURCE: WHERE needs magnetic bearings: …" when the rotor has no
/// AMBs (reduction, synthesis and everything downstream control the AMB currents).
void RequireMagneticBearings(const RotorModel& rotor, const std::string& where);

/// Mass properties of a disk given by geometry (formulas of DiskSpec), density ρ in kg/m³.
DiskSpec DiskFromGeometry(int node, double width, double inner_diameter, double outer_diameter,
                          double density);

}  // namespace gyrosyn::model
