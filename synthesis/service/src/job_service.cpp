#include "gyrosyn/service/job_service.h"
#include "gyrosyn/model/blas_threads.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <random>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include <toml++/toml.h>

#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/json_input.h"
#include "gyrosyn/formats/markdown.h"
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

/// Rotor files (inline, from --rotors-dir, the copies in the job folders) at most this large.
/// The name a job's rotor copy runs under (relative to the job's folder, where gains.json is).
constexpr const char* kRotorCopy = "rotor.toml";

/// Quotes user text for a message: at most 80 bytes, control characters escaped.
std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (std::size_t i = 0; i < text.size() && i < 80; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + (text.size() > 80 ? "…\"" : "\"");
}

/// The service's own JSON files (job.json, state.json), under the rules of every JSON input.
json ReadJsonFile(const std::string& path) { return ReadJsonInputFile(path, "service file"); }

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
  if (raw->size() > 255 || !std::regex_match(*raw, kFileName) ||
      raw->find("..") != std::string::npos) {
    throw std::invalid_argument(
        where +
        ": must be \"mbc500\", \"mbc500_heavy\", a rotor file name NAME.toml (letters, digits, "
        "'_', '-', '.'; no paths) or the rotor's TOML text, got " +
        Quoted(*raw));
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
  try {
    r.toml = ReadInputFile(path.string(), "rotor file", model::kMaxRotorFileBytes);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": rotor file \"" + *raw + "\" cannot be read");
  }
  return r;
}

/// FE nodes of a rotor: its lumped elements, then each shaft segment's elements (the first
/// segment adds its start node when there are no lumped elements). 64-bit: no overflow.
std::int64_t RotorNodes(const model::RotorSpec& spec) {
  std::int64_t n = static_cast<std::int64_t>(spec.elements.size());
  if (n == 0 && !spec.shaft_segments.empty()) n = 1;
  for (const model::ShaftSegmentSpec& s : spec.shaft_segments) n += s.elements;
  return n;
}

std::string Count(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

/// Every check RunSynthesisJob would otherwise fail on later, and the service's resource
/// limits (std::invalid_argument now). The cheap limits come before the rotor is assembled.
/// Returns the rotor's name.
std::string ValidateRunnable(const JobSpec& job, const ResolvedRotor& rotor,
                             const std::string& source, const JobLimits& limits) {
  job.Validate();
  const std::string rotor_where = source + ": rotor \"" + rotor.source + "\"";
  const int grid = job.design.synthesis.grid_points;
  if (grid > limits.max_grid_points) {
    throw std::invalid_argument(job.Origin("synthesis.grid_points") + ": " + std::to_string(grid) +
                                " grid points exceed this server's limit of " +
                                std::to_string(limits.max_grid_points) +
                                " (gyrosyn serve --max-grid)");
  }
  if (job.design.synthesis.threads != 1) {
    // The server's --workers are its parallelism: one job never takes more than one core.
    throw std::invalid_argument(job.Origin("synthesis.threads") + ": " +
                                std::to_string(job.design.synthesis.threads) +
                                " threads: this server runs every job on one thread (gyrosyn "
                                "serve --workers runs jobs side by side); omit the key or set 1");
  }
  const model::RotorSpec spec = rotor.toml.empty() ? model::DefaultRotorSpec()
                                                   : model::ParseRotorSpec(rotor.toml, rotor_where);
  const std::int64_t nodes = RotorNodes(spec);
  if (nodes > limits.max_rotor_nodes) {
    throw std::invalid_argument(
        rotor_where + ": " + std::to_string(nodes) + " FE nodes exceed this server's limit of " +
        std::to_string(limits.max_rotor_nodes) + " (gyrosyn serve --max-rotor-nodes)");
  }
  const model::RotorModel model = model::AssembleRotor(spec);
  CheckJobForRotor(job, model);
  // The eigenvalue checks of the verification: one (8n + 4r)-order closed loop per dense speed;
  // with modes_per_plane = "auto", as many verifications as orders may be tried (r up to 2n).
  const double dense = static_cast<double>(grid - 1) * VerificationOptions{}.density + 1.0;
  const bool search = job.design.reduction.automatic_order;
  const double r = search ? model.dofs_per_plane : job.design.reduction.modes_per_plane;
  const double order = 4.0 * model.dofs_per_plane + 4.0 * r;
  const double work = dense * order * order * order * (search ? model.dofs_per_plane : 1.0);
  if (work > limits.max_verification_work) {
    throw std::invalid_argument(
        source + ": the verification of this job (" + Count(dense) +
        " dense speeds × closed-loop order " + Count(order) + ", work " + Count(work) +
        ") exceeds this server's limit of " + Count(limits.max_verification_work) +
        " (gyrosyn serve --max-verification-work); use fewer grid points or a coarser rotor");
  }
  return spec.name;
}

/// The list columns of a job: {modes_per_plane, grid_points, solver}.
json ParametersJson(const JobSpec& job) {
  return json{{"modes_per_plane", job.design.reduction.modes_per_plane},
              {"grid_points", job.design.synthesis.grid_points},
              {"solver", job.design.synthesis.solver}};
}

/// The `iso14839` object of a finished job's gains.json, when it has one (null otherwise), so
/// that a job list shows the ISO zone without reading every gains file.
json IsoSummaryOf(const std::string& gains_path) {
  try {
    const json gains = ReadJsonInputFile(gains_path, "gains.json");
    if (gains.is_object() && gains.contains("iso14839") && gains["iso14839"].is_object()) {
      return gains["iso14839"];
    }
  } catch (const std::exception&) {
    // gains.json unreadable: the job's result simply has no ISO summary.
  }
  return nullptr;
}

/// report.md. Text from the job (the rotor's name, what the request named) is escaped; paths
/// are relative to the job's folder.
std::string ReportMarkdown(const std::string& id, const JobSpec& job,
                           const std::string& rotor_source, const SynthesisJobOutcome& outcome,
                           double seconds) {
  std::ostringstream out;
  out << "# gyrosyn job " << id << "\n\n"
      << "Rotor: " << MarkdownText(outcome.rotor_spec.name) << " (" << MarkdownText(rotor_source)
      << (rotor_source == "mbc500" ? ", compiled in" : ", copy in rotor.toml") << "). Run time "
      << seconds << " s.\n\n"
      << "## Job\n\n"
      << MarkdownCodeBlock(job.ToJson().dump(2, ' ', false, json::error_handler_t::replace), "json")
      << "\n## Result\n\n"
      << MarkdownCodeBlock(outcome.Summary()) << "\n"
      << "Artefacts: gains.json (docs/formats.md), gains.mat, gains.csv, gains.h, "
         "verification.png.\n\n"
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
              {"full_stable", t.verification.full_stable},
              // Where the design's time went (gains.json → stage_seconds).
              {"stage_seconds", StageSecondsToJson(t.stage_seconds)}};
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
  j["rotor_name"] = rotor_name;
  j["parameters"] = parameters;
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

bool JobLimits::IsValid(std::string* error) const {
  auto fail = [error](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_rotor_nodes < 1) return fail("--max-rotor-nodes: must be ≥ 1");
  if (max_grid_points < 2) return fail("--max-grid: must be ≥ 2");
  if (!(max_verification_work > 0.0) || !std::isfinite(max_verification_work)) {
    return fail("--max-verification-work: must be a finite number > 0");
  }
  if (!(max_job_seconds >= 0.0) || !std::isfinite(max_job_seconds)) {
    return fail("--max-job-seconds: must be a finite number ≥ 0 (0 = no limit)");
  }
  return true;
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
  if (!limits.IsValid(error)) return false;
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
  std::string rotor_name;
  bool has_rotor_file = false;  ///< JOBS_DIR/<id>/rotor.toml (else the compiled-in MBC500)
  JobProgress progress;
  double submitted_at = 0.0;
  double started_at = 0.0;
  double finished_at = 0.0;
  json result;
  std::atomic<bool> cancel{false};
  bool cancel_requested = false;  ///< by a client (not by shutdown)
  bool timed_out = false;         ///< by the watchdog (JobLimits::max_job_seconds)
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
  workers_running_ = options_.workers;
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { WorkerLoop(); });
  if (options_.limits.max_job_seconds > 0.0 && options_.workers > 0) {
    watchdog_ = std::thread([this] { WatchdogLoop(); });
  }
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
  r.rotor_name = e.rotor_name;
  if (e.job_readable) r.parameters = ParametersJson(e.job);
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
      e->rotor_name = doc.value("rotor_name", std::string());
      e->job = ParseJobJson(doc.at("job"), (dir / "job.json").string());
      e->has_rotor_file = fs::is_regular_file(dir / kRotorCopy);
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
  std::optional<std::string> raw_rotor;
  if (format == JobFormat::kJson) {
    const json doc = ParseJsonInput(body, source);
    job = ParseJobJson(doc, source);
    if (doc.is_object() && doc.contains("rotor")) raw_rotor = doc["rotor"].get<std::string>();
  } else {
    job = ParseJobToml(body, source);
    if (auto value = toml::parse(body)["rotor"].value<std::string>()) raw_rotor = *value;
  }
  const ResolvedRotor rotor =
      ResolveRemoteRotor(raw_rotor, job.Origin("rotor"), options_.rotors_dir);
  const std::string rotor_name = ValidateRunnable(job, rotor, source, options_.limits);
  job.rotor.clear();
  job.origins.erase("rotor");

  // --- reserve an id; the files are written without holding the lock ---
  SubmitOutcome out;
  auto refused = [&]() -> bool {
    if (shutting_down_) {
      out.shutting_down = true;
      out.message = "the server is shutting down";
      return true;
    }
    if (static_cast<int>(queue_.size()) >= options_.max_queued) {
      out.message = "queue full: " + std::to_string(queue_.size()) + " jobs waiting (limit " +
                    std::to_string(options_.max_queued) + "); retry later";
      return true;
    }
    return false;
  };
  std::string id;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (refused()) return out;
    static std::mt19937_64 rng{std::random_device{}()};
    do {
      char buf[17];
      std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
      id = buf;
    } while (jobs_.count(id) || reserved_ids_.count(id) || fs::exists(JobDir(id)));
    reserved_ids_.insert(id);
  }

  auto e = std::make_shared<Entry>();
  e->id = id;
  e->job = job;
  e->rotor_source = rotor.source;
  e->rotor_name = rotor_name;
  e->has_rotor_file = !rotor.toml.empty();
  e->submitted_at = NowSeconds();
  const fs::path dir = JobDir(id);
  auto unreserve = [&] {
    std::error_code ec;
    fs::remove_all(dir, ec);
    std::lock_guard<std::mutex> lock(mutex_);
    reserved_ids_.erase(id);
  };
  try {
    EnsureDirectory(dir.string());
    if (e->has_rotor_file) WriteFileAtomic((dir / kRotorCopy).string(), rotor.toml);
    WriteJsonAtomic((dir / "job.json").string(),
                    json{{"id", id},
                         {"job", job.ToJson()},
                         {"rotor_source", rotor.source},
                         {"rotor_name", rotor_name},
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
    unreserve();
    throw std::runtime_error(std::string("cannot store the job: ") + ex.what());
  }

  // --- queue ---
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reserved_ids_.erase(id);
    if (refused()) {
      std::error_code ec;
      fs::remove_all(dir, ec);
      return out;
    }
    jobs_[id] = e;
    queue_.push_back(id);
  }
  out.accepted = true;
  out.id = id;
  Log("job " + id + ": queued (rotor " + rotor.source + ")");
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
                     [&] { return e->status != JobStatus::kRunning || shutting_down_; });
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

std::vector<std::string> JobService::RotorNames() const {
  std::vector<std::string> names = {"mbc500", "mbc500_heavy"};
  if (options_.rotors_dir.empty()) return names;
  static const std::regex kFileName("[A-Za-z0-9_-][A-Za-z0-9_.-]*\\.toml");
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& item : fs::directory_iterator(options_.rotors_dir, ec)) {
    const std::string name = item.path().filename().string();
    std::error_code file_ec;
    if (name.size() > 255 || !std::regex_match(name, kFileName) ||
        name.find("..") != std::string::npos || !item.is_regular_file(file_ec)) {
      continue;
    }
    files.push_back(name);
  }
  std::sort(files.begin(), files.end());
  names.insert(names.end(), files.begin(), files.end());
  return names;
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

void JobService::BeginShutdown() {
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
  state_cv_.notify_all();
  watchdog_cv_.notify_all();
}

bool JobService::Shutdown(double grace_seconds) {
  BeginShutdown();
  {
    std::unique_lock<std::mutex> lock(mutex_);
    auto stopped = [&] { return workers_running_ == 0; };
    const bool done =
        std::isfinite(grace_seconds)
            ? state_cv_.wait_for(lock, std::chrono::duration<double>(std::max(0.0, grace_seconds)),
                                 stopped)
            : (state_cv_.wait(lock, stopped), true);
    if (!done) {
      // Checkpoint: what is still running is recorded as queued, as if it had stopped in time
      // (the attempt is not counted); the workers record nothing from now on.
      abandoned_ = true;
      for (auto& [id, e] : jobs_) {
        if (e->status != JobStatus::kRunning) continue;
        e->status = JobStatus::kQueued;
        --e->attempts;
        e->started_at = 0.0;
        e->progress = JobProgress{};
        e->progress.message = "interrupted by server shutdown; runs again after a restart";
        WriteStateLocked(*e);
        Log("job " + id + ": still running " + std::to_string(grace_seconds) +
            " s after the shutdown began; left queued for the next start");
      }
      return false;
    }
  }
  for (std::thread& t : workers_) {
    if (t.joinable()) t.join();
  }
  if (watchdog_.joinable()) watchdog_.join();
  return true;
}

void JobService::Shutdown() { Shutdown(std::numeric_limits<double>::infinity()); }

void JobService::WorkerLoop() {
  for (;;) {
    std::string id;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_cv_.wait(lock, [&] { return shutting_down_ || !queue_.empty(); });
      if (shutting_down_) break;
      id = queue_.front();
      queue_.pop_front();
    }
    try {
      Execute(id);
    } catch (...) {
      // Execute catches what the job throws; this is for the bookkeeping around it (bad_alloc
      // while recording a result, say): the job fails, the worker and the service live on.
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = jobs_.find(id);
      if (it != jobs_.end() && it->second->status == JobStatus::kRunning && !abandoned_) {
        it->second->status = JobStatus::kFailed;
        it->second->error = "internal error while running the job";
        it->second->finished_at = NowSeconds();
        it->second->progress.stage = "finished";
        WriteStateLocked(*it->second);
      }
    }
    state_cv_.notify_all();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    --workers_running_;
  }
  state_cv_.notify_all();
}

void JobService::WatchdogLoop() {
  const double limit = options_.limits.max_job_seconds;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!shutting_down_) {
    const double now = NowSeconds();
    for (auto& [id, e] : jobs_) {
      if (e->status == JobStatus::kRunning && !e->timed_out && now - e->started_at > limit) {
        e->timed_out = true;
        e->cancel = true;
        Log("job " + id + ": time limit of " + std::to_string(limit) + " s reached; stopping it");
      }
    }
    watchdog_cv_.wait_for(lock, std::chrono::milliseconds(250), [&] { return shutting_down_; });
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
    if (line.rfind("verifying", 0) == 0) raw->progress.stage = "verifying";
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
    // The rotor copy runs under its name in the job's folder: messages, progress and gains.json
    // never show the server's paths.
    const model::RotorSpec spec =
        e->has_rotor_file
            ? model::ParseRotorSpec(ReadInputFile((fs::path(JobDir(id)) / kRotorCopy).string(),
                                                  "rotor file", model::kMaxRotorFileBytes),
                                    kRotorCopy)
            : model::DefaultRotorSpec();
    outcome = RunSynthesisJob(e->job, spec, run);
    if (outcome.ok() && e->has_rotor_file) outcome.table.rotor_path = kRotorCopy;
    if (!outcome.ok()) failure = outcome.status.message();
  } catch (const std::bad_alloc&) {
    failure = "out of memory";
  } catch (const std::exception& ex) {
    failure = ex.what();
  }
  const double run_seconds = NowSeconds() - e->started_at;

  bool cancelled = false, interrupted = false, timed_out = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (abandoned_) return;  // Shutdown(grace) recorded this job as queued already
    cancelled = e->cancel_requested;
    timed_out = !cancelled && e->timed_out;
    // Only Shutdown() raises the flag without a client's request or the time limit.
    interrupted = !cancelled && !timed_out && outcome.cancelled();
  }
  if (!cancelled && !interrupted && !timed_out && failure.empty()) {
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
                      ReportMarkdown(id, e->job, e->rotor_source, outcome, run_seconds));
    } catch (const std::exception& ex) {
      failure = std::string("writing artefacts: ") + ex.what();
    }
  }

  json iso = nullptr;
  if (!cancelled && !interrupted && !timed_out && failure.empty()) {
    iso = IsoSummaryOf((fs::path(JobDir(id)) / "gains.json").string());
  }

  std::string line;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (abandoned_) return;
    cancelled = cancelled || e->cancel_requested;
    e->progress.stage = "finished";
    e->finished_at = NowSeconds();
    if (cancelled) {
      e->status = JobStatus::kCancelled;
      e->error = "cancelled by request while running";
    } else if (timed_out) {
      e->status = JobStatus::kFailed;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%g", options_.limits.max_job_seconds);
      e->error = std::string("stopped: the job ran longer than this server's limit of ") + buf +
                 " s (gyrosyn serve --max-job-seconds)";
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
      if (!iso.is_null()) e->result["iso14839"] = iso;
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
