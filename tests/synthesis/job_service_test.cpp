// JobService (issue 7) without HTTP: results equal RunSynthesisJob's, persistence and restart
// semantics, the bounded queue, cancellation, and the rotor/id/artefact rules of job_service.h.
#include "gyrosyn/service/job_service.h"
#include "gyrosyn/formats/gain_files.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"

#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

/// A fresh folder, removed at the end of the test.
class TempDir : public gyrosyn::cli_test::ScopedTempDir {
 public:
  TempDir() : ScopedTempDir("job_service_test") {}
};

/// A small job (r = 2, 5 grid points, native solver): well under a second.
json SmallJob(int grid = 5, double rate = 26.1) {
  return json{{"reduction", {{"modes_per_plane", 2}}},
              {"synthesis", {{"grid_points", grid}, {"rate", rate}, {"solver", "fast"}}}};
}

JobServiceOptions Options(const std::string& dir, int workers) {
  JobServiceOptions o;
  o.jobs_dir = dir;
  o.workers = workers;
  return o;
}

/// γ of the same job run directly (the serial reference).
double DirectGamma(const json& job) {
  const SynthesisJobOutcome out = RunSynthesisJob(ParseJobJson(job, "reference"));
  EXPECT_TRUE(out.ok()) << out.status.message();
  return out.table.gamma;
}

/// Polls until `pred(record)` or the timeout; the last record.
template <typename Pred>
JobRecord WaitFor(const JobService& service, const std::string& id, Pred pred,
                  double timeout_seconds) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
  JobRecord last;
  while (std::chrono::steady_clock::now() < deadline) {
    auto r = service.Get(id);
    if (r) {
      last = *r;
      if (pred(last)) return last;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ADD_FAILURE() << "timed out waiting for job " << id << " (status " << ToString(last.status)
                << ", stage " << last.progress.stage << ")";
  return last;
}

json ReadJson(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return json::parse(text.str());
}

std::string Submit(JobService& service, const json& job) {
  const SubmitOutcome out = service.Submit(job.dump(), JobFormat::kJson);
  EXPECT_TRUE(out.accepted) << out.message;
  EXPECT_TRUE(IsValidJobId(out.id)) << out.id;
  return out.id;
}

TEST(JobServiceTest, DoneJobMatchesDirectRunAndWritesArtefacts) {
  TempDir dir;
  JobService service(Options(dir.path(), 1));
  const std::string id = Submit(service, SmallJob());
  ASSERT_TRUE(service.WaitIdle(60));
  const JobRecord r = *service.Get(id);
  ASSERT_EQ(r.status, JobStatus::kDone) << r.error;
  EXPECT_EQ(r.attempts, 1);
  EXPECT_GT(r.progress.solves, 0);
  EXPECT_GE(r.finished_at, r.started_at);
  EXPECT_GE(r.started_at, r.submitted_at);

  const double gamma = DirectGamma(SmallJob());
  EXPECT_EQ(r.result.at("gamma").get<double>(), gamma);
  for (const std::string& name : JobArtefactNames()) {
    EXPECT_THAT(r.artefacts, ::testing::Contains(name));
    ASSERT_TRUE(service.ArtefactPath(id, name).has_value()) << name;
  }
  const GainTable table = ReadGainTable(*service.ArtefactPath(id, "gains.json"));
  EXPECT_EQ(table.gamma, gamma);
  EXPECT_EQ(table.states(), 8);
  EXPECT_EQ(static_cast<int>(table.grid.size()), 5);

  std::ifstream report(*service.ArtefactPath(id, "report.md"));
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("# gyrosyn job " + id));
  EXPECT_THAT(text.str(), HasSubstr("γ = "));

  // Persisted state says the same.
  const json state = ReadJson(dir.path() + "/" + id + "/state.json");
  EXPECT_EQ(state.at("status"), "done");
  EXPECT_EQ(state.at("result").at("gamma").get<double>(), gamma);
}

TEST(JobServiceTest, TomlBodyIsTheSameJobAsJson) {
  TempDir dir;
  JobService service(Options(dir.path(), 0));
  const std::string toml =
      "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\nrate = 26.1\n"
      "solver = \"fast\"\n";
  const SubmitOutcome a = service.Submit(toml, JobFormat::kToml);
  const SubmitOutcome b = service.Submit(SmallJob().dump(), JobFormat::kJson);
  ASSERT_TRUE(a.accepted && b.accepted);
  const json ja = ReadJson(dir.path() + "/" + a.id + "/job.json");
  const json jb = ReadJson(dir.path() + "/" + b.id + "/job.json");
  EXPECT_EQ(ja.at("job"), jb.at("job"));
  EXPECT_FALSE(ja.at("job").contains("rotor"));
  EXPECT_EQ(ja.at("rotor_source"), "mbc500");
}

/// The message the CLI's parser gives for the same document.
std::string CliMessage(const json& job) {
  try {
    ParseJobJson(job, "request body");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string SubmitError(JobService& service, const std::string& body,
                        JobFormat format = JobFormat::kJson) {
  try {
    service.Submit(body, format);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(JobServiceTest, BadJobsAreRefusedWithTheCliMessages) {
  TempDir dir;
  JobService service(Options(dir.path(), 0));
  for (const json& bad :
       {json{{"synthesis", {{"grid_points", "five"}}}}, json{{"synthesis", {{"grid_points", 1}}}},
        json{{"synthesis", {{"solvr", "fast"}}}}, json{{"colour", "red"}},
        json{{"reduction", {{"method", "svd"}}}}, json::array({1, 2})}) {
    const std::string cli = CliMessage(bad);
    ASSERT_FALSE(cli.empty()) << bad.dump();
    EXPECT_EQ(SubmitError(service, bad.dump()), cli) << bad.dump();
  }
  EXPECT_THAT(SubmitError(service, "{\"synthesis\": "), HasSubstr("request body: not valid JSON"));
  // TOML errors carry the line, as for a job file.
  EXPECT_THAT(SubmitError(service, "[synthesis]\ngrid_points = \"x\"\n", JobFormat::kToml),
              HasSubstr("request body:2: key 'synthesis.grid_points'"));
  EXPECT_THAT(SubmitError(service, "[synthesis\n", JobFormat::kToml),
              HasSubstr("request body:1: not valid TOML"));
  // Checks that need the rotor happen at submission, not later in a worker.
  EXPECT_THAT(SubmitError(service, json{{"reduction", {{"modes_per_plane", 99}}}}.dump()),
              HasSubstr("key 'reduction.modes_per_plane'"));
  EXPECT_THAT(SubmitError(service, json{{"verification", {{"model_modes", 7}}}}.dump()),
              HasSubstr("key 'verification.model_modes': must be an integer in [r, 2n] = [3, 6]"));
  EXPECT_THAT(SubmitError(service, json{{"verification", {{"model_modes", "most"}}}}.dump()),
              HasSubstr("key 'verification.model_modes': must be an integer ≥ 1, \"auto\" or "
                        "\"full\", got 'most'"));
  EXPECT_TRUE(service.List().empty()) << "a refused job left a record";
  for (const auto& item : fs::directory_iterator(dir.path())) {
    EXPECT_FALSE(item.is_directory()) << "a refused job left " << item.path();
  }
}

TEST(JobServiceTest, RotorKeyNeverReachesServerPaths) {
  TempDir dir, rotors;
  JobServiceOptions options = Options(dir.path(), 0);
  for (const std::string rotor : {"../../etc/passwd", "/etc/passwd", "model/rotors/mbc500.toml",
                                  "..toml", "a/b.toml", "mbc500.toml"}) {
    JobService service(options);
    const std::string why = SubmitError(service, json{{"rotor", rotor}}.dump());
    EXPECT_THAT(why, HasSubstr("request body: key 'rotor'")) << rotor;
  }
  // With --rotors-dir, plain names resolve there (and only there).
  WriteFileAtomic(rotors.path() + "/heavy.toml", std::string(model::HeavyDiskRotorToml()));
  options.rotors_dir = rotors.path();
  JobService service(options);
  EXPECT_THAT(SubmitError(service, json{{"rotor", "missing.toml"}}.dump()),
              HasSubstr("no rotor file \"missing.toml\""));
  EXPECT_THAT(SubmitError(service, json{{"rotor", "../heavy.toml"}}.dump()), HasSubstr("no paths"));
  const std::string bad_inline = "[material]\nE = \"steel\"\n";
  EXPECT_THAT(SubmitError(service, json{{"rotor", bad_inline}}.dump()),
              HasSubstr("request body: rotor \"inline\""));
  EXPECT_TRUE(service.List().empty());
}

TEST(JobServiceTest, NamedInlineAndFileRotorsGiveTheSameResult) {
  TempDir dir, rotors;
  WriteFileAtomic(rotors.path() + "/heavy.toml", std::string(model::HeavyDiskRotorToml()));
  JobServiceOptions options = Options(dir.path(), 2);
  options.rotors_dir = rotors.path();
  JobService service(options);
  std::vector<std::string> ids;
  for (const std::string& rotor :
       {std::string("mbc500_heavy"), std::string(model::HeavyDiskRotorToml()),
        std::string("heavy.toml")}) {
    json job = SmallJob();
    job["rotor"] = rotor;
    ids.push_back(Submit(service, job));
  }
  ASSERT_TRUE(service.WaitIdle(60));
  // The reference: the same job on the heavy rotor file, as `gyrosyn synth --job` runs it.
  JobSpec reference = ParseJobJson(SmallJob(), "reference");
  reference.rotor = rotors.path() + "/heavy.toml";
  const SynthesisJobOutcome direct = RunSynthesisJob(reference);
  ASSERT_TRUE(direct.ok()) << direct.status.message();
  const double light = DirectGamma(SmallJob());
  EXPECT_NE(direct.table.gamma, light);
  std::vector<std::string> sources;
  for (const std::string& id : ids) {
    const JobRecord r = *service.Get(id);
    ASSERT_EQ(r.status, JobStatus::kDone) << r.error;
    EXPECT_EQ(r.result.at("gamma").get<double>(), direct.table.gamma);
    sources.push_back(r.rotor_source);
    // The rotor is copied into the job folder: the job no longer depends on rotors_dir.
    EXPECT_TRUE(fs::is_regular_file(dir.path() + "/" + id + "/rotor.toml"));
  }
  EXPECT_THAT(sources, ::testing::ElementsAre("mbc500_heavy", "inline", "heavy.toml"));
}

TEST(JobServiceTest, BoundedQueueRefusesWhenFull) {
  TempDir dir;
  JobServiceOptions options = Options(dir.path(), 0);
  options.max_queued = 2;
  JobService service(options);
  EXPECT_TRUE(service.Submit(SmallJob().dump(), JobFormat::kJson).accepted);
  EXPECT_TRUE(service.Submit(SmallJob().dump(), JobFormat::kJson).accepted);
  const SubmitOutcome third = service.Submit(SmallJob().dump(), JobFormat::kJson);
  EXPECT_FALSE(third.accepted);
  EXPECT_THAT(third.message, HasSubstr("queue full"));
  EXPECT_EQ(service.List().size(), 2u);
  EXPECT_EQ(service.Health().queued, 2);
  // Cancelling a queued job frees its place.
  ASSERT_EQ(service.Cancel(service.List()[0].id), CancelOutcome::kCancelled);
  EXPECT_TRUE(service.Submit(SmallJob().dump(), JobFormat::kJson).accepted);
}

TEST(JobServiceTest, CancelQueuedJob) {
  TempDir dir;
  JobService service(Options(dir.path(), 0));
  const std::string id = Submit(service, SmallJob());
  EXPECT_EQ(service.Cancel(id), CancelOutcome::kCancelled);
  const JobRecord r = *service.Get(id);
  EXPECT_EQ(r.status, JobStatus::kCancelled);
  EXPECT_THAT(r.error, HasSubstr("before it started"));
  EXPECT_EQ(service.Cancel(id), CancelOutcome::kAlreadyFinished);
  EXPECT_EQ(service.Cancel("0123456789abcdef"), CancelOutcome::kNotFound);
  EXPECT_EQ(ReadJson(dir.path() + "/" + id + "/state.json").at("status"), "cancelled");
}

/// A job that runs for a long time (many grid points) unless cancelled.
json LongJob() { return SmallJob(400); }

TEST(JobServiceTest, CancelRunningJobStopsTheSolver) {
  TempDir dir;
  JobService service(Options(dir.path(), 1));
  const std::string id = Submit(service, LongJob());
  WaitFor(
      service, id, [](const JobRecord& r) { return r.progress.iteration > 0; }, 120);
  EXPECT_EQ(service.Cancel(id, 60.0), CancelOutcome::kCancelled);
  const JobRecord r = *service.Get(id);
  EXPECT_EQ(r.status, JobStatus::kCancelled);
  EXPECT_THAT(r.error, HasSubstr("while running"));
  EXPECT_FALSE(service.ArtefactPath(id, "gains.json").has_value());
  EXPECT_EQ(ReadJson(dir.path() + "/" + id + "/state.json").at("status"), "cancelled");
}

TEST(JobServiceTest, RestartKeepsFinishedJobsAndRunsQueuedOnes) {
  TempDir dir;
  std::string done_id, cancelled_id;
  std::vector<std::string> queued_ids;
  double done_finished_at = 0.0;
  {
    JobService service(Options(dir.path(), 1));
    done_id = Submit(service, SmallJob());
    ASSERT_TRUE(service.WaitIdle(60));
    done_finished_at = service.Get(done_id)->finished_at;
  }
  {
    JobService service(Options(dir.path(), 0));  // accepts, never runs
    for (int i = 0; i < 3; ++i) queued_ids.push_back(Submit(service, SmallJob(5 + i)));
    cancelled_id = Submit(service, SmallJob());
    ASSERT_EQ(service.Cancel(cancelled_id), CancelOutcome::kCancelled);
  }
  JobService service(Options(dir.path(), 2));
  ASSERT_TRUE(service.WaitIdle(60));
  const std::vector<JobRecord> all = service.List();
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all.front().id, done_id);  // submission order
  const JobRecord done = *service.Get(done_id);
  EXPECT_EQ(done.status, JobStatus::kDone);
  EXPECT_EQ(done.finished_at, done_finished_at);  // not re-run
  EXPECT_EQ(done.attempts, 1);
  EXPECT_EQ(service.Get(cancelled_id)->status, JobStatus::kCancelled);
  for (int i = 0; i < 3; ++i) {
    const JobRecord r = *service.Get(queued_ids[i]);
    ASSERT_EQ(r.status, JobStatus::kDone) << r.error;
    EXPECT_EQ(r.result.at("gamma").get<double>(), DirectGamma(SmallJob(5 + i)));
  }
}

TEST(JobServiceTest, InterruptedJobsAreRequeuedThenFailed) {
  TempDir dir;
  std::string once, twice, orphan;
  {
    JobService service(Options(dir.path(), 0));
    once = Submit(service, SmallJob());
    twice = Submit(service, SmallJob());
    orphan = Submit(service, SmallJob());
  }
  // What a SIGKILL mid-job leaves: state.json says running.
  auto mark_running = [&](const std::string& id, int attempts) {
    json state = ReadJson(dir.path() + "/" + id + "/state.json");
    state["status"] = "running";
    state["attempts"] = attempts;
    state["started_at"] = state["submitted_at"].get<double>() + 0.5;
    WriteJsonAtomic(dir.path() + "/" + id + "/state.json", state);
  };
  mark_running(once, 1);
  mark_running(twice, 2);
  fs::remove(dir.path() + "/" + orphan + "/state.json");     // killed between the two writes
  fs::create_directories(dir.path() + "/00000000000000ff");  // no job.json: never accepted
  fs::create_directories(dir.path() + "/not-a-job");

  JobServiceOptions options = Options(dir.path(), 0);
  options.max_attempts = 2;
  {
    JobService service(options);
    EXPECT_EQ(service.List().size(), 3u);
    const JobRecord a = *service.Get(once);
    EXPECT_EQ(a.status, JobStatus::kQueued);
    EXPECT_THAT(a.progress.message, HasSubstr("re-queued"));
    const JobRecord b = *service.Get(twice);
    EXPECT_EQ(b.status, JobStatus::kFailed);
    EXPECT_THAT(b.error, HasSubstr("interrupted"));
    EXPECT_THAT(b.error, HasSubstr("attempt 2 of 2"));
    EXPECT_EQ(service.Get(orphan)->status, JobStatus::kQueued);
    EXPECT_EQ(ReadJson(dir.path() + "/" + twice + "/state.json").at("status"), "failed");
    EXPECT_EQ(ReadJson(dir.path() + "/" + once + "/state.json").at("status"), "queued");
  }
  options.workers = 2;
  JobService service(options);
  ASSERT_TRUE(service.WaitIdle(60));
  EXPECT_EQ(service.Get(once)->status, JobStatus::kDone);
  EXPECT_EQ(service.Get(once)->attempts, 2);
  EXPECT_EQ(service.Get(orphan)->status, JobStatus::kDone);
  EXPECT_EQ(service.Get(twice)->status, JobStatus::kFailed);
}

TEST(JobServiceTest, CorruptJobFileIsReportedNotLost) {
  TempDir dir;
  std::string id;
  {
    JobService service(Options(dir.path(), 0));
    id = Submit(service, SmallJob());
  }
  WriteFileAtomic(dir.path() + "/" + id + "/job.json", "{\"job\": {\"synthesis\": 3}}");
  JobService service(Options(dir.path(), 1));
  const JobRecord r = *service.Get(id);
  EXPECT_EQ(r.status, JobStatus::kFailed);
  EXPECT_THAT(r.error, HasSubstr("job.json unreadable"));
  EXPECT_THAT(r.error, HasSubstr("key 'synthesis'"));
}

TEST(JobServiceTest, ShutdownLeavesTheRunningJobQueued) {
  TempDir dir;
  std::string id;
  {
    JobService service(Options(dir.path(), 1));
    id = Submit(service, LongJob());
    WaitFor(
        service, id, [](const JobRecord& r) { return r.progress.iteration > 0; }, 120);
    service.Shutdown();
    const JobRecord r = *service.Get(id);
    EXPECT_EQ(r.status, JobStatus::kQueued);
    EXPECT_EQ(r.attempts, 0);
  }
  JobService service(Options(dir.path(), 0));
  EXPECT_EQ(service.Get(id)->status, JobStatus::kQueued);
}

TEST(JobServiceTest, ConcurrentSubmissionsAllCompleteWithSerialResults) {
  TempDir dir;
  JobService service(Options(dir.path(), 2));
  constexpr int kThreads = 4, kPerThread = 5, kVariants = 4;
  std::vector<double> reference;
  for (int v = 0; v < kVariants; ++v) reference.push_back(DirectGamma(SmallJob(5, 10.0 + v)));
  std::vector<std::vector<std::pair<std::string, int>>> submitted(kThreads);
  std::vector<std::thread> clients;
  for (int t = 0; t < kThreads; ++t) {
    clients.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i) {
        const int v = (t + i) % kVariants;
        const SubmitOutcome out = service.Submit(SmallJob(5, 10.0 + v).dump(), JobFormat::kJson);
        if (out.accepted) submitted[t].push_back({out.id, v});
      }
    });
  }
  for (auto& c : clients) c.join();
  ASSERT_TRUE(service.WaitIdle(120));
  std::set<std::string> ids;
  for (const auto& list : submitted) {
    for (const auto& [id, v] : list) {
      ids.insert(id);
      const JobRecord r = *service.Get(id);
      ASSERT_EQ(r.status, JobStatus::kDone) << r.error;
      EXPECT_EQ(r.result.at("gamma").get<double>(), reference[v]) << id;
    }
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kThreads * kPerThread));
  EXPECT_EQ(service.List().size(), ids.size());
  EXPECT_EQ(service.Health().done, kThreads * kPerThread);
}

TEST(JobServiceTest, IdsAndArtefactNamesAreWhitelisted) {
  EXPECT_TRUE(IsValidJobId("0123456789abcdef"));
  for (const std::string bad : {"", "..", "../../etc/passwd", "0123456789ABCDEF", "0123456789abcde",
                                "0123456789abcdef0", "0123456789abcde/"}) {
    EXPECT_FALSE(IsValidJobId(bad)) << bad;
  }
  TempDir dir;
  JobService service(Options(dir.path(), 0));
  const std::string id = Submit(service, SmallJob());
  EXPECT_TRUE(service.ArtefactPath(id, "job.json").has_value());
  for (const std::string bad : {"state.json", "../job.json", "rotor.toml", "", "."}) {
    EXPECT_FALSE(service.ArtefactPath(id, bad).has_value()) << bad;
  }
  EXPECT_FALSE(service.ArtefactPath(id, "gains.json").has_value());  // not run yet
  EXPECT_FALSE(service.ArtefactPath("..", "job.json").has_value());
}

TEST(JobServiceTest, OneServicePerJobsDir) {
  TempDir dir;
  {
    JobService first(Options(dir.path(), 0));
    EXPECT_THROW(JobService(Options(dir.path(), 0)), std::runtime_error);
  }
  JobService again(Options(dir.path(), 0));  // the lock went with the first service
  EXPECT_TRUE(again.List().empty());
}

TEST(JobServiceTest, OptionsAreValidated) {
  JobServiceOptions o;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("--jobs-dir"));
  o.jobs_dir = "x";
  o.max_queued = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("--max-queue"));
  o.max_queued = 1;
  o.rotors_dir = "/nonexistent/rotors";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("--rotors-dir"));
  EXPECT_THROW(JobService{o}, std::invalid_argument);
}

}  // namespace
}  // namespace gyrosyn::synthesis
