// Helpers shared by the benchmark programs (header only; benchmarks are never run by ctest).
#pragma once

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

}  // namespace gyrosyn::bench
