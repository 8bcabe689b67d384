#include "gyrosyn/formats/output.h"

#include <matio.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace gyrosyn::synthesis {
namespace {
namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("gyrosyn_output_test_" + name);
  fs::remove_all(dir);
  return dir;
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Output, AtomicWriteCreatesParentsAndLeavesNoTemporaries) {
  const fs::path dir = TempDir("atomic");
  const fs::path file = dir / "a" / "b.txt";
  WriteFileAtomic(file.string(), "first");
  WriteFileAtomic(file.string(), "second");
  EXPECT_EQ(ReadAll(file), "second");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(file.parent_path())) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(Output, AtomicWriteIntoUncreatableDirectoryThrows) {
  const fs::path dir = TempDir("blocked");
  fs::create_directories(dir);
  WriteFileAtomic((dir / "plain").string(), "x");  // a file where a directory is expected
  EXPECT_THROW(WriteFileAtomic((dir / "plain" / "child.txt").string(), "y"), std::runtime_error);
}

TEST(Output, JsonMatrixRoundTripIsRowMajorAndExact) {
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6.000000000000001;
  const nlohmann::json j = MatrixToJson(m);
  EXPECT_EQ(j[0][2].get<double>(), 3.0);
  EXPECT_EQ(j[1][0].get<double>(), 4.0);
  const Eigen::MatrixXd back = MatrixFromJson(nlohmann::json::parse(j.dump()), "m");
  EXPECT_EQ(back, m);
}

TEST(Output, MatrixFromJsonRejectsRaggedAndNonNumeric) {
  EXPECT_THROW(MatrixFromJson(nlohmann::json::parse("[[1,2],[3]]"), "K"), std::invalid_argument);
  EXPECT_THROW(MatrixFromJson(nlohmann::json::parse("[[1,\"a\"]]"), "K"), std::invalid_argument);
  EXPECT_THROW(MatrixFromJson(nlohmann::json::parse("{\"a\":1}"), "K"), std::invalid_argument);
  try {
    MatrixFromJson(nlohmann::json::parse("[[1,2],[3]]"), "schedule[0].K");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("schedule[0].K"), std::string::npos);
  }
}

TEST(Output, MatFileReadsBackWithMatio) {
  const fs::path dir = TempDir("mat");
  Eigen::MatrixXd a(2, 3);
  a << 1, 2, 3, 4, 5, 6;
  WriteMatFile((dir / "x.mat").string(), {{"A", a}, {"s", Eigen::MatrixXd::Constant(1, 1, 7.5)}});
  mat_t* mat = Mat_Open((dir / "x.mat").c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(mat, nullptr);
  matvar_t* var = Mat_VarRead(mat, "A");
  ASSERT_NE(var, nullptr);
  ASSERT_EQ(var->rank, 2);
  EXPECT_EQ(var->dims[0], 2u);
  EXPECT_EQ(var->dims[1], 3u);
  const double* data = static_cast<const double*>(var->data);
  EXPECT_EQ(data[0], 1.0);  // column-major: (0,0), (1,0), (0,1) ...
  EXPECT_EQ(data[1], 4.0);
  EXPECT_EQ(data[2], 2.0);
  Mat_VarFree(var);
  Mat_Close(mat);
}

TEST(Output, CsvHasHeaderAndFullPrecision) {
  const fs::path dir = TempDir("csv");
  WriteCsvAtomic((dir / "t.csv").string(), {"a", "b"}, {{0.1, 1.0 / 3.0}});
  const std::string text = ReadAll(dir / "t.csv");
  EXPECT_EQ(text.substr(0, 4), "a,b\n");
  std::stringstream line(text.substr(4));
  double a = 0, b = 0;
  char comma = 0;
  line >> a >> comma >> b;
  EXPECT_EQ(a, 0.1);
  EXPECT_EQ(b, 1.0 / 3.0);
}

TEST(Output, GnuplotRendersPngOrExplainsWhy) {
  const fs::path dir = TempDir("png");
  std::string error;
  const bool ok = RenderGnuplotPng((dir / "p.png").string(), "plot sin(x)", &error);
  if (!ok) GTEST_SKIP() << "gnuplot unavailable: " << error;
  std::ifstream in(dir / "p.png", std::ios::binary);
  char magic[4] = {};
  in.read(magic, 4);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  std::string bad_error;
  EXPECT_FALSE(RenderGnuplotPng((dir / "q.png").string(), "plot this is not gnuplot", &bad_error));
  EXPECT_FALSE(bad_error.empty());
  EXPECT_FALSE(fs::exists(dir / "q.png"));
}

// Every file in `dir` (the temporaries "<name>.tmp.<pid>…" included).
std::vector<std::string> Listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Whether gnuplot renders here (a probe plot in `dir`, removed again); *why when not.
bool GnuplotRenders(const fs::path& dir, std::string* why) {
  if (!RenderGnuplotPng((dir / "probe.png").string(), "plot x", why)) return false;
  fs::remove(dir / "probe.png");
  return true;
}

TEST(Output, PlotBatchRendersSideBySideAndReportsEachFailure) {
  const fs::path dir = TempDir("batch");
  std::string probe;
  if (!GnuplotRenders(dir, &probe)) GTEST_SKIP() << "gnuplot unavailable: " << probe;
  PlotBatch batch;
  std::string error;
  // Inside the batch every call only starts its gnuplot.
  EXPECT_TRUE(RenderGnuplotPng((dir / "a.png").string(), "plot sin(x)", &error));
  EXPECT_TRUE(RenderGnuplotPng((dir / "bad.png").string(), "plot this is not gnuplot", &error));
  EXPECT_TRUE(RenderGnuplotPng((dir / "b.png").string(), "plot cos(x)", &error));
  EXPECT_TRUE(error.empty());
  const auto failed = batch.Finish();
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].first, (dir / "bad.png").string());
  EXPECT_THAT(failed[0].second, ::testing::HasSubstr("gnuplot failed"));
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{"a.png", "b.png"}));
  // After Finish the batch is closed: the next call renders at once again.
  EXPECT_FALSE(RenderGnuplotPng((dir / "c.png").string(), "plot this is not gnuplot", &error));
  EXPECT_FALSE(error.empty());
}

TEST(Output, PlotBatchLeftWithoutFinishLeavesNothing) {
  const fs::path dir = TempDir("batch_abandoned");
  {
    PlotBatch batch;
    std::string error;
    RenderGnuplotPng((dir / "a.png").string(), "plot sin(x)", &error);
  }
  EXPECT_TRUE(Listing(dir).empty());
}

TEST(Output, PlotBatchInsideAFileSetCommitsWithTheSet) {
  const fs::path dir = TempDir("batch_set");
  std::string probe;
  if (!GnuplotRenders(dir, &probe)) GTEST_SKIP() << "gnuplot unavailable: " << probe;
  FileSet set;
  PlotBatch batch;
  std::string error;
  RenderGnuplotPng((dir / "a.png").string(), "plot sin(x)", &error);
  WriteFileAtomic((dir / "t.txt").string(), "x");
  EXPECT_TRUE(batch.Finish().empty());
  EXPECT_FALSE(fs::exists(dir / "a.png"));  // pending with the set
  set.Commit();
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{"a.png", "t.txt"}));
}

}  // namespace
}  // namespace gyrosyn::synthesis
