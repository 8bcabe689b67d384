#include "gyrosyn/synthesis/number_text.h"

#include <cstdio>
#include <cstdlib>

namespace gyrosyn::synthesis {

std::string FormatNumber(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string RoundTripNumber(double x) {
  char buf[40];
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

}  // namespace gyrosyn::synthesis
