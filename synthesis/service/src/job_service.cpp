#include "gyrosyn/service/job_service.h"
#include "gyrosyn/model/blas_threads.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <toml++/toml.h>

#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/gain_table.h"

namespace gyrosyn::synthesis {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double NowSeconds() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

/// "2026-12-14T20:51:42.123Z"; empty for 0 (never).
std::string IsoTime(double unix_seconds) {
  if (unix_seconds <= 0.0) return "";
  const std::time_t whole = static_cast<std::time_t>(unix_seconds);
  const int millis = static_cast<int>((unix_seconds - static_cast<double>(whole)) * 1000.0);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, millis);
  return buf;
}

std::string ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

json ReadJsonFile(const std::string& path) {
  try {
    return json::parse(ReadTextFile(path));
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": not valid JSON: " + e.what());
  }
}

/// The rotor a remote job runs on: empty toml = the compiled-in MBC500 stand-in.
struct ResolvedRotor {
  std::string source;  ///< what the request named: "mbc500", "inline", "NAME.toml"
  std::string toml;    ///< rotor file text to store as rotor.toml; empty = compiled-in default
};

ResolvedRotor ResolveRemoteRotor(const std::optional<std::string>& raw, const std::string& where,
                                 const std::string& rotors_dir) {
  ResolvedRotor r;
  if (!raw || *raw == "mbc500") {
    r.source = "mbc500";
    return r;
  }
  if (*raw == "mbc500_heavy") {
    r.source = "mbc500_heavy";
    r.toml = std::string(model::HeavyDiskRotorToml());
    return r;
  }
  if (raw->find('\n') != std::string::npos) {
    r.source = "inline";
    r.toml = *raw;
    return r;
  }
  static const std::regex kFileName("[A-Za-z0-9_-][A-Za-z0-9_.-]*\\.toml");
  if (!std::regex_match(*raw, kFileName) || raw->find("..") != std::string::npos) {
    throw std::invalid_argument(
        where +
        ": must be \"mbc500\", \"mbc500_heavy\", a rotor file name NAME.toml (letters, digits, "
        "'_', '-', '.'; no paths) or the rotor's TOML text, got \"" +
        *raw + "\"");
  }
  if (rotors_dir.empty()) {
    throw std::invalid_argument(where +
                                ": this server accepts no rotor files (it was started "
                                "without --rotors-dir); use \"mbc500\", \"mbc500_heavy\" "
                                "or send the rotor's TOML text inline");
  }
  const fs::path path = fs::path(rotors_dir) / *raw;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw std::invalid_argument(where + ": no rotor file \"" + *raw + "\" on this server");
  }
  r.source = *raw;
  r.toml = ReadTextFile(path.string());
  return r;
}

/// The raw `rotor` string of a request body (already type-checked by the job parser).
std::optional<std::string> RawRotor(const std::string& body, JobFormat format, const json* doc) {
  if (format == JobFormat::kJson) {
    if (doc->is_object() && doc->contains("rotor") && (*doc)["rotor"].is_string()) {
      return (*doc)["rotor"].get<std::string>();
    }
    return std::nullopt;
  }
  const toml::table table = toml::parse(body);
  if (auto value = table["rotor"].value<std::string>()) return *value;
  return std::nullopt;
}

/// Every check RunSynthesisJob would otherwise fail on later (std::invalid_argument now).
void ValidateRunnable(const JobSpec& job, const ResolvedRotor& rotor, const std::string& source) {
  const model::RotorSpec spec =
      rotor.toml.empty()
          ? model::DefaultRotorSpec()
          : model::ParseRotorSpec(rotor.toml, source + ": rotor \"" + rotor.source + "\"");
  const model::RotorModel model = model::AssembleRotor(spec);
  CheckModesPerPlane(job.design.reduction.modes_per_plane, model.dofs_per_plane,
                     job.Origin("reduction.modes_per_plane"));
  job.Validate();
}

std::string ReportMarkdown(const std::string& id, const JobSpec& job,
                           const SynthesisJobOutcome& outcome, double seconds) {
  std::ostringstream out;
  out << "# gyrosyn job " << id << "\n\n"
      << "Rotor: " << outcome.rotor_spec.name << ". Run time " << seconds << " s.\n\n"
      << "## Job\n\n```json\n"
      << job.ToJson().dump(2) << "\n```\n\n"
      << "## Result\n\n```\n"
      << outcome.Summary() << "```\n\n"
      << "Artefacts: gains.json (SPEC §8), gains.mat, gains.csv, gains.h, verification.png.\n\n"
      << "![verification](verification.png)\n";
  return out.str();
}

json ResultJson(const SynthesisJobOutcome& outcome) {
  const GainTable& t = outcome.table;
  return json{{"gamma", t.gamma},
              {"gamma_lower_bound", t.gamma_lower_bound},
              {"states", t.states()},
              {"solver",
               {{"name", t.solver.name},
                {"status", t.solver.status},
                {"seconds", t.solver.seconds},
                {"iterations", t.solver.iterations}}},
              {"lmi_ok", t.verification.lmi_ok},
              {"reduced_stable", t.verification.reduced_stable},
              {"full_stable", t.verification.full_stable}};
}

}  // namespace

// --- small public helpers ---------------------------------------------------------------------

std::string ToString(JobStatus status) {
  switch (status) {
    case JobStatus::kQueued:
      return "queued";
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kDone:
      return "done";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCancelled:
      return "cancelled";
  }
  return "failed";
}

bool ParseJobStatus(const std::string& text, JobStatus* status) {
  for (JobStatus s : {JobStatus::kQueued, JobStatus::kRunning, JobStatus::kDone, JobStatus::kFailed,
                      JobStatus::kCancelled}) {
    if (ToString(s) == text) {
      *status = s;
      return true;
    }
  }
  return false;
}

bool IsFinal(JobStatus status) {
  return status == JobStatus::kDone || status == JobStatus::kFailed ||
         status == JobStatus::kCancelled;
}

bool IsValidJobId(const std::string& id) {
  if (id.size() != 16) return false;
  return std::all_of(id.begin(), id.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

const std::vector<std::string>& JobArtefactNames() {
  static const std::vector<std::string> kNames = {"gains.json",      "gains.mat", "gains.csv",
                                                  "gains.h",         "report.md", "job.json",
                                                  "verification.png"};
  return kNames;
}

json JobRecord::ToJson() const {
  json j;
  j["id"] = id;
  j["status"] = ToString(status);
  j["attempts"] = attempts;
  j["rotor"] = rotor_source;
  j["progress"] = {{"stage", progress.stage},         {"phase", progress.phase},
                   {"iteration", progress.iteration}, {"solves", progress.solves},
                   {"objective", progress.objective}, {"gap", progress.gap},
                   {"message", progress.message}};
  json timings = {{"submitted_at", IsoTime(submitted_at)},
                  {"started_at", IsoTime(started_at)},
                  {"finished_at", IsoTime(finished_at)}};
  const double now = NowSeconds();
  if (started_at > 0.0) {
    timings["queued_seconds"] = started_at - submitted_at;
    timings["run_seconds"] = (finished_at > 0.0 ? finished_at : now) - started_at;
  } else {
    timings["queued_seconds"] = (finished_at > 0.0 ? finished_at : now) - submitted_at;
  }
  j["timings"] = timings;
  j["error"] = error.empty() ? json(nullptr) : json(error);
  j["result"] = result;
  j["artefacts"] = artefacts;
  return j;
}

json ServiceHealth::ToJson() const {
  return json{{"status", "ok"},
              {"workers", workers},
              {"queued", queued},
              {"running", running},
              {"done", done},
              {"failed", failed},
              {"cancelled", cancelled},
              {"max_queued", max_queued},
              {"uptime_seconds", uptime_seconds}};
}

bool JobServiceOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (jobs_dir.empty()) return fail("--jobs-dir: must be a non-empty folder path");
  if (workers < 0 || workers > 256) return fail("--workers: must be in [0, 256]");
  if (max_queued < 1) return fail("--max-queue: must be ≥ 1");
  if (max_attempts < 1) return fail("--max-attempts: must be ≥ 1");
  if (certify_rounds < 1 || certify_rounds > 50) return fail("certify_rounds: must be in [1, 50]");
  if (!rotors_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(rotors_dir, ec)) {
      return fail("--rotors-dir: \"" + rotors_dir + "\" is not a folder");
    }
  }
  return true;
}

// --- the service ------------------------------------------------------------------------------

struct JobService::Entry {
  std::string id;
  JobSpec job;
  bool job_readable = true;
  JobStatus status = JobStatus::kQueued;
  std::string error;
  int attempts = 0;
  std::string rotor_source = "mbc500";
  JobProgress progress;
  double submitted_at = 0.0;
  double started_at = 0.0;
  double finished_at = 0.0;
  json result;
  std::atomic<bool> cancel{false};
  bool cancel_requested = false;  ///< by a client (not by shutdown)
};

JobService::JobService(JobServiceOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  started_at_ = NowSeconds();
  EnsureDirectory(options_.jobs_dir);
  // One service per jobs folder: a second one would run the same queued jobs again.
  const std::string lock_path = (fs::path(options_.jobs_dir) / ".lock").string();
  lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    if (lock_fd_ >= 0) ::close(lock_fd_);
    lock_fd_ = -1;
    throw std::runtime_error("jobs dir " + options_.jobs_dir +
                             " is in use by another gyrosyn serve (lock " + lock_path + ")");
  }
  try {
    Rescan();
  } catch (...) {
    ::close(lock_fd_);
    throw;
  }
  model::UseSingleThreadedBlas();
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

JobService::~JobService() {
  Shutdown();
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

std::string JobService::JobDir(const std::string& id) const {
  return (fs::path(options_.jobs_dir) / id).string();
}

void JobService::Log(const std::string& line) const {
  if (options_.log) options_.log(line);
}

void JobService::WriteStateLocked(const Entry& e) {
  json state = {{"id", e.id},
                {"status", ToString(e.status)},
                {"attempts", e.attempts},
                {"submitted_at", e.submitted_at},
                {"started_at", e.started_at},
                {"finished_at", e.finished_at},
                {"error", e.error},
                {"result", e.result}};
  try {
    WriteJsonAtomic((fs::path(JobDir(e.id)) / "state.json").string(), state);
  } catch (const std::exception& ex) {
    // The in-memory state stays authoritative; the next transition writes again.
    Log("job " + e.id + ": cannot write state.json: " + ex.what());
  }
}

JobRecord JobService::SnapshotLocked(const Entry& e) const {
  JobRecord r;
  r.id = e.id;
  r.status = e.status;
  r.error = e.error;
  r.attempts = e.attempts;
  r.rotor_source = e.rotor_source;
  r.progress = e.progress;
  r.submitted_at = e.submitted_at;
  r.started_at = e.started_at;
  r.finished_at = e.finished_at;
  r.result = e.result;
  std::error_code ec;
  for (const std::string& name : JobArtefactNames()) {
    if (fs::is_regular_file(fs::path(JobDir(e.id)) / name, ec)) r.artefacts.push_back(name);
  }
  return r;
}

void JobService::Rescan() {
  std::vector<std::shared_ptr<Entry>> queued;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(options_.jobs_dir, ec)) {
    const std::string id = item.path().filename().string();
    if (!item.is_directory() || !IsValidJobId(id)) continue;
    const fs::path dir = item.path();
    if (!fs::is_regular_file(dir / "job.json")) {
      Log("skipping " + dir.string() + ": no job.json (a submission that was never accepted)");
      continue;
    }
    auto e = std::make_shared<Entry>();
    e->id = id;
    try {
      const json doc = ReadJsonFile((dir / "job.json").string());
      e->submitted_at = doc.value("submitted_at", 0.0);
      e->rotor_source = doc.value("rotor_source", std::string("mbc500"));
      e->job = ParseJobJson(doc.at("job"), (dir / "job.json").string());
      if (fs::is_regular_file(dir / "rotor.toml")) {
        e->job.rotor = fs::absolute(dir / "rotor.toml").lexically_normal().string();
      }
    } catch (const std::exception& ex) {
      e->job_readable = false;
      e->error = std::string("job.json unreadable: ") + ex.what();
    }
    bool have_state = false;
    try {
      const json state = ReadJsonFile((dir / "state.json").string());
      JobStatus status;
      if (!ParseJobStatus(state.at("status").get<std::string>(), &status)) {
        throw std::runtime_error("unknown status");
      }
      e->status = status;
      e->attempts = state.value("attempts", 0);
      e->started_at = state.value("started_at", 0.0);
      e->finished_at = state.value("finished_at", 0.0);
      e->error = e->job_readable ? state.value("error", std::string()) : e->error;
      e->result = state.value("result", json(nullptr));
      have_state = true;
    } catch (const std::exception& ex) {
      Log("job " + id + ": state.json unreadable (" + ex.what() + "); re-queued");
    }
    if (!have_state) e->status = JobStatus::kQueued;
    bool changed = !have_state;
    if (e->status == JobStatus::kRunning) {
      changed = true;
      if (e->attempts >= options_.max_attempts) {
        e->status = JobStatus::kFailed;
        e->error = "interrupted: the server stopped while the job was running (attempt " +
                   std::to_string(e->attempts) + " of " + std::to_string(options_.max_attempts) +
                   "); not retried";
        e->finished_at = NowSeconds();
      } else {
        e->status = JobStatus::kQueued;
        e->progress.message =
            "re-queued after the server stopped during attempt " + std::to_string(e->attempts);
      }
    }
    if (!e->job_readable && !IsFinal(e->status)) {
      e->status = JobStatus::kFailed;
      e->finished_at = NowSeconds();
      changed = true;
    }
    if (e->status == JobStatus::kQueued) {
      e->started_at = 0.0;
      queued.push_back(e);
    } else {
      e->progress.stage = "finished";
    }
    if (changed) WriteStateLocked(*e);
    jobs_[id] = e;
  }
  std::sort(queued.begin(), queued.end(), [](const auto& a, const auto& b) {
    return a->submitted_at != b->submitted_at ? a->submitted_at < b->submitted_at : a->id < b->id;
  });
  for (const auto& e : queued) queue_.push_back(e->id);
  if (!jobs_.empty()) {
    Log("jobs dir " + options_.jobs_dir + ": " + std::to_string(jobs_.size()) + " jobs, " +
        std::to_string(queued.size()) + " queued");
  }
}

SubmitOutcome JobService::Submit(const std::string& body, JobFormat format,
                                 const std::string& source) {
  // --- parse and validate (std::invalid_argument, the CLI's messages) ---
  JobSpec job;
  json doc;
  if (format == JobFormat::kJson) {
    try {
      doc = json::parse(body);
    } catch (const json::parse_error& e) {
      throw std::invalid_argument(source + ": not valid JSON: " + e.what());
    }
    job = ParseJobJson(doc, source);
  } else {
    job = ParseJobToml(body, source);
  }
  const ResolvedRotor rotor =
      ResolveRemoteRotor(RawRotor(body, format, &doc), job.Origin("rotor"), options_.rotors_dir);
  ValidateRunnable(job, rotor, source);
  job.rotor.clear();
  job.origins.erase("rotor");

  // --- persist and queue ---
  std::unique_lock<std::mutex> lock(mutex_);
  SubmitOutcome out;
  if (shutting_down_) {
    out.message = "the server is shutting down";
    return out;
  }
  if (static_cast<int>(queue_.size()) >= options_.max_queued) {
    out.message = "queue full: " + std::to_string(queue_.size()) + " jobs waiting (limit " +
                  std::to_string(options_.max_queued) + "); retry later";
    return out;
  }
  static std::mt19937_64 rng{std::random_device{}()};
  std::string id;
  do {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
    id = buf;
  } while (jobs_.count(id) || fs::exists(JobDir(id)));

  auto e = std::make_shared<Entry>();
  e->id = id;
  e->job = job;
  e->rotor_source = rotor.source;
  e->submitted_at = NowSeconds();
  const fs::path dir = JobDir(id);
  try {
    EnsureDirectory(dir.string());
    if (!rotor.toml.empty()) {
      WriteFileAtomic((dir / "rotor.toml").string(), rotor.toml);
      e->job.rotor = fs::absolute(dir / "rotor.toml").lexically_normal().string();
    }
    WriteJsonAtomic((dir / "job.json").string(),
                    json{{"id", id},
                         {"job", job.ToJson()},
                         {"rotor_source", rotor.source},
                         {"format", format == JobFormat::kJson ? "json" : "toml"},
                         {"submitted_at", e->submitted_at}});
    WriteJsonAtomic((dir / "state.json").string(), json{{"id", id},
                                                        {"status", "queued"},
                                                        {"attempts", 0},
                                                        {"submitted_at", e->submitted_at},
                                                        {"started_at", 0.0},
                                                        {"finished_at", 0.0},
                                                        {"error", ""},
                                                        {"result", nullptr}});
  } catch (const std::exception& ex) {
    std::error_code ec;
    fs::remove_all(dir, ec);
    throw std::runtime_error(std::string("cannot store the job: ") + ex.what());
  }
  jobs_[id] = e;
  queue_.push_back(id);
  out.accepted = true;
  out.id = id;
  Log("job " + id + ": queued (rotor " + rotor.source + ")");
  lock.unlock();
  work_cv_.notify_one();
  state_cv_.notify_all();
  return out;
}

std::optional<JobRecord> JobService::Get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return SnapshotLocked(*it->second);
}

std::vector<JobRecord> JobService::List() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<JobRecord> all;
  for (const auto& [id, e] : jobs_) all.push_back(SnapshotLocked(*e));
  std::sort(all.begin(), all.end(), [](const JobRecord& a, const JobRecord& b) {
    return a.submitted_at != b.submitted_at ? a.submitted_at < b.submitted_at : a.id < b.id;
  });
  return all;
}

CancelOutcome JobService::Cancel(const std::string& id, double wait_seconds) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return CancelOutcome::kNotFound;
  std::shared_ptr<Entry> e = it->second;
  if (IsFinal(e->status)) return CancelOutcome::kAlreadyFinished;
  e->cancel_requested = true;
  e->cancel = true;
  if (e->status == JobStatus::kQueued) {
    queue_.erase(std::remove(queue_.begin(), queue_.end(), id), queue_.end());
    e->status = JobStatus::kCancelled;
    e->error = "cancelled by request before it started";
    e->finished_at = NowSeconds();
    e->progress.stage = "finished";
    WriteStateLocked(*e);
    lock.unlock();
    state_cv_.notify_all();
    Log("job " + id + ": cancelled (was queued)");
    return CancelOutcome::kCancelled;
  }
  Log("job " + id + ": cancel requested");
  state_cv_.wait_for(lock, std::chrono::duration<double>(std::max(0.0, wait_seconds)),
                     [&] { return e->status != JobStatus::kRunning; });
  if (e->status == JobStatus::kCancelled) return CancelOutcome::kCancelled;
  if (IsFinal(e->status)) return CancelOutcome::kAlreadyFinished;
  return CancelOutcome::kCancelling;
}

std::optional<std::string> JobService::ArtefactPath(const std::string& id,
                                                    const std::string& name) const {
  if (!IsValidJobId(id)) return std::nullopt;
  const auto& names = JobArtefactNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) return std::nullopt;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!jobs_.count(id)) return std::nullopt;
  }
  const fs::path path = fs::path(JobDir(id)) / name;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  return path.string();
}

ServiceHealth JobService::Health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  ServiceHealth h;
  h.workers = static_cast<int>(workers_.size());
  h.max_queued = options_.max_queued;
  h.uptime_seconds = NowSeconds() - started_at_;
  for (const auto& [id, e] : jobs_) {
    switch (e->status) {
      case JobStatus::kQueued:
        ++h.queued;
        break;
      case JobStatus::kRunning:
        ++h.running;
        break;
      case JobStatus::kDone:
        ++h.done;
        break;
      case JobStatus::kFailed:
        ++h.failed;
        break;
      case JobStatus::kCancelled:
        ++h.cancelled;
        break;
    }
  }
  return h;
}

bool JobService::WaitIdle(double timeout_seconds) const {
  std::unique_lock<std::mutex> lock(mutex_);
  return state_cv_.wait_for(lock, std::chrono::duration<double>(timeout_seconds), [&] {
    for (const auto& [id, e] : jobs_) {
      if (!IsFinal(e->status)) return false;
    }
    return true;
  });
}

void JobService::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!shutting_down_) {
      shutting_down_ = true;
      for (auto& [id, e] : jobs_) {
        if (e->status == JobStatus::kRunning) e->cancel = true;
      }
    }
  }
  work_cv_.notify_all();
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
}

void JobService::WorkerLoop() {
  for (;;) {
    std::string id;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_cv_.wait(lock, [&] { return shutting_down_ || !queue_.empty(); });
      if (shutting_down_) return;
      id = queue_.front();
      queue_.pop_front();
    }
    Execute(id);
  }
}

void JobService::Execute(const std::string& id) {
  std::shared_ptr<Entry> e;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = jobs_.find(id);
    if (it == jobs_.end() || it->second->status != JobStatus::kQueued) return;
    e = it->second;
    e->status = JobStatus::kRunning;
    ++e->attempts;
    e->started_at = NowSeconds();
    e->progress = JobProgress{};
    e->progress.stage = "starting";
    e->error.clear();
    WriteStateLocked(*e);
  }
  state_cv_.notify_all();
  Log("job " + id + ": running (attempt " + std::to_string(e->attempts) + ")");

  SynthesisJobOptions run;
  run.certify_rounds = options_.certify_rounds;
  run.cancel = &e->cancel;
  Entry* raw = e.get();
  run.log = [this, raw](const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex_);
    raw->progress.message = line;
  };
  run.progress = [this, raw](const solvers::SdpProgress& p) {
    std::lock_guard<std::mutex> lock(mutex_);
    JobProgress& g = raw->progress;
    if (g.solves == 0 || p.iteration < g.iteration) ++g.solves;
    g.stage = "solving";
    g.phase = p.phase;
    g.iteration = p.iteration;
    g.objective = p.objective;
    g.gap = p.gap;
  };

  SynthesisJobOutcome outcome;
  std::string failure;
  try {
    outcome = RunSynthesisJob(e->job, run);
    if (!outcome.ok()) failure = outcome.status.message();
  } catch (const std::exception& ex) {
    failure = ex.what();
  }
  const double run_seconds = NowSeconds() - e->started_at;

  bool cancelled = false, interrupted = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cancelled = e->cancel_requested;
    // Only Shutdown() raises the flag without a client's request.
    interrupted = !cancelled && outcome.cancelled();
  }
  if (!cancelled && !interrupted && failure.empty()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      e->progress.stage = "writing";
    }
    try {
      // A plot is a convenience: a gnuplot failure does not fail the job.
      for (const std::string& warning : WriteSynthesisJobFiles(outcome, JobDir(id))) {
        Log("job " + id + ": " + warning);
      }
      WriteFileAtomic((fs::path(JobDir(id)) / "report.md").string(),
                      ReportMarkdown(id, e->job, outcome, run_seconds));
    } catch (const std::exception& ex) {
      failure = std::string("writing artefacts: ") + ex.what();
    }
  }

  std::string line;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cancelled = cancelled || e->cancel_requested;
    e->progress.stage = "finished";
    e->finished_at = NowSeconds();
    if (cancelled) {
      e->status = JobStatus::kCancelled;
      e->error = "cancelled by request while running";
    } else if (interrupted) {
      // Server shutdown: the job runs again after a restart; this start does not count.
      e->status = JobStatus::kQueued;
      --e->attempts;
      e->started_at = 0.0;
      e->finished_at = 0.0;
      e->progress = JobProgress{};
      e->progress.message = "interrupted by server shutdown; runs again after a restart";
    } else if (!failure.empty()) {
      e->status = JobStatus::kFailed;
      e->error = failure;
    } else {
      e->status = JobStatus::kDone;
      e->result = ResultJson(outcome);
    }
    WriteStateLocked(*e);
    line = "job " + id + ": " + ToString(e->status) +
           (e->error.empty() ? "" : " (" + e->error + ")") + " after " +
           std::to_string(run_seconds) + " s";
  }
  state_cv_.notify_all();
  Log(line);
}

}  // namespace gyrosyn::synthesis
