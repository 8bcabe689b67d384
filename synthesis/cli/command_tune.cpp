// gyrosyn tune: NLopt weight tuning (docs/tuning.md) → DIR/tune.json,
// DIR/tuned.toml (a job `gyrosyn synth --job` accepts) and DIR/tune_history.png.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include "command.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/jobs/job.h"
#include "gyrosyn/synthesis/number_text.h"
#include "gyrosyn/tuning/tuning.h"
#include "job_flags.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

std::string Fmt(const char* format, double x) { return FormatNumber(format, x); }

std::string Value(double x) { return std::isfinite(x) ? Fmt("%.6g", x) : std::string("—"); }

// Objective history: NLopt's value per evaluation and the best feasible objective so far.
std::string HistoryPlotScript(const TuningResult& r) {
  std::ostringstream s;
  s << "$data << EOD\n";
  double best = NAN;
  for (const auto& e : r.history) {
    if (e.feasible && !(best <= e.objective)) best = e.objective;
    s << (e.index + 1) << " " << (std::isfinite(e.objective) ? Fmt("%.17g", e.objective) : "NaN")
      << " " << (std::isfinite(best) ? Fmt("%.17g", best) : "NaN") << " " << (e.feasible ? 1 : 0)
      << "\n";
  }
  s << "EOD\n"
    << "set title 'gyrosyn tune (" << ToString(r.algorithm) << ", objective "
    << ToString(r.objective) << ")'\n"
    << "set xrange [0:" << r.history.size() + 1 << "]\n"
    << "set xlabel 'evaluation'\nset ylabel '"
    << (r.objective == TuningObjective::kGamma ? "gamma / lower bound" : "peak response (m)")
    << "'\nset logscale y\nset format y '%.2e'\nset grid\nset datafile missing 'NaN'\n"
    << "plot $data using 1:($4 > 0 ? $2 : 1/0) with points pt 7 title 'feasible', \\\n"
    << "     $data using 1:($4 > 0 ? 1/0 : $2) with points pt 6 title 'infeasible', \\\n"
    << "     $data using 1:3 with steps lw 2 title 'best feasible'\n";
  return s.str();
}

class TuneCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    flags_.AddJobFile(sub).AddKeys(
        sub, {"rotor", "tuning.algorithm", "tuning.max_evals", "tuning.objective",
              "tuning.stability_margin", "tuning.current_limit", "tuning.max_sensitivity",
              "tuning.response_points", "reduction.modes_per_plane", "synthesis.grid_points",
              "synthesis.solver"});
    sub.add_flag("--no-warm-start", no_warm_start_,
                 "Solve every evaluation cold (default: warm-start from the previous one)");
    sub.add_option("--threads", threads_, "Threads for the response speeds (0 = all cores)")
        ->check(CLI::Range(0, 1024));
    sub.add_option("--out", out_, "Output folder for tune.json, tuned.toml, tune_history.png")
        ->capture_default_str();
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2) ---
    const JobSpec job = flags_.Load();
    const std::vector<TunedWeight> tuned = TunedWeights(job);  // validates the bounds

    std::cout << "gyrosyn tune: " << ToString(job.tuning.algorithm) << ", objective "
              << ToString(job.tuning.objective) << ", at most " << job.tuning.max_evals
              << " evaluations; tuning";
    for (const auto& t : tuned) {
      std::cout << " " << t.name << " ∈ [" << Fmt("%g", t.lower) << ", " << Fmt("%g", t.upper)
                << "] (start " << Fmt("%g", t.start) << ")";
    }
    std::cout << "\n";

    // --- computation ---
    TuningOptions options;
    options.threads = threads_;
    options.warm_start = !no_warm_start_;
    const int max_evals = job.tuning.max_evals;
    options.on_evaluation = [max_evals](const TuningEvaluation& e, const TuningEvaluation* best) {
      std::cerr << "  eval " << (e.index + 1) << "/" << max_evals << ": "
                << (e.ok ? "objective " + Value(e.objective) : "failed (" + e.message + ")")
                << (e.ok ? ", max Re " + Value(e.max_real) + " 1/s, peak current " +
                               Value(e.peak_current) + " A"
                         : std::string())
                << ", " << (e.feasible ? "feasible" : "infeasible") << "; best "
                << (best ? Value(best->objective) : std::string("none yet")) << " ("
                << Fmt("%.2f", e.seconds) << " s)\n";
    };
    const TuningResult result = TuneWeights(job, options);

    // --- output (atomic) ---
    EnsureDirectory(out_);
    WriteJsonAtomic(out_ + "/tune.json", result.ToJson());
    std::string why;
    if (!RenderGnuplotPng(out_ + "/tune_history.png", HistoryPlotScript(result), &why)) {
      std::cerr << "gyrosyn tune: warning: no tune_history.png: " << why << "\n";
    }
    const std::string tuned_path = out_ + "/tuned.toml";
    std::cout << "  " << result.history.size() << " evaluations (" << result.cache_hits
              << " cache hits), NLopt: " << result.stop_reason << ", "
              << Fmt("%.1f", result.seconds) << " s\n";
    if (!result.found_feasible()) {
      std::error_code ec;
      std::filesystem::remove(tuned_path, ec);  // no stale tuned job next to a failed run
      std::cerr << "gyrosyn tune: failed: no feasible weights found in " << result.history.size()
                << " evaluations (stability margin " << Fmt("%g", result.stability_margin)
                << " 1/s, current limit " << Fmt("%g", result.current_limit) << " A); wrote "
                << out_ << "/tune.json, no tuned.toml\n";
      return kExitFailed;
    }
    JobSpec tuned_job = result.tuned_job;
    if (!tuned_job.rotor.empty()) {
      tuned_job.rotor = std::filesystem::absolute(tuned_job.rotor).lexically_normal().string();
    }
    WriteFileAtomic(tuned_path, "# written by gyrosyn tune (" + ToString(result.algorithm) +
                                    ", objective " + ToString(result.objective) + ")\n" +
                                    tuned_job.ToToml());
    const TuningEvaluation& start = result.start();
    const TuningEvaluation& best = result.history[result.best];
    std::cout << "  start objective " << Value(start.objective)
              << (start.feasible ? "" : " (infeasible)") << ", best " << Value(best.objective)
              << " at evaluation " << (best.index + 1) << ": γ = " << Fmt("%.10g", best.gamma)
              << "\n  best weights: displacement_ref " << Fmt("%.6g", best.weights.displacement_ref)
              << ", velocity_ref " << Fmt("%.6g", best.weights.velocity_ref) << ", current_ref "
              << Fmt("%.6g", best.weights.current_ref) << ", sensor_noise "
              << Fmt("%.6g", best.weights.sensor_noise) << "\n";
    if (result.has_confirmation) {
      std::cout << "  confirmation (cold re-run): γ = " << Fmt("%.10g", result.confirmation.gamma)
                << ", objective " << Value(result.confirmation.objective)
                << (result.confirmation.feasible ? "" : " (INFEASIBLE when re-run cold)") << "\n";
    }
    std::cout << "  wrote " << out_ << "/tune.json, " << tuned_path << "\n";
    return kExitOk;
  }

 private:
  JobFlags flags_;
  std::string out_ = ".";
  int threads_ = 0;
  bool no_warm_start_ = false;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("tune",
                         "NLopt weight tuning → DIR/tune.json, DIR/tuned.toml (docs/tuning.md)",
                         TuneCommand);

}  // namespace gyrosyn::cli
