#include "gyrosyn/cluster/slurm.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace gyrosyn::cluster {
namespace {

[[noreturn]] void Fail(const std::string& where, const std::string& rule) {
  throw std::invalid_argument(where + ": " + rule);
}

struct Reserved {
  const char* key;
  const char* instead;
};
// Options the scripts set themselves; a second value would silently break the task numbering,
// the dependency or the log and result paths.
const Reserved kReserved[] = {
    {"array", "the array is one task per shard or job; re-run tasks with sbatch --array=LIST"},
    {"dependency", "the merge job depends on the array (afterany) by itself"},
    {"cpus-per-task", "use --jobs N"},
    {"output", "the logs go to the Slurm folder's logs/"},
    {"error", "the logs go to the Slurm folder's logs/"},
    {"chdir", "the scripts run in the folder gyrosyn was started in"},
    {"parsable", "gyrosyn reads the job ids itself"},
    {"wrap", "the scripts are written by gyrosyn"},
};

bool IsWordChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-';
}

/// "{task}" → "$task", "{cpus}" → "${SLURM_CPUS_PER_TASK:-N}"; the rest single-quoted.
std::string Expand(const std::string& text, int cpus) {
  std::string out, literal;
  auto flush = [&]() {
    if (!literal.empty()) out += ShellQuote(literal);
    literal.clear();
  };
  for (size_t i = 0; i < text.size();) {
    if (text.compare(i, 6, "{task}") == 0) {
      flush();
      out += "\"$task\"";
      i += 6;
    } else if (text.compare(i, 6, "{cpus}") == 0) {
      flush();
      out += "\"${SLURM_CPUS_PER_TASK:-" + std::to_string(cpus) + "}\"";
      i += 6;
    } else {
      literal += text[i++];
    }
  }
  flush();
  return out.empty() ? "''" : out;
}

/// Paths in #SBATCH lines: sbatch splits those lines at blanks and reads % as a file pattern.
void CheckDirectivePath(const std::string& path, const char* what) {
  if (path.empty()) return;
  if (path.find_first_of(" \t\n\r\"'") != std::string::npos) {
    Fail(what, "the Slurm scripts need a path without blanks or quotes, got '" + path + "'");
  }
}

}  // namespace

std::string SbatchOption::Line() const {
  return "#SBATCH --" + key + (has_value ? "=" + value : "");
}

SbatchOption ParseSbatchOption(const std::string& text, const std::string& where) {
  std::string s = text;
  if (s.compare(0, 2, "--") == 0) s = s.substr(2);
  const size_t eq = s.find('=');
  SbatchOption opt;
  opt.key = s.substr(0, eq);
  opt.has_value = eq != std::string::npos;
  if (opt.has_value) opt.value = s.substr(eq + 1);
  const std::string rule =
      "must be KEY=VALUE or KEY with KEY a long sbatch option (e.g. partition=short, time=1:00:00, "
      "mem=4G, hold)";
  const bool key_ok = opt.key.size() >= 2 && std::isalpha(static_cast<unsigned char>(opt.key[0])) &&
                      std::all_of(opt.key.begin(), opt.key.end(), IsWordChar);
  if (!key_ok) Fail(where, rule + ", got '" + text + "'");
  if (opt.value.find_first_of("\n\r") != std::string::npos) {
    Fail(where, "the value must be on one line, got '" + text + "'");
  }
  for (const Reserved& r : kReserved) {
    if (opt.key == r.key) {
      Fail(where,
           "--" + opt.key + " is set by gyrosyn's scripts (" + r.instead + "), got '" + text + "'");
    }
  }
  return opt;
}

std::string ShellQuote(const std::string& text) {
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return IsWordChar(c) || c == '_' || c == '.' || c == '/' || c == ',' || c == ':' || c == '+' ||
           c == '@';
  });
  if (plain) return text;
  std::string out = "'";
  for (char c : text) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

std::string ShellWord(const std::string& text, int cpus_per_task) {
  return Expand(text, cpus_per_task);
}

std::string SlurmScript::Text() const {
  CheckDirectivePath(log, "the Slurm log path");
  CheckDirectivePath(workdir, "the working folder");
  std::string s = "#!/bin/bash\n";
  for (const auto& line : comment) s += line.empty() ? "#\n" : "# " + line + "\n";
  const bool own_name = std::none_of(options.begin(), options.end(),
                                     [](const SbatchOption& o) { return o.key == "job-name"; });
  if (own_name && !job_name.empty()) s += "#SBATCH --job-name=" + job_name + "\n";
  if (array_size > 0) s += "#SBATCH --array=1-" + std::to_string(array_size) + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(std::max(1, cpus_per_task)) + "\n";
  if (!log.empty()) s += "#SBATCH --output=" + log + "\n";
  if (!workdir.empty()) s += "#SBATCH --chdir=" + workdir + "\n";
  for (const auto& o : options) s += o.Line() + "\n";
  s += "set -u\n";
  if (array_size > 0) {
    s += "task=\"${SLURM_ARRAY_TASK_ID:?run this script as a Slurm array task (sbatch), or set "
         "SLURM_ARRAY_TASK_ID}\"\n";
  }
  if (!remove_first.empty()) {
    s += "rm -f --";
    for (const auto& w : remove_first) s += " " + Expand(w, cpus_per_task);
    s += "\n";
  }
  for (size_t i = 0; i < command.size(); ++i) {
    const bool flag = command[i].compare(0, 2, "--") == 0;
    s += (i == 0 ? "" : flag ? " \\\n  " : " ") + Expand(command[i], cpus_per_task);
  }
  s += "\ncode=$?\n";
  if (!status_file.empty()) s += "echo \"$code\" > " + Expand(status_file, cpus_per_task) + "\n";
  s += "exit \"$code\"\n";
  return s;
}

std::string SubmitSbatch(const std::string& script, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back(script);
  std::string shown;
  for (const auto& a : argv) shown += (shown.empty() ? "" : " ") + ShellQuote(a);

  int out_pipe[2], err_pipe[2], exec_pipe[2];
  if (::pipe(out_pipe) != 0 || ::pipe(err_pipe) != 0 || ::pipe2(exec_pipe, O_CLOEXEC) != 0) {
    throw std::runtime_error(shown + ": cannot create pipes: " + std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(shown + ": cannot fork: " + std::strerror(errno));
  if (pid == 0) {
    ::dup2(out_pipe[1], STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    ::close(out_pipe[0]);
    ::close(err_pipe[0]);
    ::close(exec_pipe[0]);
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    ::execvp(cargv[0], cargv.data());
    const int e = errno;
    (void)!::write(exec_pipe[1], &e, sizeof e);
    ::_exit(127);
  }
  ::close(out_pipe[1]);
  ::close(err_pipe[1]);
  ::close(exec_pipe[1]);
  std::string out, err;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open = 2;
  while (open > 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[4096];
      const ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        (k == 0 ? out : err).append(buf, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        ::close(fds[k].fd);
        fds[k].fd = -1;
        --open;
      }
    }
  }
  for (const pollfd& f : fds) {
    if (f.fd >= 0) ::close(f.fd);
  }
  int exec_errno = 0;
  const bool exec_failed =
      ::read(exec_pipe[0], &exec_errno, sizeof exec_errno) == sizeof exec_errno;
  ::close(exec_pipe[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (exec_failed) {
    throw std::runtime_error(shown + ": cannot run sbatch (" + std::strerror(exec_errno) +
                             "): Slurm's client commands must be on PATH");
  }
  auto trim = [](std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    return s;
  };
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    const std::string code =
        WIFEXITED(status) ? "exit " + std::to_string(WEXITSTATUS(status)) : "killed";
    throw std::runtime_error(shown + " failed (" + code +
                             "): " + (trim(err).empty() ? trim(out) : trim(err)));
  }
  std::string id = trim(out);
  id = id.substr(0, id.find(';'));
  if (id.empty() ||
      !std::all_of(id.begin(), id.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    throw std::runtime_error(shown + ": expected a job id on stdout, got '" + trim(out) + "'" +
                             (trim(err).empty() ? "" : " (" + trim(err) + ")"));
  }
  return id;
}

std::string SubmitCommandLine(const std::string& array_script, const std::string& after_script,
                              const std::string& array_list) {
  return "id=$(sbatch --parsable " + (array_list.empty() ? "" : "--array=" + array_list + " ") +
         ShellQuote(array_script) + ") && sbatch --dependency=afterany:${id%%;*} " +
         ShellQuote(after_script);
}

std::string ArrayList(std::vector<int> tasks) {
  std::sort(tasks.begin(), tasks.end());
  tasks.erase(std::unique(tasks.begin(), tasks.end()), tasks.end());
  std::string out;
  for (size_t i = 0; i < tasks.size();) {
    size_t j = i;
    while (j + 1 < tasks.size() && tasks[j + 1] == tasks[j] + 1) ++j;
    out += (out.empty() ? "" : ",") + std::to_string(tasks[i]);
    if (j > i) out += "-" + std::to_string(tasks[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace gyrosyn::cluster
