// `gyrosyn simulate` end to end, on gain tables built in the test from frozen-speed LQ designs.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "simulation_test_util.h"

namespace gyrosyn::synthesis {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int code = -1;
  std::string out, err;
};

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gyrosyn_simulate_cli_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

CliRun Gyrosyn(const std::string& args, const fs::path& scratch) {
  const fs::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string cmd = std::string("'") + GYROSYN_EXECUTABLE + "' " + args + " > '" +
                          out.string() + "' 2> '" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadAll(out);
  r.err = ReadAll(err);
  return r;
}

// gains.json for the default rotor (design plant = its full model), written once.
const fs::path& DefaultGains() {
  static const fs::path path = [] {
    const fs::path dir = Scratch("gains");
    const GainTable t =
        testing::LqDesignTable(testing::DesignPlant(), {0.0, 523.0, 1047.0, 1571.0});
    WriteGainFiles(t, dir.string());
    return dir / "gains.json";
  }();
  return path;
}

TEST(SimulateCli, WritesEveryFileWithConsistentSummary) {
  const fs::path dir = Scratch("ok");
  const CliRun r = Gyrosyn("simulate --gains '" + DefaultGains().string() +
                               "' --p0 900 --p1 1100 --samples 300 --response-points 41 --out '" +
                               (dir / "out").string() + "'",
                           dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  for (const char* f : {"runup.csv", "runup.png", "unbalance_response.csv",
                        "unbalance_response.png", "simulation.json"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / "out" / f)) << f;
    EXPECT_GT(fs::file_size(dir / "out" / f), 100u) << f;
  }
  const json j = json::parse(ReadAll(dir / "out" / "simulation.json"));
  EXPECT_EQ(j["acceleration"].get<double>(), 26.1);
  EXPECT_EQ(j["p0"].get<double>(), 900.0);
  EXPECT_EQ(j["p1"].get<double>(), 1100.0);
  EXPECT_TRUE(j["plot_warnings"].empty()) << j["plot_warnings"].dump();
  for (const char* c : {"gs", "lq"}) {
    const json& k = j["controllers"][c];
    EXPECT_FALSE(k["diverged"].get<bool>()) << c;
    EXPECT_GT(k["peak_displacement"].get<double>(), 0.0) << c;
    EXPECT_GE(k["peak_speed"].get<double>(), 900.0) << c;
    EXPECT_LE(k["peak_speed"].get<double>(), 1100.0) << c;
    EXPECT_GT(k["peak_current"].get<double>(), 0.0) << c;
    EXPECT_FALSE(k["saturated"].get<bool>()) << c;
    EXPECT_TRUE(k["frozen"]["all_stable"].get<bool>()) << c;
    EXPECT_GT(k["wall_seconds"].get<double>(), 0.0) << c;
  }
  // CSV: header and ~300 rows; the peak in the JSON is at least the sampled envelope.
  std::ifstream csv(dir / "out" / "runup.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,p,gs_y_h1,gs_y_h2,gs_y_v1,gs_y_v2,gs_i_h1", 0), 0u) << header;
  EXPECT_NE(header.find("lq_env_y_h1"), std::string::npos);
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_NEAR(rows, 300, 1);
  const std::string resp = ReadAll(dir / "out" / "unbalance_response.csv");
  EXPECT_EQ(resp.rfind("p,gs_y_h1", 0), 0u);
}

TEST(SimulateCli, SingleControllerAndDivergenceIsAResult) {
  const fs::path dir = Scratch("diverge");
  GainTable zero =
      testing::ZeroGainTable(testing::LqDesignTable(testing::DesignPlant(), {0.0, 1571.0}));
  WriteGainFiles(zero, dir.string());
  const std::string gains = (dir / "gains.json").string();
  const std::string base = "simulate --gains '" + gains + "' --controller gs --p1 300 --accel 100" +
                           " --samples 100 --response-points 11 --out '" + (dir / "out").string() +
                           "'";
  const CliRun r = Gyrosyn(base, dir);
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const json j = json::parse(ReadAll(dir / "out" / "simulation.json"));
  EXPECT_FALSE(j["controllers"].contains("lq"));
  const json& gs = j["controllers"]["gs"];
  EXPECT_TRUE(gs["diverged"].get<bool>());
  EXPECT_GT(gs["diverged_time"].get<double>(), 0.0);
  EXPECT_FALSE(gs["frozen"]["all_stable"].get<bool>());
  EXPECT_NE(r.out.find("diverged at t = "), std::string::npos) << r.out;
  // No steady state anywhere: the plots still render (saying so), nothing is left out.
  EXPECT_TRUE(j["plot_warnings"].empty()) << j["plot_warnings"].dump();
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "unbalance_response.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "runup.png"));

  const CliRun strict = Gyrosyn(base + " --require-stable", dir);
  EXPECT_EQ(strict.code, 1) << strict.out << strict.err;
}

TEST(SimulateCli, BadInputExitsTwoWithAMessage) {
  const fs::path dir = Scratch("bad");
  const std::string gains = DefaultGains().string();
  const std::string out = " --out '" + (dir / "out").string() + "'";

  CliRun r = Gyrosyn("simulate --gains '" + (dir / "missing.json").string() + "'" + out, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.json"), std::string::npos) << r.err;

  { std::ofstream(dir / "corrupt.json") << "{\"gamma\": 1.0, \"schedule\": ["; }
  r = Gyrosyn("simulate --gains '" + (dir / "corrupt.json").string() + "'" + out, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("corrupt.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("JSON"), std::string::npos) << r.err;

  for (const char* accel : {"0", "-3"}) {
    r = Gyrosyn("simulate --gains '" + gains + "' --accel " + accel + out, dir);
    EXPECT_EQ(r.code, 2) << accel;
    EXPECT_NE(r.err.find("--accel"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("> 0"), std::string::npos) << r.err;
  }
  r = Gyrosyn("simulate --gains '" + gains + "' --current-limit -1" + out, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--current-limit"), std::string::npos) << r.err;
  r = Gyrosyn("simulate --gains '" + gains + "' --p0 800 --p1 700" + out, dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--p1"), std::string::npos) << r.err;
  r = Gyrosyn("simulate --gains '" + gains + "' --controller pid" + out, dir);
  EXPECT_EQ(r.code, 2);

  // Gains designed for another rotor: three sensors per plane instead of two.
  std::string toml = ReadAll(fs::path(GYROSYN_SOURCE_DIR) / "model/rotors/mbc500.toml");
  toml += "\n[sensors]\nelements = [1, 2, 3]\n";
  const fs::path other_rotor = dir / "three_sensors.toml";
  std::ofstream(other_rotor) << toml;
  const model::RotorModel other = model::AssembleRotor(model::LoadRotorSpec(other_rotor.string()));
  GainTable t = testing::LqDesignTable(model::ReduceRotor(other, model::ReductionMethod::kModal, 3),
                                       {0.0, 1571.0});
  t.rotor_path.clear();  // the file claims nothing: simulate falls back to the default rotor
  const fs::path other_dir = dir / "other";
  WriteGainFiles(t, other_dir.string());
  r = Gyrosyn("simulate --gains '" + (other_dir / "gains.json").string() + "'" + out, dir);
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("does not match"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sensors"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "simulation.json"));
  // … and it works against the rotor it was designed for.
  r = Gyrosyn("simulate --gains '" + (other_dir / "gains.json").string() + "' --rotor '" +
                  other_rotor.string() + "' --p0 500 --p1 520 --response-points 5 --samples 20" +
                  out,
              dir);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
}

}  // namespace
}  // namespace gyrosyn::synthesis
