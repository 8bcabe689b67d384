// `gyrosyn serve` end to end (issue 7): the built executable runs as a child process on a free
// loopback port with a temporary jobs folder; requests go through httplib::Client.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "cli_test_util.h"

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/jobs/synthesis_job.h"

// Last: it includes <httplib.h>, whose <resolv.h> `_res` macro breaks Eigen headers after it.
#include "serve_test_util.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using namespace gyrosyn::serve_test;

class TempDir : public gyrosyn::cli_test::ScopedTempDir {
 public:
  TempDir() : ScopedTempDir("serve_test") {}
};

double DirectGamma(const json& job) {
  using namespace gyrosyn::synthesis;
  const SynthesisJobOutcome out = RunSynthesisJob(ParseJobJson(job, "reference"));
  EXPECT_TRUE(out.ok()) << out.status.message();
  return out.table.gamma;
}

TEST(ServeTest, DefaultJobGivesTheCliGamma) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  auto health = c->Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  EXPECT_EQ(Body(health).value("workers", 0), 1);

  const std::string id =
      Submit(*c, json::object());  // the default job of docs/formats.md#job-files
  const json status = WaitFor(*c, id, IsFinal, 300);
  ASSERT_EQ(status.value("status", ""), "done") << status.dump();
  EXPECT_EQ(status.at("attempts"), 1);
  EXPECT_FALSE(status.at("timings").at("finished_at").get<std::string>().empty());
  auto gains = c->Get(("/v1/jobs/" + id + "/gains.json").c_str());
  ASSERT_TRUE(gains);
  ASSERT_EQ(gains->status, 200);
  EXPECT_EQ(gains->get_header_value("Content-Type"), "application/json");
  const json g = json::parse(gains->body);

  // The CLI on the same (default) job.
  const std::string out = dir.path() + "/cli";
  const std::string cmd = std::string(GYROSYN_EXECUTABLE) + " synth --out " + out + " > " +
                          dir.path() + "/cli.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out + "/gains.json");
  std::stringstream text;
  text << in.rdbuf();
  const json cli = json::parse(text.str());
  EXPECT_EQ(g.at("gamma").get<double>(), cli.at("gamma").get<double>());
  EXPECT_EQ(status.at("result").at("gamma").get<double>(), cli.at("gamma").get<double>());
  EXPECT_EQ(g.at("schedule").size(), cli.at("schedule").size());
  // The result carries the stage timings of the job's gains.json.
  EXPECT_EQ(status.at("result").at("stage_seconds"), g.at("stage_seconds"));

  for (const std::string name :
       {"gains.mat", "gains.csv", "gains.h", "report.md", "job.json", "verification.png"}) {
    auto r = c->Get(("/v1/jobs/" + id + "/" + name).c_str());
    ASSERT_TRUE(r) << name;
    EXPECT_EQ(r->status, 200) << name;
    EXPECT_FALSE(r->body.empty()) << name;
    if (name == "verification.png") {
      EXPECT_EQ(r->get_header_value("Content-Type"), "image/png");
      EXPECT_EQ(r->body.substr(1, 3), "PNG");
    }
  }
  auto list = c->Get("/v1/jobs");
  ASSERT_TRUE(list);
  EXPECT_EQ(Body(list).at("jobs").size(), 1u);
  EXPECT_EQ(server.Terminate(), 0);  // SIGTERM: a clean exit
}

TEST(ServeTest, FortyConcurrentJobsAllCompleteWithSerialResults) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "2"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  constexpr int kThreads = 4, kPerThread = 10, kVariants = 4;
  std::vector<double> reference;
  for (int v = 0; v < kVariants; ++v) reference.push_back(DirectGamma(SmallJob(5, 10.0 + v)));

  std::vector<std::vector<std::pair<std::string, int>>> submitted(kThreads);
  std::vector<std::thread> clients;
  for (int t = 0; t < kThreads; ++t) {
    clients.emplace_back([&, t] {
      auto c = server.Client();
      for (int i = 0; i < kPerThread; ++i) {
        const int v = (t * kPerThread + i) % kVariants;
        auto r = c->Post("/v1/jobs", SmallJob(5, 10.0 + v).dump(), "application/json");
        if (r && r->status == 201) submitted[t].push_back({Body(r).value("id", ""), v});
      }
    });
  }
  for (auto& t : clients) t.join();
  auto c = server.Client();
  std::set<std::string> ids;
  for (const auto& list : submitted) {
    for (const auto& [id, v] : list) {
      ids.insert(id);
      const json s = WaitFor(*c, id, IsFinal, 120);
      ASSERT_EQ(s.value("status", ""), "done") << s.dump();
      EXPECT_EQ(s.at("result").at("gamma").get<double>(), reference[v]) << id;
      auto g = c->Get(("/v1/jobs/" + id + "/gains.json").c_str());
      ASSERT_TRUE(g);
      EXPECT_EQ(json::parse(g->body).at("gamma").get<double>(), reference[v]) << id;
    }
  }
  EXPECT_EQ(ids.size(), static_cast<std::size_t>(kThreads * kPerThread));  // none lost/duplicated
  auto list = c->Get("/v1/jobs");
  ASSERT_TRUE(list);
  std::set<std::string> listed;
  const json all = Body(list);
  for (const json& j : all.at("jobs")) listed.insert(j.at("id").get<std::string>());
  EXPECT_EQ(listed, ids);
  EXPECT_EQ(Body(c->Get("/v1/health")).value("done", 0), kThreads * kPerThread);
}

TEST(ServeTest, SigkillMidJobThenRestartAccountsForEveryJob) {
  TempDir dir;
  const std::vector<std::string> args = {"--jobs-dir", dir.path() + "/jobs", "--workers", "1"};
  std::vector<std::string> ids;
  std::map<std::string, double> done_before;
  std::string running;
  {
    ServerProcess server(args, dir.path() + "/server.log");
    ASSERT_TRUE(server.ok());
    auto c = server.Client();
    ids.push_back(Submit(*c, SmallJob()));
    WaitFor(*c, ids[0], IsFinal, 60);
    // A long job (cancelled later), then small ones queued behind it.
    running = Submit(*c, SmallJob(400));
    ids.push_back(running);
    for (int i = 0; i < 3; ++i) ids.push_back(Submit(*c, SmallJob(5 + i)));
    WaitFor(
        *c, running, [](const json& s) { return s.at("progress").at("iteration").get<int>() > 0; },
        120);
    const json first = Body(c->Get(("/v1/jobs/" + ids[0]).c_str()));
    ASSERT_EQ(first.value("status", ""), "done");
    done_before[ids[0]] = first.at("result").at("gamma").get<double>();
    server.Kill();  // SIGKILL mid-job
  }
  ServerProcess server(args, dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  auto list = c->Get("/v1/jobs");
  ASSERT_TRUE(list);
  std::vector<std::string> listed;
  const json all = Body(list);
  for (const json& j : all.at("jobs")) listed.push_back(j.at("id").get<std::string>());
  EXPECT_EQ(listed, ids);  // all of them, in submission order
  // The finished job kept its result; the interrupted one was re-queued and restarted.
  const json first = Body(c->Get(("/v1/jobs/" + ids[0]).c_str()));
  EXPECT_EQ(first.value("status", ""), "done");
  EXPECT_EQ(first.at("result").at("gamma").get<double>(), done_before[ids[0]]);
  const json again = WaitFor(
      *c, running, [](const json& s) { return s.value("status", "") == "running"; }, 60);
  EXPECT_EQ(again.at("attempts"), 2);
  auto del = c->Delete(("/v1/jobs/" + running).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 200) << del->body;
  for (std::size_t i = 2; i < ids.size(); ++i) {
    const json s = WaitFor(*c, ids[i], IsFinal, 60);
    EXPECT_EQ(s.value("status", ""), "done") << s.dump();
    EXPECT_EQ(s.at("result").at("gamma").get<double>(), DirectGamma(SmallJob(5 + (i - 2))));
  }
}

TEST(ServeTest, BadRequestsGetTheRightStatusAndTheServerKeepsServing) {
  TempDir dir;
  const std::string token_file = dir.path() + "/token";
  std::ofstream(token_file) << "s3cret-token\n";
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--token-file",
                        token_file, "--max-body", "4096"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const httplib::Headers auth = {{"Authorization", "Bearer s3cret-token"}};
  auto expect = [](const httplib::Result& r, int status, const std::string& message) {
    ASSERT_TRUE(r) << message;
    EXPECT_EQ(r->status, status) << r->body;
    const json body = Body(r);
    ASSERT_TRUE(body.is_object()) << r->body;
    EXPECT_THAT(body.value("error", ""), HasSubstr(message));
  };

  // Token.
  expect(c->Post("/v1/jobs", SmallJob().dump(), "application/json"), 401, "missing bearer token");
  expect(c->Get("/v1/jobs", httplib::Headers{{"Authorization", "Bearer wrong"}}), 401,
         "wrong bearer token");
  expect(c->Get("/v1/jobs/0123456789abcdef", httplib::Headers{{"Authorization", "s3cret-token"}}),
         401, "wrong bearer token");
  auto health = c->Get("/v1/health");  // health needs no token
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);

  // Job validation: the CLI's messages.
  expect(c->Post("/v1/jobs", auth, "{\"synthesis\": ", "application/json"), 400,
         "request body: not valid JSON");
  expect(c->Post("/v1/jobs", auth, R"({"synthesis": {"grid_points": "five"}})", "application/json"),
         400, "request body: key 'synthesis.grid_points'");
  expect(c->Post("/v1/jobs", auth, R"({"synthesis": {"solvr": "fast"}})", "application/json"), 400,
         "key 'synthesis.solvr'");
  expect(c->Post("/v1/jobs", auth, "[synthesis]\ngrid_points = 1\n", "application/toml"), 400,
         "request body:2: key 'synthesis.grid_points'");
  expect(c->Post("/v1/jobs", auth, R"({"rotor": "../../etc/passwd"})", "application/json"), 400,
         "request body: key 'rotor'");
  expect(c->Post("/v1/jobs", auth, std::string(8192, ' ') + "{}", "application/json"), 413,
         "too large");

  // Ids, artefacts, routes.
  expect(c->Get("/v1/jobs/0123456789abcdef", auth), 404, "no job 0123456789abcdef");
  expect(c->Delete("/v1/jobs/0123456789abcdef", auth), 404, "no job");
  expect(c->Get("/v1/jobs/..", auth), 400, "invalid job id");
  expect(c->Get("/v1/jobs/..%2F..%2Fetc%2Fpasswd", auth), 404, "no route");
  expect(c->Get("/v1/jobs/%2e%2e/job.json", auth), 400, "invalid job id");
  expect(c->Delete("/v1/jobs/ABCDEF0123456789", auth), 400, "invalid job id");
  expect(c->Get("/v1/nothing-here"), 404, "no route GET /v1/nothing-here");

  const std::string id = Submit(*c, SmallJob(), auth);
  expect(c->Get(("/v1/jobs/" + id + "/state.json").c_str(), auth), 404, "no artefact");
  expect(c->Get(("/v1/jobs/" + id + "/rotor.toml").c_str(), auth), 404, "no artefact");
  expect(c->Get(("/v1/jobs/" + id + "/..%2Fjob.json").c_str(), auth), 404, "no route");
  expect(c->Get(("/v1/jobs/" + id + "/%2e%2e").c_str(), auth), 404, "no artefact");
  const json done = WaitFor(*c, id, IsFinal, 60, auth);
  EXPECT_EQ(done.value("status", ""), "done");
  expect(c->Delete(("/v1/jobs/" + id).c_str(), auth), 409, "already done");

  // Still serving after all that.
  auto g = c->Get(("/v1/jobs/" + id + "/gains.json").c_str(), auth);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 200);
  EXPECT_EQ(Body(c->Get("/v1/health")).value("status", ""), "ok");
}

TEST(ServeTest, TomlBodiesAndTheQueueBound) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--max-queue", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const std::string id = Submit(*c, SmallJob(400));  // occupies the worker
  WaitFor(
      *c, id, [](const json& s) { return s.value("status", "") == "running"; }, 60);
  auto toml = c->Post("/v1/jobs",
                      "[reduction]\nmodes_per_plane = 2\n[synthesis]\ngrid_points = 5\n"
                      "solver = \"fast\"\n",
                      "application/toml");
  ASSERT_TRUE(toml);
  ASSERT_EQ(toml->status, 201) << toml->body;
  auto full = c->Post("/v1/jobs", SmallJob().dump(), "application/json");
  ASSERT_TRUE(full);
  EXPECT_EQ(full->status, 429);
  EXPECT_THAT(Body(full).value("error", ""), HasSubstr("queue full"));
  EXPECT_EQ(full->get_header_value("Retry-After"), "1");
  auto del = c->Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 200);
  const json s = WaitFor(*c, Body(toml).value("id", ""), IsFinal, 60);
  EXPECT_EQ(s.value("status", ""), "done");
  EXPECT_EQ(s.at("result").at("gamma").get<double>(), DirectGamma(SmallJob()));
}

TEST(ServeTest, CancellingALongJobReturnsPromptlyAndLeavesItCancelled) {
  TempDir dir;
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  const std::string id = Submit(*c, SmallJob(400));
  const json running = WaitFor(
      *c, id, [](const json& s) { return s.at("progress").at("iteration").get<int>() > 0; }, 120);
  EXPECT_EQ(running.value("status", ""), "running");
  EXPECT_EQ(running.at("progress").at("stage"), "solving");
  auto del = c->Delete(("/v1/jobs/" + id).c_str());
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 200) << del->body;  // 202 would mean it did not stop within --cancel-wait
  EXPECT_EQ(Body(del).value("status", ""), "cancelled");
  const json s = Body(c->Get(("/v1/jobs/" + id).c_str()));
  EXPECT_EQ(s.value("status", ""), "cancelled");
  EXPECT_THAT(s.value("error", ""), HasSubstr("cancelled by request"));
  auto g = c->Get(("/v1/jobs/" + id + "/gains.json").c_str());
  ASSERT_TRUE(g);
  EXPECT_EQ(g->status, 404);
}

TEST(ServeTest, BadCommandLinesExit2AndABusyPortExits1) {
  TempDir dir;
  auto run = [&](const std::string& args) {
    const std::string cmd = std::string(GYROSYN_EXECUTABLE) + " serve --jobs-dir " + dir.path() +
                            "/jobs " + args + " >> " + dir.path() + "/cli.log 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run("--listen nonsense"), 2);
  EXPECT_EQ(run("--listen 127.0.0.1:99999"), 2);
  EXPECT_EQ(run("--workers 0"), 2);
  EXPECT_EQ(run("--token-file " + dir.path() + "/missing"), 2);
  std::ofstream(dir.path() + "/empty");
  EXPECT_EQ(run("--token-file " + dir.path() + "/empty"), 2);
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs1", "--workers", "1"},
                       dir.path() + "/server.log");
  ASSERT_TRUE(server.ok());
  EXPECT_EQ(run("--listen 127.0.0.1:" + std::to_string(server.port())), 1);
  std::ifstream log(dir.path() + "/cli.log");
  std::stringstream text;
  text << log.rdbuf();
  EXPECT_THAT(text.str(), HasSubstr("--listen: must be HOST:PORT"));
  EXPECT_THAT(text.str(), HasSubstr("the token file is empty"));
  EXPECT_THAT(text.str(), HasSubstr("cannot listen on 127.0.0.1:"));
}

}  // namespace
