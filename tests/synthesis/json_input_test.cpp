// The rules every JSON input goes through (gyrosyn/formats/json_input.h): nesting depth,
// duplicate keys, out-of-range numbers, UTF-8; and the file reader's refusals.
#include "gyrosyn/formats/json_input.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"

namespace gyrosyn::synthesis {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string ErrorOf(const std::string& text) {
  try {
    ParseJsonInput(text, "doc.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string Nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

TEST(JsonInputTest, NestingUpToTheLimitIsReadBeyondItRefusedWithoutRecursion) {
  EXPECT_EQ(ParseJsonInput(Nested(kJsonMaxDepth), "doc.json").size(), 1u);
  EXPECT_EQ(ErrorOf(Nested(kJsonMaxDepth + 1)),
            "doc.json: not valid JSON: arrays and objects nested deeper than 64 levels");
  // Deep enough to overflow the stack in a recursive copy or destructor of a DOM.
  EXPECT_THAT(ErrorOf(Nested(200000)), HasSubstr("nested deeper than 64 levels"));
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"a\":";
  objects += "1" + std::string(100000, '}');
  EXPECT_THAT(ErrorOf(objects), HasSubstr("nested deeper than 64 levels"));
  // An unterminated one is refused for its depth too, before the parser reaches its end.
  EXPECT_THAT(ErrorOf(std::string(100000, '[')), HasSubstr("nested deeper than 64 levels"));
}

TEST(JsonInputTest, DuplicateKeysAreRefusedWithTheirPath) {
  EXPECT_EQ(ErrorOf(R"({"a": 1, "a": 2})"),
            "doc.json: not valid JSON: duplicate key 'a' (a key may appear only once in an "
            "object)");
  EXPECT_THAT(ErrorOf(R"({"synthesis": {"rate": 1, "grid_points": 3, "rate": 2}})"),
              HasSubstr("duplicate key 'synthesis.rate'"));
  EXPECT_THAT(ErrorOf(R"({"schedule": [{"p": 0}, {"p": 1, "K": [], "p": 2}]})"),
              HasSubstr("duplicate key 'schedule[1].p'"));
  // Escapes are decoded before comparing: "\u0061" is "a".
  EXPECT_THAT(ErrorOf(R"({"a": 1, "\u0061": 2})"), HasSubstr("duplicate key 'a'"));
  // The same key in different objects is fine.
  const auto doc =
      ParseJsonInput(R"({"x": {"a": 1}, "y": {"a": 2}, "z": [{"a": 3}, {"a": 4}]})", "doc.json");
  EXPECT_EQ(doc.at("z").at(1).at("a"), 4);
}

TEST(JsonInputTest, NumbersOutOfRangeAndBadUtf8AreRefused) {
  EXPECT_THAT(ErrorOf(R"({"synthesis": {"rate": 1e400}})"),
              HasSubstr("doc.json: not valid JSON: number overflow parsing '1e400'"));
  EXPECT_THAT(ErrorOf("[-1e400]"), HasSubstr("number overflow"));
  EXPECT_EQ(ParseJsonInput("[1e308, -1e308, 5e-324]", "doc.json").size(), 3u);
  EXPECT_THAT(ErrorOf("{\"a\": \"\xff\xfe\"}"), HasSubstr("ill-formed UTF-8"));
  EXPECT_THAT(ErrorOf("{\"\xc3\": 1}"), HasSubstr("doc.json: not valid JSON"));
  EXPECT_THAT(ErrorOf(""), HasSubstr("doc.json: not valid JSON"));
  EXPECT_THAT(ErrorOf("{} {}"), HasSubstr("doc.json: not valid JSON"));
  EXPECT_THAT(ErrorOf("{\"a\": 1, /* c */ \"b\": 2}"), HasSubstr("doc.json: not valid JSON"));
  // What nlohmann says is kept, without its "[json.exception…]" prefix.
  EXPECT_THAT(ErrorOf("{\"a\": }"), Not(HasSubstr("json.exception")));
}

TEST(JsonInputTest, OnlyRegularFilesWithinTheSizeLimitAreRead) {
  cli_test::ScopedTempDir dir("json_input_test");
  const std::string file = dir.path() + "/a.json";
  std::ofstream(file) << R"({"a": [1, 2, 3]})";
  EXPECT_EQ(ReadJsonInputFile(file, "gain table").at("a").size(), 3u);
  auto error = [](const std::string& path, std::size_t max = kMaxInputFileBytes) {
    try {
      ReadInputFile(path, "job file", max);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error(dir.path() + "/missing.json"),
            dir.path() + "/missing.json: cannot read job file: no such file");
  EXPECT_EQ(error(dir.path()), dir.path() + ": cannot read job file: is a directory");
  EXPECT_EQ(error("/dev/zero"),
            "/dev/zero: cannot read job file: not a regular file (a device, pipe or socket)");
  EXPECT_THAT(error(file, 8), HasSubstr("cannot read job file: it has 16 bytes, more than the "
                                        "limit of 8"));
  EXPECT_EQ(error(file, 16), "");
}

}  // namespace
}  // namespace gyrosyn::synthesis
