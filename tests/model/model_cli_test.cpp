// `gyrosyn model`: the JSON contract (docs/cli.md), Campbell output files, exit codes.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout and stderr
};

RunResult RunGyrosyn(const std::string& args) {
  const std::string command = std::string(GYROSYN_EXECUTABLE) + " " + args + " 2>&1";
  RunResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Stdout only (JSON), stderr discarded.
RunResult RunGyrosynStdout(const std::string& args) { return RunGyrosyn(args + " 2>/dev/null"); }

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("gyrosyn_model_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(ModelCliTest, JsonHasSpecKeysAndOracleValues) {
  const RunResult r = RunGyrosynStdout("model --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("free_free"));
  for (const char* plane : {"horizontal", "vertical"}) {
    const auto& f = j["free_free"][plane];
    ASSERT_EQ(f.size(), 6u) << plane;
    EXPECT_NEAR(f[2].get<double>(), 1042.00, 0.11);
    EXPECT_NEAR(f[5].get<double>(), 4817.05, 0.49);
    for (size_t i = 1; i < f.size(); ++i) EXPECT_GE(f[i].get<double>(), f[i - 1].get<double>());
  }
  EXPECT_NEAR(j["bearings"]["ki"].get<double>(), 25.0, 1e-12);
  EXPECT_NEAR(j["bearings"]["kx_h"].get<double>(), 3.125e4, 1e-6);
  EXPECT_NEAR(j["bearings"]["kx_v"].get<double>(), 4.23270e4, 0.05);
  EXPECT_NEAR(j["bearings"]["steady_current_v"].get<double>(), 0.29768, 1e-5);
  EXPECT_NEAR(j["mass"].get<double>(), 1.51725, 1e-5);
  const auto& poles = j["open_loop_poles"];
  ASSERT_EQ(poles.size(), 2u);
  EXPECT_EQ(poles[0]["p"].get<double>(), 0.0);
  EXPECT_EQ(poles[1]["p"].get<double>(), 1571.0);
  ASSERT_EQ(poles[0]["poles"].size(), 24u);
  // Sorted by real part, descending: the first four are the unstable AMB poles.
  EXPECT_NEAR(poles[0]["poles"][0][0].get<double>(), 440.156, 1e-3);
  EXPECT_NEAR(poles[0]["poles"][3][0].get<double>(), 211.366, 1e-3);
  EXPECT_EQ(poles[0]["poles"][0].size(), 2u);
}

TEST(ModelCliTest, HumanSummaryByDefault) {
  const RunResult r = RunGyrosyn("model");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("mbc500"));
  EXPECT_THAT(r.out, HasSubstr("free-free"));
  EXPECT_THAT(r.out, HasSubstr("440.156"));
}

TEST(ModelCliTest, ShippedHeavyRotor) {
  const RunResult r = RunGyrosynStdout("model --json --rotor " + std::string(GYROSYN_SOURCE_DIR) +
                                       "/model/rotors/mbc500_heavy.toml");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["free_free"]["horizontal"][2].get<double>(), 999.51, 0.1);
  EXPECT_NEAR(j["free_free"]["horizontal"][3].get<double>(), 1137.94, 0.12);
}

// The shipped compressor without damping (modal_ratio = 0): every flexible pair is exactly ±iω.
// The modes are still listed (Arnoldi stalls on that spectrum; the dense solve takes over) and the
// open-loop poles are the four AMB ones at both speeds: unbalanced QR put 17.7 ± 181975j and
// more in the right half-plane; the balanced DGEEV puts every flexible pair within 1e-6 of the
// axis, as they are.
TEST(ModelCliTest, UndampedRotorListsItsModesAndOnlyTheBearingPolesAreUnstable) {
  const fs::path dir = TempDir("undamped");
  std::ifstream in(std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/amb_compressor.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "modal_ratio = 0.003";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "modal_ratio = 0.0");
  const fs::path rotor = dir / "undamped.toml";
  std::ofstream(rotor) << text;
  const RunResult human = RunGyrosyn("model --rotor " + rotor.string());
  ASSERT_EQ(human.exit_code, 0) << human.out;
  EXPECT_THAT(human.out, HasSubstr("modal damping zeta 0 on 78 flexible modes"));
  EXPECT_THAT(human.out, HasSubstr("modes at p = 0 rad/s"));
  const RunResult r = RunGyrosynStdout("model --json --rotor " + rotor.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const auto& poles = j["open_loop_poles"];
  ASSERT_EQ(poles.size(), 2u);
  for (const auto& at_speed : poles) {
    SCOPED_TRACE(at_speed["p"].get<double>());
    ASSERT_EQ(at_speed["poles"].size(), 320u);
    int unstable = 0;
    double flexible_max = -1e300;
    for (const auto& s : at_speed["poles"]) {
      const double re = s[0].get<double>(), im = s[1].get<double>();
      if (re > 100.0) {
        ++unstable;  // the AMB's negative stiffness: 285–324 s⁻¹
      } else if (std::abs(im) > 1000.0) {
        flexible_max = std::max(flexible_max, re);
      }
    }
    EXPECT_EQ(unstable, 4);
    EXPECT_LT(std::abs(flexible_max), 1e-6);
  }
  fs::remove_all(dir);
}

TEST(ModelCliTest, CampbellWritesCsvAndPng) {
  const fs::path dir = TempDir("campbell");
  const fs::path csv = dir / "campbell.csv";
  const RunResult r = RunGyrosyn("model --campbell " + csv.string() + " --speeds 7");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  ASSERT_TRUE(fs::exists(csv));
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "p,mode,re,im,frequency,damping_ratio,whirl_hv,direction,unstable");
  int rows = 0;
  for (std::string line; std::getline(in, line);) rows += line.empty() ? 0 : 1;
  // Per speed: one row per oscillatory pair (8) plus each real pole (8 at p = 0; real pairs that
  // turn complex under gyroscopic coupling count once).
  EXPECT_GE(rows, 7 * 12);
  EXPECT_LE(rows, 7 * 16);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    EXPECT_TRUE(fs::exists(dir / "campbell.png")) << r.out;
    EXPECT_GT(fs::file_size(dir / "campbell.png"), 1000u);
  }
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".tmp")));
  }
  fs::remove_all(dir);
}

TEST(ModelCliTest, BadRotorFileExitsTwoNamingTheKey) {
  const fs::path dir = TempDir("bad");
  const fs::path rotor = dir / "bad.toml";
  {
    std::ifstream in(std::string(GYROSYN_SOURCE_DIR) + "/model/rotors/mbc500.toml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("elements = [1, 3]"), 17, "elements = [1, 4]");
    std::ofstream(rotor) << text;
  }
  const fs::path csv = dir / "c.csv";
  const RunResult r = RunGyrosyn("model --rotor " + rotor.string() + " --campbell " + csv.string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_THAT(r.out, HasSubstr("bad.toml"));
  EXPECT_THAT(r.out, HasSubstr("bearings.elements"));
  EXPECT_FALSE(fs::exists(csv));
  const RunResult missing = RunGyrosyn("model --rotor " + (dir / "nope.toml").string());
  EXPECT_EQ(missing.exit_code, 2) << missing.out;
  EXPECT_THAT(missing.out, HasSubstr("nope.toml"));
  fs::remove_all(dir);
}

TEST(ModelCliTest, BadFlagsExitTwoAndHelpWorks) {
  const RunResult speeds = RunGyrosyn("model --campbell /tmp/never_written_gyrosyn.csv --speeds 1");
  EXPECT_EQ(speeds.exit_code, 2) << speeds.out;
  EXPECT_THAT(speeds.out, HasSubstr("--speeds"));
  EXPECT_FALSE(fs::exists("/tmp/never_written_gyrosyn.csv"));
  EXPECT_EQ(RunGyrosyn("model --no-such-flag").exit_code, 2);
  const RunResult help = RunGyrosyn("model --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, HasSubstr("--campbell"));
  EXPECT_THAT(help.out, HasSubstr("--rotor"));
}

}  // namespace
