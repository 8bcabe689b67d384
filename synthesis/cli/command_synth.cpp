// gyrosyn synth: gain-scheduled LQ synthesis (docs/synthesis.md, docs/cli.md) →
// DIR/gains.{json,mat,csv,h}. With --modes-per-plane auto the order search runs first; when no
// order is accepted it exits 1 with the search's table.
#include <iostream>
#include <stdexcept>
#include <string>

#include "command.h"
#include "gyrosyn/jobs/synthesis_job.h"
#include "job_flags.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

class SynthCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    flags_.AddJobFile(sub).AddKeys(
        sub,
        {"rotor", "reduction.modes_per_plane", "reduction.cutoff", "reduction.stability_margin",
         "reduction.method", "synthesis.grid_points", "synthesis.rate", "synthesis.lyapunov",
         "synthesis.gamma_mode", "synthesis.solver", "synthesis.lq_speed", "synthesis.certify",
         "synthesis.sample_time", "synthesis.threads", "verification.perturb_ki",
         "verification.perturb_kx", "verification.model_modes", "verification.full_poles"});
    sub.add_option("--export-sdpa", export_sdpa_, "Also write the LMIs as SDPA sparse (.dat-s)");
    sub.add_option("--certify-rounds", certify_rounds_, "Refinement rounds for --certify")
        ->check(CLI::Range(1, 50));
    sub.add_option("--output-grid", output_grid_,
                   "Write the table on N equally spaced speeds (K = Y X⁻¹, L re-designed)")
        ->check(CLI::Range(2, 100001));
    sub.add_flag("--require-stable", require_stable_,
                 "Exit 1 (after writing) when the full-model closed loop is unstable");
    AddOutputDir(sub, &out_, "gains.{json,mat,csv,h} and verification.png");
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2) ---
    const JobSpec job = flags_.Load();

    SynthesisJobOptions options;
    options.certify_rounds = certify_rounds_;
    options.output_grid = output_grid_;
    options.export_sdpa = export_sdpa_;
    // Flushed: a long run piped to a file or a batch log shows where it is.
    options.log = [](const std::string& line) {
      std::cout << "gyrosyn synth: " << line << "\n" << std::flush;
    };
    const SynthesisJobOutcome outcome = RunSynthesisJob(job, options);
    if (!outcome.ok()) return Fail(outcome.status.message());
    std::cout << outcome.Summary();

    for (const std::string& warning : WriteSynthesisJobFiles(outcome, out_)) {
      std::cerr << "gyrosyn synth: warning: " << warning << "\n";
    }
    std::cout << "  wrote " << out_ << "/gains.{json,mat,csv,h}, verification.png, iso14839.png\n";
    if (require_stable_ && !outcome.verification.full_stable) {
      std::cerr << "gyrosyn synth: failed: full-model closed loop unstable (--require-stable)\n";
      return kExitFailed;
    }
    return kExitOk;
  }

 private:
  static int Fail(const std::string& what) {
    std::cerr << "gyrosyn synth: failed: " << what << "\n  no gains files written.\n";
    return kExitFailed;
  }

  JobFlags flags_;
  std::string export_sdpa_;
  std::string out_ = ".";
  int certify_rounds_ = 5, output_grid_ = 0;
  bool require_stable_ = false;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("synth", "Gain-scheduled LQ synthesis → DIR/gains.{json,mat,csv,h}",
                         SynthCommand);

}  // namespace gyrosyn::cli
