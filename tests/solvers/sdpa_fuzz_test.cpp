// Randomised mutation test of the SDPA reader: small valid files are mutated (bytes flipped,
// inserted, deleted; tokens replaced by nasty ones; lines duplicated, dropped or swapped;
// truncation). The reader must either parse — and then the problem is valid and round-trips
// through the writer exactly — or throw std::invalid_argument with "<name>:<line>: ". Nothing
// else: no other exception, crash, hang or huge allocation.
//
// Seeded and bounded (GYROSYN_FUZZ_ITERATIONS mutations per seed file; the environment
// variable of the same name overrides it). This file is also built with
// -fsanitize=address,undefined as the ctest `sdpa_fuzz_asan` (solvers/fuzz/CMakeLists.txt).
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <vector>

#include <gtest/gtest.h>

#include "gyrosyn/solvers/sdpa_format.h"

#ifndef GYROSYN_FUZZ_ITERATIONS
#define GYROSYN_FUZZ_ITERATIONS 4000
#endif

namespace gyrosyn::solvers {
namespace {

namespace fs = std::filesystem;

std::vector<std::pair<std::string, std::string>> Seeds() {
  std::vector<std::pair<std::string, std::string>> seeds = {
      {"example",
       "\"A sample problem.\n2 =mdim\n2 =nblocks\n{2, 2}\n10.0 20.0\n0 1 1 1 1.0\n0 1 2 2 2.0\n"
       "0 2 1 1 3.0\n0 2 2 2 4.0\n1 1 1 1 1.0\n1 1 2 2 1.0\n2 1 2 2 1.0\n2 2 1 1 5.0\n"
       "2 2 1 2 2.0\n2 2 2 2 6.0\n"},
      {"diagonal",
       "* lp block\n2\n2\n-3 1\n-1 -1\n0 1 1 1 1\n0 1 2 2 -3\n1 1 1 1 1\n"
       "1 1 2 2 -1\n2 1 3 3 1\n2 2 1 1 -1\n0 2 1 1 -2\n"}};
#ifdef GYROSYN_SDPLIB_DIR
  for (const char* name : {"truss1", "truss4", "hinf1"}) {
    const fs::path path = fs::path(GYROSYN_SDPLIB_DIR) / (std::string(name) + ".dat-s");
    std::ifstream in(path, std::ios::binary);
    if (!in) continue;
    std::ostringstream text;
    text << in.rdbuf();
    seeds.emplace_back(name, text.str());
  }
#endif
  return seeds;
}

const std::vector<std::string> kNastyTokens = {
    "",           "0",           "-0",         "-1",     "1e308",  "1e999",
    "-1e-400",    "nan",         "inf",        "-inf",   "0x1p3",  "99999999999",
    "2147483647", "-2147483648", "2147483648", "100000", "100001", "-100000",
    "10000000",   "10000001",    "1.5",        "+",      "-",      ".",
    "e5",         "{",           "}",          ",",      "(",      "=",
    "\"",         "*",           "\t",         "\r",     "1 1",    "\n"};

std::string Mutate(const std::string& seed, std::mt19937_64& rng) {
  std::string text = seed;
  auto pick = [&](size_t n) { return n == 0 ? size_t{0} : static_cast<size_t>(rng() % n); };
  const int mutations = 1 + static_cast<int>(rng() % 4);
  for (int m = 0; m < mutations; ++m) {
    switch (rng() % 8) {
      case 0:  // flip a byte
        if (!text.empty()) text[pick(text.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1: {  // insert a byte, often an interesting one
        static const char kBytes[] = "0123456789-+.eE {},()=\"*\n\r\t\x00\x7f\xff";
        const char ch = (rng() % 2) ? kBytes[pick(sizeof kBytes - 1)] : static_cast<char>(rng());
        text.insert(text.begin() + static_cast<long>(pick(text.size() + 1)), ch);
        break;
      }
      case 2:  // delete a run of bytes
        if (!text.empty()) {
          const size_t at = pick(text.size());
          text.erase(at, 1 + pick(8));
        }
        break;
      case 3:  // truncate
        text.resize(pick(text.size() + 1));
        break;
      case 4: {  // replace a whitespace-delimited token
        if (text.empty()) break;
        size_t at = pick(text.size());
        while (at > 0 && !std::isspace(static_cast<unsigned char>(text[at - 1]))) --at;
        size_t end = at;
        while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
        text.replace(at, end - at, kNastyTokens[pick(kNastyTokens.size())]);
        break;
      }
      case 5:    // duplicate a line
      case 6:    // drop a line
      case 7: {  // swap two lines
        std::vector<std::string> lines;
        std::stringstream stream(text);
        std::string line;
        while (std::getline(stream, line)) lines.push_back(line);
        if (lines.empty()) break;
        const size_t a = pick(lines.size()), b = pick(lines.size());
        const int op = static_cast<int>(rng() % 3);
        if (op == 0) {
          lines.insert(lines.begin() + static_cast<long>(b), lines[a]);
        } else if (op == 1) {
          lines.erase(lines.begin() + static_cast<long>(a));
        } else {
          std::swap(lines[a], lines[b]);
        }
        text.clear();
        for (const std::string& l : lines) text += l + "\n";
        break;
      }
    }
  }
  return text;
}

long Iterations() {
  if (const char* env = std::getenv("GYROSYN_FUZZ_ITERATIONS")) {
    const long n = std::strtol(env, nullptr, 10);
    if (n > 0) return n;
  }
  return GYROSYN_FUZZ_ITERATIONS;
}

TEST(SdpaFuzzTest, MutatedFilesParseOrThrowInvalidArgument) {
  const auto seeds = Seeds();
  ASSERT_GE(seeds.size(), 2u);
  const long iterations = Iterations();
  long parsed = 0, rejected = 0;
  for (size_t s = 0; s < seeds.size(); ++s) {
    const auto& [name, seed] = seeds[s];
    // The seeds themselves are valid.
    ASSERT_NO_THROW(ParseSdpa(seed, name)) << name;
    std::mt19937_64 rng(0x5d9a + 7919 * s);
    for (long i = 0; i < iterations; ++i) {
      const std::string text = Mutate(seed, rng);
      try {
        const SdpProblem p = ParseSdpa(text, "fuzz");
        ++parsed;
        std::string why;
        ASSERT_TRUE(p.IsValid(&why))
            << name << " #" << i << ": parsed but invalid: " << why << "\n--- input ---\n"
            << text;
        // What was accepted is written and read back identically.
        const std::string written = WriteSdpaString(p);
        const SdpProblem back = ParseSdpa(written, "fuzz");
        ASSERT_EQ(WriteSdpaString(back), written) << name << " #" << i;
      } catch (const std::invalid_argument& e) {
        ++rejected;
        ASSERT_EQ(std::string(e.what()).rfind("fuzz:", 0), 0u) << e.what();
      } catch (const std::exception& e) {
        FAIL() << name << " #" << i << ": unexpected " << typeid(e).name() << ": " << e.what()
               << "\n--- input ---\n"
               << text;
      }
    }
  }
  // Both outcomes occur, so the mutations neither always break nor never break the input.
  EXPECT_GT(parsed, iterations / 20);
  EXPECT_GT(rejected, iterations / 20);
  std::printf("sdpa fuzz: %ld mutations, %ld parsed, %ld rejected\n",
              iterations * static_cast<long>(seeds.size()), parsed, rejected);
}

}  // namespace
}  // namespace gyrosyn::solvers
