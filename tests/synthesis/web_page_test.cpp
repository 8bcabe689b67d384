// The results page of `gyrosyn serve` (docs/service.md#results-page) in a real browser: headless
// Chromium driven over the DevTools protocol on a pipe (--remote-debugging-pipe: JSON messages
// separated by NUL bytes on fds 3 and 4), against a server started by the test. The page is
// used as a user would: keys go in through Input.insertText, clicks through mouse events at the
// element's position; the checks read the rendered DOM.
//
// Skipped (with a message) only when no chromium executable is found (GYROSYN_CHROMIUM or
// chromium / chromium-browser on PATH). Every wait is bounded; Chromium runs in its own process
// group with a temporary profile and is killed with it at the end of each test. Screenshots and
// DOM dumps are kept in BUILD/test-artefacts/web_page/.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "synthesis/cli_test_util.h"
#include "synthesis/serve_test_util.h"  // last: <httplib.h>

namespace gyrosyn {
namespace {

namespace fs = std::filesystem;
using cli_test::RunGyrosyn;
using cli_test::ScopedTempDir;
using nlohmann::json;
using serve_test::ServerProcess;
using Clock = std::chrono::steady_clock;

std::string FindChromium() {
  if (const char* env = std::getenv("GYROSYN_CHROMIUM"); env && *env) return env;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    for (const char* name : {"chromium", "chromium-browser"}) {
      const fs::path p = fs::path(dir) / name;
      if (::access(p.c_str(), X_OK) == 0) return p.string();
    }
  }
  return "";
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Base64Decode(const std::string& in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  int bits = 0, acc = 0;
  for (char c : in) {
    const int v = value(c);
    if (v < 0) continue;
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

fs::path ArtefactDir() {
  const fs::path dir = fs::path(GYROSYN_TEST_ARTEFACTS_DIR) / "web_page";
  fs::create_directories(dir);
  return dir;
}

/// Headless Chromium with one page, driven over the DevTools protocol on a pipe.
class Browser {
 public:
  Browser(const std::string& executable, const std::string& profile_dir,
          const std::string& log_path) {
    int to_chrome[2], from_chrome[2];
    if (::pipe2(to_chrome, O_CLOEXEC) != 0 || ::pipe2(from_chrome, O_CLOEXEC) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a test that dies takes its browser with it
      // fds 3 and 4 as Chromium expects them; dup first so that no pipe end is overwritten.
      const int in = ::fcntl(to_chrome[0], F_DUPFD, 10);
      const int out = ::fcntl(from_chrome[1], F_DUPFD, 10);
      ::dup2(in, 3);
      ::dup2(out, 4);
      const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (log >= 0) {
        ::dup2(log, STDOUT_FILENO);
        ::dup2(log, STDERR_FILENO);
      }
      std::vector<std::string> args = {executable,
                                       "--headless",
                                       "--remote-debugging-pipe",
                                       "--user-data-dir=" + profile_dir,
                                       "--no-sandbox",
                                       "--disable-gpu",
                                       "--no-first-run",
                                       "--no-default-browser-check",
                                       "--disable-extensions",
                                       "--disable-background-networking",
                                       "--disable-component-update",
                                       "--disable-sync",
                                       "--hide-scrollbars",
                                       "--mute-audio",
                                       "--window-size=1280,900",
                                       "about:blank"};
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::setpgid(pid_, pid_);  // also here: no race with the child's own call
    ::close(to_chrome[0]);
    ::close(from_chrome[1]);
    write_fd_ = to_chrome[1];
    read_fd_ = from_chrome[0];
  }

  ~Browser() { Close(); }
  Browser(const Browser&) = delete;
  Browser& operator=(const Browser&) = delete;

  /// Attaches to a new page target; false (with a test failure) when Chromium does not answer.
  bool Start() {
    if (pid_ <= 0) return false;
    const json target = Call("Target.createTarget", {{"url", "about:blank"}}, "", 30.0);
    if (!target.contains("targetId")) return false;
    const json attached = Call("Target.attachToTarget",
                               {{"targetId", target["targetId"]}, {"flatten", true}}, "", 10.0);
    session_ = attached.value("sessionId", "");
    if (session_.empty()) return false;
    Page("Page.enable");
    Page("Emulation.setDeviceMetricsOverride",
         {{"width", 1280}, {"height", 900}, {"deviceScaleFactor", 1}, {"mobile", false}});
    return true;
  }

  /// One command; its result, or null after an error answer or the timeout (test failure).
  json Call(const std::string& method, const json& params, const std::string& session,
            double timeout = 20.0) {
    const int id = ++last_id_;
    json msg = {{"id", id}, {"method", method}, {"params", params}};
    if (!session.empty()) msg["sessionId"] = session;
    std::string data = msg.dump();
    data.push_back('\0');
    for (std::size_t sent = 0; sent < data.size();) {
      const ssize_t n = ::write(write_fd_, data.data() + sent, data.size() - sent);
      if (n <= 0) {
        ADD_FAILURE() << "cannot write to chromium (" << method << ")";
        return nullptr;
      }
      sent += static_cast<std::size_t>(n);
    }
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout);
    while (true) {
      std::size_t end;
      while ((end = buffer_.find('\0')) != std::string::npos) {
        const json reply = json::parse(buffer_.substr(0, end), nullptr, false);
        buffer_.erase(0, end + 1);
        if (!reply.is_object() || reply.value("id", -1) != id) continue;  // events, old replies
        if (reply.contains("error")) {
          // An evaluation that meets a navigation (the page a click or Page.navigate replaces)
          // is answered with an error; it is no failure: the caller's value is null and a
          // WaitUntil polls again in the new document.
          const std::string what = reply["error"].value("message", "");
          const bool navigating = method == "Runtime.evaluate" &&
                                  (what.find("navigated or closed") != std::string::npos ||
                                   what.find("Cannot find context") != std::string::npos);
          if (!navigating) ADD_FAILURE() << method << ": " << reply["error"].dump();
          return nullptr;
        }
        return reply.value("result", json::object());
      }
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) {
        ADD_FAILURE() << "chromium did not answer " << method << " within " << timeout << " s";
        return nullptr;
      }
      pollfd p{read_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(std::min<long long>(left, 200))) <= 0) continue;
      char buf[65536];
      const ssize_t n = ::read(read_fd_, buf, sizeof buf);
      if (n <= 0) {
        ADD_FAILURE() << "chromium closed its pipe during " << method;
        return nullptr;
      }
      buffer_.append(buf, static_cast<std::size_t>(n));
    }
  }

  json Page(const std::string& method, const json& params = json::object(), double timeout = 20.0) {
    return Call(method, params, session_, timeout);
  }

  void Navigate(const std::string& url) { Page("Page.navigate", {{"url", url}}); }

  /// The value of a JavaScript expression in the page (promises awaited); null on an exception.
  json Eval(const std::string& expression) {
    const json r =
        Page("Runtime.evaluate",
             {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    if (r.is_null() || r.contains("exceptionDetails")) return nullptr;
    return r["result"].value("value", json(nullptr));
  }

  /// Waits until `expression` is truthy; false (test failure naming `what`) after the timeout.
  bool WaitUntil(const std::string& expression, double timeout, const std::string& what) {
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout);
    while (Clock::now() < deadline) {
      const json v = Eval("!!(" + expression + ")");
      if (v.is_boolean() && v.get<bool>()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ADD_FAILURE() << "timed out after " << timeout << " s waiting for " << what
                  << "; page text: " << Text("body");
    return false;
  }

  std::string Text(const std::string& selector) {
    const json v = Eval("(document.querySelector(" + json(selector).dump() +
                        ") || {textContent: ''}).textContent");
    return v.is_string() ? v.get<std::string>() : "";
  }

  /// A mouse click in the middle of the element, as a user makes it. The page may still be
  /// laying out (a list that fills in moves the forms beside it), so the click waits (bounded)
  /// until the element has kept its place for one poll and is the one under that point.
  bool Click(const std::string& selector, double timeout = 10.0) {
    const std::string where = "(() => { const e = document.querySelector(" + json(selector).dump() +
                              "); if (!e) return null; e.scrollIntoView({block: 'center'});"
                              " const r = e.getBoundingClientRect();"
                              " const x = r.left + r.width / 2, y = r.top + r.height / 2;"
                              " const hit = document.elementFromPoint(x, y);"
                              " return {x, y, hit: !!hit && (hit === e || e.contains(hit))}; })()";
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout);
    json box = Eval(where);
    while (true) {
      if (!box.is_object()) {
        ADD_FAILURE() << "no element " << selector << " to click";
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      const json again = Eval(where);
      if (again.is_object() && again["hit"] == true && again["x"] == box["x"] &&
          again["y"] == box["y"]) {
        break;
      }
      if (Clock::now() > deadline) {
        ADD_FAILURE() << selector << " did not keep still under the pointer within " << timeout
                      << " s (last " << again.dump() << ")";
        return false;
      }
      box = again;
    }
    for (const char* type : {"mousePressed", "mouseReleased"}) {
      Page("Input.dispatchMouseEvent", {{"type", type},
                                        {"x", box["x"]},
                                        {"y", box["y"]},
                                        {"button", "left"},
                                        {"clickCount", 1}});
    }
    return true;
  }

  /// Focuses the field, clears it and types `text` into it.
  /// A test failure when the field does not hold `text` afterwards.
  void Type(const std::string& selector, const std::string& text) {
    Eval("(() => { const e = document.querySelector(" + json(selector).dump() +
         "); e.focus(); e.value = ''; })()");
    Page("Input.insertText", {{"text", text}});
    const json value = Eval("(document.querySelector(" + json(selector).dump() + ") || {}).value");
    EXPECT_EQ(value, json(text)) << "typing into " << selector;
  }

  /// Picks an option of a <select> (there is no keyboard-free way; the change event fires as
  /// it does for a user).
  void Choose(const std::string& selector, const std::string& value) {
    Eval("(() => { const e = document.querySelector(" + json(selector).dump() + "); e.value = " +
         json(value).dump() + "; e.dispatchEvent(new Event('change', {bubbles: true})); })()");
  }

  void Screenshot(const fs::path& path) {
    const json shot =
        Page("Page.captureScreenshot", {{"format", "png"}, {"captureBeyondViewport", true}});
    if (shot.is_null()) return;
    std::ofstream(path, std::ios::binary) << Base64Decode(shot.value("data", ""));
  }

  /// Puts `path` into an <input type=file> as a user's file choice would (the change event
  /// fires).
  bool SetFile(const std::string& selector, const std::string& path) {
    const json handle =
        Page("Runtime.evaluate",
             {{"expression", "document.querySelector(" + json(selector).dump() + ")"}});
    if (handle.is_null() || !handle["result"].contains("objectId")) {
      ADD_FAILURE() << "no file input " << selector;
      return false;
    }
    return !Page("DOM.setFileInputFiles",
                 {{"files", {path}}, {"objectId", handle["result"]["objectId"]}})
                .is_null();
  }

  std::string Dom() {
    const json v = Eval("document.documentElement.outerHTML");
    return v.is_string() ? v.get<std::string>() : "";
  }

  void Close() {
    if (pid_ <= 0) return;
    if (!session_.empty()) {
      // Best effort: a polite close first, then the whole process group goes.
      const std::string bye = json{{"id", ++last_id_}, {"method", "Browser.close"}}.dump() + '\0';
      [[maybe_unused]] const ssize_t n = ::write(write_fd_, bye.data(), bye.size());
      const auto deadline = Clock::now() + std::chrono::seconds(3);
      while (Clock::now() < deadline && ::waitpid(pid_, nullptr, WNOHANG) == 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
    ::kill(-pid_, SIGKILL);
    ::waitpid(pid_, nullptr, WNOHANG);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
    ::close(write_fd_);
    ::close(read_fd_);
  }

 private:
  pid_t pid_ = -1;
  int write_fd_ = -1, read_fd_ = -1;
  int last_id_ = 0;
  std::string buffer_;
  std::string session_;
};

/// A server and a browser for one test.
class WebPageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    if (chromium_.empty()) {
      GTEST_SKIP() << "chromium not found (install Debian's chromium or set GYROSYN_CHROMIUM); "
                      "the results page is not tested in a browser";
    }
  }

  /// Starts `gyrosyn serve` with `args` and a browser; false when either is not up.
  bool Start(const std::vector<std::string>& args) {
    std::vector<std::string> all = {"--jobs-dir", dir_.path() + "/jobs"};
    all.insert(all.end(), args.begin(), args.end());
    server_ = std::make_unique<ServerProcess>(all, dir_.path() + "/serve.log");
    if (!server_->ok()) {
      ADD_FAILURE() << "server did not start: " << ReadFile(dir_.path() + "/serve.log");
      return false;
    }
    base_ = "http://127.0.0.1:" + std::to_string(server_->port());
    browser_ = std::make_unique<Browser>(chromium_, dir_.path() + "/profile",
                                         dir_.path() + "/chromium.log");
    if (!browser_->Start()) {
      ADD_FAILURE() << "chromium did not start: " << ReadFile(dir_.path() + "/chromium.log");
      return false;
    }
    return true;
  }

  void TearDown() override {
    browser_.reset();  // kills Chromium's process group
    server_.reset();
  }

  /// Waits (bounded) for the job page to show a final status; that status.
  std::string WaitForFinal(double timeout) {
    browser_->WaitUntil(
        "['done', 'failed', 'cancelled'].includes(document.querySelector('#status-text')"
        " && document.querySelector('#status-text').textContent)",
        timeout, "a final job status");
    return browser_->Text("#status-text");
  }

  std::string JobIdOfPage() {
    const json path = browser_->Eval("location.pathname");
    const std::string p = path.is_string() ? path.get<std::string>() : "";
    return p.rfind("/jobs/", 0) == 0 ? p.substr(6) : "";
  }

  ScopedTempDir dir_{"web_page"};
  std::string chromium_;
  std::string base_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Browser> browser_;
};

constexpr const char* kNoInjectedNodes =
    "document.querySelectorAll('img[src=\"x\"], b, script:not([src])').length === 0 && "
    "window.pwned === undefined";

TEST_F(WebPageTest, SubmittedThroughTheFormShowsTheGammaOfTheCli) {
  ASSERT_TRUE(Start({"--workers", "1"}));
  browser_->Navigate(base_ + "/");
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('#quick-solver option[value=fast]')", 20,
                                  "the submit form with the solver list"));
  browser_->Choose("#quick-rotor", "mbc500");
  browser_->Type("#quick-r", "2");
  browser_->Type("#quick-grid", "5");
  browser_->Choose("#quick-solver", "fast");
  ASSERT_TRUE(browser_->Click("#submit-quick"));
  ASSERT_TRUE(browser_->WaitUntil("location.pathname.startsWith('/jobs/')", 20,
                                  "the job page after submitting"));
  const std::string id = JobIdOfPage();
  ASSERT_EQ(id.size(), 16u);
  ASSERT_EQ(WaitForFinal(120), "done") << browser_->Text("#job-error");
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#plots img[data-artefact=\"verification"
                          ".png\"]') && document.querySelector('#plots img').complete &&"
                          " document.querySelector('#plots img').naturalWidth > 0",
                          20, "the verification plot"));
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#parameter-table')", 20, "the parameter table"));

  // The same job on the command line.
  const std::string out = dir_.path() + "/cli";
  const auto cli = RunGyrosyn("web_page_cli",
                              "synth --modes-per-plane 2 --grid 5 --solver fast "
                              "--out '" +
                                  out + "'");
  ASSERT_EQ(cli.code, 0) << cli.output;
  const json gains = json::parse(ReadFile(out + "/gains.json"));
  const double cli_gamma = gains.at("gamma").get<double>();

  const std::string shown = browser_->Text("#gamma");
  ASSERT_FALSE(shown.empty());
  EXPECT_EQ(std::stod(shown), cli_gamma) << "page shows γ = " << shown;
  EXPECT_EQ(browser_->Text("#rotor"), "mbc500");
  EXPECT_EQ(browser_->Text("#solver"), "fast, optimal");
  // Where the time went, from result.stage_seconds.
  const std::string stages = browser_->Text("#stages");
  EXPECT_EQ(stages.rfind("solve ", 0), 0u) << stages;
  EXPECT_NE(stages.find(" s · checks "), std::string::npos) << stages;
  EXPECT_NE(stages.find(" s · other "), std::string::npos) << stages;
  // Every artefact is linked; the parameters come from job.json.
  const json links =
      browser_->Eval("[...document.querySelectorAll('#artefact-list a')].map(a => a.textContent)");
  for (const char* name : {"gains.json", "gains.mat", "gains.csv", "gains.h", "report.md",
                           "job.json", "verification.png"}) {
    EXPECT_NE(std::find(links.begin(), links.end(), json(name)), links.end()) << name;
  }
  EXPECT_EQ(browser_->Eval("[...document.querySelectorAll('#parameter-table tr')].find(r => "
                           "r.firstChild.textContent === 'synthesis.grid_points')"
                           ".lastChild.textContent"),
            json("5"));

  const fs::path artefacts = ArtefactDir();
  std::ofstream(artefacts / "job.html") << browser_->Dom();
  EXPECT_NE(browser_->Dom().find(shown), std::string::npos);
  browser_->Screenshot(artefacts / "job.png");
  EXPECT_GT(fs::file_size(artefacts / "job.png"), 10000u);

  // The list shows the job with its columns.
  browser_->Navigate(base_ + "/");
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('tr[data-id=\"" + id + "\"] td.col-gamma')", 20,
                          "the job in the list"));
  const std::string row = "tr[data-id=\"" + id + "\"] ";
  EXPECT_EQ(browser_->Text(row + "td.col-status"), "done");
  EXPECT_EQ(browser_->Text(row + "td.col-r"), "2");
  EXPECT_EQ(browser_->Text(row + "td.col-grid"), "5");
  EXPECT_EQ(browser_->Text(row + "td.col-solver"), "fast");
  EXPECT_NEAR(std::stod(browser_->Text(row + "td.col-gamma")), cli_gamma, 1e-5 * cli_gamma);
  browser_->Screenshot(artefacts / "list.png");
}

TEST_F(WebPageTest, BadJobShowsTheServersMessage) {
  ASSERT_TRUE(Start({"--workers", "1"}));
  const std::string toml = "[synthesis]\ngrid_points = 1\n";
  auto client = server_->Client();
  auto direct = client->Post("/v1/jobs", toml, "application/toml");
  ASSERT_TRUE(direct);
  ASSERT_EQ(direct->status, 400);
  const std::string expected = json::parse(direct->body).at("error").get<std::string>();
  EXPECT_NE(expected.find("request body:2: key 'synthesis.grid_points'"), std::string::npos)
      << expected;

  browser_->Navigate(base_ + "/");
  // The catalog fills the quick form's lists and moves the file form beside it: wait for it.
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#job-text') && "
                          "document.querySelector('#quick-solver option[value=fast]')",
                          20, "the forms with the solver list"));
  browser_->Type("#job-text", toml);
  ASSERT_TRUE(browser_->Click("#submit-file"));
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('#submit-error').textContent !== ''", 20,
                                  "the validation message"));
  EXPECT_EQ(browser_->Text("#submit-error"), expected);
  EXPECT_EQ(browser_->Eval("location.pathname"), json("/"));

  // An uploaded job file goes the same way.
  const std::string upload = "[reduction]\nmodes_per_plane = 2\n\n[synthesis]\nrate = -1\n";
  const std::string upload_path = dir_.path() + "/upload.toml";
  std::ofstream(upload_path) << upload;
  auto direct_upload = client->Post("/v1/jobs", upload, "application/toml");
  ASSERT_TRUE(direct_upload);
  ASSERT_EQ(direct_upload->status, 400);
  ASSERT_TRUE(browser_->SetFile("#job-file", upload_path));
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#job-text').value === " + json(upload).dump(),
                          10, "the uploaded file in the text area"));
  ASSERT_TRUE(browser_->Click("#submit-file"));
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('#submit-error').textContent === " +
                                      json(json::parse(direct_upload->body)["error"]).dump(),
                                  20, "the upload's validation message"));
  // A value the quick form lets through is refused by the server with its own message.
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('#quick-solver option[value=fast]')", 20,
                                  "the solver list"));
  browser_->Type("#quick-r", "0");
  ASSERT_TRUE(browser_->Click("#submit-quick"));
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#submit-error').textContent"
                          ".includes('reduction.modes_per_plane')",
                          20, "the message naming modes_per_plane"));
}

TEST_F(WebPageTest, HtmlInARotorNameIsShownAsText) {
  ASSERT_TRUE(Start({"--workers", "1"}));
  const std::string name = "<img src=\"x\" onerror=\"window.pwned=1\"><b>bold</b> & co";
  std::string rotor = ReadFile(fs::path(GYROSYN_SOURCE_DIR) / "model/rotors/mbc500.toml");
  const auto at = rotor.find("name = \"mbc500\"");
  ASSERT_NE(at, std::string::npos);
  rotor.replace(at, std::string("name = \"mbc500\"").size(), "name = " + json(name).dump());
  const json job = {{"rotor", rotor},
                    {"reduction", {{"modes_per_plane", 2}}},
                    {"synthesis", {{"grid_points", 5}, {"solver", "fast"}}}};

  browser_->Navigate(base_ + "/");
  // The catalog fills the quick form's lists and moves the file form beside it: wait for it.
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#job-text') && "
                          "document.querySelector('#quick-solver option[value=fast]')",
                          20, "the forms with the solver list"));
  browser_->Type("#job-text", job.dump(2));
  ASSERT_TRUE(browser_->Click("#submit-file"));
  ASSERT_TRUE(browser_->WaitUntil("location.pathname.startsWith('/jobs/')", 20, "the job page"));
  const std::string id = JobIdOfPage();
  ASSERT_EQ(WaitForFinal(120), "done") << browser_->Text("#job-error");
  EXPECT_EQ(browser_->Text("#rotor"), name + " (inline)");
  EXPECT_EQ(browser_->Eval(kNoInjectedNodes), json(true));

  browser_->Navigate(base_ + "/");
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('tr[data-id=\"" + id + "\"]')", 20,
                                  "the job in the list"));
  EXPECT_EQ(browser_->Text("tr[data-id=\"" + id + "\"] td.col-rotor"), name + " (inline)");
  EXPECT_EQ(browser_->Eval(kNoInjectedNodes), json(true));
  browser_->Screenshot(ArtefactDir() / "escaping.png");
}

TEST_F(WebPageTest, TheScriptsNeverParseHtml) {
  // The page builds every element from text; no code path hands a string to the HTML parser.
  for (const char* file : {"app.js", "shell.js"}) {
    const std::string code =
        ReadFile(fs::path(GYROSYN_SOURCE_DIR) / "synthesis/service/http/web" / file);
    ASSERT_FALSE(code.empty()) << file;
    for (const char* sink : {"innerHTML", "outerHTML", "insertAdjacentHTML", "document.write",
                             "DOMParser", "createContextualFragment", "eval("}) {
      EXPECT_EQ(code.find(sink), std::string::npos) << file << " uses " << sink;
    }
  }
}

TEST_F(WebPageTest, WithATokenThePageAsksForItOnce) {
  const std::string token_file = dir_.path() + "/token";
  std::ofstream(token_file) << "web-s3cret\n";
  ASSERT_TRUE(Start({"--workers", "1", "--token-file", token_file}));
  const httplib::Headers auth = {{"Authorization", "Bearer web-s3cret"}};
  auto client = server_->Client();
  // The shell and its loader are public and hold no data; the application is not.
  for (const char* path : {"/", "/ui/shell.js"}) {
    auto r = client->Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << path;
  }
  for (const char* path : {"/ui/app.js", "/ui/app.css", "/v1/catalog", "/v1/jobs"}) {
    auto r = client->Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401) << path;
    auto ok = client->Get(path, auth);
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 200) << path;
  }
  const std::string id = serve_test::Submit(*client, serve_test::SmallJob(), auth);
  serve_test::WaitFor(*client, id, serve_test::IsFinal, 120, auth);
  EXPECT_EQ(client->Get("/", auth)->body.find(id), std::string::npos);

  browser_->Navigate(base_ + "/jobs/" + id);
  ASSERT_TRUE(browser_->WaitUntil("!document.querySelector('#login').hidden", 20, "the login"));
  EXPECT_EQ(browser_->Text("#app"), "");
  browser_->Type("#token-input", "wrong");
  ASSERT_TRUE(browser_->Click("#token-submit"));
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#login-error').textContent.includes('refused')",
                          20, "the refusal of a wrong token"));
  browser_->Type("#token-input", "web-s3cret");
  ASSERT_TRUE(browser_->Click("#token-submit"));
  ASSERT_EQ(WaitForFinal(30), "done");
  EXPECT_EQ(browser_->Eval("sessionStorage.getItem('gyrosyn.token')"), json("web-s3cret"));
  // The plot is fetched with the token (an <img src> could not send it).
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#plots img') &&"
                          " document.querySelector('#plots img').src.startsWith('blob:')"
                          " && document.querySelector('#plots img').naturalWidth > 0",
                          20, "the plot fetched with the token"));
  // Once per tab: another page of the same tab does not ask again.
  browser_->Navigate(base_ + "/");
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('tr[data-id=\"" + id + "\"]')", 20,
                                  "the list without a second login"));
  EXPECT_TRUE(browser_->Eval("document.querySelector('#login').hidden").get<bool>());
}

TEST_F(WebPageTest, CompareTwoJobsAndCancelOne) {
  ASSERT_TRUE(Start({"--workers", "1"}));
  auto client = server_->Client();
  std::vector<std::string> ids;
  std::vector<double> gammas;
  for (int r : {2, 3}) {
    json job = serve_test::SmallJob();
    job["reduction"]["modes_per_plane"] = r;
    ids.push_back(serve_test::Submit(*client, job));
    const json s = serve_test::WaitFor(*client, ids.back(), serve_test::IsFinal, 120);
    ASSERT_EQ(s.value("status", ""), "done") << s.dump();
    gammas.push_back(s["result"]["gamma"].get<double>());
  }

  browser_->Navigate(base_ + "/");
  for (const std::string& id : ids) {
    ASSERT_TRUE(browser_->WaitUntil("document.querySelector('tr[data-id=\"" + id + "\"]')", 20,
                                    "the job rows"));
  }
  // Sorting by γ puts the smaller γ first, then last.
  ASSERT_TRUE(browser_->Click("th[data-key=gamma]"));
  auto first_row = [&] {
    return browser_->Eval("document.querySelector('#job-table tbody tr').dataset.id");
  };
  const std::size_t smaller = gammas[0] < gammas[1] ? 0 : 1;
  EXPECT_EQ(first_row(), json(ids[smaller]));
  ASSERT_TRUE(browser_->Click("th[data-key=gamma]"));
  EXPECT_EQ(first_row(), json(ids[1 - smaller]));

  for (const std::string& id : ids) {
    ASSERT_TRUE(browser_->Click("tr[data-id=\"" + id + "\"] input.select"));
  }
  ASSERT_TRUE(browser_->WaitUntil("!document.querySelector('#compare').disabled", 10,
                                  "the compare button"));
  ASSERT_TRUE(browser_->Click("#compare"));
  ASSERT_TRUE(browser_->WaitUntil("document.querySelector('#gamma-plot')", 20, "the comparison"));
  const json cells = browser_->Eval(
      "[...[...document.querySelectorAll('#compare-table tr')].find(r => r.firstChild.textContent "
      "=== 'γ').querySelectorAll('td')].map(td => td.textContent)");
  ASSERT_TRUE(cells.is_array() && cells.size() == 2) << cells.dump();
  const json heads = browser_->Eval(
      "[...document.querySelectorAll('#compare-table thead th a')].map(a => a.textContent)");
  ASSERT_TRUE(heads.is_array() && heads.size() == 2) << heads.dump();
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t job = heads[k] == json(ids[0]) ? 0 : 1;
    EXPECT_EQ(std::stod(cells[k].get<std::string>()), gammas[job]) << cells.dump();
  }
  EXPECT_EQ(browser_->Eval("document.querySelectorAll('#gamma-plot circle.point').length"),
            json(2));
  EXPECT_EQ(browser_->Eval("document.querySelectorAll('#gamma-plot circle.bound').length"),
            json(2));
  browser_->Screenshot(ArtefactDir() / "compare.png");

  // Cancel: a long job keeps the only worker busy; the one queued behind it is cancelled from
  // its page, then the running one from its page (which shows the solver's progress).
  const std::string running = serve_test::Submit(*client, serve_test::SmallJob(400));
  const std::string queued = serve_test::Submit(*client, serve_test::SmallJob());
  browser_->Navigate(base_ + "/jobs/" + queued);
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#status-text') &&"
                          " document.querySelector('#status-text').textContent === "
                          "'queued' && !document.querySelector('#cancel').hidden",
                          20, "the queued job with its cancel button"));
  ASSERT_TRUE(browser_->Click("#cancel"));
  EXPECT_EQ(WaitForFinal(20), "cancelled");

  browser_->Navigate(base_ + "/jobs/" + running);
  ASSERT_TRUE(
      browser_->WaitUntil("document.querySelector('#status-text') &&"
                          " /^running: solving \\(.*iteration [1-9]/.test("
                          "document.querySelector('#status-text').textContent)",
                          60, "the running job's progress"));
  browser_->Screenshot(ArtefactDir() / "running.png");
  ASSERT_TRUE(browser_->Click("#cancel"));
  EXPECT_EQ(WaitForFinal(30), "cancelled");
  EXPECT_NE(browser_->Text("#job-error").find("cancelled by request"), std::string::npos);
}

// The page's routes over plain HTTP (no browser needed).
TEST(WebPageRoutes, ShellAssetsCatalogAndJobColumns) {
  ScopedTempDir dir("web_routes");
  ServerProcess server({"--jobs-dir", dir.path() + "/jobs", "--workers", "1", "--rotors-dir",
                        std::string(GYROSYN_SOURCE_DIR) + "/model/rotors"},
                       dir.path() + "/serve.log");
  ASSERT_TRUE(server.ok());
  auto c = server.Client();
  for (const char* path : {"/", "/jobs/0123456789abcdef", "/compare"}) {
    auto r = c->Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << path;
    EXPECT_EQ(r->get_header_value("Content-Type"), "text/html; charset=utf-8") << path;
    EXPECT_NE(r->body.find("<script src=\"/ui/shell.js\" defer></script>"), std::string::npos);
    const std::string csp = r->get_header_value("Content-Security-Policy");
    EXPECT_NE(csp.find("script-src 'self' blob:"), std::string::npos) << csp;
    EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos) << csp;
    EXPECT_EQ(r->get_header_value("X-Content-Type-Options"), "nosniff");
  }
  // The embedded files are the ones in the source tree, byte for byte.
  for (const char* file : {"shell.js", "app.js", "app.css"}) {
    auto r = c->Get((std::string("/ui/") + file).c_str());
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 200) << file;
    EXPECT_EQ(r->body, ReadFile(fs::path(GYROSYN_SOURCE_DIR) / "synthesis/service/http/web" / file))
        << file;
  }
  EXPECT_EQ(c->Get("/ui/app.js")->get_header_value("Content-Type"),
            "text/javascript; charset=utf-8");
  EXPECT_EQ(c->Get("/ui/index.html")->status, 404);
  EXPECT_EQ(c->Get("/ui/../app.js")->status, 404);
  EXPECT_EQ(c->Get("/jobs/a/b")->status, 404);
  EXPECT_EQ(c->Get("/jobs/")->status, 404);
  EXPECT_EQ(c->Post("/", "x", "text/plain")->status, 405);
  EXPECT_EQ(c->Head("/")->status, 200);

  const json catalog = json::parse(c->Get("/v1/catalog")->body);
  EXPECT_EQ(catalog["rotors"], json({"mbc500", "mbc500_heavy", "amb_compressor.toml", "mbc500.toml",
                                     "mbc500_heavy.toml"}));
  for (const char* solver : {"ipopt", "newton", "fast"}) {
    EXPECT_NE(std::find(catalog["solvers"].begin(), catalog["solvers"].end(), json(solver)),
              catalog["solvers"].end())
        << solver;
  }
  EXPECT_EQ(c->Post("/v1/catalog", "{}", "application/json")->status, 405);

  // The list columns: rotor name and parameters in every status, from submission on.
  json job = serve_test::SmallJob();
  job["rotor"] = "amb_compressor.toml";
  const std::string id = serve_test::Submit(*c, job);
  const json s = json::parse(c->Get(("/v1/jobs/" + id).c_str())->body);
  EXPECT_EQ(s["rotor"], "amb_compressor.toml");
  EXPECT_EQ(s["rotor_name"], "amb_compressor");
  EXPECT_EQ(s["parameters"],
            json({{"modes_per_plane", 2}, {"grid_points", 5}, {"solver", "fast"}}));
  c->Delete(("/v1/jobs/" + id).c_str());
}

}  // namespace
}  // namespace gyrosyn
