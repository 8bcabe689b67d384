// Helpers shared by the benchmark programs (header only; benchmarks are never run by ctest).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace gyrosyn::bench {

/// "a,b,,c" → {"a", "b", "c"} (command-line lists such as --solvers fast,csdp).
inline std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

/// Which BLAS the binary at `path` calls, as benchmarks/peers.py says it: the libblas.so.3 or
/// libopenblas.so.0 that ldd resolves (through Debian's alternatives), e.g. "OpenBLAS (pthread
/// build, 1 thread)" or "reference BLAS (netlib)"; "OpenBLAS (linked statically)" when none is
/// linked but the binary carries OpenBLAS; "unknown" when ldd cannot tell.
inline std::string BlasOf(const std::string& path) {
  const std::string command = "ldd '" + path + "' 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return "unknown";
  std::string listing;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe.get()) != nullptr) listing += buf;
  std::string resolved;
  std::istringstream lines(listing);
  std::string line;
  while (std::getline(lines, line)) {
    for (const char* key : {"libopenblas.so.0", "libblas.so.3"}) {
      const size_t at = line.find(key);
      const size_t arrow = line.find("=> ");
      if (at == std::string::npos || arrow == std::string::npos) continue;
      std::string target = line.substr(arrow + 3);
      target = target.substr(0, target.find(' '));
      char* real = realpath(target.c_str(), nullptr);
      if (real != nullptr) {
        resolved = real;  // libblas.so.3 (listed after libopenblas, if both) wins, as in peers.py
        std::free(real);
      }
    }
  }
  if (resolved.empty()) {
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return bytes.find("OpenBLAS") != std::string::npos ? "OpenBLAS (linked statically)"
                                                       : "none found";
  }
  if (resolved.find("openblas") != std::string::npos) {
    const char* variant = resolved.find("pthread") != std::string::npos  ? "pthread build, "
                          : resolved.find("serial") != std::string::npos ? "serial build, "
                          : resolved.find("openmp") != std::string::npos ? "OpenMP build, "
                                                                         : "";
    return std::string("OpenBLAS (") + variant + "1 thread)";
  }
  if (resolved.find("/blas/") != std::string::npos) return "reference BLAS (netlib)";
  if (resolved.find("atlas") != std::string::npos) return "ATLAS";
  if (resolved.find("mkl") != std::string::npos) return "MKL";
  return resolved.substr(resolved.find_last_of('/') + 1);
}

/// Full path of `program` on PATH, or "" (the external solvers' binaries, for BlasOf).
inline std::string FindOnPath(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? "." : dir) + "/" + program;
    if (std::ifstream(candidate).good()) return candidate;
  }
  return "";
}

/// "BLAS: gyrosyn (ipopt, newton, fast) OpenBLAS (…); csdp …; sdpa …; dsdp …" for the table
/// headers: what each solver of the run calls.
inline std::string BlasLine() {
  // Resolved here: in ldd's own process /proc/self/exe would be ldd.
  char* self = realpath("/proc/self/exe", nullptr);
  const std::string exe = self != nullptr ? self : "/proc/self/exe";
  std::free(self);
  std::string line = "BLAS each solver calls: gyrosyn's own backends (this process) " + BlasOf(exe);
  for (const auto& [name, binary] : std::vector<std::pair<std::string, std::string>>{
           {"csdp", "csdp"}, {"sdpa", "sdpa"}, {"dsdp", "dsdp5"}}) {
    const std::string where = FindOnPath(binary);
    line += "; " + name + " " + (where.empty() ? std::string("not installed") : BlasOf(where));
  }
  return line + ". One thread each (OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1).";
}

}  // namespace gyrosyn::bench
