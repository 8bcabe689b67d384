// `gyrosyn run` end to end on a small grid: every step runs, report.md links only files that
// exist, and the numbers in it come from the artefacts.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {
namespace fs = std::filesystem;

int RunGyrosyn(const std::string& args, const fs::path& log) {
  const std::string cmd =
      std::string(GYROSYN_EXECUTABLE) + " " + args + " > " + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WEXITSTATUS(status);
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RunCli, DefaultPipelineProducesEveryLinkedFile) {
  const fs::path out = fs::temp_directory_path() / "gyrosyn_run_cli_test";
  fs::remove_all(out);
  const int code = RunGyrosyn("run --grid 3 --out " + out.string(), out.string() + ".log");
  // Exit 0, or 1 when a step failed; either way the report must exist and be consistent.
  ASSERT_TRUE(code == 0 || code == 1) << ReadAll(out.string() + ".log");
  const fs::path report = out / "report.md";
  ASSERT_TRUE(fs::exists(report)) << ReadAll(out.string() + ".log");
  const std::string md = ReadAll(report);
  EXPECT_NE(md.find("## MBC500 stand-in"), std::string::npos);
  EXPECT_NE(md.find("## Heavy-disk rotor"), std::string::npos);
  EXPECT_NE(md.find("1042.00"), std::string::npos);  // Table 1 reproduced
  // The claims table opens the report, one verdict per claim.
  const size_t claims = md.find("## The paper's claims");
  ASSERT_NE(claims, std::string::npos);
  EXPECT_LT(claims, md.find("## MBC500 stand-in"));
  for (const char* claim : {"| Table 1:", "| Fig. 3:", "| Fig. 4:", "| Fig. 5:"}) {
    const size_t row = md.find(claim, claims);
    ASSERT_NE(row, std::string::npos) << claim;
    const std::string line = md.substr(row, md.find('\n', row) - row);
    EXPECT_TRUE(line.find("reproduced") != std::string::npos ||
                line.find("not run") != std::string::npos)
        << line;
  }
  // Every image link resolves to a file.
  const std::regex link(R"(!\[[^\]]*\]\(([^)]+)\))");
  int links = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), link); it != std::sregex_iterator();
       ++it) {
    ++links;
    EXPECT_TRUE(fs::exists(out / (*it)[1].str())) << (*it)[1].str();
  }
  EXPECT_GE(links, 6);
  for (const char* f : {"model.json", "reduction.json", "gains.json", "simulation.json"}) {
    EXPECT_TRUE(fs::exists(out / "mbc500" / f)) << f;
  }
  // The heavy-disk rotor's order search may find no stable order on a grid of 3 (synth exits 1,
  // later steps skipped); the report then says so.
  EXPECT_TRUE(fs::exists(out / "mbc500_heavy" / "model.json"));
  if (!fs::exists(out / "mbc500_heavy" / "gains.json")) {
    EXPECT_NE(md.find("Step `synth` failed"), std::string::npos);
  }
  // γ in the report is the one in gains.json.
  std::ifstream gains(out / "mbc500" / "gains.json");
  const nlohmann::json g = nlohmann::json::parse(gains);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.8g", g["gamma"].get<double>());
  EXPECT_NE(md.find(buf), std::string::npos) << buf;
  EXPECT_EQ(g["grid"].size(), 3u);
  // The MBC500 order comes from the automatic search, which starts at the paper's r = 3.
  ASSERT_TRUE(g.contains("order_selection"));
  EXPECT_EQ(g["order_selection"][0]["modes_per_plane"], 3);
  EXPECT_EQ(g["order_selection"].back()["modes_per_plane"], g["modes_per_plane"]);
}

TEST(RunCli, BadJobFileIsAUsageError) {
  const fs::path dir = fs::temp_directory_path() / "gyrosyn_run_cli_badjob";
  fs::create_directories(dir);
  std::ofstream(dir / "job.toml") << "[synthesis]\ngrid_points = 1\n";
  const fs::path log = dir / "log.txt";
  EXPECT_EQ(
      RunGyrosyn("run --job " + (dir / "job.toml").string() + " --out " + (dir / "out").string(),
                 log),
      2);
  EXPECT_NE(ReadAll(log).find("grid_points"), std::string::npos) << ReadAll(log);
  EXPECT_FALSE(fs::exists(dir / "out" / "report.md"));
}

}  // namespace
