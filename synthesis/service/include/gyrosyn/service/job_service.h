// The synthesis job service behind `gyrosyn serve` (docs/service.md): a persistent job store, a
// bounded queue and a pool of worker threads, each job run by RunSynthesisJob
// (gyrosyn/jobs/synthesis_job.h) as `gyrosyn synth --job` runs it. No HTTP here: the HTTP layer
// (gyrosyn/service/http_server.h) only maps requests onto this class, so all of it is testable
// in-process.
//
// Persistence, one folder per job, every file written atomically (output.h):
//   JOBS_DIR/<id>/job.json     the normalised job (JobSpec::ToJson() without "rotor") plus
//                              "rotor_source" (what the request named) — written once at submit
//   JOBS_DIR/<id>/rotor.toml   the rotor the job runs on, when it is not the compiled-in MBC500
//                              (inline text, a compiled-in name or a copy from --rotors-dir: a
//                              queued job never changes when the rotors folder does)
//   JOBS_DIR/<id>/state.json   status, attempts, timings, error, result summary
//   JOBS_DIR/<id>/gains.{json,mat,csv,h}, report.md, verification.png   artefacts of a finished job
// A job is accepted (Submit returns) only after job.json and state.json are on disk.
//
// Restart (the constructor rescans JOBS_DIR): done / failed / cancelled stay as they are; queued
// jobs are queued again in submission order; a job found `running` (the process died under it)
// is re-queued — unless it has already been started `max_attempts` times, then it is marked
// failed with the reason. A folder with job.json but no readable state.json is re-queued; one
// whose job.json is unreadable is marked failed with the parse error. Nothing accepted is lost.
//
// Remote jobs may not name server paths. The job key `rotor` (a string) is one of:
//   "mbc500" | "mbc500_heavy"          the compiled-in rotors (docs/model.md);
//   a plain file name "NAME.toml"      ([A-Za-z0-9_-][A-Za-z0-9_.-]*, no '/', no "..") looked up
//                                      in JobServiceOptions::rotors_dir (refused when unset);
//   TOML text (contains a newline)     an inline rotor file, validated at submission.
// Omitted: the compiled-in MBC500 stand-in, as on the command line.
//
// Resource limits (JobLimits): a job whose rotor, grid or verification work exceeds them is
// refused at submission (std::invalid_argument naming the limit), before the rotor is assembled
// when the node count alone is too large; a running job is stopped when it exceeds its time.
// Cancelling, the time limit and Shutdown raise the job's cancel flag, which the solver polls
// once per iteration and the design between its stages and once per verification speed.
//
// Paths: nothing the service writes or answers names its own folders. A job runs on its rotor
// copy under the name "rotor.toml" (gains.json: rotor.path = "rotor.toml", relative to the
// job's folder; progress and error messages say "rotor.toml").
//
// Thread safety: every public method may be called from any thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "gyrosyn/jobs/job.h"

namespace gyrosyn::synthesis {

enum class JobStatus { kQueued, kRunning, kDone, kFailed, kCancelled };
std::string ToString(JobStatus status);
/// "queued" → kQueued etc.; false for anything else.
bool ParseJobStatus(const std::string& text, JobStatus* status);
/// done, failed or cancelled.
bool IsFinal(JobStatus status);

/// The job body's format (the HTTP Content-Type).
enum class JobFormat { kJson, kToml };

/// Job ids: 16 lowercase hex digits. Everything else (e.g. "..", "a/b") is not an id.
bool IsValidJobId(const std::string& id);
/// Artefacts a client may fetch, a fixed whitelist: gains.json, gains.mat, gains.csv, gains.h,
/// report.md, job.json, verification.png (closed-loop stability and LMI eigenvalues vs speed).
const std::vector<std::string>& JobArtefactNames();

/// Where a running job is (updated from RunSynthesisJob's log and progress callbacks).
struct JobProgress {
  std::string stage = "queued";  ///< queued | starting | solving | verifying | writing | finished
  std::string phase;             ///< solver phase of the last iteration (e.g. "barrier")
  int iteration = 0;             ///< solver iteration within the current solve
  int solves = 0;                ///< solves started so far (> 1 with certify rounds)
  double objective = 0.0;
  double gap = 0.0;
  std::string message;  ///< last log line of the pipeline
};

/// A snapshot of one job.
struct JobRecord {
  std::string id;
  JobStatus status = JobStatus::kQueued;
  std::string error;  ///< failed / cancelled: why
  int attempts = 0;   ///< how many times a worker started it
  std::string rotor_source;
  JobProgress progress;
  double submitted_at = 0.0;  ///< Unix time, s
  double started_at = 0.0;    ///< 0 = not started
  double finished_at = 0.0;   ///< 0 = not finished
  /// done: {gamma, gamma_lower_bound, solver, full_stable, …}; else null.
  nlohmann::json result;
  std::vector<std::string> artefacts;  ///< names present on disk

  /// The GET /v1/jobs/{id} body: id, status, attempts, progress, timings, error, result,
  /// artefacts.
  nlohmann::json ToJson() const;
};

/// Per-job resource limits of the service (the command line has none of these).
struct JobLimits {
  /// FE nodes n of the job's rotor (lumped elements + shaft-segment elements); the full model
  /// has 8n states.
  int max_rotor_nodes = 200;
  int max_grid_points = 401;  ///< synthesis.grid_points
  /// Verification work of a job: dense speeds × (full closed-loop order)³, where the dense
  /// speeds are (grid_points − 1)·10 + 1 and the order is 8n + the reduced plant's states;
  /// 1 unit ≈ one scalar operation of the eigenvalue checks.
  double max_verification_work = 5e10;
  /// A running job is stopped (failed, "time limit") after this many seconds; 0 = none.
  double max_job_seconds = 3600.0;
  bool IsValid(std::string* error) const;
};

struct JobServiceOptions {
  std::string jobs_dir;    ///< required; created when missing
  std::string rotors_dir;  ///< folder of rotor files jobs may name; empty = none
  int workers = 1;         ///< worker threads (0: accept and persist only, for tests)
  int max_queued = 64;     ///< bound on queued (not yet running) jobs; Submit refuses beyond
  int max_attempts = 2;    ///< starts before an interrupted job is marked failed
  int certify_rounds = 5;  ///< SynthesisJobOptions::certify_rounds
  JobLimits limits;
  /// Optional log sink ("job 0123…: done in 0.21 s"); null = silent. Called from any thread.
  std::function<void(const std::string&)> log;

  bool IsValid(std::string* error) const;
};

/// What Submit did.
struct SubmitOutcome {
  bool accepted = false;
  bool shutting_down = false;  ///< not accepted because the service is stopping
  std::string id;              ///< when accepted
  std::string message;         ///< when not: why (queue full, shutting down)
};

/// What Cancel did.
enum class CancelOutcome {
  kNotFound,         ///< no such job
  kAlreadyFinished,  ///< done / failed / cancelled: nothing to cancel
  kCancelled,        ///< was queued, or was running and stopped within the wait
  kCancelling,       ///< running; the flag is raised, the solver has not stopped yet
};

struct ServiceHealth {
  int workers = 0;
  int queued = 0;
  int running = 0;
  int done = 0;
  int failed = 0;
  int cancelled = 0;
  int max_queued = 0;
  double uptime_seconds = 0.0;
  nlohmann::json ToJson() const;
};

class JobService {
 public:
  /// Validates the options (std::invalid_argument naming the option), locks jobs_dir (flock on
  /// JOBS_DIR/.lock; std::runtime_error when another service holds it), rescans it as
  /// described above and starts the workers.
  explicit JobService(JobServiceOptions options);
  /// Shutdown(), then joins the workers.
  ~JobService();
  JobService(const JobService&) = delete;
  JobService& operator=(const JobService&) = delete;

  /// Parses and validates the job (std::invalid_argument with the CLI's messages, `source`
  /// naming it, e.g. "request body"; also when it exceeds options().limits), persists it and
  /// queues it. Not accepted when the queue is full or the service is stopping.
  /// std::runtime_error when the job cannot be written.
  SubmitOutcome Submit(const std::string& body, JobFormat format,
                       const std::string& source = "request body");

  std::optional<JobRecord> Get(const std::string& id) const;
  /// All jobs, in submission order.
  std::vector<JobRecord> List() const;
  /// Cancels a queued job at once; raises the running job's cancel flag and waits up to
  /// `wait_seconds` for it to stop (less when the service begins shutting down).
  CancelOutcome Cancel(const std::string& id, double wait_seconds = 5.0);
  /// Path of an artefact of a job, when `name` is in the whitelist and the file exists.
  std::optional<std::string> ArtefactPath(const std::string& id, const std::string& name) const;

  ServiceHealth Health() const;
  /// Blocks until no job is queued or running (true) or `timeout_seconds` passed (false).
  bool WaitIdle(double timeout_seconds) const;
  /// Stops taking jobs and raises the cancel flag of every running job; returns at once.
  /// Idempotent.
  void BeginShutdown();
  /// BeginShutdown(), then waits for the workers. Interrupted jobs are left `queued` on disk
  /// (they run again after a restart, without counting the attempt). Returns true when every
  /// worker stopped within `grace_seconds`. Otherwise the jobs still running are checkpointed
  /// (state.json says `queued`, as if they had stopped; nothing they do later is recorded) and
  /// false is returned: the workers are still running, so the caller must end the process
  /// (std::_Exit) instead of destroying the service.
  bool Shutdown(double grace_seconds);
  /// Shutdown without a time bound (joins the workers). Idempotent.
  void Shutdown();

  const JobServiceOptions& options() const { return options_; }

 private:
  struct Entry;

  void Rescan();
  void WorkerLoop();
  void WatchdogLoop();
  void Execute(const std::string& id);
  void Log(const std::string& line) const;
  /// Persists entry's state.json; caller holds mutex_.
  void WriteStateLocked(const Entry& entry);
  JobRecord SnapshotLocked(const Entry& entry) const;
  std::string JobDir(const std::string& id) const;

  JobServiceOptions options_;
  double started_at_ = 0.0;
  mutable std::mutex mutex_;
  mutable std::condition_variable work_cv_;   ///< a job was queued, or shutdown
  mutable std::condition_variable state_cv_;  ///< a job changed status, or a worker ended
  std::condition_variable watchdog_cv_;       ///< shutdown, for the time-limit watchdog
  std::map<std::string, std::shared_ptr<Entry>> jobs_;
  std::deque<std::string> queue_;
  std::set<std::string> reserved_ids_;  ///< ids of submissions being written
  bool shutting_down_ = false;
  bool abandoned_ = false;  ///< Shutdown(grace) gave up waiting: workers record nothing more
  int workers_running_ = 0;
  std::vector<std::thread> workers_;
  std::thread watchdog_;
  int lock_fd_ = -1;  ///< holds the flock on JOBS_DIR/.lock
};

}  // namespace gyrosyn::synthesis
