// The shipped industrial-style rotor (model/rotors/amb_compressor.toml) in the sweep baseline:
// benchmarks/baselines/amb_compressor_sweep.csv holds the γ sweep
//   gyrosyn sweep --rotor model/rotors/amb_compressor.toml --orders 2,3,4 --grids 5 --jobs 2
//                 --no-png --out benchmarks/baselines/amb_compressor_sweep.csv
// (9 cases, about half a minute). This test re-runs its r = 2 rows (3 cases, grid 5: seconds) and
// compares them with those rows of the stored file, so that a change in the rotor model, the
// reductions or the synthesis that moves γ on this rotor is caught.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli_test_util.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

size_t Column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(AmbCompressorSweepTest, StoredBaselineRowsAreReproduced) {
  const std::string root = GYROSYN_SOURCE_DIR;
  const std::string baseline = root + "/benchmarks/baselines/amb_compressor_sweep.csv";
  std::ifstream in(baseline);
  ASSERT_TRUE(in) << baseline;
  std::ostringstream text;
  text << in.rdbuf();
  const std::vector<std::string> lines = Lines(text.str());
  ASSERT_EQ(lines.size(), 10u);  // header + 3 orders × 3 methods
  const std::vector<std::string> header = Split(lines[0]);
  const size_t order = Column(header, "order"), method = Column(header, "method");
  const size_t status = Column(header, "status"), rotor = Column(header, "rotor");
  const size_t full_stable = Column(header, "full_stable"), grid = Column(header, "grid");

  // The stored sweep: every case solved; the modal reductions stabilise the full model.
  std::string subset = lines[0] + "\n";
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> f = Split(lines[i]);
    EXPECT_EQ(f[status], "ok") << lines[i];
    EXPECT_EQ(f[rotor], "amb_compressor");
    EXPECT_EQ(f[grid], "5");
    if (f[method] == "modal") EXPECT_EQ(f[full_stable], "true") << lines[i];
    if (f[order] == "2") subset += lines[i] + "\n";
  }
  const gyrosyn::cli_test::ScopedTempDir dir("amb_compressor_sweep");
  const std::string subset_path = dir.path() + "/baseline_r2.csv";
  std::ofstream(subset_path) << subset;

  const auto r =
      gyrosyn::cli_test::RunGyrosyn("amb_compressor_sweep",
                                    "sweep --rotor '" + root +
                                        "/model/rotors/amb_compressor.toml' --orders 2 --grids 5 "
                                        "--jobs 2 --no-png --out '" +
                                        dir.path() + "/now.csv' --baseline '" + subset_path + "'",
                                    "OMP_NUM_THREADS=1");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("3 rows within 1e-06 of baseline"));
}

}  // namespace
