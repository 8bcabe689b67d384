// run.json: the record every command that writes an output folder leaves in it, on success and
// on failure, so that files from an earlier run are never mistaken for this run's result.
//
//   {"status": "ok" | "failed" | "bad_input", "exit_code": 0 | 1 | 2, "message": "...",
//    "command": "gyrosyn synth --out d", "started": "2026-12-17T19:30:27Z", "finished": "...",
//    "files": [written by this run], "earlier_files": [in the folder, not written by this run]}
//
// A file counts as this run's when it was modified after the run started (every writer renames
// a fresh temporary into place). A folder that does not exist when the command ends (input
// refused before anything was written) gets no record.
#pragma once

#include <chrono>
#include <string>

#include <CLI/CLI.hpp>

namespace gyrosyn::cli {

/// The --out folder of the commands that write one (synth, simulate, reduce, tune, run); empty
/// for the others.
std::string OutputFolderOf(const CLI::App& sub);

class RunRecord {
 public:
  RunRecord(std::string command, int argc, char** argv, std::string folder);
  /// Writes FOLDER/run.json (when the folder exists) and returns `exit_code`. A failure to
  /// write the record is reported on stderr and turns exit 0 into 1.
  int Finish(int exit_code, const std::string& message);

 private:
  std::string name_, command_line_, folder_;
  std::chrono::system_clock::time_point started_;
};

}  // namespace gyrosyn::cli
