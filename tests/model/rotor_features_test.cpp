// Disks, passive supports, rotors without AMBs, non-collocated sensors: parsing and validation
// (every rule, with file:line), assembly, the full model, and the exact reconnection of
// cross-coupled supports in the plane reductions (similarity with the full model at r = 2n).
#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/model/state_space.h"

namespace gyrosyn::model {
namespace {

using ::testing::HasSubstr;

// Five-node shaft (4 Euler–Bernoulli elements of 0.1 m) with a disk, a cross-coupled damped
// support and two AMBs; sensors off the bearings.
const char kBase[] = R"(name = "features"
[material]
youngs_modulus = 2.0e11
density = 7800.0
[[shaft_segment]]
length = 0.4
diameter = 0.03
elements = 4
[[disk]]
node = 3
mass = 2.0
polar_inertia = 0.004
diametral_inertia = 0.0025
[[support]]
node = 5
k_h = 2.0e5
k_v = 3.0e5
c_h = 40.0
c_v = 60.0
k_hv = -5.0e4
k_vh = 5.0e4
c_hv = 5.0
c_vh = 3.0
[bearings]
elements = [1, 4]
force_constant = 2.0e-6
bias_current = 2.0
nominal_gap = 0.5e-3
[sensors]
elements = [2, 4]
[damping]
modal_ratio = 0.002
[speed]
max = 1500.0
[unbalance]
element = 3
magnitude = 1e-6
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string Without(const std::string& text, const std::string& from) {
  return Replace(text, from, "");
}

// Expects ParseRotorSpec to throw std::invalid_argument "f.toml:LINE: key 'KEY': …" with all
// fragments.
void ExpectRejected(const std::string& text, const std::string& key, int line,
                    const std::vector<std::string>& fragments) {
  try {
    ParseRotorSpec(text, "f.toml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr("f.toml:" + std::to_string(line) + ": key '" + key + "': "))
        << what;
    for (const auto& f : fragments) EXPECT_THAT(what, HasSubstr(f)) << what;
  }
}

// Line numbers of kBase (1-based): the [[disk]] block starts at line 9, [[support]] at 14.
constexpr int kDiskNode = 10, kDiskMass = 11, kDiskPolar = 12, kDiskDiametral = 13;
constexpr int kSupportNode = 15, kSupportKh = 16, kSupportCh = 18, kSupportKhv = 20,
              kSupportChv = 22;

TEST(RotorFeaturesParseTest, AcceptsTheBaseFile) {
  const RotorSpec spec = ParseRotorSpec(kBase, "f.toml");
  ASSERT_EQ(spec.disks.size(), 1u);
  EXPECT_EQ(spec.disks[0].node, 3);
  EXPECT_EQ(spec.disks[0].mass, 2.0);
  ASSERT_EQ(spec.supports.size(), 1u);
  EXPECT_EQ(spec.supports[0].k_vh, 5.0e4);
  EXPECT_EQ(spec.supports[0].c_vh, 3.0);
  EXPECT_TRUE(spec.supports[0].cross_coupled());
  EXPECT_EQ(spec.sensor_elements, (std::vector<int>{2, 4}));
}

TEST(RotorFeaturesParseTest, DiskGeometryFormulas) {
  const std::string text =
      Replace(kBase, "mass = 2.0\npolar_inertia = 0.004\ndiametral_inertia = 0.0025",
              "width = 0.02\ninner_diameter = 0.03\nouter_diameter = 0.2");
  const DiskSpec d = ParseRotorSpec(text, "f.toml").disks.at(0);
  const double m = 7800.0 * M_PI * (0.04 - 0.0009) * 0.02 / 4.0;
  EXPECT_NEAR(d.mass, m, 1e-12 * m);
  EXPECT_NEAR(d.polar_inertia, m * (0.04 + 0.0009) / 8.0, 1e-15);
  EXPECT_NEAR(d.diametral_inertia, d.polar_inertia / 2.0 + m * 0.0004 / 12.0, 1e-15);
  // The disk's own density overrides the material's; inner diameter defaults to 0.
  const DiskSpec alu =
      ParseRotorSpec(Replace(text, "inner_diameter = 0.03", "density = 2700.0"), "f.toml")
          .disks.at(0);
  EXPECT_NEAR(alu.mass, 2700.0 * M_PI * 0.04 * 0.02 / 4.0, 1e-12);
}

TEST(RotorFeaturesParseTest, RejectsBadDisks) {
  ExpectRejected(Replace(kBase, "node = 3", "node = 6"), "disk[1].node", kDiskNode,
                 {"node must exist (valid: 1..5), got 6"});
  ExpectRejected(Replace(kBase, "node = 3", "node = 0"), "disk[1].node", kDiskNode, {"got 0"});
  ExpectRejected(Replace(kBase, "node = 3", "node = 2.5"), "disk[1].node", kDiskNode,
                 {"expected an integer"});
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = 0.0"), "disk[1].mass", kDiskMass,
                 {"must be > 0, got 0"});
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = -1.0"), "disk[1].mass", kDiskMass,
                 {"got -1"});
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = nan"), "disk[1].mass", kDiskMass,
                 {"must be finite, got nan"});
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = inf"), "disk[1].mass", kDiskMass,
                 {"must be finite, got inf"});
  ExpectRejected(Replace(kBase, "polar_inertia = 0.004", "polar_inertia = -0.004"),
                 "disk[1].polar_inertia", kDiskPolar, {"must be >= 0, got -0.004"});
  ExpectRejected(Replace(kBase, "diametral_inertia = 0.0025", "diametral_inertia = 0.001"),
                 "disk[1].diametral_inertia", kDiskDiametral,
                 {">= polar_inertia / 2 = 0.002", "got 0.001"});
  ExpectRejected(Without(kBase, "polar_inertia = 0.004\n"), "disk[1].polar_inertia", 9,
                 {"required key is missing"});
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = 2.0\ncolour = 1"), "disk[1].colour",
                 kDiskMass + 1, {"unknown key"});
  // Mixed forms, geometry rules.
  ExpectRejected(Replace(kBase, "mass = 2.0", "mass = 2.0\nwidth = 0.01"), "disk[1]", 9,
                 {"not both"});
  const std::string geometry =
      Replace(kBase, "mass = 2.0\npolar_inertia = 0.004\ndiametral_inertia = 0.0025",
              "width = 0.02\ninner_diameter = 0.03\nouter_diameter = 0.2");
  ExpectRejected(Replace(geometry, "width = 0.02", "width = 0.0"), "disk[1].width", 11,
                 {"must be > 0, got 0"});
  ExpectRejected(Replace(geometry, "inner_diameter = 0.03", "inner_diameter = 0.3"),
                 "disk[1].inner_diameter", 12, {"below outer_diameter = 0.2", "got 0.3"});
  ExpectRejected(Replace(geometry, "inner_diameter = 0.03", "inner_diameter = -0.03"),
                 "disk[1].inner_diameter", 12, {"must be >= 0, got -0.03"});
  ExpectRejected(Without(geometry, "outer_diameter = 0.2\n"), "disk[1].outer_diameter", 9,
                 {"missing"});
  ExpectRejected(Replace(geometry, "outer_diameter = 0.2", "outer_diameter = 0.2\ndensity = 0"),
                 "disk[1].density", 14, {"must be > 0, got 0"});
  ExpectRejected(
      Replace(kBase, "mass = 2.0\npolar_inertia = 0.004\ndiametral_inertia = 0.0025", ""),
      "disk[1]", 9, {"got none"});
  // A disk twice on the same node.
  ExpectRejected(Replace(kBase, "[[support]]",
                         "[[disk]]\nnode = 3\nmass = 1.0\npolar_inertia = 0.0\n"
                         "diametral_inertia = 0.0\n[[support]]"),
                 "disk[2].node", 15, {"one disk per node", "disk[1] is on node 3", "got 3"});
  ExpectRejected(Replace(kBase, "[[disk]]", "[disk]"), "disk", 9, {"array of tables"});
}

TEST(RotorFeaturesParseTest, RejectsBadSupports) {
  ExpectRejected(Replace(kBase, "node = 5", "node = 9"), "support[1].node", kSupportNode,
                 {"valid: 1..5", "got 9"});
  ExpectRejected(Replace(kBase, "k_h = 2.0e5", "k_h = 0.0"), "support[1].k_h", kSupportKh,
                 {"must be > 0, got 0"});
  ExpectRejected(Replace(kBase, "k_h = 2.0e5", "k_h = -2.0e5"), "support[1].k_h", kSupportKh,
                 {"got -200000"});
  ExpectRejected(Replace(kBase, "k_h = 2.0e5", "k_h = nan"), "support[1].k_h", kSupportKh,
                 {"finite"});
  ExpectRejected(Without(kBase, "k_v = 3.0e5\n"), "support[1].k_v", 14, {"missing"});
  ExpectRejected(Replace(kBase, "c_h = 40.0", "c_h = -1.0"), "support[1].c_h", kSupportCh,
                 {"must be >= 0, got -1"});
  ExpectRejected(Replace(kBase, "k_hv = -5.0e4", "k_hv = inf"), "support[1].k_hv", kSupportKhv,
                 {"finite"});
  ExpectRejected(Replace(kBase, "c_hv = 5.0", "c_hv = 500.0"), "support[1].c_hv", kSupportChv,
                 {"must dissipate"});
  ExpectRejected(Replace(kBase, "c_vh = 3.0", "c_vh = 3.0\nk_hh = 1.0"), "support[1].k_hh", 24,
                 {"unknown key", "allowed here"});
  ExpectRejected(
      Replace(kBase, "[bearings]", "[[support]]\nnode = 5\nk_h = 1.0\nk_v = 1.0\n[bearings]"),
      "support[2].node", 25, {"one support per node", "got 5"});
}

TEST(RotorFeaturesParseTest, BearingsAreOptionalButStillValidatedWhenGiven) {
  const std::string passive =
      Without(kBase,
              "[bearings]\nelements = [1, 4]\nforce_constant = 2.0e-6\nbias_current = "
              "2.0\nnominal_gap = 0.5e-3\n");
  const RotorSpec spec = ParseRotorSpec(passive, "f.toml");
  EXPECT_TRUE(spec.bearing_elements.empty());
  const RotorModel rotor = AssembleRotor(spec);
  EXPECT_FALSE(rotor.has_magnetic_bearings());
  EXPECT_EQ(rotor.num_bearings(), 0);
  EXPECT_EQ(rotor.num_sensors(), 2);  // sensors anywhere, even without AMBs
  EXPECT_EQ(rotor.bearings.ki, 0.0);
  // Reduction and synthesis need AMBs: a clear std::invalid_argument, not a crash.
  for (auto method : {ReductionMethod::kModal, ReductionMethod::kBalanced}) {
    try {
      ReduceRotor(rotor, method, 2);
      ADD_FAILURE();
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("f.toml"));
      EXPECT_THAT(e.what(), HasSubstr("needs magnetic bearings"));
      EXPECT_THAT(e.what(), HasSubstr("no [bearings] table"));
    }
  }
  EXPECT_THROW(ReduceConventional(rotor, 0.0, 4), std::invalid_argument);
  EXPECT_THROW(RequireMagneticBearings(rotor, "synthesis"), std::invalid_argument);
  EXPECT_NO_THROW(RequireMagneticBearings(AssembleRotor(ParseRotorSpec(kBase, "f.toml")), "x"));
  // The full model is still defined (no inputs), and stable: supports carry the rotor.
  const LpvPlant full = FullModel(rotor);
  EXPECT_EQ(full.inputs(), 0);
  // Without any support or AMB the rotor is free: also valid for `model`.
  const std::string free_rotor = Without(
      passive,
      "[[support]]\nnode = 5\nk_h = 2.0e5\nk_v = 3.0e5\nc_h = 40.0\nc_v = 60.0\nk_hv = -5.0e4\n"
      "k_vh = 5.0e4\nc_hv = 5.0\nc_vh = 3.0\n");
  EXPECT_NO_THROW(AssembleRotor(ParseRotorSpec(free_rotor, "f.toml")));
  // A [bearings] table with bad values is still an error.
  ExpectRejected(Replace(kBase, "bias_current = 2.0", "bias_current = 0.0"),
                 "bearings.bias_current", 27, {"must be > 0, got 0"});
}

TEST(RotorFeaturesParseTest, CodeBuiltSpecsAreValidatedToo) {
  RotorSpec spec = ParseRotorSpec(kBase, "code");
  spec.disks.push_back(spec.disks[0]);
  EXPECT_THROW(AssembleRotor(spec), std::invalid_argument);
  spec = ParseRotorSpec(kBase, "code");
  spec.supports[0].k_v = 0.0;
  EXPECT_THROW(AssembleRotor(spec), std::invalid_argument);
  spec = ParseRotorSpec(kBase, "code");
  spec.disks[0].node = 7;
  try {
    AssembleRotor(spec);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("key 'disk[1].node'"));
    EXPECT_THAT(e.what(), HasSubstr("got 7"));
  }
}

TEST(RotorFeaturesAssemblyTest, DiskAndSupportEntries) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kBase, "f.toml"));
  RotorSpec bare = ParseRotorSpec(kBase, "f.toml");
  bare.disks.clear();
  bare.supports.clear();
  const RotorModel shaft = AssembleRotor(bare);
  const Eigen::MatrixXd dM = Eigen::MatrixXd(rotor.M) - Eigen::MatrixXd(shaft.M);
  const Eigen::MatrixXd dJ = Eigen::MatrixXd(rotor.Jp) - Eigen::MatrixXd(shaft.Jp);
  EXPECT_DOUBLE_EQ(dM(4, 4), 2.0);
  EXPECT_DOUBLE_EQ(dM(5, 5), 0.0025);
  EXPECT_DOUBLE_EQ(dJ(5, 5), 0.004);
  EXPECT_NEAR(dM.norm(), std::hypot(2.0, 0.0025), 1e-15);
  EXPECT_NEAR(rotor.total_mass - shaft.total_mass, 2.0, 1e-12);
  // Direct support stiffness in Kh/Kv (on top of the AMB negative stiffness), the rest in
  // the support matrices; K0 is the shaft alone.
  const Eigen::MatrixXd dKh = Eigen::MatrixXd(rotor.Kh) - Eigen::MatrixXd(shaft.Kh);
  const Eigen::MatrixXd dKv = Eigen::MatrixXd(rotor.Kv) - Eigen::MatrixXd(shaft.Kv);
  EXPECT_DOUBLE_EQ(dKh(8, 8), 2.0e5);
  EXPECT_DOUBLE_EQ(dKv(8, 8), 3.0e5);
  EXPECT_NEAR(dKh.norm(), 2.0e5, 1e-6);  // (the disk's weight changes kx_v, not kx_h)
  EXPECT_EQ((Eigen::MatrixXd(rotor.K0) - Eigen::MatrixXd(shaft.K0)).norm(), 0.0);
  EXPECT_TRUE(rotor.supports.damped);
  EXPECT_TRUE(rotor.supports.cross_coupled);
  EXPECT_DOUBLE_EQ(rotor.supports.Ch.coeff(8, 8), 40.0);
  EXPECT_DOUBLE_EQ(rotor.supports.Cv.coeff(8, 8), 60.0);
  EXPECT_DOUBLE_EQ(rotor.supports.Khv.coeff(8, 8), -5.0e4);
  EXPECT_DOUBLE_EQ(rotor.supports.Kvh.coeff(8, 8), 5.0e4);
  EXPECT_DOUBLE_EQ(rotor.supports.Chv.coeff(8, 8), 5.0);
  EXPECT_DOUBLE_EQ(rotor.supports.Cvh.coeff(8, 8), 3.0);
  EXPECT_EQ(rotor.supports.Khv.nonZeros(), 1);
  // Non-collocated sensors: nodes 2 and 4.
  ASSERT_EQ(rotor.Cq.rows(), 2);
  EXPECT_EQ(rotor.Cq(0, 2), 1.0);
  EXPECT_EQ(rotor.Cq(1, 6), 1.0);
  EXPECT_EQ(rotor.F(0, 0), rotor.bearings.ki);
  EXPECT_EQ(rotor.F(6, 1), rotor.bearings.ki);
}

TEST(RotorFeaturesAssemblyTest, FullModelBlocks) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kBase, "f.toml"));
  const LpvPlant full = FullModel(rotor);
  const int N = rotor.dofs_per_plane, nq = 2 * N;
  const Eigen::MatrixXd M(rotor.M);
  // M · (velocity rows) recovers −K and −C blocks.
  const Eigen::MatrixXd MKhv = M * full.A0.block(nq, N, N, N);
  const Eigen::MatrixXd MKvh = M * full.A0.block(nq + N, 0, N, N);
  const Eigen::MatrixXd MChv = M * full.A0.block(nq, nq + N, N, N);
  const Eigen::MatrixXd MCvh = M * full.A0.block(nq + N, nq, N, N);
  EXPECT_NEAR(MKhv(8, 8), 5.0e4, 1e-6);
  EXPECT_NEAR(MKvh(8, 8), -5.0e4, 1e-6);
  EXPECT_NEAR(MChv(8, 8), -5.0, 1e-9);
  EXPECT_NEAR(MCvh(8, 8), -3.0, 1e-9);
  const Eigen::MatrixXd MCh = M * full.A0.block(nq, nq, N, N);
  const Eigen::MatrixXd MCv = M * full.A0.block(nq + N, nq + N, N, N);
  EXPECT_NEAR(MCv(8, 8) - MCh(8, 8), -(60.0 - 40.0), 1e-9);
}

// The sign convention of the cross coupling: the forward whirl turns v → h, so k_vh = −k_hv = q
// > 0 feeds it (power per cycle ∝ q), and k_vh = −k_hv = −q starves it.
TEST(RotorFeaturesAssemblyTest, CrossCouplingFeedsTheForwardWhirlForPositiveKvh) {
  const std::string passive = Without(
      kBase,
      "[bearings]\nelements = [1, 4]\nforce_constant = 2.0e-6\nbias_current = 2.0\nnominal_gap "
      "= 0.5e-3\n");
  // Supports at both ends, no other damping except modal ζ.
  auto rotor_with = [&](double q) {
    std::string text = Replace(passive, "c_h = 40.0\nc_v = 60.0\n", "");
    text = Replace(text, "k_hv = -5.0e4\nk_vh = 5.0e4\nc_hv = 5.0\nc_vh = 3.0\n",
                   "k_hv = " + std::to_string(-q) + "\nk_vh = " + std::to_string(q) + "\n");
    text = Replace(text, "[sensors]", "[[support]]\nnode = 1\nk_h = 2.0e5\nk_v = 3.0e5\n[sensors]");
    return AssembleRotor(ParseRotorSpec(text, "q.toml"));
  };
  ModesAtSpeedOptions options;
  options.count = 4;
  const double p = 800.0;
  auto lowest_forward_damping = [&](double q) {
    for (const RotorMode& m : ModesAtSpeed(rotor_with(q), p, options)) {
      if (m.whirl == Whirl::kForward) return m.damping_ratio;
    }
    ADD_FAILURE() << "no forward mode";
    return 0.0;
  };
  const double none = lowest_forward_damping(0.0);
  EXPECT_LT(lowest_forward_damping(4e4), none);
  EXPECT_GT(lowest_forward_damping(-4e4), none);
  EXPECT_LT(lowest_forward_damping(4e5), 0.0);  // strong enough: unstable forward whirl
}

// ---------------------------------------------------------------------------------------------
// Reduction with disks and cross-coupled, damped supports: exact reconnection.

double EigenvalueMismatch(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  EXPECT_EQ(a.size(), b.size());
  std::vector<bool> used(b.size(), false);
  double worst = 0.0;
  for (int i = 0; i < a.size(); ++i) {
    int best = -1;
    double dist = 0.0;
    for (int j = 0; j < b.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(a(i) - b(j));
      if (best < 0 || d < dist) best = j, dist = d;
    }
    used[best] = true;
    worst = std::max(worst, dist / std::max(1.0, std::abs(a(i))));
  }
  return worst;
}

std::complex<double> Response(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                              const Eigen::RowVectorXd& c, double omega) {
  Eigen::MatrixXcd m = -A.cast<std::complex<double>>();
  m.diagonal().array() += std::complex<double>(0.0, omega);
  return (c.cast<std::complex<double>>() *
          m.partialPivLu().solve(b.cast<std::complex<double>>()))(0);
}

void ExpectSimilar(const LpvPlant& red, const LpvPlant& full, double tol) {
  ASSERT_EQ(red.states(), full.states());
  for (double p : {0.0, 700.0, 1500.0}) {
    EXPECT_LT(EigenvalueMismatch(Eigenvalues(red.A(p)), Eigenvalues(full.A(p))), tol) << p;
    for (double w : {40.0, 900.0, 4000.0}) {
      for (int i = 0; i < full.inputs(); ++i) {
        for (int o = 0; o < full.outputs(); ++o) {
          const auto hf = Response(full.A(p), full.B.col(i), full.C.row(o), w);
          const auto hr = Response(red.A(p), red.B.col(i), red.C.row(o), w);
          EXPECT_LT(std::abs(hf - hr), tol * std::abs(hf) + 1e-18) << p << " " << w;
        }
      }
      // Cross-plane response (h current → v sensor) exists only through gyro/cross coupling.
      const auto hf = Response(full.A(p), full.Bd.col(0), full.Cv.row(3), w);
      const auto hr = Response(red.A(p), red.Bd.col(0), red.Cv.row(3), w);
      EXPECT_LT(std::abs(hf - hr), tol * std::abs(hf) + 1e-18) << p << " " << w;
    }
  }
}

TEST(RotorFeaturesReductionTest, ModalAllModesIsSimilarToTheFullModelWithCrossCoupledSupports) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kBase, "f.toml"));
  const LpvPlant full = FullModel(rotor);
  const LpvPlant red = ReduceRotor(rotor, ReductionMethod::kModal, rotor.dofs_per_plane);
  // The coupling is speed independent: in A0, off the plane diagonal.
  const int np = red.states() / 2;
  EXPECT_GT(red.A0.topRightCorner(np, np).norm(), 0.0);
  EXPECT_GT(red.A0.bottomLeftCorner(np, np).norm(), 0.0);
  ExpectSimilar(red, full, 1e-8);
  // Without the cross coupling the off-diagonal blocks of A0 vanish.
  RotorSpec spec = ParseRotorSpec(kBase, "f.toml");
  spec.supports[0].k_hv = spec.supports[0].k_vh = spec.supports[0].c_hv = spec.supports[0].c_vh =
      0.0;
  const RotorModel plain = AssembleRotor(spec);
  const LpvPlant red0 = ReduceRotor(plain, ReductionMethod::kModal, plain.dofs_per_plane);
  EXPECT_EQ(red0.A0.topRightCorner(np, np).norm(), 0.0);
  ExpectSimilar(red0, FullModel(plain), 1e-8);
}

TEST(RotorFeaturesReductionTest, BalancedFullOrderIsSimilarWithCrossCoupledSupports) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kBase, "f.toml"));
  const LpvPlant full = FullModel(rotor);
  for (auto method : {ReductionMethod::kBalanced, ReductionMethod::kCoprime}) {
    const LpvPlant red = ReduceRotor(rotor, method, rotor.dofs_per_plane);
    ExpectSimilar(red, full, 1e-6);
  }
}

// Truncated plants approximate the coupled plant's unstable poles: the AMB pair (547 ± 6.9j s⁻¹)
// and the forward whirl destabilised by the cross-coupled support (2.26 + 322.5j s⁻¹). The planes
// are reduced separately, so the coupled unstable part is approximated, not kept exactly:
// measured |Δλ|/|λ| ≤ 1.4e-3 for r = 3 and ≤ 1.3e-4 for r = 5 (both methods).
TEST(RotorFeaturesReductionTest, TruncatedPlantsApproximateTheCoupledUnstablePoles) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kBase, "f.toml"));
  const LpvPlant full = FullModel(rotor);
  const Eigen::VectorXcd ef = Eigenvalues(full.A(0.0));
  int unstable = 0;
  for (int i = 0; i < ef.size(); ++i) unstable += ef(i).real() > 1e-6 ? 1 : 0;
  ASSERT_EQ(unstable, 4);
  for (auto method : {ReductionMethod::kModal, ReductionMethod::kBalanced}) {
    for (int r : {3, 5}) {
      const LpvPlant red = ReduceRotor(rotor, method, r);
      const Eigen::VectorXcd er = Eigenvalues(red.A(0.0));
      int unstable_r = 0;
      for (int i = 0; i < er.size(); ++i) unstable_r += er(i).real() > 1e-6 ? 1 : 0;
      EXPECT_EQ(unstable_r, unstable) << ToString(method) << " r = " << r;
      for (int i = 0; i < unstable; ++i) {
        EXPECT_LT(std::abs(er(i) - ef(i)), (r == 3 ? 2e-3 : 3e-4) * std::abs(ef(i)))
            << ToString(method) << " r = " << r << ": " << er(i) << " vs " << ef(i);
      }
    }
  }
}

}  // namespace
}  // namespace gyrosyn::model
