#include "gyrosyn/formats/json_input.h"

#include "gyrosyn/model/input_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unordered_set>
#include <vector>

namespace gyrosyn::synthesis {
namespace {

using nlohmann::json;

/// A rule of ParseJsonInput broken inside the parser callback.
struct RuleBroken : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Where the parser is: one frame per open array/object, for the depth limit, the duplicate-key
/// check and the key path in messages ("schedule[3].K").
class Tracker {
 public:
  explicit Tracker(int max_depth) : max_depth_(max_depth) {}

  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (static_cast<int>(frames_.size()) >= max_depth_) {
          throw RuleBroken("arrays and objects nested deeper than " + std::to_string(max_depth_) +
                           " levels");
        }
        frames_.push_back(Frame{event == json::parse_event_t::object_start, {}, {}, 0});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        std::string key = parsed.get<std::string>();
        if (!top.keys.insert(key).second) {
          top.key = key;
          throw RuleBroken("duplicate key '" + Path() +
                           "' (a key may appear only once in an object)");
        }
        top.key = std::move(key);
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        Advance();
        break;
      case json::parse_event_t::value:
        if (parsed.is_number_float() && !std::isfinite(parsed.get<double>())) {
          throw RuleBroken("number out of range at " + Path());
        }
        Advance();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object;
    std::unordered_set<std::string> keys;
    std::string key;    ///< object: the current member
    std::size_t index;  ///< array: the current element
  };

  void Advance() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }

  std::string Path() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.object) {
        if (f.key.empty() && f.keys.empty()) continue;  // no member read yet
        path += (path.empty() ? "" : ".") + f.key;
      } else {
        path += "[" + std::to_string(f.index) + "]";
      }
    }
    return path.empty() ? "<root>" : path;
  }

  int max_depth_;
  std::vector<Frame> frames_;
};

/// nlohmann's what() without its "[json.exception.parse_error.101] " prefix.
std::string Describe(const json::exception& e) {
  std::string what = e.what();
  if (!what.empty() && what.front() == '[') {
    const auto close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
  }
  return what;
}

}  // namespace

nlohmann::json ParseJsonInput(std::string_view text, const std::string& source, int max_depth) {
  Tracker tracker(max_depth);
  try {
    return json::parse(text.begin(), text.end(), std::ref(tracker), /*allow_exceptions=*/true,
                       /*ignore_comments=*/false);
  } catch (const RuleBroken& e) {
    throw std::invalid_argument(source + ": not valid JSON: " + e.what());
  } catch (const json::exception& e) {
    throw std::invalid_argument(source + ": not valid JSON: " + Describe(e));
  }
}

nlohmann::json ReadJsonInputFile(const std::string& path, const std::string& what,
                                 std::size_t max_bytes) {
  return ParseJsonInput(ReadInputFile(path, what, max_bytes), path);
}

}  // namespace gyrosyn::synthesis
