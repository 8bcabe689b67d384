#include "gyrosyn/model/input_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace gyrosyn::model {

std::string ReadInputFile(const std::string& path, const std::string& what, std::size_t max_bytes) {
  namespace fs = std::filesystem;
  const std::string prefix = path + ": cannot read " + what + ": ";
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw std::invalid_argument(prefix + "no such file");
  if (fs::is_directory(status)) throw std::invalid_argument(prefix + "is a directory");
  if (!fs::is_regular_file(status)) {
    throw std::invalid_argument(prefix + "not a regular file (a device, pipe or socket)");
  }
  const auto size = fs::file_size(path, ec);
  if (!ec && size > max_bytes) {
    throw std::invalid_argument(prefix + "it has " + std::to_string(size) +
                                " bytes, more than the limit of " + std::to_string(max_bytes));
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(prefix + (errno == EACCES || errno == 0
                                              ? "permission denied"
                                              : std::string(std::strerror(errno))));
  }
  std::string data;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    data.append(buf, static_cast<std::size_t>(in.gcount()));
    if (data.size() > max_bytes) {
      throw std::invalid_argument(prefix + "more than the limit of " + std::to_string(max_bytes) +
                                  " bytes");
    }
  }
  if (in.bad()) throw std::invalid_argument(prefix + "read error");
  return data;
}

}  // namespace gyrosyn::model
