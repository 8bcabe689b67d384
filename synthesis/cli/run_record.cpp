#include "run_record.h"

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <set>
#include <vector>

#include <nlohmann/json.hpp>

#include "command.h"
#include "gyrosyn/formats/output.h"

namespace gyrosyn::cli {
namespace {

namespace fs = std::filesystem;

std::string IsoTime(std::chrono::system_clock::time_point t) {
  const std::time_t s = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Shell-like quoting for the record: words with spaces or quotes in single quotes.
std::string Quote(const std::string& word) {
  if (!word.empty() && word.find_first_of(" \t\n'\"\\$`") == std::string::npos) return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string OutputFolderOf(const CLI::App& sub) {
  static const std::set<std::string> kFolderCommands = {"synth", "simulate", "reduce", "tune",
                                                        "run"};
  if (kFolderCommands.count(sub.get_name()) == 0) return "";
  const CLI::Option* out = sub.get_option_no_throw("--out");
  if (out == nullptr) return "";
  return out->as<std::string>();
}

RunRecord::RunRecord(std::string command, int argc, char** argv, std::string folder)
    : name_(std::move(command)),
      folder_(std::move(folder)),
      started_(std::chrono::system_clock::now()) {
  for (int i = 0; i < argc; ++i) {
    command_line_ += (i ? " " : "") + Quote(i == 0 ? std::string("gyrosyn") : argv[i]);
  }
}

int RunRecord::Finish(int exit_code, const std::string& message) {
  std::error_code ec;
  if (folder_.empty() || !fs::is_directory(folder_, ec)) return exit_code;
  nlohmann::json files = nlohmann::json::array(), earlier = nlohmann::json::array();
  // File times are compared with one second of slack below the start (coarse file systems).
  const auto started_file_time = fs::file_time_type::clock::now() -
                                 std::chrono::duration_cast<fs::file_time_type::duration>(
                                     std::chrono::system_clock::now() - started_) -
                                 std::chrono::seconds(1);
  std::vector<std::string> names;
  for (fs::directory_iterator it(folder_, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name == "run.json" || name.find(".tmp.") != std::string::npos) continue;
    names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (const std::string& name : names) {
    const auto t = fs::last_write_time(fs::path(folder_) / name, ec);
    (!ec && t >= started_file_time ? files : earlier).push_back(name);
  }
  const char* status = exit_code == kExitOk      ? "ok"
                       : exit_code == kExitUsage ? "bad_input"
                                                 : "failed";
  const nlohmann::json record = {{"status", status},
                                 {"exit_code", exit_code},
                                 {"message", message},
                                 {"command", command_line_},
                                 {"started", IsoTime(started_)},
                                 {"finished", IsoTime(std::chrono::system_clock::now())},
                                 {"files", files},
                                 {"earlier_files", earlier}};
  try {
    synthesis::WriteJsonAtomic((fs::path(folder_) / "run.json").string(), record);
  } catch (const std::exception& e) {
    std::cerr << "gyrosyn " << name_ << ": failed: cannot write the run record: " << e.what()
              << "\n";
    return exit_code == kExitOk ? kExitFailed : exit_code;
  }
  return exit_code;
}

}  // namespace gyrosyn::cli
