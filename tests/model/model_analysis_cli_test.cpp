// `gyrosyn model` as a rotordynamics tool: modes at speed with whirl, critical speeds, mode
// shapes, the critical-speed map, rotors without AMBs (and `reduce`/`synth` refusing them), the
// shipped industrial-style rotor, and exit 2 with FILE:LINE: key 'x': rule for bad rotor files.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct RunResult {
  int code = -1;
  std::string out;     // stdout
  std::string output;  // stdout + stderr
};

RunResult RunCli(const std::string& args) {
  const fs::path dir = fs::temp_directory_path();
  const std::string tag = std::to_string(::getpid());
  const fs::path out = dir / ("gyrosyn_model_analysis_" + tag + ".out");
  const fs::path err = dir / ("gyrosyn_model_analysis_" + tag + ".err");
  const std::string cmd = std::string("OMP_NUM_THREADS=1 '") + GYROSYN_EXECUTABLE + "' " + args +
                          " > '" + out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = read(out);
  r.output = r.out + read(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("gyrosyn_model_analysis_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const std::string kRotors = std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/";

// The two-disk rotor of Friswell et al. (2010), Example 5.9.1, on passive bearings only.
const char kPassive[] = R"(name = "passive"
[material]
youngs_modulus = 2.11e11
density = 7810.0
shear_modulus = 8.12e10
[[shaft_segment]]
length = 1.5
diameter = 0.05
elements = 6
theory = "timoshenko"
[[disk]]
node = 3
width = 0.07
inner_diameter = 0.05
outer_diameter = 0.28
[[disk]]
node = 5
width = 0.07
inner_diameter = 0.05
outer_diameter = 0.35
[[support]]
node = 1
k_h = 1.0e6
k_v = 1.0e6
[[support]]
node = 7
k_h = 1.0e6
k_v = 1.0e6
[damping]
modal_ratio = 0.0
[speed]
max = 1000.0
)";

fs::path WriteRotor(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

TEST(ModelAnalysisCliTest, PassiveRotorModesWhirlCriticalSpeedsShapesAndMap) {
  const fs::path dir = TempDir("passive");
  const fs::path rotor = WriteRotor(dir, "passive.toml", kPassive);
  const fs::path shapes = dir / "shapes.png", map = dir / "map.png", campbell = dir / "c.csv";
  const RunResult r = RunCli("model --json --rotor " + rotor.string() +
                             " --at-speed 0 --at-speed 418.879 --modes 6 --mode-shapes " +
                             shapes.string() + " --critical-speed-map " + map.string() +
                             " --campbell " + campbell.string() + " --speeds 21");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["magnetic_bearings"].get<bool>());
  EXPECT_FALSE(j.contains("bearings"));
  ASSERT_EQ(j["disks"].size(), 2u);
  ASSERT_EQ(j["supports"].size(), 2u);
  const auto& at = j["modes_at_speed"];
  ASSERT_EQ(at.size(), 2u);
  EXPECT_EQ(at[1]["p"].get<double>(), 418.879);
  ASSERT_EQ(at[1]["modes"].size(), 6u);
  // Friswell et al. (2010), Example 5.9.1 at 4000 rev/min: 85.39 (backward), 87.80 (forward).
  EXPECT_NEAR(at[1]["modes"][0]["frequency"].get<double>(), 85.39, 0.01);
  EXPECT_EQ(at[1]["modes"][0]["whirl"], "backward");
  EXPECT_NEAR(at[1]["modes"][1]["frequency"].get<double>(), 87.80, 0.01);
  EXPECT_EQ(at[1]["modes"][1]["whirl"], "forward");
  for (const auto& m : at[1]["modes"]) {
    EXPECT_TRUE(m["whirl"] == "forward" || m["whirl"] == "backward") << m.dump();
    EXPECT_NEAR(m["damping_ratio"].get<double>(), 0.0, 1e-9);
  }
  for (size_t i = 1; i < at[0]["modes"].size(); ++i) {
    EXPECT_GE(at[0]["modes"][i]["frequency"].get<double>(),
              at[0]["modes"][i - 1]["frequency"].get<double>());
  }
  // Forward critical speeds below 1000 rad/s: the first two forward branches cross ω = p.
  const auto& crit = j["critical_speeds"];
  ASSERT_GE(crit.size(), 2u) << crit.dump();
  EXPECT_EQ(crit[0]["order"], 1);
  EXPECT_EQ(crit[0]["whirl"], "forward");
  EXPECT_NEAR(crit[0]["speed"].get<double>(), crit[0]["frequency"].get<double>(),
              1e-8 * crit[0]["speed"].get<double>());
  EXPECT_GT(crit[0]["speed"].get<double>(), 86.0);
  EXPECT_LT(crit[0]["speed"].get<double>(), 89.0);
  // Files: mode-shape CSV (one row per node) and PNG, map CSV and PNG, Campbell CSV and PNG.
  ASSERT_TRUE(j.contains("mode_shapes"));
  EXPECT_EQ(j["mode_shapes"]["p"].get<double>(), 0.0);
  const fs::path shapes_csv = dir / "shapes.csv";
  ASSERT_TRUE(fs::exists(shapes_csv));
  {
    std::ifstream in(shapes_csv);
    std::string header;
    std::getline(in, header);
    EXPECT_THAT(header, HasSubstr("x,mode1_orbit,mode1_h_re"));
    int rows = 0;
    for (std::string line; std::getline(in, line);) rows += line.empty() ? 0 : 1;
    EXPECT_EQ(rows, 7);
  }
  ASSERT_TRUE(fs::exists(dir / "map.csv"));
  EXPECT_EQ(j["critical_speed_map"]["nodes"], nlohmann::json({1, 7}));
  EXPECT_EQ(j["critical_speed_map"]["actual_stiffness"].get<double>(), 1.0e6);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const fs::path& png : {shapes, map, dir / "c.png"}) {
      EXPECT_TRUE(fs::exists(png)) << png << "\n" << r.output;
      if (fs::exists(png)) EXPECT_GT(fs::file_size(png), 1000u);
    }
  }
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".tmp")));
  }
  fs::remove_all(dir);
}

TEST(ModelAnalysisCliTest, HumanSummaryOfAPassiveRotor) {
  const fs::path dir = TempDir("summary");
  const RunResult r = RunCli("model --rotor " + WriteRotor(dir, "p.toml", kPassive).string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.out, HasSubstr("AMB: none"));
  EXPECT_THAT(r.out, HasSubstr("modes at p = 1000 rad/s"));
  EXPECT_THAT(r.out, HasSubstr("forward"));
  EXPECT_THAT(r.out, HasSubstr("critical speeds up to p_max"));
  fs::remove_all(dir);
}

TEST(ModelAnalysisCliTest, ReduceSynthAndSweepRefuseARotorWithoutAmbs) {
  const fs::path dir = TempDir("refuse");
  const std::string rotor = WriteRotor(dir, "p.toml", kPassive).string();
  for (const std::string cmd :
       {"reduce --rotor " + rotor + " --out " + (dir / "red").string(),
        "synth --rotor " + rotor + " --modes-per-plane 2 --out " + (dir / "syn").string(),
        "tune --rotor " + rotor + " --max-evals 2 --out " + (dir / "tune").string()}) {
    const RunResult r = RunCli(cmd);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("needs magnetic bearings")) << cmd;
    EXPECT_THAT(r.output, HasSubstr("p.toml")) << cmd;
  }
  EXPECT_FALSE(fs::exists(dir / "red" / "plant.json"));
  EXPECT_FALSE(fs::exists(dir / "syn" / "gains.json"));
  // `sweep` runs its cases before it can know: every case fails with the same message (the CLI
  // has no up-front AMB check yet, so the exit code is that of failed cases).
  const RunResult sweep =
      RunCli("sweep --rotor " + rotor + " --orders 2 --no-png --out " + (dir / "s.csv").string());
  EXPECT_NE(sweep.code, 0) << sweep.output;
  EXPECT_THAT(sweep.output, HasSubstr("needs magnetic bearings"));
  fs::remove_all(dir);
}

TEST(ModelAnalysisCliTest, DefaultRotorKeepsItsContractAndGainsTheNewKeys) {
  const RunResult r = RunCli("model --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["magnetic_bearings"].get<bool>());
  EXPECT_NEAR(j["bearings"]["ki"].get<double>(), 25.0, 1e-12);
  // Default speeds 0 and p_max; at p = 0 the four unstable AMB poles (real, planar) come first
  // among the low |λ| entries, with damping ratio −1.
  ASSERT_EQ(j["modes_at_speed"].size(), 2u);
  EXPECT_EQ(j["modes_at_speed"][1]["p"].get<double>(), 1571.0);
  int unstable = 0;
  for (const auto& m : j["modes_at_speed"][0]["modes"]) {
    if (m["damping_ratio"].get<double>() < 0.0) {
      ++unstable;
      EXPECT_FALSE(m["oscillatory"].get<bool>());
      EXPECT_EQ(m["whirl"], "planar");
    }
  }
  EXPECT_EQ(unstable, 4);
  // The MBC500 stand-in's first bending mode (~1042 rad/s at rest) has its forward critical
  // speed inside [0, 1571] rad/s.
  ASSERT_GE(j["critical_speeds"].size(), 1u);
  bool bending = false;
  for (const auto& c : j["critical_speeds"]) {
    if (c["speed"].get<double>() > 1000.0 && c["speed"].get<double>() < 1571.0) bending = true;
  }
  EXPECT_TRUE(bending) << j["critical_speeds"].dump();
}

TEST(ModelAnalysisCliTest, ShippedAmbCompressorRotor) {
  const fs::path dir = TempDir("compressor");
  const RunResult r =
      RunCli("model --json --rotor " + kRotors + "amb_compressor.toml --speeds 21 --mode-shapes " +
             (dir / "shapes.png").string() + " --critical-speed-map " + (dir / "map.png").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["nodes"], 40);
  EXPECT_TRUE(j["magnetic_bearings"].get<bool>());
  EXPECT_EQ(j["sensors"], nlohmann::json({11, 29}));
  EXPECT_EQ(j["bearings"]["elements"], nlohmann::json({8, 32}));
  EXPECT_EQ(j["disks"].size(), 11u);
  EXPECT_NEAR(j["mass"].get<double>(), 57.37, 0.01);
  // A subcritical design: the first bending mode lies above p_max, so the uncontrolled rotor has
  // no (flexible) critical speed below p_max.
  EXPECT_GT(j["free_free"]["horizontal"][2].get<double>(), 1.15 * 3141.6);
  EXPECT_EQ(j["critical_speeds"].size(), 0u);
  EXPECT_EQ(j["pmax"].get<double>(), 3141.6);
  ASSERT_TRUE(fs::exists(dir / "shapes.csv"));
  ASSERT_TRUE(fs::exists(dir / "map.csv"));
  EXPECT_EQ(j["critical_speed_map"]["nodes"], nlohmann::json({8, 32}));  // springs at the AMBs
  fs::remove_all(dir);
}

TEST(ModelAnalysisCliTest, BadRotorFilesExitTwoWithFileLineKeyRule) {
  const fs::path dir = TempDir("bad");
  struct Case {
    std::string from, to, fragment;
  };
  const std::vector<Case> cases = {
      {"node = 3", "node = 8", ":12: key 'disk[1].node': node must exist (valid: 1..7), got 8"},
      {"width = 0.07\ninner_diameter = 0.05\nouter_diameter = 0.28",
       "width = -0.07\ninner_diameter = 0.05\nouter_diameter = 0.28",
       ":13: key 'disk[1].width': must be > 0, got -0.07"},
      {"outer_diameter = 0.35", "outer_diameter = 0.35\nmass = 3.0",
       ":16: key 'disk[2]': give either mass"},
      {"node = 5\nwidth", "node = 3\nwidth", ":17: key 'disk[2].node': one disk per node"},
      {"k_h = 1.0e6\nk_v = 1.0e6\n[[support]]", "k_h = 0.0\nk_v = 1.0e6\n[[support]]",
       ":23: key 'support[1].k_h': must be > 0, got 0"},
      {"node = 7\nk_h", "node = 1\nk_h", ":26: key 'support[2].node': one support per node"},
      {"node = 7\nk_h", "node = 70\nk_h", ":26: key 'support[2].node': node must exist"},
      {"k_v = 1.0e6\n[damping]", "k_v = 1.0e6\nk_xy = 1.0\n[damping]",
       ":29: key 'support[2].k_xy': unknown key"},
      {"k_v = 1.0e6\n[damping]", "k_v = nan\n[damping]",
       ":28: key 'support[2].k_v': must be finite, got nan"},
      {"shear_modulus = 8.12e10", "shear_modulus = 5.0e10",
       ":5: key 'material.shear_modulus': must exceed youngs_modulus / 3"},
  };
  for (const Case& c : cases) {
    std::string text = kPassive;
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const fs::path rotor = WriteRotor(dir, "bad.toml", text);
    const fs::path shapes = dir / "s.png";
    const RunResult r =
        RunCli("model --rotor " + rotor.string() + " --mode-shapes " + shapes.string());
    EXPECT_EQ(r.code, 2) << c.to << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr("bad.toml" + c.fragment)) << r.output;
    EXPECT_FALSE(fs::exists(shapes));
    EXPECT_FALSE(fs::exists(dir / "s.csv"));
  }
  fs::remove_all(dir);
}

TEST(ModelAnalysisCliTest, BadFlagsExitTwo) {
  const fs::path dir = TempDir("flags");
  const std::string rotor = WriteRotor(dir, "p.toml", kPassive).string();
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases = {
      {"--at-speed -5", "--at-speed: must be a finite speed >= 0 rad/s, got -5"},
      {"--at-speed nan", "--at-speed"},
      {"--modes 0", "--modes: must be an integer >= 1, got 0"},
      {"--critical-orders 0", "--critical-orders"},
      {"--critical-orders 1,x", "--critical-orders"},
      {"--shape-modes 9 --mode-shapes " + (dir / "s.png").string(), "--shape-modes"},
      {"--critical-speed-map " + (dir / "m.png").string() + " --map-range 10", "--map-range"},
      {"--critical-speed-map " + (dir / "m.png").string() + " --map-range 1e8,1e4", "--map-range"},
  };
  for (const Case& c : cases) {
    const RunResult r = RunCli("model --rotor " + rotor + " " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.fragment)) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "s.png"));
  EXPECT_FALSE(fs::exists(dir / "m.png"));
  // One support only (plus no AMBs): the map needs two spring nodes.
  std::string single = kPassive;
  single.erase(single.find("[[support]]\nnode = 7"), std::string("[[support]]\nnode = 7\nk_h = "
                                                                 "1.0e6\nk_v = 1.0e6\n")
                                                         .size());
  const RunResult r =
      RunCli("model --rotor " + WriteRotor(dir, "one.toml", single).string() +
             " --critical-speed-map " + (dir / "m.png").string() + " --campbell " +
             (dir / "c.csv").string() + " --mode-shapes " + (dir / "s.png").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr("at least two AMB (or, without AMBs, support) nodes"));
  EXPECT_FALSE(fs::exists(dir / "m.csv"));
  EXPECT_FALSE(fs::exists(dir / "c.csv"));  // nothing is written when the input is refused
  EXPECT_FALSE(fs::exists(dir / "s.csv"));
  fs::remove_all(dir);
}

}  // namespace
