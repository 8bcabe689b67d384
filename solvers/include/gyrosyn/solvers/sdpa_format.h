// SDPA sparse format (.dat-s) reader and writer (docs/formats.md).
//
// Reader: accepts comments ('"' or '*' lines before the data), `{ } , ( )` as separators in the
// block-structure and c lines, entries of one triangle (mirrored), negative block sizes for
// diagonal blocks. Rejects malformed input by throwing std::invalid_argument with
// "<name>:<line>: <rule>" — never crashes, hangs or allocates absurd sizes.
#pragma once

#include <iosfwd>
#include <string>

#include "gyrosyn/solvers/sdp_problem.h"

namespace gyrosyn::solvers {

/// Parses SDPA sparse text; `name` is used in messages.
SdpProblem ParseSdpa(const std::string& text, const std::string& name);
/// Reads a .dat-s file.
SdpProblem ReadSdpaFile(const std::string& path);
/// Writes the problem in SDPA sparse format (upper triangle, full precision).
void WriteSdpa(const SdpProblem& problem, std::ostream& out);
std::string WriteSdpaString(const SdpProblem& problem);

}  // namespace gyrosyn::solvers
