#pragma once
// Reading a user's input file (rotor files here; job files, gains.json and request bodies in the
// libraries above): only regular files, with a size limit, so that a path such as /dev/zero, a
// FIFO or a multi-gigabyte file is refused with a message instead of read until memory runs out.

#include <cstddef>
#include <string>

namespace gyrosyn::model {

/// Largest input file read by default, bytes (a gains.json of 2001 speeds is ~20 MB).
constexpr std::size_t kMaxInputFileBytes = std::size_t{256} << 20;
/// Largest rotor file, bytes: a TOML rotor of the largest accepted chain is far below this.
constexpr std::size_t kMaxRotorFileBytes = std::size_t{16} << 20;

/// The bytes of the regular file `path`, at most `max_bytes` of them. `what` names the file's
/// role in messages: "PATH: cannot read rotor file: not a regular file (a device, pipe or
/// socket)". Throws std::invalid_argument.
std::string ReadInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes = kMaxInputFileBytes);

}  // namespace gyrosyn::model
