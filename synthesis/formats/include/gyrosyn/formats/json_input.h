// Every JSON document gyrosyn reads from outside (job files, gains.json, the job service's request
// bodies and its own state files) goes through ParseJsonInput, so one set of rules holds for all
// of them (docs/formats.md, "JSON inputs"):
//   - nesting deeper than kJsonMaxDepth levels is refused while parsing, before any deeper value
//     exists (a document like [[[[…]]]] 200000 levels deep must not exhaust the stack in the
//     recursive copies and destructors of a DOM);
//   - a key that appears twice in one object is refused (JSON leaves it open; silently taking
//     the last value would hide a typo — the TOML reader refuses it too);
//   - numbers beyond ±1.8e308 (1e400) are refused;
//   - strings must be valid UTF-8 (the JSON parser checks it).
// Files are read only when they are regular files (not a device, pipe or folder) of at most
// `max_bytes` bytes.
//
// Errors throw std::invalid_argument "SOURCE: not valid JSON: <what, where>" / "PATH: cannot read
// WHAT: <why>".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "gyrosyn/model/input_file.h"

namespace gyrosyn::synthesis {

/// Deepest accepted nesting of arrays and objects (the root counts as level 1). gains.json, the
/// deepest document gyrosyn writes, needs 4.
constexpr int kJsonMaxDepth = 64;
/// Largest JSON or job file read by default, bytes (a gains.json of 2001 speeds is ~20 MB).
constexpr std::size_t kMaxInputFileBytes = model::kMaxInputFileBytes;

/// Parses `text` under the rules above. `source` names the document in messages.
nlohmann::json ParseJsonInput(std::string_view text, const std::string& source,
                              int max_depth = kJsonMaxDepth);

/// The bytes of a regular file of at most `max_bytes` bytes (gyrosyn/model/input_file.h: the
/// one reader of user files, rotor files included).
using model::ReadInputFile;

/// ReadInputFile + ParseJsonInput (source = path).
nlohmann::json ReadJsonInputFile(const std::string& path, const std::string& what,
                                 std::size_t max_bytes = kMaxInputFileBytes);

}  // namespace gyrosyn::synthesis
