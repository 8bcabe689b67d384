// A synthesis job (`gyrosyn synth --job`, sweeps, tuning, the job service): the job's rotor file
// loaded, its design settings run through DesignController (gyrosyn/synthesis/design.h), and —
// when asked — the result files written.
//
// Bad input (job keys, rotor file, options out of range) throws std::invalid_argument naming
// file/key/rule. A failed computation is an outcome with ok = false and a message.
#pragma once

#include <string>
#include <vector>

#include "gyrosyn/jobs/job.h"
#include "gyrosyn/synthesis/design.h"

namespace gyrosyn::synthesis {

struct SynthesisJobOptions : DesignRunOptions {
  std::string export_sdpa;  ///< non-empty: also write the LMIs there (SDPA sparse, atomically)
};

using SynthesisJobOutcome = DesignOutcome;

/// Runs the job. Never writes files except `export_sdpa` (see WriteSynthesisJobFiles). The
/// table's rotor_path is the job's rotor file, absolute (empty for the compiled-in rotor).
SynthesisJobOutcome RunSynthesisJob(const JobSpec& job, const SynthesisJobOptions& options = {});
/// The same on an already parsed rotor (job.rotor is ignored; the table's rotor_path is left
/// empty for the caller to fill in), e.g. for the job service, which names its rotor copies
/// relative to the job's folder.
SynthesisJobOutcome RunSynthesisJob(const JobSpec& job, const model::RotorSpec& rotor,
                                    const SynthesisJobOptions& options);

/// The result files of a successful job in `dir`: gains.{json,mat,csv,h} (atomically; throws
/// std::runtime_error on I/O errors) and verification.png (a plot: when gnuplot fails the reason
/// is returned as a warning, the numbers are written regardless) and iso14839.png (the same).
/// Returns the warnings.
std::vector<std::string> WriteSynthesisJobFiles(const SynthesisJobOutcome& outcome,
                                                const std::string& dir);

}  // namespace gyrosyn::synthesis
