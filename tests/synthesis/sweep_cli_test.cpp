// `gyrosyn sweep` end to end: exit codes (0 / 1 failed case or baseline difference / 2 bad input,
// nothing written), progress lines, thread-count independence of the CSV, shards merged equal to
// the unsharded sweep (and overlapping/incomplete/incompatible merges refused), and the shipped
// baseline of the default sweep checked both ways (unchanged passes; a γ perturbed by 10·T fails
// and names its row).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

using gyrosyn::cli_test::RunResult;
RunResult RunGyrosyn(const std::string& args, const std::string& env = "") {
  return gyrosyn::cli_test::RunGyrosyn("sweep_cli", args, env);
}
fs::path TempDir(const std::string& name) {
  return gyrosyn::cli_test::TempDir("sweep_cli_test", name);
}

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

size_t Column(const std::string& csv, const std::string& name) {
  const auto header = Split(Lines(csv).at(0));
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return i;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

/// The CSV with the timing column `seconds` blanked (rows of successful cases hold no quotes).
std::string WithoutTiming(const std::string& csv) {
  const size_t col = Column(csv, "seconds");
  std::string out;
  for (const auto& line : Lines(csv)) {
    auto fields = Split(line);
    if (col < fields.size() && fields[col] != "seconds") fields[col] = "-";
    for (size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
    out += "\n";
  }
  return out;
}

const std::string kSmall = " --orders 2,3 --methods modal,balanced --grids 5";

TEST(SweepCliTest, BadInputExitsTwoNamingTheFlagAndWritesNothing) {
  const fs::path dir = TempDir("bad_input");
  const fs::path out = dir / "out.csv";
  Write(dir / "part.csv", "order,method\n");
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{"", "--orders: is required"},
           Case{"--orders 2 --methods modal,svd", "--methods: must be a list of 'modal'"},
           Case{"--orders 0", "--orders"},
           Case{"--orders 2,7", "must be an integer in [1, 6]"},
           Case{"--orders 2,x", "--orders: must be a comma-separated list of integers, got 'x'"},
           Case{"--orders 2,2", "--orders: duplicate value 2"},
           Case{"--orders 2 --grids 1", "--grids: must be integers ≥ 2"},
           Case{"--orders 2 --lyapunov affine,quadratic", "--lyapunov: must be a list of"},
           Case{"--orders 2 --solver mosek", "--solver: must be one of"},
           Case{"--orders 2 --shard 0/3", "--shard: must be i/k with integers 1 ≤ i ≤ k"},
           Case{"--orders 2 --shard 4/3", "--shard: must be i/k"},
           Case{"--orders 2 --shard 1-3", "--shard: must be i/k"},
           Case{"--orders 2 --jobs 0", "--jobs: must be an integer ≥ 1"},
           Case{"--orders 2 --tolerance 1e-3", "--tolerance: only makes sense with --baseline"},
           Case{"--orders 2 --baseline /nonexistent/base.csv", "/nonexistent/base.csv"},
           Case{"--orders 2 --rotor /nonexistent/rotor.toml", "/nonexistent/rotor.toml"},
           Case{"--merge /nonexistent/a.csv", "/nonexistent/a.csv"},
           Case{"--merge '" + (dir / "part.csv").string() + "'", "part.csv:1: missing column"},
           Case{"--merge '" + (dir / "part.csv").string() + "' --orders 2",
                "--orders: cannot be combined with --merge"},
       }) {
    const auto r = RunGyrosyn("sweep " + c.args + " --out '" + out.string() + "'");
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  fs::remove_all(dir);
}

TEST(SweepCliTest, InvalidBaselineFilesNameFileLineAndColumn) {
  const fs::path dir = TempDir("bad_baseline");
  const fs::path missing = dir / "missing.csv", garbled = dir / "garbled.csv";
  Write(missing, "order,method,grid,lyapunov,status\n2,modal,5,affine,ok\n");
  Write(garbled,
        "order,method,grid,lyapunov,status,gamma\n2,modal,5,affine,ok,27.1\n"
        "3,modal,5,affine,ok,31.4x\n");
  for (const auto& [file, message] :
       {std::pair{missing, missing.string() + ":1: missing column 'gamma'"},
        std::pair{garbled, garbled.string() + ":3: column 'gamma': not a number: '31.4x'"}}) {
    const auto r = RunGyrosyn("sweep" + kSmall + " --baseline '" + file.string() + "' --out '" +
                              (dir / "out.csv").string() + "'");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_THAT(r.output, HasSubstr(message));
    EXPECT_THAT(r.output, Not(HasSubstr("[1/4]")));  // refused before any case ran
  }
  fs::remove_all(dir);
}

TEST(SweepCliTest, OutputIsIndependentOfTheThreadCount) {
  const fs::path dir = TempDir("threads");
  const auto one =
      RunGyrosyn("sweep" + kSmall + " --jobs 1 --out '" + (dir / "one.csv").string() + "'");
  ASSERT_EQ(one.code, 0) << one.output;
  const auto two =
      RunGyrosyn("sweep" + kSmall + " --jobs 2 --out '" + (dir / "two.csv").string() + "'");
  ASSERT_EQ(two.code, 0) << two.output;
  // Progress: one line per finished case.
  for (const char* line : {"[1/4] ", "[2/4] ", "[3/4] ", "[4/4] "}) {
    EXPECT_THAT(two.output, HasSubstr(line));
  }
  EXPECT_THAT(one.output, HasSubstr("r=2 modal grid 5 affine: γ = "));
  EXPECT_THAT(two.output, HasSubstr("solver fast, 2 threads"));

  const std::string a = Read(dir / "one.csv"), b = Read(dir / "two.csv");
  EXPECT_EQ(WithoutTiming(a), WithoutTiming(b));
  const auto lines = Lines(a);
  ASSERT_EQ(lines.size(), 5u);
  const size_t status = Column(a, "status"), gamma = Column(a, "gamma"),
               bound = Column(a, "gamma_lower_bound"), order = Column(a, "order"),
               method = Column(a, "method");
  const char* expected[4][2] = {
      {"2", "modal"}, {"2", "balanced"}, {"3", "modal"}, {"3", "balanced"}};
  for (size_t k = 1; k < lines.size(); ++k) {
    const auto f = Split(lines[k]);
    EXPECT_EQ(f[0], std::to_string(k - 1));  // case column, in case order
    EXPECT_EQ(f[order], expected[k - 1][0]);
    EXPECT_EQ(f[method], expected[k - 1][1]);
    EXPECT_EQ(f[status], "ok");
    EXPECT_GE(std::stod(f[gamma]), std::stod(f[bound]) * (1.0 - 1e-9));
    EXPECT_GE(f[gamma].size(), 15u) << "γ at full precision";
  }
  // The plot goes next to the CSV.
  EXPECT_TRUE(fs::exists(dir / "two.png")) << two.output;
  fs::remove_all(dir);
}

// Ipopt (serialised process-wide because Ipopt 3.11/MUMPS is not thread-safe) under the pool: no
// crash, and the same γ for one and three threads.
TEST(SweepCliTest, IpoptSweepIsIndependentOfTheThreadCount) {
  const fs::path dir = TempDir("ipopt_threads");
  const std::string args =
      "sweep --orders 1,2 --methods modal,coprime --grids 3 --solver ipopt "
      "--no-png";
  const auto one = RunGyrosyn(args + " --jobs 1 --out '" + (dir / "one.csv").string() + "'");
  ASSERT_EQ(one.code, 0) << one.output;
  const auto three = RunGyrosyn(args + " --jobs 3 --out '" + (dir / "three.csv").string() + "'");
  ASSERT_EQ(three.code, 0) << three.output;
  EXPECT_THAT(three.output, HasSubstr("solver ipopt, 3 threads"));
  EXPECT_EQ(WithoutTiming(Read(dir / "one.csv")), WithoutTiming(Read(dir / "three.csv")));
  EXPECT_THAT(Read(dir / "one.csv"), HasSubstr(",ipopt,optimal,"));
  fs::remove_all(dir);
}

// The base job: its grid, rate and solver are used (the sweep's own default solver `fast` only
// applies when the job does not name one); a bad job file is exit 2 naming file and key.
TEST(SweepCliTest, BaseJobFileSetsTheDefaults) {
  const fs::path dir = TempDir("job");
  Write(dir / "job.toml", "[synthesis]\ngrid_points = 3\nrate = 10.0\nsolver = \"newton\"\n");
  const auto r =
      RunGyrosyn("sweep --job '" + (dir / "job.toml").string() +
                 "' --orders 1 --methods modal --no-png --out '" + (dir / "s.csv").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = Read(dir / "s.csv");
  const auto row = Split(Lines(csv).at(1));
  EXPECT_EQ(row[Column(csv, "grid")], "3");
  EXPECT_EQ(row[Column(csv, "rate")], "10");
  EXPECT_EQ(row[Column(csv, "solver")], "newton");
  // Flags override the job.
  const auto flag = RunGyrosyn("sweep --job '" + (dir / "job.toml").string() +
                               "' --orders 1 --methods modal --grids 4 --solver fast --no-png "
                               "--out '" +
                               (dir / "f.csv").string() + "'");
  ASSERT_EQ(flag.code, 0) << flag.output;
  const std::string fcsv = Read(dir / "f.csv");
  EXPECT_EQ(Split(Lines(fcsv).at(1))[Column(fcsv, "grid")], "4");
  EXPECT_EQ(Split(Lines(fcsv).at(1))[Column(fcsv, "solver")], "fast");
  Write(dir / "bad.toml", "[synthesis]\ngrid_pints = 3\n");
  const auto bad = RunGyrosyn("sweep --job '" + (dir / "bad.toml").string() +
                              "' --orders 1 --out '" + (dir / "b.csv").string() + "'");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("bad.toml:2"));
  EXPECT_FALSE(fs::exists(dir / "b.csv"));
  fs::remove_all(dir);
}

TEST(SweepCliTest, ShardsMergeToTheUnshardedSweep) {
  const fs::path dir = TempDir("shards");
  auto path = [&](const std::string& name) { return "'" + (dir / name).string() + "'"; };
  ASSERT_EQ(RunGyrosyn("sweep" + kSmall + " --no-png --jobs 2 --out " + path("all.csv")).code, 0);
  for (int i = 1; i <= 3; ++i) {
    const auto r = RunGyrosyn("sweep" + kSmall + " --no-png --jobs 1 --shard " + std::to_string(i) +
                              "/3 --out " + path("part-" + std::to_string(i) + ".csv"));
    ASSERT_EQ(r.code, 0) << r.output;
  }
  EXPECT_EQ(Lines(Read(dir / "part-1.csv")).size(), 3u);  // cases 0 and 3
  EXPECT_EQ(Lines(Read(dir / "part-2.csv")).size(), 2u);  // case 1
  // A shard checked against the full sweep compares only its own rows.
  const auto shard_check = RunGyrosyn("sweep" + kSmall + " --no-png --shard 2/3 --out " +
                                      path("check-2.csv") + " --baseline " + path("all.csv"));
  EXPECT_EQ(shard_check.code, 0) << shard_check.output;
  EXPECT_THAT(shard_check.output, HasSubstr("1 rows within 1e-06 of baseline"));
  // Parts given in any order.
  const auto merge =
      RunGyrosyn("sweep --no-png --merge " + path("part-3.csv") + " " + path("part-1.csv") + " " +
                 path("part-2.csv") + " --out " + path("merged.csv"));
  ASSERT_EQ(merge.code, 0) << merge.output;
  EXPECT_EQ(WithoutTiming(Read(dir / "merged.csv")), WithoutTiming(Read(dir / "all.csv")));

  const auto overlap =
      RunGyrosyn("sweep --no-png --merge " + path("part-1.csv") + " " + path("part-2.csv") + " " +
                 path("part-3.csv") + " " + path("part-1.csv") + " --out " + path("bad.csv"));
  EXPECT_EQ(overlap.code, 2) << overlap.output;
  EXPECT_THAT(overlap.output, HasSubstr("overlapping shards"));
  const auto missing = RunGyrosyn("sweep --no-png --merge " + path("part-1.csv") + " " +
                                  path("part-2.csv") + " --out " + path("bad.csv"));
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_THAT(missing.output, HasSubstr("1 of 4 cases missing (case 2)"));
  // A shard of another sweep (grid 7 instead of 5) with the same case count.
  ASSERT_EQ(RunGyrosyn("sweep --orders 2,3 --methods modal,balanced --grids 7 --no-png --shard "
                       "3/3 --out " +
                       path("other-3.csv"))
                .code,
            0);
  const auto incompatible =
      RunGyrosyn("sweep --no-png --merge " + path("part-1.csv") + " " + path("part-2.csv") + " " +
                 path("other-3.csv") + " --out " + path("bad.csv"));
  EXPECT_EQ(incompatible.code, 2) << incompatible.output;
  EXPECT_THAT(incompatible.output, HasSubstr("not shards of one sweep"));
  EXPECT_FALSE(fs::exists(dir / "bad.csv"));
  fs::remove_all(dir);
}

TEST(SweepCliTest, ShippedBaselineOfTheDefaultSweepPassesAndAPerturbedCopyFails) {
  const fs::path dir = TempDir("baseline");
  const std::string baseline =
      std::string(GYROSYN_SOURCE_DIR) + "/benchmarks/baselines/default_sweep.csv";
  ASSERT_TRUE(fs::exists(baseline));
  const std::string out = (dir / "now.csv").string();
  // The default sweep as documented in the README (γ sweeps).
  const auto r = RunGyrosyn("sweep --orders 2,3,4 --jobs 2 --no-png --baseline '" + baseline +
                            "' --out '" + out + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("9 rows within 1e-06 of baseline"));

  // Perturb one γ by 10·T (relative) in a copy: the comparison (here through --merge, which
  // re-reads the sweep just written instead of re-running it) fails and names that row.
  const std::string text = Read(baseline);
  auto lines = Lines(text);
  const size_t gamma = Column(text, "gamma");
  auto fields = Split(lines.at(5));  // case 4
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", std::stod(fields[gamma]) * (1.0 + 10.0 * 1e-6));
  fields[gamma] = buf;
  lines[5].clear();
  for (size_t i = 0; i < fields.size(); ++i) lines[5] += (i ? "," : "") + fields[i];
  std::string perturbed;
  for (const auto& l : lines) perturbed += l + "\n";
  Write(dir / "perturbed.csv", perturbed);
  const std::string label = "r=" + fields[Column(text, "order")] + " " +
                            fields[Column(text, "method")] + " grid " +
                            fields[Column(text, "grid")] + " " + fields[Column(text, "lyapunov")];
  const auto bad =
      RunGyrosyn("sweep --no-png --merge '" + out + "' --out '" + (dir / "again.csv").string() +
                 "' --baseline '" + (dir / "perturbed.csv").string() + "'");
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr("1 difference"));
  EXPECT_THAT(bad.output, HasSubstr(label + ": γ "));
  EXPECT_THAT(bad.output, HasSubstr("> tolerance 1e-06"));
  // The unperturbed baseline through the same path passes; a looser tolerance too.
  EXPECT_EQ(RunGyrosyn("sweep --no-png --merge '" + out + "' --out '" +
                       (dir / "again.csv").string() + "' --baseline '" + baseline + "'")
                .code,
            0);
  const auto loose =
      RunGyrosyn("sweep --no-png --merge '" + out + "' --out '" + (dir / "again.csv").string() +
                 "' --baseline '" + (dir / "perturbed.csv").string() + "' --tolerance 1e-4");
  EXPECT_EQ(loose.code, 0) << loose.output;
  // A baseline missing a row: reported as missing in the baseline.
  std::string shorter;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (i != 5) shorter += Lines(text)[i] + "\n";
  }
  Write(dir / "shorter.csv", shorter);
  const auto fewer =
      RunGyrosyn("sweep --no-png --merge '" + out + "' --out '" + (dir / "again.csv").string() +
                 "' --baseline '" + (dir / "shorter.csv").string() + "'");
  EXPECT_EQ(fewer.code, 1) << fewer.output;
  EXPECT_THAT(fewer.output, HasSubstr(label + ": in this sweep, missing in the baseline"));
  fs::remove_all(dir);
}

TEST(SweepCliTest, FailedCasesAreRowsAndExitOne) {
  const fs::path dir = TempDir("failed");
  // CSDP cannot start without PATH: every case fails, the CSV is still written.
  const auto r = RunGyrosyn(
      "sweep --orders 2 --methods modal,balanced --grids 3 --no-png "
      "--solver csdp --out '" +
          (dir / "f.csv").string() + "'",
      "env PATH=/nonexistent-gyrosyn-path");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("2 of 2 cases failed"));
  EXPECT_THAT(r.output, HasSubstr("FAILED: "));
  const std::string csv = Read(dir / "f.csv");
  const auto lines = Lines(csv);
  ASSERT_EQ(lines.size(), 3u) << csv;
  EXPECT_THAT(lines[1], HasSubstr(",failed,"));
  EXPECT_THAT(lines[1], HasSubstr("csdp"));
  fs::remove_all(dir);
}

}  // namespace
