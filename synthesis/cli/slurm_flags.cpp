#include "slurm_flags.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "gyrosyn/formats/output.h"

namespace gyrosyn::cli {

namespace fs = std::filesystem;

SlurmFlags& SlurmFlags::Add(CLI::App& sub, const std::string& what) {
  sub.add_flag("--slurm", slurm_,
               "Run as a Slurm array (" + what +
                   ") and a merge job after it: write the sbatch scripts and submit them");
  sub.add_option("--slurm-option", options_,
                 "Extra #SBATCH line for both scripts, KEY=VALUE or KEY (e.g. partition=short, "
                 "time=2:00:00, mem=4G, account=me); repeatable")
      ->take_all()
      ->expected(1)
      ->allow_extra_args(false);
  sub.add_flag("--dry-run", dry_run_, "With --slurm: write the scripts, submit nothing");
  return *this;
}

void SlurmFlags::Check() const {
  if (!slurm_ && dry_run_) {
    throw std::invalid_argument("command line: --dry-run: only with --slurm");
  }
  if (!slurm_ && !options_.empty()) {
    throw std::invalid_argument("command line: --slurm-option: only with --slurm");
  }
  (void)Options();
}

std::vector<cluster::SbatchOption> SlurmFlags::Options() const {
  std::vector<cluster::SbatchOption> out;
  for (const auto& text : options_) {
    out.push_back(cluster::ParseSbatchOption(text, "command line: --slurm-option"));
  }
  return out;
}

namespace {

void WriteScript(const std::string& path, const std::string& text) {
  synthesis::WriteFileAtomic(path, text);
  ::chmod(path.c_str(), 0755);
}

}  // namespace

int WriteAndSubmit(const SlurmRun& run, bool dry_run, const std::function<void()>& prepare) {
  const std::string prefix = "gyrosyn " + run.command + ": ";
  const std::string array_text = run.array.Text(), merge_text = run.merge.Text();
  prepare();
  WriteScript(run.array_path, array_text);
  WriteScript(run.merge_path, merge_text);
  std::cout << prefix << "wrote " << run.array_path << " (array of " << run.array.array_size << " "
            << run.tasks_what << ", " << run.array.cpus_per_task << " CPU"
            << (run.array.cpus_per_task == 1 ? "" : "s") << " each) and " << run.merge_path
            << " (the merge)\n";
  if (dry_run) {
    std::cout << prefix << "dry run: nothing submitted; submit both with\n  "
              << cluster::SubmitCommandLine(run.array_path, run.merge_path) << "\n";
    for (const auto& line : run.results) std::cout << prefix << line << "\n";
    return 0;
  }
  std::string array_id, merge_id;
  try {
    array_id = cluster::SubmitSbatch(run.array_path);
  } catch (const std::exception& e) {
    std::cerr << prefix << "failed: " << e.what() << "\n  nothing submitted; the scripts are "
              << "written (submit them by hand with\n  "
              << cluster::SubmitCommandLine(run.array_path, run.merge_path) << ")\n";
    return 1;
  }
  try {
    merge_id = cluster::SubmitSbatch(run.merge_path, {"--dependency=afterany:" + array_id});
  } catch (const std::exception& e) {
    std::cerr << prefix << "failed: the array job " << array_id
              << " is submitted, but the merge job is not: " << e.what()
              << "\n  submit it by hand with\n  sbatch --dependency=afterany:" << array_id << " "
              << cluster::ShellQuote(run.merge_path) << "\n";
    return 1;
  }
  std::cout << prefix << "submitted array job " << array_id << " (tasks 1-" << run.array.array_size
            << ") and merge job " << merge_id << " (runs when every task has ended)\n";
  for (const auto& line : run.results) std::cout << prefix << line << "\n";
  std::cout << prefix << "watch with: squeue -j " << array_id << "," << merge_id
            << "   (after the end, with accounting: sacct -j " << array_id << "," << merge_id
            << ")\n"
            << prefix << "logs: " << run.logs << "\n";
  return 0;
}

std::string SelfExecutable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find this executable's path (/proc/self/exe)");
  return self.string();
}

std::string AbsolutePath(const std::string& path) {
  return fs::absolute(path).lexically_normal().string();
}

std::string CurrentFolder() { return fs::current_path().string(); }

}  // namespace gyrosyn::cli
