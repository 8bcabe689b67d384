// `gyrosyn reduce` end to end: files, keys, values (re-read from JSON and .mat), exit codes.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <matio.h>
#include <nlohmann/json.hpp>

#include "gyrosyn/model/reduction.h"
#include "gyrosyn/model/rotor.h"

namespace {

namespace fs = std::filesystem;
using gyrosyn::model::AssembleRotor;
using gyrosyn::model::DefaultRotorSpec;
using gyrosyn::model::LpvPlant;
using gyrosyn::model::ReduceRotor;
using gyrosyn::model::ReductionMethod;

struct RunResult {
  int code = -1;
  std::string out;
};

RunResult RunReduce(const std::string& args) {
  const std::string cmd = std::string(GYROSYN_EXECUTABLE) + " reduce " + args + " 2>&1";
  RunResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) r.out += buf;
  const int status = ::pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class ReduceCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/gyrosyn_reduce_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  nlohmann::json ReadJson(const std::string& name) const {
    std::ifstream in(dir_ + "/" + name);
    EXPECT_TRUE(in.good()) << name;
    return nlohmann::json::parse(in);
  }
  std::string dir_;
};

Eigen::MatrixXd FromJson(const nlohmann::json& j) {
  Eigen::MatrixXd m(j.size(), j.empty() ? 0 : j[0].size());
  for (size_t i = 0; i < j.size(); ++i)
    for (size_t k = 0; k < j[i].size(); ++k) m(i, k) = j[i][k].get<double>();
  return m;
}

Eigen::MatrixXd ReadMatVar(const std::string& path, const char* name) {
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!mat) return {};
  Eigen::MatrixXd m;
  matvar_t* var = Mat_VarRead(mat, name);
  if (var && var->rank == 2 && var->class_type == MAT_C_DOUBLE && !var->isComplex) {
    m = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(var->data),
                                          static_cast<Eigen::Index>(var->dims[0]),
                                          static_cast<Eigen::Index>(var->dims[1]));
  }
  if (var) Mat_VarFree(var);
  Mat_Close(mat);
  return m;
}

TEST_F(ReduceCliTest, DefaultModalPlantFilesMatchTheLibrary) {
  const RunResult r = RunReduce("--out " + dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("modal"), std::string::npos) << r.out;
  const nlohmann::json j = ReadJson("plant.json");
  for (const char* key : {"A0", "A1", "B", "C", "Cv", "Bd", "pmax", "modes_per_plane", "method",
                          "state_scale", "ki", "position_states"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["method"], "modal");
  EXPECT_EQ(j["modes_per_plane"], 3);
  EXPECT_DOUBLE_EQ(j["pmax"].get<double>(), 1571.0);

  const LpvPlant lib = ReduceRotor(AssembleRotor(DefaultRotorSpec()), ReductionMethod::kModal, 3);
  const Eigen::MatrixXd A0 = FromJson(j["A0"]), A1 = FromJson(j["A1"]), B = FromJson(j["B"]);
  const Eigen::MatrixXd C = FromJson(j["C"]);
  ASSERT_EQ(A0.rows(), 12);
  ASSERT_EQ(A0.cols(), 12);
  ASSERT_EQ(B.rows(), 12);
  ASSERT_EQ(B.cols(), 4);
  ASSERT_EQ(C.rows(), 4);
  // Row-major nested lists at full precision: exact round trip.
  EXPECT_EQ((A0 - lib.A0).norm(), 0.0);
  EXPECT_EQ((A1 - lib.A1).norm(), 0.0);
  EXPECT_EQ((B - lib.B).norm(), 0.0);
  EXPECT_EQ((C - lib.C).norm(), 0.0);

  // The .mat file holds the same matrices.
  const std::string mat = dir_ + "/plant.mat";
  ASSERT_TRUE(fs::exists(mat));
  const Eigen::MatrixXd A0m = ReadMatVar(mat, "A0"), Bm = ReadMatVar(mat, "B");
  const Eigen::MatrixXd pmax = ReadMatVar(mat, "pmax");
  ASSERT_EQ(A0m.rows(), 12);
  ASSERT_EQ(A0m.cols(), 12);
  EXPECT_EQ((A0m - lib.A0).norm(), 0.0);
  EXPECT_EQ((Bm - lib.B).norm(), 0.0);
  ASSERT_EQ(pmax.size(), 1);
  EXPECT_EQ(pmax(0, 0), 1571.0);
  EXPECT_EQ(ReadMatVar(mat, "A1").rows(), 12);
  EXPECT_EQ(ReadMatVar(mat, "C").rows(), 4);
  // No Bode without --bode-speed.
  EXPECT_FALSE(fs::exists(dir_ + "/bode.csv"));
}

TEST_F(ReduceCliTest, BodeComparisonWritesCsvPlotAndBandErrors) {
  const RunResult r = RunReduce(
      "--method balanced --modes-per-plane 3 --bode-speed 628 "
      "--compare-conventional --out " +
      dir_);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("band error"), std::string::npos) << r.out;
  const nlohmann::json s = ReadJson("reduction.json");
  EXPECT_EQ(s["method"], "balanced");
  EXPECT_DOUBLE_EQ(s["bode_speed"].get<double>(), 628.0);
  ASSERT_TRUE(s["band_error"].contains("balanced"));
  ASSERT_TRUE(s["band_error"].contains("conventional"));
  // Same bounds as the library tests (measured 6.9e-3 and 5.4e-2).
  EXPECT_LT(s["band_error"]["balanced"].get<double>(), 2e-2);
  EXPECT_LT(s["band_error"]["conventional"].get<double>(), 0.1);
  EXPECT_GT(s["band_error"]["conventional"].get<double>(), 0.0);
  EXPECT_EQ(s["reduced_states"]["conventional"], 12);

  std::ifstream csv(dir_ + "/bode.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("omega_rad_s,full_gain_m_per_A,full_phase_deg,balanced_gain", 0), 0u)
      << header;
  int rows = 0;
  double first = 0.0, last = 0.0;
  while (std::getline(csv, line)) {
    const double w = std::stod(line.substr(0, line.find(',')));
    if (rows == 0) first = w;
    last = w;
    ++rows;
  }
  EXPECT_EQ(rows, 500);
  EXPECT_DOUBLE_EQ(first, 10.0);
  EXPECT_DOUBLE_EQ(last, 1e4);
  // The PNG is optional (gnuplot), but reported truthfully.
  EXPECT_EQ(s["bode_png"].is_null(), !fs::exists(dir_ + "/bode.png"));

  const nlohmann::json c = ReadJson("plant_conventional.json");
  EXPECT_EQ(c["method"], "conventional");
  EXPECT_EQ(FromJson(c["A0"]).rows(), 12);
  EXPECT_EQ(FromJson(c["A1"]).norm(), 0.0);
  EXPECT_TRUE(fs::exists(dir_ + "/plant_conventional.mat"));
}

TEST_F(ReduceCliTest, BadInputExitsTwoAndWritesNothing) {
  const char* bad[] = {"--modes-per-plane 0",
                       "--modes-per-plane 7",
                       "--method svd",
                       "--bode-speed -1",
                       "--bode-speed nan",
                       "--frobnicate",
                       "--rotor /nonexistent/rotor.toml",
                       "--modes-per-plane two"};
  for (const char* args : bad) {
    const RunResult r = RunReduce(std::string(args) + " --out " + dir_);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_FALSE(r.out.empty()) << args;
    EXPECT_FALSE(fs::exists(dir_ + "/plant.json")) << args;
  }
  const RunResult r = RunReduce("--modes-per-plane 7 --out " + dir_);
  EXPECT_NE(r.out.find("--modes-per-plane"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1..6"), std::string::npos) << r.out;
  const RunResult m = RunReduce("--method svd --out " + dir_);
  EXPECT_NE(m.out.find("--method"), std::string::npos) << m.out;
}

}  // namespace
