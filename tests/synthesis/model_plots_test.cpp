// The plot scripts of `gyrosyn model` (Campbell, mode shapes, critical-speed map): gnuplot input
// that other tools can read and that never drops a group silently.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/formats/model_plots.h"
#include "gyrosyn/model/campbell.h"
#include "gyrosyn/model/modal_analysis.h"
#include "gyrosyn/model/rotor.h"

namespace gyrosyn::synthesis {
namespace {

using model::AssembleRotor;
using model::CriticalSpeedMap;
using model::ParseRotorSpec;
using model::RotorMode;
using model::RotorModel;

// The plot scripts read CSVs with `set datafile separator ','`: their inline data blocks must use
// commas too, or gnuplot silently drops the markers.
TEST(PlotScriptTest, MarkersUseTheCsvSeparatorAndEveryGroupIsPlotted) {
  const std::string campbell = model::CampbellGnuplotScript(
      "c.csv", 1000.0, 1200.0, {{86.5, 86.5, 1}, {43.25, 86.5, 2}}, {1, 2});
  EXPECT_NE(campbell.find("set datafile separator ','"), std::string::npos);
  EXPECT_NE(campbell.find("$critical << EOD\n86.5,86.5\n43.25,86.5\nEOD\n"), std::string::npos)
      << campbell;
  EXPECT_NE(campbell.find("$critical using 1:2"), std::string::npos);
  EXPECT_NE(campbell.find("2*x with lines"), std::string::npos);

  const RotorModel rotor = AssembleRotor(ParseRotorSpec(R"(name = "plot_me"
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
[bearings]
elements = [1, 5]
force_constant = 2.0e-6
bias_current = 2.0
nominal_gap = 0.5e-3
[sensors]
elements = [2, 4]
[damping]
modal_ratio = 0.002
[speed]
max = 1500.0
)",
                                                        "plot.toml"));
  const std::vector<RotorMode> modes = model::ModesAtSpeed(rotor, 100.0);
  const std::vector<RotorMode> shown(modes.begin(), modes.begin() + 3);
  const std::string shapes = ModeShapeGnuplotScript("s.csv", rotor, shown, 100.0);
  EXPECT_NE(shapes.find("$disk << EOD\n0.2,0\nEOD"), std::string::npos) << shapes;
  EXPECT_NE(shapes.find("$amb << EOD\n0,0\n0.4,0\nEOD"), std::string::npos) << shapes;
  EXPECT_NE(shapes.find("$sensor << EOD\n0.1,0\n0.3,0\nEOD"), std::string::npos) << shapes;
  EXPECT_EQ(shapes.find("$support"), std::string::npos);  // none: no empty block
  EXPECT_NE(shapes.find("'plot_me'"), std::string::npos);
  EXPECT_NE(shapes.find("noenhanced"), std::string::npos);  // the underscore stays literal
  for (int k = 0; k < 3; ++k) {
    EXPECT_NE(shapes.find("using 1:" + std::to_string(2 + 5 * k) + " with linespoints"),
              std::string::npos);
  }
  const std::vector<std::vector<double>> rows = ModeShapeCsvRows(rotor, shown);
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].size(), ModeShapeCsvHeader(3).size());

  CriticalSpeedMap map;
  map.nodes = {1, 5};
  map.stiffness = {1e5, 1e6};
  map.speeds = {{10.0}, {20.0, 30.0}};
  const auto map_rows = CriticalSpeedMapCsvRows(map, 2);
  EXPECT_TRUE(std::isnan(map_rows[0][2]));  // fewer critical speeds than columns
  EXPECT_EQ(map_rows[1][2], 30.0);
  EXPECT_EQ(CsvPathBeside("out/map.png"), "out/map.csv");
  EXPECT_EQ(CsvPathBeside("out.d/map"), "out.d/map.csv");
}

}  // namespace
}  // namespace gyrosyn::synthesis
