// gyrosyn synth: gain-scheduled LQ synthesis (SPEC §5, §6, §8) → DIR/gains.{json,mat,csv,h}.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "command.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdpa_format.h"
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/synthesis/job.h"
#include "gyrosyn/synthesis/lq.h"
#include "gyrosyn/synthesis/output.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::cli {
namespace {

using namespace gyrosyn::synthesis;

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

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
    solver_opt_ = sub.add_option("--solver", solver_, "ipopt|newton|csdp|sdpa|dsdp|fast");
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

    const model::RotorSpec spec = model::LoadRotorSpecOrDefault(job.rotor);
    const model::RotorModel rotor = model::AssembleRotor(spec);
    CheckModesPerPlane(job.modes_per_plane, rotor.dofs_per_plane,
                       job.Origin("reduction.modes_per_plane"));
    const model::LpvPlant plant = model::ReduceRotor(rotor, job.method, job.modes_per_plane);
    const SynthesisOptions opts = job.ToSynthesisOptions();
    opts.Validate();

    std::cout << "gyrosyn synth: rotor " << spec.name << " (" << spec.source << "), "
              << plant.method << " r = " << plant.modes_per_plane << " (" << plant.states()
              << " states), grid " << opts.grid_points << ", rate " << opts.rate << " rad/s², "
              << ToString(opts.lyapunov) << " Lyapunov, γ " << ToString(opts.gamma_mode)
              << ", solver " << opts.solver << "\n";

    if (!export_sdpa_.empty()) {
      const GainScheduledLmi lmi = BuildGainScheduledLmi(plant, opts);
      WriteFileAtomic(export_sdpa_, solvers::WriteSdpaString(lmi.sdp));
      std::cout << "  wrote " << export_sdpa_ << " (" << lmi.sdp.num_vars() << " variables, "
                << lmi.sdp.num_blocks() << " blocks)\n";
    }

    // --- synthesis (failure → exit 1, nothing written) ---
    SynthesisResult result;
    SynthesisOptions used = opts;
    std::string certify_message = "off";
    if (job.certify) {
      CertifiedSynthesis cert = SynthesiseCertified(plant, opts, certify_rounds_);
      result = std::move(cert.result);
      used = cert.options;
      certify_message = cert.message;
      std::cout << "  certify: " << cert.message << " (" << cert.rounds + 1 << " solves, "
                << cert.total_iterations << " iterations, " << Fmt("%.3f", cert.total_seconds)
                << " s in total)\n";
    } else {
      result = SynthesiseGainScheduled(plant, opts);
    }
    if (!result.ok) {
      std::cerr << "gyrosyn synth: failed: solver " << result.solver.backend << " status "
                << solvers::ToString(result.solver.status)
                << (result.solver.backend_status.empty()
                        ? ""
                        : " (" + result.solver.backend_status + ")")
                << ": " << result.message << "\n  no gains files written.\n";
      return kExitFailed;
    }

    const Eigen::MatrixXd bw = DisturbanceInput(plant, opts.gamma_mode);
    const LqrLowerBound bound = PointwiseLqrBound(plant, opts.weights, bw, result.speeds);
    if (!bound.ok) return Fail("lower bound: " + bound.message);
    const ObserverSchedule observers = DesignObserverSchedule(plant, opts.weights, result.speeds);
    if (!observers.ok) return Fail("observer: " + observers.message);
    const ConventionalLq lq = DesignConventionalLq(plant, opts.weights);
    if (!lq.ok) return Fail(lq.message);

    GainTable table;
    table.speeds = result.speeds;
    table.K = result.K;
    table.L = observers.L;
    table.grid = result.speeds;
    table.gamma = result.gamma;
    table.gamma_lower_bound = bound.gamma_lower_bound;
    table.options = used;
    table.plant = plant;
    table.rotor_path = job.rotor.empty()
                           ? std::string()
                           : std::filesystem::absolute(job.rotor).lexically_normal().string();
    table.rotor_name = spec.name;
    table.solution = result.solution;
    table.solver.name = result.solver.backend;
    table.solver.status = solvers::ToString(result.solver.status);
    table.solver.seconds = result.solver.seconds;
    table.solver.iterations = result.solver.iterations;
    table.solver.duality_gap = result.solver.duality_gap;
    table.lq.p = lq.p;
    table.lq.K = lq.K;
    table.lq.L = lq.L;
    if (output_grid_ > 0) {
      std::string why;
      if (!RefineOutputGrid(output_grid_, &table, &why)) return Fail("output grid: " + why);
    }

    // --- verification (always) ---
    const model::LpvPlant full = model::FullModel(rotor);
    const VerificationReport rep = VerifyGainTable(table, &full);
    table.verification = rep.Summary();
    table.verification.certify = certify_message;
    table.lq.full_max_real = rep.lq_full_max_real;
    table.lq.full_stable = rep.lq_full_stable;

    std::cout << "  γ = " << Fmt("%.10g", result.gamma) << ", pointwise-LQR lower bound "
              << Fmt("%.10g", bound.gamma_lower_bound) << " (at p = " << bound.p_at_max
              << " rad/s), gap "
              << Fmt("%.3f", 100.0 * RelativeGap(result.gamma, bound.gamma_lower_bound)) << " %\n"
              << "  solver " << result.solver.backend << ": "
              << solvers::ToString(result.solver.status) << ", "
              << Fmt("%.3f", result.solver.seconds) << " s, " << result.solver.iterations
              << " iterations, gap " << Fmt("%.3g", result.solver.duality_gap) << "\n"
              << rep.Report();

    WriteGainFiles(table, out_);
    std::cout << "  wrote " << out_ << "/gains.{json,mat,csv,h}\n";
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
