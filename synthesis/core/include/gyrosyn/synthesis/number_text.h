// Numbers as text, for messages, reports and file formats.
#pragma once

#include <string>

namespace gyrosyn::synthesis {

/// printf-style: FormatNumber("%.3f", x). `format` must hold exactly one double conversion.
std::string FormatNumber(const char* format, double x);
/// The shortest decimal text (≤ 17 significant digits) that reads back as exactly x.
std::string RoundTripNumber(double x);

}  // namespace gyrosyn::synthesis
