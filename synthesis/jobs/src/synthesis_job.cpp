#include "gyrosyn/jobs/synthesis_job.h"

#include <algorithm>
#include <filesystem>

#include "gyrosyn/formats/deployment_files.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/formats/output.h"
#include "gyrosyn/formats/verification_files.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/solvers/sdpa_format.h"

namespace gyrosyn::synthesis {

SynthesisJobOutcome RunSynthesisJob(const JobSpec& job, const SynthesisJobOptions& options) {
  SynthesisJobOutcome out = RunSynthesisJob(job, model::LoadRotorSpecOrDefault(job.rotor), options);
  if (out.ok() && !job.rotor.empty()) {
    out.table.rotor_path = std::filesystem::absolute(job.rotor).lexically_normal().string();
  }
  return out;
}

SynthesisJobOutcome RunSynthesisJob(const JobSpec& job, const model::RotorSpec& spec,
                                    const SynthesisJobOptions& options) {
  const model::RotorModel rotor = model::AssembleRotor(spec);
  // r and the LQ speed against the rotor here, where the keys' origins (file and line) are known.
  CheckJobForRotor(job, rotor);
  DesignRunOptions run = options;
  if (!options.export_sdpa.empty()) {
    const std::string path = options.export_sdpa;
    auto log = options.log;
    run.on_lmi = [path, log](const GainScheduledLmi& lmi) {
      WriteFileAtomic(path, solvers::WriteSdpaString(lmi.sdp));
      if (log) {
        log("wrote " + path + " (" + std::to_string(lmi.sdp.num_vars()) + " variables, " +
            std::to_string(lmi.sdp.num_blocks()) + " blocks)");
      }
    };
  }
  DesignSettings design = job.design;
  if (job.origins.count("synthesis.lq_speed") == 0) {
    design.synthesis.lq_speed = std::min(design.synthesis.lq_speed, rotor.spec.max_speed);
  }
  return DesignController(rotor, design, run);
}

std::vector<std::string> WriteSynthesisJobFiles(const SynthesisJobOutcome& outcome,
                                                const std::string& dir) {
  std::vector<std::string> warnings;
  EnsureDirectory(dir);
  RemoveStaleTemporaries(dir);
  FileSet set;  // gains.{json,mat,csv,h} and the plot appear together or not at all
  // The plots carry their data inline, so both gnuplots start first and render side by side
  // while the gain files are written.
  PlotBatch plots;
  std::string plot_error;
  if (!PlotVerification(outcome.verification, outcome.table.speeds, dir + "/verification.png",
                        &plot_error)) {
    warnings.push_back("verification.png: " + plot_error);
  }
  if (outcome.table.iso_gs.checked &&
      !PlotIsoMargins(outcome.table, outcome.full, dir + "/iso14839.png", &plot_error)) {
    warnings.push_back("iso14839.png: " + plot_error);
  }
  WriteGainFiles(outcome.table, dir);
  for (const auto& [png, error] : plots.Finish()) {
    warnings.push_back(std::filesystem::path(png).filename().string() + ": " + error);
  }
  set.Commit();
  return warnings;
}

}  // namespace gyrosyn::synthesis
