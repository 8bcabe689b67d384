// The Slurm path without a Slurm (slurm_test.cpp runs it against a real one): gyrosyn::cluster
// (sbatch options, shell quoting, array lists, the sbatch call, against a stand-in `sbatch` that
// records its arguments), `gyrosyn sweep --slurm` and `gyrosyn batch --slurm` scripts — written
// by --dry-run and run here with bash as Slurm would run them (SLURM_ARRAY_TASK_ID) — the merge
// job's report of missing shards and jobs, the bad-input contract (exit 2, nothing written), and
// the local `gyrosyn batch`.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"
#include "gyrosyn/cluster/slurm.h"
#include "gyrosyn/sweep/batch.h"
#include "slurm_test_util.h"

namespace {

namespace fs = std::filesystem;
using gyrosyn::cli_test::RunResult;
using gyrosyn::cli_test::ScopedTempDir;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace gyrosyn::slurm_test;
namespace cluster = gyrosyn::cluster;

RunResult Gyrosyn(const std::string& args, const std::string& env = "") {
  return gyrosyn::cli_test::RunGyrosyn("slurm_scripts", args, "OMP_NUM_THREADS=1 " + env);
}

/// A stand-in `sbatch` in DIR: appends its arguments to DIR/calls and answers "N;cluster" with N
/// = 41, 42, …; with DIR/fail present it fails as sbatch does for a bad partition.
fs::path FakeSbatch(const fs::path& dir) {
  const fs::path sbatch = dir / "sbatch";
  Write(
      sbatch,
      "#!/bin/bash\n"
      "dir=$(dirname \"$0\")\n"
      "echo \"$*\" >> \"$dir/calls\"\n"
      "if [ -f \"$dir/fail\" ]; then\n"
      "  echo 'sbatch: error: Batch job submission failed: Invalid partition name specified' >&2\n"
      "  exit 1\n"
      "fi\n"
      "n=$(cat \"$dir/next\" 2>/dev/null || echo 41)\n"
      "echo $((n + 1)) > \"$dir/next\"\n"
      "echo \"$n;cluster\"\n");
  ::chmod(sbatch.c_str(), 0755);
  return sbatch;
}

std::string PathWith(const fs::path& dir) { return "PATH=" + Quoted(dir) + ":\"$PATH\""; }

// --- gyrosyn::cluster ---------------------------------------------------------------------------

TEST(SlurmClusterTest, SbatchOptionsAreCheckedAndWrittenAsGiven) {
  EXPECT_EQ(cluster::ParseSbatchOption("partition=short", "w").Line(), "#SBATCH --partition=short");
  EXPECT_EQ(cluster::ParseSbatchOption("--time=1:00:00", "w").Line(), "#SBATCH --time=1:00:00");
  EXPECT_EQ(cluster::ParseSbatchOption("hold", "w").Line(), "#SBATCH --hold");
  EXPECT_EQ(cluster::ParseSbatchOption("comment=a b=c", "w").Line(), "#SBATCH --comment=a b=c");
  struct Bad {
    std::string text, message;
  };
  for (const Bad& b :
       {Bad{"array=1-3", "w: --array is set by gyrosyn's scripts"},
        Bad{"cpus-per-task=4", "use --jobs N"},
        Bad{"dependency=afterok:1", "--dependency is set by gyrosyn's scripts"},
        Bad{"output=x.log", "--output is set by gyrosyn's scripts"},
        Bad{"p=short", "must be KEY=VALUE or KEY"}, Bad{"bad key=1", "must be KEY=VALUE or KEY"},
        Bad{"=x", "must be KEY=VALUE or KEY"}, Bad{"", "must be KEY=VALUE or KEY"},
        Bad{"comment=a\nb", "must be on one line"}}) {
    try {
      cluster::ParseSbatchOption(b.text, "w");
      ADD_FAILURE() << "accepted '" << b.text << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr(b.message)) << b.text;
    }
  }
}

TEST(SlurmClusterTest, ShellWordsReadBackExactlyInBash) {
  for (const std::string text :
       {"plain", "with space", "it's", "$HOME", "a\"b", "", "-x", "semi;colon", "tab\there",
        "back\\slash", "ümlaut", "*", "~user", "a=b"}) {
    const auto r =
        Shell("bash -c " + cluster::ShellQuote("printf '%s|' " + cluster::ShellWord(text)));
    EXPECT_EQ(r.output, text + "|") << text;
  }
  // {task} and {cpus} expand inside a word; the rest stays literal.
  const auto r = Shell("bash -c " + cluster::ShellQuote("task=7; printf '%s|' " +
                                                        cluster::ShellWord("a b/part-{task}.csv") +
                                                        " " + cluster::ShellWord("{task}/3") + " " +
                                                        cluster::ShellWord("{cpus}", 4)));
  EXPECT_EQ(r.output, "a b/part-7.csv|7/3|4|");
}

TEST(SlurmClusterTest, ArrayListsCompressRuns) {
  EXPECT_EQ(cluster::ArrayList({1, 2, 3, 5}), "1-3,5");
  EXPECT_EQ(cluster::ArrayList({5, 1, 1}), "1,5");
  EXPECT_EQ(cluster::ArrayList({2}), "2");
  EXPECT_EQ(cluster::ArrayList({}), "");
}

TEST(SlurmClusterTest, ScriptsRefusePathsSbatchCannotRead) {
  cluster::SlurmScript s;
  s.command = {"true"};
  s.log = "/tmp/a b/log";
  EXPECT_THROW(s.Text(), std::invalid_argument);
  s.log = "/tmp/ab/log";
  s.workdir = "/tmp/it's";
  EXPECT_THROW(s.Text(), std::invalid_argument);
  s.workdir = "/tmp";
  EXPECT_THAT(s.Text(), HasSubstr("#SBATCH --output=/tmp/ab/log\n#SBATCH --chdir=/tmp\n"));
}

TEST(SlurmClusterTest, SubmitSbatchReadsTheJobIdAndReportsWhatSbatchSaid) {
  ScopedTempDir tmp("slurm_cluster");
  const fs::path dir(tmp.path());
  FakeSbatch(dir);
  const std::string saved = std::getenv("PATH");
  ::setenv("PATH", (dir.string() + ":" + saved).c_str(), 1);
  EXPECT_EQ(cluster::SubmitSbatch("/x/a.sbatch"), "41");
  EXPECT_EQ(cluster::SubmitSbatch("/x/m.sbatch", {"--dependency=afterany:41"}), "42");
  EXPECT_EQ(Read(dir / "calls"),
            "--parsable /x/a.sbatch\n--parsable --dependency=afterany:41 /x/m.sbatch\n");
  Write(dir / "fail", "");
  try {
    cluster::SubmitSbatch("/x/a.sbatch");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("failed (exit 1): sbatch: error: Batch job submission failed: "
                                    "Invalid partition name specified"));
  }
  ::setenv("PATH", (dir / "nowhere").c_str(), 1);
  try {
    cluster::SubmitSbatch("/x/a.sbatch");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("Slurm's client commands must be on PATH"));
  }
  ::setenv("PATH", saved.c_str(), 1);
}

// --- gyrosyn sweep --slurm
// ------------------------------------------------------------------------

const std::string kSweep = "sweep --orders 2,3 --methods modal,balanced --grids 5 --solver fast";

TEST(SweepSlurmCliTest, DryRunScriptsRunAsSlurmWouldAndTheMergeNamesMissingCases) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), fake = dir / "bin";
  fs::create_directories(fake);
  FakeSbatch(fake);
  const auto local = Gyrosyn(kSweep + " --jobs 1 --no-png --out " + Quoted(dir / "local.csv"));
  ASSERT_EQ(local.code, 0) << local.output;
  const std::string local_csv = Read(dir / "local.csv");

  const auto dry =
      Gyrosyn(kSweep +
                  " --slurm --dry-run --shards 2 --jobs 2 --slurm-option partition=short"
                  " --slurm-option time=0:10:00 --baseline " +
                  Quoted(dir / "local.csv") + " --tolerance 1e-5 --out " + Quoted(dir / "all.csv"),
              PathWith(fake));
  ASSERT_EQ(dry.code, 0) << dry.output;
  EXPECT_FALSE(fs::exists(fake / "calls")) << "a dry run must not call sbatch";
  const fs::path sl = dir / "all.slurm";
  EXPECT_THAT(dry.output, HasSubstr("dry run: nothing submitted; submit both with\n  id=$(sbatch "
                                    "--parsable " +
                                    (sl / "sweep-array.sbatch").string() +
                                    ") && sbatch --dependency=afterany:${id%%;*} " +
                                    (sl / "sweep-merge.sbatch").string()));
  EXPECT_THAT(dry.output, HasSubstr("the merged CSV will be " + (dir / "all.csv").string()));
  const std::string array = Read(sl / "sweep-array.sbatch"),
                    merge = Read(sl / "sweep-merge.sbatch");
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --array=1-2\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --partition=short\n",
           "#SBATCH --time=0:10:00\n",
           "#SBATCH --output=" + (sl / "logs").string() + "/shard-%a.log\n",
           "  --jobs \"${SLURM_CPUS_PER_TASK:-2}\" \\\n", "  --shard \"$task\"/2 \\\n",
           "  --job " + (sl / "job.toml").string() + " \\\n"}) {
    EXPECT_THAT(array, HasSubstr(line));
  }
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --cpus-per-task=1\n", "#SBATCH --partition=short\n", "  --shards 2 \\\n",
           "  --collect " + sl.string() + " \\\n",
           "  --baseline " + (dir / "local.csv").string() + " \\\n", "  --tolerance 1e-05"}) {
    EXPECT_THAT(merge, HasSubstr(line));
  }
  EXPECT_THAT(merge, Not(HasSubstr("--array")));
  EXPECT_NE(fs::status(sl / "sweep-array.sbatch").permissions() & fs::perms::owner_exec,
            fs::perms::none);

  // As Slurm runs them: each task with its SLURM_ARRAY_TASK_ID, then the merge.
  for (int task : {1, 2}) {
    const auto r = Shell("SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                         " SLURM_CPUS_PER_TASK=1 bash " + Quoted(sl / "sweep-array.sbatch"));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(Read(sl / "parts" / ("part-" + std::to_string(task) + ".exit")), "0\n");
  }
  auto merged = Shell("bash " + Quoted(sl / "sweep-merge.sbatch"));
  ASSERT_EQ(merged.code, 0) << merged.output;
  EXPECT_EQ(WithoutSeconds(Read(dir / "all.csv")), WithoutSeconds(local_csv));
  EXPECT_THAT(Read(dir / "all-summary.txt"), HasSubstr("4 rows within 1e-05 of baseline"));

  // Shard 2's task ended with exit 2 before writing its part: the merge names its cases (1, 3).
  fs::remove(sl / "parts" / "part-2.csv");
  Write(sl / "parts" / "part-2.exit", "2\n");
  merged = Shell("bash " + Quoted(sl / "sweep-merge.sbatch"));
  EXPECT_EQ(merged.code, 1) << merged.output;
  const std::string summary = Read(dir / "all-summary.txt");
  EXPECT_THAT(summary,
              HasSubstr("missing: 2 of 4 cases (not in " + (dir / "all.csv").string() +
                        "):\n"
                        "  shard 2/2: no part file: the task exited with code 2 without writing "
                        "it; log " +
                        (sl / "logs" / "shard-2.log").string() +
                        "\n    case 1: r=2 balanced grid 5 affine\n"
                        "    case 3: r=3 balanced grid 5 affine\n"));
  EXPECT_THAT(summary, HasSubstr("in the baseline, missing in this sweep"));
  EXPECT_EQ(LineAfter(summary, "re-run only those shards"),
            "id=$(sbatch --parsable --array=2 " + (sl / "sweep-array.sbatch").string() +
                ") && sbatch --dependency=afterany:${id%%;*} " +
                (sl / "sweep-merge.sbatch").string());
  EXPECT_EQ(WithoutSeconds(Read(dir / "all.csv")),
            WithoutSeconds(Rows(local_csv, [](int c) { return c % 2 == 0; })));
}

TEST(SweepSlurmCliTest, SubmitsTheArrayAndThenTheMergeAfterAnyEndOfIt) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), fake = dir / "bin";
  fs::create_directories(fake);
  FakeSbatch(fake);
  const auto r = Gyrosyn(kSweep + " --slurm --out " + Quoted(dir / "s.csv"), PathWith(fake));
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path sl = dir / "s.slurm";
  EXPECT_THAT(r.output, HasSubstr("wrote " + (sl / "sweep-array.sbatch").string() +
                                  " (array of 4 shards, 1 CPU each)"));  // one per case
  EXPECT_THAT(r.output, HasSubstr("submitted array job 41 (tasks 1-4) and merge job 42 (runs when "
                                  "every task has ended)"));
  EXPECT_THAT(r.output, HasSubstr("watch with: squeue -j 41,42"));
  EXPECT_EQ(Read(fake / "calls"), "--parsable " + (sl / "sweep-array.sbatch").string() +
                                      "\n--parsable --dependency=afterany:41 " +
                                      (sl / "sweep-merge.sbatch").string() + "\n");

  // sbatch refuses: exit 1 with sbatch's message, and the way to submit by hand.
  Write(fake / "fail", "");
  const auto f = Gyrosyn(kSweep + " --slurm --out " + Quoted(dir / "s.csv"), PathWith(fake));
  EXPECT_EQ(f.code, 1) << f.output;
  EXPECT_THAT(f.output, HasSubstr("Invalid partition name specified"));
  EXPECT_THAT(f.output, HasSubstr("nothing submitted"));
}

TEST(SweepSlurmCliTest, BadSlurmUsageExitsTwoAndWritesNothing) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path());
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{"--dry-run", "--dry-run: only with --slurm"},
           Case{"--slurm-option partition=x", "--slurm-option: only with --slurm"},
           Case{"--slurm --slurm-option array=1-4", "--array is set by gyrosyn's scripts"},
           Case{"--slurm --slurm-option cpus-per-task=4", "use --jobs N"},
           Case{"--slurm --shards 0", "--shards: must be an integer in [1, 4]"},
           Case{"--slurm --shards 5", "--shards: must be an integer in [1, 4]"},
           Case{"--shards 2", "--shards: only with --slurm or --collect"},
           Case{"--slurm --shard 1/2", "--shard: not with --slurm"},
           Case{"--slurm --jobs 0", "--jobs: must be an integer ≥ 1"},
           Case{"--slurm-dir x", "--slurm-dir: only with --slurm"},
           Case{"--collect x", "--collect: needs --shards k"},
           Case{"--slurm --collect x --shards 2", "exclude each other"},
           Case{"--slurm --slurm-dir '" + (dir / "a b").string() + "'",
                "the Slurm scripts need a path without blanks"},
       }) {
    const auto r = Gyrosyn(kSweep + " " + c.args + " --out " + Quoted(dir / "s.csv"));
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
    EXPECT_TRUE(fs::is_empty(dir)) << c.args;
  }
}

TEST(SweepSlurmCliTest, CollectRefusesAPartOfAnotherSweep) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), parts = dir / "sl" / "parts";
  fs::create_directories(parts);
  // Shard 1/2 of a sweep with the methods the other way round (same case count) in this
  // sweep's folder.
  const auto other = Gyrosyn(
      "sweep --orders 2,3 --methods balanced,modal --grids 5 --solver fast --shard 1/2 "
      "--no-png --out " +
      Quoted(parts / "part-1.csv"));
  ASSERT_EQ(other.code, 0) << other.output;
  const auto r = Gyrosyn(kSweep + " --shards 2 --collect " + Quoted(dir / "sl") + " --out " +
                         Quoted(dir / "s.csv"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr((parts / "part-1.csv").string() +
                                  ": case 0 (r=2 balanced grid 5 affine): this sweep has r=2 "
                                  "modal grid 5 affine at that case index"));
  EXPECT_THAT(r.output, HasSubstr("the folder holds a part of another sweep"));
  EXPECT_FALSE(fs::exists(dir / "s.csv"));
}

// A failed case (here 'paper' on a balanced plant) has a row naming the sweep's rotor, so that
// shards with failed cases merge (--merge used to refuse them: "has rotor 'mbc500' but … has ''").
TEST(SweepSlurmCliTest, ShardsWithFailedCasesMergeIntoTheUnshardedSweep) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path());
  const std::string sweep =
      "sweep --orders 2 --methods modal,balanced --grids 5 --lyapunov "
      "affine,paper --solver fast --jobs 1 --no-png";
  const auto all = Gyrosyn(sweep + " --out " + Quoted(dir / "all.csv"));
  ASSERT_EQ(all.code, 1) << all.output;  // case 3 fails
  EXPECT_THAT(Read(dir / "all.csv"), HasSubstr(",mbc500,"));
  std::string parts;
  for (int i = 1; i <= 2; ++i) {
    const fs::path part = dir / ("part-" + std::to_string(i) + ".csv");
    const auto r = Gyrosyn(sweep + " --shard " + std::to_string(i) + "/2 --out " + Quoted(part));
    EXPECT_EQ(r.code, i == 2 ? 1 : 0) << r.output;
    parts += " " + Quoted(part);
  }
  const auto merged = Gyrosyn("sweep --merge" + parts + " --no-png --out " + Quoted(dir / "m.csv"));
  EXPECT_EQ(merged.code, 1) << merged.output;  // merged fine; the failed case fails the sweep
  EXPECT_THAT(merged.output, HasSubstr("merged 2 parts, 4 cases"));
  EXPECT_EQ(WithoutSeconds(Read(dir / "m.csv")), WithoutSeconds(Read(dir / "all.csv")));
}

// --- gyrosyn batch -------------------------------------------------------------------------------

void WriteJobs(const fs::path& jobs) {
  fs::create_directories(jobs);
  Write(jobs / "a_modal.toml",
        "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\nsolver = \"fast\"\n");
  Write(jobs / "b_paper_balanced.toml",
        "[reduction]\nmethod = \"balanced\"\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\n"
        "lyapunov = \"paper\"\nsolver = \"fast\"\n");
  Write(jobs / "notes.txt", "not a job");
}

TEST(BatchCliTest, RunsEveryJobIntoItsFolderAndWritesTheTable) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), jobs = dir / "jobs", out = dir / "out";
  WriteJobs(jobs);
  const auto r = Gyrosyn("batch " + Quoted(jobs) + " --jobs 1 --out " + Quoted(out));
  EXPECT_EQ(r.code, 1) << r.output;  // b_paper_balanced fails
  EXPECT_THAT(r.output, HasSubstr("gyrosyn batch: 2 jobs, 1 at once"));
  EXPECT_THAT(r.output, HasSubstr("[1/2] a_modal (r=2 modal grid 5 affine): γ = "));
  EXPECT_THAT(r.output,
              HasSubstr("failed: 1 of 2 jobs failed (status failed, see column message):\n"
                        "  task 2 b_paper_balanced: gain-scheduled synthesis: lyapunov 'paper' "
                        "needs a modal plant"));
  const std::string csv = Read(out / "batch.csv");
  const auto lines = Lines(csv);
  ASSERT_EQ(lines.size(), 3u) << csv;
  std::string header;
  for (const auto& c : gyrosyn::synthesis::BatchCsvColumns())
    header += (header.empty() ? "" : ",") + c;
  EXPECT_EQ(lines[0], header);
  EXPECT_EQ(lines[0].substr(0, 33), "task,tasks,name,order,method,grid");
  EXPECT_THAT(lines[1], HasSubstr("1,2,a_modal,2,modal,5,affine,8,ok,"));
  EXPECT_THAT(lines[2], HasSubstr("2,2,b_paper_balanced,2,balanced,5,paper,,failed,"));
  // Per job: its row, the job as run, and the gains of the successful one only.
  EXPECT_EQ(Read(out / "a_modal" / "result.csv"), lines[0] + "\n" + lines[1] + "\n");
  EXPECT_EQ(Read(out / "b_paper_balanced" / "result.csv"), lines[0] + "\n" + lines[2] + "\n");
  for (const char* f : {"gains.json", "gains.mat", "gains.csv", "gains.h", "job.toml"}) {
    EXPECT_TRUE(fs::exists(out / "a_modal" / f)) << f;
  }
  EXPECT_TRUE(fs::exists(out / "b_paper_balanced" / "job.toml"));
  EXPECT_FALSE(fs::exists(out / "b_paper_balanced" / "gains.json"));
  EXPECT_THAT(Read(out / "a_modal" / "job.toml"), HasSubstr("grid_points = 5"));
  EXPECT_THAT(Read(out / "batch-summary.txt"), HasSubstr("task 2 b_paper_balanced:"));

  // The table does not depend on how many jobs run at once.
  const auto two = Gyrosyn("batch " + Quoted(jobs) + " --jobs 2 --out " + Quoted(dir / "two"));
  EXPECT_EQ(two.code, 1) << two.output;
  EXPECT_EQ(WithoutSeconds(Read(dir / "two" / "batch.csv")), WithoutSeconds(csv));
}

TEST(BatchCliTest, BadInputExitsTwoBeforeAnyJobRuns) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), jobs = dir / "jobs", out = dir / "out";
  WriteJobs(jobs);
  fs::create_directories(dir / "empty");
  fs::create_directories(dir / "other");
  Write(dir / "other" / "a_modal.json", "{}");
  Write(dir / "bad_key.toml", "[synthesis]\ngrid_pints = 5\n");
  Write(dir / "bad_order.toml", "[reduction]\nmodes_per_plane = 9\n");
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{Quoted(dir / "nowhere.toml"), "nowhere.toml: no such job file or folder"},
           Case{Quoted(dir / "empty"), "the folder holds no job files (*.toml, *.json)"},
           Case{Quoted(jobs) + " " + Quoted(dir / "other"), "two jobs are named 'a_modal'"},
           Case{Quoted(jobs) + " " + Quoted(dir / "bad_key.toml"), "bad_key.toml:2: "},
           Case{Quoted(dir / "bad_order.toml"), "must be an integer in [1, 6]"},
           Case{Quoted(jobs) + " --task 3", "--task: must be an integer in [1, 2]"},
           Case{Quoted(jobs) + " --jobs 0", "--jobs: must be an integer ≥ 1"},
           Case{Quoted(jobs) + " --slurm --jobs 2", "--jobs: only for a batch run here"},
           Case{Quoted(jobs) + " --dry-run", "--dry-run: only with --slurm"},
           Case{Quoted(jobs) + " --slurm --task 1", "exclude each other"},
       }) {
    const auto r = Gyrosyn("batch " + c.args + " --out " + Quoted(out));
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

TEST(BatchCliTest, DryRunScriptsRunAsSlurmWouldAndTheMergeNamesTheMissingJob) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), jobs = dir / "jobs", out = dir / "study";
  WriteJobs(jobs);
  const auto local = Gyrosyn("batch " + Quoted(jobs) + " --out " + Quoted(dir / "local"));
  ASSERT_EQ(local.code, 1) << local.output;

  const auto dry = Gyrosyn("batch " + Quoted(jobs) + " --slurm --dry-run --out " + Quoted(out));
  ASSERT_EQ(dry.code, 0) << dry.output;
  const fs::path sl = out / "slurm";
  const std::string array = Read(sl / "batch-array.sbatch");
  EXPECT_THAT(array, HasSubstr("#SBATCH --array=1-2\n"));
  EXPECT_THAT(array, HasSubstr("#   task 2: b_paper_balanced  " +
                               (jobs / "b_paper_balanced.toml").string()));
  EXPECT_THAT(array, HasSubstr("  --task \"$task\"\n"));
  EXPECT_THAT(Read(sl / "batch-merge.sbatch"), HasSubstr("  --collect\n"));

  auto task = [&](int t) {
    return Shell("SLURM_ARRAY_TASK_ID=" + std::to_string(t) + " bash " +
                 Quoted(sl / "batch-array.sbatch"));
  };
  EXPECT_EQ(task(2).code, 1);  // the failing job
  auto merged = Shell("bash " + Quoted(sl / "batch-merge.sbatch"));
  EXPECT_EQ(merged.code, 1) << merged.output;
  EXPECT_THAT(Read(out / "batch-summary.txt"),
              HasSubstr("missing: 1 of 2 jobs have no result:\n  task 1 a_modal: no result: the "
                        "task was cancelled, killed (time or memory limit, node failure) or has "
                        "not run; log " +
                        (sl / "logs" / "job-1.log").string()));
  EXPECT_EQ(LineAfter(Read(out / "batch-summary.txt"), "re-run only those jobs"),
            "id=$(sbatch --parsable --array=1 " + (sl / "batch-array.sbatch").string() +
                ") && sbatch --dependency=afterany:${id%%;*} " +
                (sl / "batch-merge.sbatch").string());
  EXPECT_EQ(task(1).code, 0);
  EXPECT_EQ(Read(sl / "status" / "task-1.exit"), "0\n");
  EXPECT_EQ(Read(sl / "status" / "task-2.exit"), "1\n");
  merged = Shell("bash " + Quoted(sl / "batch-merge.sbatch"));
  EXPECT_EQ(merged.code, 1) << merged.output;  // the failed job stays failed
  EXPECT_THAT(Read(out / "batch-summary.txt"), Not(HasSubstr("missing")));
  EXPECT_EQ(WithoutSeconds(Read(out / "batch.csv")),
            WithoutSeconds(Read(dir / "local" / "batch.csv")));
}

TEST(BatchCliTest, CollectRefusesAResultOfAnotherBatch) {
  ScopedTempDir tmp("slurm_scripts");
  const fs::path dir(tmp.path()), jobs = dir / "jobs", out = dir / "out";
  WriteJobs(jobs);
  const auto a = Gyrosyn("batch " + Quoted(jobs / "a_modal.toml") + " --out " + Quoted(out));
  ASSERT_EQ(a.code, 0) << a.output;
  // The same folder collected for a batch in which a_modal is task 2 of 2.
  const auto r = Gyrosyn("batch " + Quoted(jobs / "b_paper_balanced.toml") + " " +
                         Quoted(jobs / "a_modal.toml") + " --collect --out " + Quoted(out));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr((out / "a_modal" / "result.csv").string() +
                                  ": holds task 1 of 1 'a_modal', this batch has task 2 of 2"));
}

}  // namespace
