// Campbell diagram: whirl classification (analytic eigenvectors, free-disk nutation), gyroscopic
// branches of the default rotor, CSV layout, option validation.
#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "gyrosyn/model/campbell.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::model {
namespace {

using cd = std::complex<double>;
const cd kJ(0.0, 1.0);

// A 1-node full-model eigenvector (8 states) with given h and v position components.
Eigen::VectorXcd Vector(cd h, cd v, cd lambda) {
  Eigen::VectorXcd x = Eigen::VectorXcd::Zero(8);
  x[0] = h;
  x[2] = v;
  x[4] = lambda * h;
  x[6] = lambda * v;
  return x;
}

TEST(CampbellTest, ClassifiesCircularAndPlanarWhirl) {
  const cd lambda(-1.0, 100.0);
  // φ_v = −j φ_h: v(t) = h(t − π/(2ω)), turning from h towards v.
  const CampbellMode hv = ClassifyMode(lambda, Vector(1.0, -kJ, lambda));
  EXPECT_NEAR(hv.whirl_hv, 1.0, 1e-15);
  EXPECT_EQ(hv.kind, WhirlKind::kBackward);  // spin turns v → h under G(p) = p·[[0, −Jp], [Jp, 0]]
  const CampbellMode vh = ClassifyMode(lambda, Vector(2.0, 2.0 * kJ, lambda));
  EXPECT_NEAR(vh.whirl_hv, -1.0, 1e-15);
  EXPECT_EQ(vh.kind, WhirlKind::kForward);
  CampbellOptions flipped;
  flipped.spin_hv = +1;
  EXPECT_EQ(ClassifyMode(lambda, Vector(1.0, -kJ, lambda), flipped).kind, WhirlKind::kForward);
  const CampbellMode planar = ClassifyMode(lambda, Vector(1.0, 0.5, lambda));
  EXPECT_NEAR(planar.whirl_hv, 0.0, 1e-15);
  EXPECT_EQ(planar.kind, WhirlKind::kPlanar);
  EXPECT_NEAR(planar.damping_ratio, 1.0 / std::abs(lambda), 1e-15);
  EXPECT_EQ(ClassifyMode(cd(5.0, 0.0), Vector(1.0, 0.0, 5.0)).kind, WhirlKind::kUnstable);
  EXPECT_EQ(ClassifyMode(cd(-5.0, 0.0), Vector(1.0, 0.0, -5.0)).kind, WhirlKind::kRigid);
  EXPECT_EQ(ClassifyMode(cd(0.1, 50.0), Vector(1.0, -kJ, cd(0.1, 50.0))).kind,
            WhirlKind::kUnstable);
}

// A free spinning disk nutates forward at ω = p Jp / Jd: the physical reference for "forward".
TEST(CampbellTest, FreeDiskNutationIsForward) {
  const char text[] = R"(
[material]
youngs_modulus = 2.0e11
density = 7850.0
[[element]]
length = 0.02
radius = 0.05
[bearings]
elements = [1]
force_constant = 2.0e-6
bias_current = 2.0
nominal_gap = 0.5e-3
[damping]
modal_ratio = 0.0
[speed]
max = 1000.0
)";
  const RotorModel rotor = AssembleRotor(ParseRotorSpec(text, "disk.toml"));
  CampbellOptions options;
  options.speeds = 3;
  const CampbellDiagram diagram = ComputeCampbell(rotor, options);
  ASSERT_EQ(diagram.speeds.size(), 3u);
  const double ratio = 0.05 * 0.05 / 2.0 / ((3 * 0.05 * 0.05 + 0.02 * 0.02) / 12.0);  // Jp/Jd
  int nutation = 0;
  for (const CampbellMode& m : diagram.modes[2]) {
    if (m.frequency > 1.0) {
      ++nutation;
      EXPECT_NEAR(m.frequency, 1000.0 * ratio, 1e-9 * 1000.0 * ratio);
      EXPECT_NEAR(m.whirl_hv, -1.0, 1e-9);
      EXPECT_EQ(m.kind, WhirlKind::kForward);
    }
  }
  EXPECT_EQ(nutation, 1);
}

TEST(CampbellTest, DefaultRotorBranches) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  CampbellOptions options;
  options.speeds = 5;
  const CampbellDiagram diagram = ComputeCampbell(rotor, options);
  ASSERT_EQ(diagram.speeds.size(), 5u);
  EXPECT_EQ(diagram.speeds.front(), 0.0);
  EXPECT_EQ(diagram.speeds.back(), 1571.0);

  // p = 0: planes decouple, no whirl; four unstable real AMB poles, their stable mirrors rigid.
  int unstable = 0, rigid = 0;
  for (const CampbellMode& m : diagram.modes[0]) {
    if (m.kind == WhirlKind::kUnstable) ++unstable;
    if (m.kind == WhirlKind::kRigid) ++rigid;
    if (m.frequency > 1.0) EXPECT_EQ(m.kind, WhirlKind::kPlanar) << m.frequency;
  }
  EXPECT_EQ(unstable, 4);
  EXPECT_EQ(rigid, 4);
  EXPECT_EQ(diagram.modes[0].size(), 4u + 4u + 8u);  // 8 oscillatory pairs (Im > 0 only)

  // Second flexible mode (~2306 rad/s): the forward branch rises with p, the backward falls.
  auto branch = [&](int k, WhirlKind kind) {
    double f = -1.0;
    for (const CampbellMode& m : diagram.modes[k]) {
      if (m.kind == kind && m.frequency > 1500.0 && m.frequency < 3300.0) f = m.frequency;
    }
    return f;
  };
  double forward = 2306.0, backward = 2306.0;
  for (int k = 1; k < 5; ++k) {
    const double f = branch(k, WhirlKind::kForward), b = branch(k, WhirlKind::kBackward);
    ASSERT_GT(f, 0.0) << "speed " << diagram.speeds[k];
    ASSERT_GT(b, 0.0) << "speed " << diagram.speeds[k];
    EXPECT_GT(f, forward);
    EXPECT_LT(b, backward);
    forward = f;
    backward = b;
  }
  // Frequencies ascending within each speed.
  for (const auto& modes : diagram.modes) {
    for (size_t i = 1; i < modes.size(); ++i) EXPECT_GE(modes[i].frequency, modes[i - 1].frequency);
  }
}

TEST(CampbellTest, CsvRowsAndScript) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  CampbellOptions options;
  options.speeds = 3;
  options.max_frequency = 3000.0;
  const CampbellDiagram diagram = ComputeCampbell(rotor, options);
  const auto header = CampbellCsvHeader();
  const auto rows = CampbellCsvRows(diagram);
  size_t total = 0;
  for (const auto& m : diagram.modes) total += m.size();
  ASSERT_EQ(rows.size(), total);
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), header.size());
    EXPECT_LE(row[4], 3000.0);
    EXPECT_TRUE(row[7] == -1.0 || row[7] == 0.0 || row[7] == 1.0);
  }
  EXPECT_EQ(rows.front()[0], 0.0);
  EXPECT_EQ(rows.back()[0], 1571.0);
  const std::string script = CampbellGnuplotScript("c.csv", 1571.0, 3000.0);
  EXPECT_NE(script.find("'c.csv'"), std::string::npos);
  EXPECT_NE(script.find("forward"), std::string::npos);
}

TEST(CampbellTest, RejectsInvalidOptionsAndReducedPlants) {
  const RotorModel rotor = AssembleRotor(DefaultRotorSpec());
  CampbellOptions bad;
  bad.speeds = 0;
  std::string error;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("speeds"), std::string::npos);
  EXPECT_THROW(ComputeCampbell(rotor, bad), std::invalid_argument);
  LpvPlant reduced = FullModel(rotor);
  reduced.method = "modal";
  EXPECT_THROW(ComputeCampbell(reduced, CampbellOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::model
