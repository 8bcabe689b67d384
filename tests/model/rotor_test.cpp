// Rotor files and FE assembly: docs/rotors.md oracles, matrix properties, analytic cases, bad
// input.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {
namespace {

using ::testing::HasSubstr;

const std::string kRotors = std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/";

// A minimal valid rotor file; tests break one rule at a time by substitution.
const char kTwoMass[] = R"(
name = "two-mass"
[material]
youngs_modulus = 2.0e11
density = 8000.0
[shaft]
diameter = 0.01
[[element]]
length = 0.1
radius = 0.02
[[element]]
length = 0.1
radius = 0.02
[bearings]
elements = [1, 2]
force_constant = 2.0e-6
bias_current = 1.0
nominal_gap = 0.5e-3
[damping]
modal_ratio = 0.0
[speed]
max = 1000.0
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Expects ParseRotorSpec(text) to throw std::invalid_argument mentioning every fragment.
void ExpectRejected(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    ParseRotorSpec(text, "test.toml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_THAT(what, HasSubstr("test.toml:")) << what;
    for (const auto& f : fragments) EXPECT_THAT(what, HasSubstr(f)) << what;
  }
}

TEST(RotorSpecTest, ParsesShippedDefaultRotor) {
  const RotorSpec spec = LoadRotorSpec(kRotors + "mbc500.toml");
  EXPECT_EQ(spec.name, "mbc500");
  ASSERT_EQ(spec.elements.size(), 3u);
  EXPECT_DOUBLE_EQ(spec.elements[1].radius, 37.388e-3);
  EXPECT_EQ(spec.bearing_elements, (std::vector<int>{1, 3}));
  EXPECT_TRUE(spec.sensor_elements.empty());
  EXPECT_DOUBLE_EQ(spec.max_speed, 1571.0);
  EXPECT_DOUBLE_EQ(spec.run_up_acceleration, 26.1);
  EXPECT_EQ(spec.unbalance_element, 2);
  EXPECT_DOUBLE_EQ(spec.unbalance_magnitude, 2.0e-6);
  EXPECT_DOUBLE_EQ(spec.modal_damping, 0.005);
}

TEST(RotorSpecTest, CompiledInDefaultEqualsShippedFile) {
  const RotorModel a = AssembleRotor(DefaultRotorSpec());
  const RotorModel b = AssembleRotor(LoadRotorSpecOrDefault(kRotors + "mbc500.toml"));
  EXPECT_EQ(Eigen::MatrixXd(a.M - b.M).norm(), 0.0);
  EXPECT_EQ(Eigen::MatrixXd(a.Kv - b.Kv).norm(), 0.0);
  EXPECT_EQ(LoadRotorSpecOrDefault("").source, DefaultRotorSpec().source);
}

TEST(RotorAssemblyTest, DefaultRotorMatchesSpecOracles) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  EXPECT_EQ(rotor.nodes, 3);
  EXPECT_NEAR(rotor.total_mass, 1.51725, 1e-5);
  EXPECT_NEAR(rotor.bearings.ki, 25.0, 1e-12);
  EXPECT_NEAR(rotor.bearings.kx_h, 3.125e4, 1e-7);
  EXPECT_NEAR(rotor.bearings.steady_current_v, 0.29768, 1e-5);
  EXPECT_NEAR(rotor.bearings.kx_v, 4.23270e4, 0.05);
  ASSERT_EQ(rotor.free_free.size(), 6);
  EXPECT_LT(rotor.free_free[0], 1e-3);
  EXPECT_LT(rotor.free_free[1], 1e-3);
  const double oracle[] = {1042.00, 2306.02, 3896.01, 4817.05};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(rotor.free_free[i + 2], oracle[i], 1e-4 * oracle[i]) << i;
  }
  EXPECT_EQ(rotor.unbalance_dof, 2);
}

TEST(RotorAssemblyTest, HeavyRotorMatchesSpecOracles) {
  const RotorModel rotor = AssembleRotor(LoadRotorSpec(kRotors + "mbc500_heavy.toml"));
  const double oracle[] = {999.51, 1137.94, 3742.33, 3767.64};
  ASSERT_EQ(rotor.free_free.size(), 6);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(rotor.free_free[i + 2], oracle[i], 1e-4 * oracle[i]) << i;
  }
  EXPECT_LT(rotor.bearings.steady_current_v, 1.0);
}

TEST(RotorAssemblyTest, MatrixStructure) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  const Eigen::MatrixXd M(rotor.M), K0(rotor.K0), Kh(rotor.Kh), Kv(rotor.Kv), Jp(rotor.Jp);
  const int N = rotor.dofs_per_plane;
  ASSERT_EQ(N, 6);
  EXPECT_LT((M - M.transpose()).norm(), 1e-15);
  EXPECT_LT((Kh - Kh.transpose()).norm(), 1e-9 * Kh.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
  // K0 positive semidefinite with the two rigid modes in its kernel, Kh/Kv indefinite, Kh ≠ Kv.
  Eigen::VectorXd translation = Eigen::VectorXd::Zero(N), rotation = translation;
  for (int i = 0; i < rotor.nodes; ++i) {
    translation[2 * i] = 1.0;
    rotation[2 * i] = rotor.node_positions[i];
    rotation[2 * i + 1] = 1.0;
  }
  EXPECT_LT((K0 * translation).norm(), 1e-9 * K0.norm());
  EXPECT_LT((K0 * rotation).norm(), 1e-9 * K0.norm());
  const Eigen::VectorXd eh = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Kh).eigenvalues();
  EXPECT_LT(eh.minCoeff(), 0.0);
  EXPECT_GT(eh.maxCoeff(), 0.0);
  EXPECT_GT((Kh - Kv).norm(), 1e3);
  EXPECT_NEAR((K0 - Kh)(0, 0), rotor.bearings.kx_h, 1e-9);
  EXPECT_NEAR((K0 - Kv)(4, 4), rotor.bearings.kx_v, 1e-9);
  // Jp only on rotation DOFs, Jp_k = m r² / 2.
  const double m2 = 7850.0 * M_PI * std::pow(37.388e-3, 2) * 0.03480;
  EXPECT_NEAR(Jp(3, 3), m2 * std::pow(37.388e-3, 2) / 2.0, 1e-15);
  EXPECT_EQ(Jp(2, 2), 0.0);
  // F = ki e_j, Cq = e_jᵀ for the bearings at nodes 1 and 3.
  EXPECT_EQ(rotor.F(0, 0), 25.0);
  EXPECT_EQ(rotor.F(4, 1), 25.0);
  EXPECT_EQ(rotor.F.cwiseAbs().sum(), 50.0);
  EXPECT_EQ(rotor.Cq(0, 0), 1.0);
  EXPECT_EQ(rotor.Cq(1, 4), 1.0);
  EXPECT_EQ(rotor.Cq.sum(), 2.0);
}

TEST(RotorAssemblyTest, ModalDampingOnFlexibleModesOnly) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  ASSERT_EQ(rotor.damping_modes.cols(), 4);
  const Eigen::MatrixXd M(rotor.M), K0(rotor.K0), C = rotor.DampingDense();
  const Eigen::MatrixXd& Phi = rotor.damping_modes;
  EXPECT_LT((Phi.transpose() * M * Phi - Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-9);
  // Φᵀ C Φ = diag(2 ζ ω), rigid modes undamped: C annihilates them.
  const Eigen::MatrixXd modal = Phi.transpose() * C * Phi;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(modal(i, i), 2 * 0.005 * rotor.free_free[i + 2], 1e-9 * rotor.free_free[i + 2]);
  }
  Eigen::VectorXd translation = Eigen::VectorXd::Zero(6);
  translation << 1, 0, 1, 0, 1, 0;
  EXPECT_LT((C * translation).norm(), 1e-12 * C.norm());
  EXPECT_LT((C - C.transpose()).norm(), 1e-12 * C.norm());
}

// Two equal lumped masses (m, Jd) on one massless beam of length a: free–free ω² are
// 0, 0, 2EI/(a Jd) (symmetric bending) and EI/a³ (24/m + 6a²/Jd) (antisymmetric).
TEST(RotorAssemblyTest, TwoMassRotorMatchesClosedForm) {
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(kTwoMass, "two-mass.toml"));
  const double m = 8000.0 * M_PI * 0.02 * 0.02 * 0.1;
  const double jd = m * (3 * 0.02 * 0.02 + 0.1 * 0.1) / 12.0;
  const double EI = 2.0e11 * M_PI * std::pow(0.01, 4) / 64.0, a = 0.1;
  std::vector<double> expected = {std::sqrt(2 * EI / (a * jd)),
                                  std::sqrt(EI / (a * a * a) * (24 / m + 6 * a * a / jd))};
  std::sort(expected.begin(), expected.end());
  ASSERT_EQ(rotor.free_free.size(), 4);
  EXPECT_NEAR(rotor.free_free[2], expected[0], 1e-9 * expected[0]);
  EXPECT_NEAR(rotor.free_free[3], expected[1], 1e-9 * expected[1]);
  EXPECT_NEAR(rotor.total_mass, 2 * m, 1e-12);
}

TEST(RotorAssemblyTest, ExplicitMassAndSensorsAreUsed) {
  std::string text =
      Replace(kTwoMass, "radius = 0.02\n[[element]]", "radius = 0.02\nmass = 3.0\n[[element]]");
  text += "[sensors]\nelements = [2]\n";
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(text, "t.toml"));
  EXPECT_DOUBLE_EQ(Eigen::MatrixXd(rotor.M)(0, 0), 3.0);
  ASSERT_EQ(rotor.num_sensors(), 1);
  EXPECT_EQ(rotor.Cq(0, 2), 1.0);
  EXPECT_EQ(rotor.num_bearings(), 2);
}

TEST(RotorSpecTest, AcceptsTheValidBaseFile) {
  EXPECT_NO_THROW(AssembleRotor(ParseRotorSpec(kTwoMass, "test.toml")));
}

TEST(RotorSpecTest, RejectsUnknownKey) {
  ExpectRejected(Replace(kTwoMass, "density = 8000.0", "density = 8000.0\ncolour = 1"),
                 {"material.colour", "unknown key"});
  ExpectRejected(std::string(kTwoMass) + "[extra]\nx = 1\n", {"'extra'", "unknown key"});
}

TEST(RotorSpecTest, RejectsMissingKey) {
  ExpectRejected(Replace(kTwoMass, "youngs_modulus = 2.0e11", ""),
                 {"material.youngs_modulus", "missing"});
  ExpectRejected(Replace(kTwoMass, "[damping]\nmodal_ratio = 0.0", ""), {"'damping'", "missing"});
}

TEST(RotorSpecTest, RejectsWrongType) {
  ExpectRejected(Replace(kTwoMass, "max = 1000.0", "max = \"fast\""),
                 {"speed.max", "expected a number"});
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = 1"),
                 {"bearings.elements", "expected an array"});
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = [1.0, 2]"),
                 {"bearings.elements", "expected an integer"});
  ExpectRejected(Replace(Replace(kTwoMass, "[shaft]\ndiameter = 0.01\n", ""), "name = \"two-mass\"",
                         "name = \"two-mass\"\nshaft = 3"),
                 {"'shaft'", "expected a table"});
  ExpectRejected(Replace(kTwoMass, "name = \"two-mass\"", "name = 5"), {"'name'", "string"});
}

TEST(RotorSpecTest, RejectsNonPositiveLengthOrRadius) {
  ExpectRejected(Replace(kTwoMass, "length = 0.1", "length = 0.0"),
                 {"element[1].length", "> 0", ":9:"});
  ExpectRejected(Replace(kTwoMass, "radius = 0.02", "radius = -0.02"),
                 {"element[1].radius", "> 0"});
}

TEST(RotorSpecTest, RejectsNanAndInf) {
  ExpectRejected(Replace(kTwoMass, "diameter = 0.01", "diameter = nan"),
                 {"shaft.diameter", "finite"});
  ExpectRejected(Replace(kTwoMass, "max = 1000.0", "max = inf"), {"speed.max", "finite"});
}

TEST(RotorSpecTest, RejectsBearingOutOfRangeOrDuplicate) {
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = [1, 3]"),
                 {"bearings.elements", "element 3 does not exist", "1..2"});
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = [0]"),
                 {"bearings.elements", "element 0"});
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = [2, 2]"),
                 {"bearings.elements", "twice"});
  ExpectRejected(Replace(kTwoMass, "elements = [1, 2]", "elements = []"),
                 {"bearings.elements", "at least one"});
}

TEST(RotorSpecTest, RejectsSteadyCurrentAboveBias) {
  // The heavy rotor with the default bias 0.5 A (docs/rotors.md): I_v > b.
  std::ifstream in(kRotors + "mbc500_heavy.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ExpectRejected(Replace(text, "bias_current = 1.0", "bias_current = 0.5"),
                 {"bearings.bias_current", "steady vertical current", "bias"});
  // A rotor spec built in code is checked by AssembleRotor too.
  RotorSpec spec = ParseRotorSpec(kTwoMass, "code.toml");
  spec.bias_current = 0.01;
  EXPECT_THROW(AssembleRotor(spec), std::invalid_argument);
}

TEST(RotorSpecTest, RejectsBadDampingAndUnbalance) {
  ExpectRejected(Replace(kTwoMass, "modal_ratio = 0.0", "modal_ratio = 1.0"),
                 {"damping.modal_ratio", "[0, 1)"});
  ExpectRejected(std::string(kTwoMass) + "[unbalance]\nelement = 5\nmagnitude = 1e-6\n",
                 {"unbalance.element", "does not exist"});
  ExpectRejected(std::string(kTwoMass) + "[unbalance]\nmagnitude = 1e-6\n",
                 {"unbalance.element", "missing"});
}

TEST(RotorSpecTest, RejectsSyntaxErrorsAndEmptyFiles) {
  ExpectRejected("[material\nyoungs_modulus = 1", {"TOML syntax error", ":1:"});
  ExpectRejected("this is not toml", {"TOML syntax error"});
  ExpectRejected("", {"'material'", "missing"});
}

TEST(RotorSpecTest, RejectsUnreadablePath) {
  try {
    LoadRotorSpec("/nonexistent/rotor.toml");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/rotor.toml"));
    EXPECT_THAT(e.what(), HasSubstr("cannot read"));
  }
  EXPECT_THROW(LoadRotorSpec(kRotors), std::invalid_argument);  // a directory
}

}  // namespace
}  // namespace gyrosyn::model
