// gyrosyn synth: gain-scheduled LQ synthesis (SPEC §5, §6, §8) → DIR/gains.{json,mat,csv,h}.
#include <iostream>
#include <stdexcept>
#include <string>

#include "command.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/job.h"
#include "gyrosyn/synthesis/output.h"
#include "gyrosyn/synthesis/pipeline.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

class SynthCommand : public Command {
 public:
  void Configure(CLI::App& sub) override {
    sub.add_option("--rotor", rotor_, "Rotor TOML file (default: compiled-in MBC500 stand-in)");
    sub.add_option("--job", job_, "Job file (TOML, or JSON with the same keys; SPEC §9)");
    modes_opt_ = sub.add_option("--modes-per-plane", modes_, "Modes per plane r (1 ≤ r ≤ 2n)");
    method_opt_ = sub.add_option("--method", method_, "Plane reduction: modal|balanced|coprime");
    grid_opt_ = sub.add_option("--grid", grid_, "Synthesis grid points in [0, pmax] (≥ 2)");
    rate_opt_ = sub.add_option("--rate", rate_, "Bound ν on |dp/dt|, rad/s² (≥ 0)");
    lyapunov_opt_ = sub.add_option("--lyapunov", lyapunov_, "affine|constant|paper");
    gamma_opt_ = sub.add_option("--gamma-mode", gamma_mode_, "physical|paper");
    solver_opt_ =
        sub.add_option("--solver", solver_, "ipopt|newton|csdp|sdpa|dsdp|fast|fast-barrier");
    sub.add_option("--export-sdpa", export_sdpa_, "Also write the LMIs as SDPA sparse (.dat-s)");
    certify_opt_ = sub.add_flag("--certify", certify_,
                                "Refine the grid where the dense LMI check fails, re-solve");
    sub.add_option("--certify-rounds", certify_rounds_, "Refinement rounds for --certify")
        ->check(CLI::Range(1, 50));
    sub.add_option("--output-grid", output_grid_,
                   "Write the table on N equally spaced speeds (K = Y X⁻¹, L re-designed)")
        ->check(CLI::Range(2, 100001));
    sub.add_flag("--require-stable", require_stable_,
                 "Exit 1 (after writing) when the full-model closed loop is unstable");
    sub.add_option("--out", out_, "Output folder for gains.{json,mat,csv,h}")
        ->capture_default_str();
  }

  int Run() override {
    // --- input (std::invalid_argument → exit 2) ---
    JobSpec job = LoadJobFileOrDefault(job_);
    JobOverrides o;
    if (!rotor_.empty()) o.rotor = rotor_;
    if (modes_opt_->count()) o.modes_per_plane = modes_;
    if (method_opt_->count()) o.method = method_;
    if (grid_opt_->count()) o.grid_points = grid_;
    if (rate_opt_->count()) o.rate = rate_;
    if (lyapunov_opt_->count()) o.lyapunov = lyapunov_;
    if (gamma_opt_->count()) o.gamma_mode = gamma_mode_;
    if (solver_opt_->count()) o.solver = solver_;
    if (certify_opt_->count()) o.certify = certify_;
    ApplyOverrides(o, &job);

    SynthesisJobOptions options;
    options.certify_rounds = certify_rounds_;
    options.output_grid = output_grid_;
    options.export_sdpa = export_sdpa_;
    options.log = [](const std::string& line) { std::cout << "gyrosyn synth: " << line << "\n"; };
    const SynthesisJobOutcome outcome = RunSynthesisJob(job, options);
    if (!outcome.ok) return Fail(outcome.message);
    const GainTable& table = outcome.table;
    const VerificationReport& rep = outcome.verification;
    std::cout << outcome.Summary();

    WriteGainFiles(table, out_);
    std::cout << "  wrote " << out_ << "/gains.{json,mat,csv,h}\n";
    std::string plot_error;
    if (PlotVerification(rep, table.speeds, out_ + "/verification.png", &plot_error)) {
      std::cout << "  wrote " << out_ << "/verification.png\n";
    } else {
      std::cerr << "gyrosyn synth: warning: verification.png: " << plot_error << "\n";
    }
    if (require_stable_ && !rep.full_stable) {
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

  std::string rotor_, job_, method_, lyapunov_, gamma_mode_, solver_, export_sdpa_;
  std::string out_ = ".";
  int modes_ = 0, grid_ = 0, certify_rounds_ = 5, output_grid_ = 0;
  double rate_ = 0.0;
  bool certify_ = false, require_stable_ = false;
  CLI::Option *modes_opt_ = nullptr, *method_opt_ = nullptr, *grid_opt_ = nullptr,
              *rate_opt_ = nullptr, *lyapunov_opt_ = nullptr, *gamma_opt_ = nullptr,
              *solver_opt_ = nullptr, *certify_opt_ = nullptr;
};

}  // namespace

GYROSYN_REGISTER_COMMAND("synth", "Gain-scheduled LQ synthesis → DIR/gains.{json,mat,csv,h}",
                         SynthCommand);

}  // namespace gyrosyn::cli
