// Gain tables (docs/synthesis.md#verification, docs/cli.md#exit-codes-and-errors): interpolation
// exact at grid points, JSON round trip with the docs/cli.md#exit-codes-and-errors keys, shape
// validation of corrupt files, the four output files, and gains.h compiling with the system C
// compiler (cc -std=c99 -Wall -Werror) and agreeing with the C++ interpolation.
#include "gyrosyn/synthesis/gain_table.h"
#include "gyrosyn/formats/gain_files.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gyrosyn/formats/output.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

// A synthetic but consistent table: n = 4 states, nu = 2, ny = 2, 3 rows.
GainTable SyntheticTable() {
  std::srand(7);
  GainTable t;
  const int n = 4, nu = 2, ny = 2;
  t.plant.A0 = Eigen::MatrixXd::Random(n, n);
  t.plant.A1 = Eigen::MatrixXd::Random(n, n) * 1e-3;
  t.plant.B = Eigen::MatrixXd::Random(n, nu);
  t.plant.C = Eigen::MatrixXd::Random(ny, n);
  t.plant.Cv = Eigen::MatrixXd::Random(ny, n);
  t.plant.pmax = 1571.0;
  t.plant.ki = 25.0;
  t.plant.method = "modal";
  t.plant.modes_per_plane = 1;
  t.plant.state_scale = Eigen::VectorXd::Constant(n, 2.0);
  t.plant.position_states = {0, 2};
  t.speeds = {0.0, 785.5, 1571.0};
  t.grid = t.speeds;
  for (int k = 0; k < 3; ++k) {
    t.K.push_back(Eigen::MatrixXd::Random(nu, n) * (k + 1));
    t.L.push_back(Eigen::MatrixXd::Random(n, ny) * 1e3);
  }
  t.gamma = 12.5;
  t.gamma_lower_bound = 10.0;
  t.options.grid_points = 3;
  t.options.rate = 26.1;
  t.options.lyapunov = LyapunovStructure::kAffine;
  t.options.gamma_mode = GammaMode::kPhysical;
  t.rotor_path = "/some/rotor.toml";
  t.rotor_name = "mbc500";
  t.solution.X0 = Eigen::MatrixXd::Identity(n, n);
  t.solution.XP = Eigen::MatrixXd::Identity(n, n) * 0.1;
  t.solution.Y0 = Eigen::MatrixXd::Random(nu, n);
  t.solution.YP = Eigen::MatrixXd::Random(nu, n);
  t.solution.Z = Eigen::MatrixXd::Identity(nu, nu);
  t.solver = {"ipopt", "optimal", 0.25, 17, 1e-9};
  t.lq.p = 1042.0;
  t.lq.K = Eigen::MatrixXd::Random(nu, n);
  t.lq.L = Eigen::MatrixXd::Random(n, ny);
  t.lq.full_max_real = -3.0;
  t.lq.full_stable = true;
  t.verification.lmi_min_eig = 1e-9;
  t.verification.reduced_max_real = -10.0;
  t.verification.full_max_real = 5.0;
  t.verification.full_stable = false;
  return t;
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("gyrosyn_gain_table_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(GainTableTest, InterpolationIsExactAtGridPointsAndLinearBetween) {
  const GainTable t = SyntheticTable();
  for (size_t k = 0; k < t.speeds.size(); ++k) {
    // Bitwise: the stored row, not a recomputation.
    EXPECT_TRUE((t.GainAt(t.speeds[k]).array() == t.K[k].array()).all()) << "row " << k;
    EXPECT_TRUE((t.ObserverGainAt(t.speeds[k]).array() == t.L[k].array()).all()) << "row " << k;
  }
  const double mid = 0.5 * (t.speeds[0] + t.speeds[1]);
  EXPECT_TRUE(t.GainAt(mid).isApprox(0.5 * (t.K[0] + t.K[1]), 1e-14));
  const double quarter = t.speeds[1] + 0.25 * (t.speeds[2] - t.speeds[1]);
  EXPECT_TRUE(t.GainAt(quarter).isApprox(0.75 * t.K[1] + 0.25 * t.K[2], 1e-14));
  // Clamped outside the table.
  EXPECT_TRUE((t.GainAt(-5.0).array() == t.K.front().array()).all());
  EXPECT_TRUE((t.GainAt(9999.0).array() == t.K.back().array()).all());
}

TEST(GainTableTest, JsonHasTheSpecKeysAndRoundTrips) {
  const GainTable t = SyntheticTable();
  const json j = GainTableToJson(t);
  for (const char* key : {"gamma", "gamma_lower_bound", "lyapunov", "gamma_mode", "modes_per_plane",
                          "states", "grid", "rate", "solver", "schedule", "verification", "lq"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"name", "status", "seconds", "iterations", "duality_gap"}) {
    EXPECT_TRUE(j["solver"].contains(key)) << "solver." << key;
  }
  for (const char* key : {"lmi_min_eig", "reduced_max_real", "full_max_real", "full_stable"}) {
    EXPECT_TRUE(j["verification"].contains(key)) << "verification." << key;
  }
  for (const char* key : {"p", "K", "L", "full_max_real", "full_stable"}) {
    EXPECT_TRUE(j["lq"].contains(key)) << "lq." << key;
  }
  EXPECT_EQ(j["lyapunov"], "affine");
  EXPECT_EQ(j["gamma_mode"], "physical");
  EXPECT_EQ(j["states"], 4);
  ASSERT_EQ(j["schedule"].size(), 3u);
  // Row-major nested lists in plant coordinates.
  EXPECT_EQ(j["schedule"][1]["K"].size(), 2u);
  EXPECT_EQ(j["schedule"][1]["K"][1].size(), 4u);
  EXPECT_EQ(j["schedule"][1]["K"][1][3].get<double>(), t.K[1](1, 3));
  EXPECT_EQ(j["schedule"][2]["L"][3][0].get<double>(), t.L[2](3, 0));

  // Through text, as a file would be.
  const GainTable back = GainTableFromJson(json::parse(j.dump()), "gains.json");
  EXPECT_EQ(back.speeds, t.speeds);
  for (size_t k = 0; k < t.speeds.size(); ++k) {
    EXPECT_EQ(back.K[k], t.K[k]);
    EXPECT_EQ(back.L[k], t.L[k]);
  }
  EXPECT_EQ(back.plant.A0, t.plant.A0);
  EXPECT_EQ(back.plant.A1, t.plant.A1);
  EXPECT_EQ(back.plant.B, t.plant.B);
  EXPECT_EQ(back.plant.C, t.plant.C);
  EXPECT_EQ(back.plant.Cv, t.plant.Cv);
  EXPECT_EQ(back.plant.state_scale, t.plant.state_scale);
  EXPECT_EQ(back.plant.position_states, t.plant.position_states);
  EXPECT_EQ(back.plant.pmax, t.plant.pmax);
  EXPECT_EQ(back.plant.ki, t.plant.ki);
  EXPECT_EQ(back.solution.X0, t.solution.X0);
  EXPECT_EQ(back.solution.YP, t.solution.YP);
  EXPECT_EQ(back.solution.Z, t.solution.Z);
  EXPECT_EQ(back.lq.K, t.lq.K);
  EXPECT_EQ(back.lq.L, t.lq.L);
  EXPECT_EQ(back.gamma, t.gamma);
  EXPECT_EQ(back.gamma_lower_bound, t.gamma_lower_bound);
  EXPECT_EQ(back.options.grid_points, 3);
  EXPECT_EQ(back.options.rate, 26.1);
  EXPECT_EQ(back.rotor_path, t.rotor_path);
  EXPECT_EQ(back.solver.iterations, 17);
  EXPECT_FALSE(back.verification.full_stable);
  EXPECT_EQ(GainTableToJson(back), j);
}

TEST(GainTableTest, CorruptOrMismatchedFilesAreRejected) {
  const json good = GainTableToJson(SyntheticTable());
  auto error = [](const json& j) { return ErrorOf([&] { GainTableFromJson(j, "g.json"); }); };
  EXPECT_EQ(error(good), "");

  json j = good;
  j["schedule"][1]["K"] = json::array({json::array({1.0, 2.0})});
  EXPECT_THAT(error(j), AllOf(HasSubstr("g.json: key 'schedule[1].K'"), HasSubstr("2×4")));
  j = good;
  j["schedule"][2]["p"] = 10.0;
  EXPECT_THAT(error(j), AllOf(HasSubstr("schedule[2].p"), HasSubstr("ascending")));
  j = good;
  j["schedule"][0]["p"] = 5000.0;
  EXPECT_THAT(error(j), HasSubstr("[0, pmax]"));
  j = good;
  j.erase("gamma");
  EXPECT_THAT(error(j), AllOf(HasSubstr("key 'gamma'"), HasSubstr("missing")));
  j = good;
  j["plant"]["B"] = json::array({json::array({1.0})});
  EXPECT_THAT(error(j), HasSubstr("plant.B"));
  j = good;
  j["states"] = 6;
  EXPECT_THAT(error(j), HasSubstr("key 'states'"));
  j = good;
  j["lyapunov"] = "banana";
  EXPECT_THAT(error(j), HasSubstr("g.json"));
  j = good;
  j["schedule"][0]["L"][0][0] = "x";
  EXPECT_THAT(error(j), HasSubstr("schedule[0].L"));
  j = good;
  j["lq"]["K"] = json::array({json::array({1.0, 2.0, 3.0, 4.0})});
  EXPECT_THAT(error(j), HasSubstr("lq.K"));
  j = good;
  j["schedule"] = json::array({good["schedule"][0]});
  EXPECT_THAT(error(j), HasSubstr("at least 2"));
  EXPECT_THAT(error(json::array()), HasSubstr("must be a JSON object"));

  const fs::path dir = TempDir("corrupt");
  { std::ofstream(dir / "gains.json") << "{\"gamma\": 1.0, "; }
  EXPECT_THAT(ErrorOf([&] { ReadGainTable((dir / "gains.json").string()); }),
              HasSubstr("not valid JSON"));
  EXPECT_THAT(ErrorOf([&] { ReadGainTable((dir / "nothing.json").string()); }),
              HasSubstr("no such file"));
  fs::remove_all(dir);
}

TEST(GainTableTest, WritesAllFourFiles) {
  const GainTable t = SyntheticTable();
  const fs::path dir = TempDir("files") / "out";
  WriteGainFiles(t, dir.string());
  for (const char* f : {"gains.json", "gains.mat", "gains.csv", "gains.h"}) {
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
    EXPECT_GT(fs::file_size(dir / f), 0u) << f;
  }
  // No temporary files are left behind.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  EXPECT_EQ(entries, 4);
  const GainTable back = ReadGainTable((dir / "gains.json").string());
  EXPECT_EQ(back.K[2], t.K[2]);
  // CSV: header + one row per table speed, 1 + nu·n + n·ny columns.
  std::istringstream csv(Slurp(dir / "gains.csv"));
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 1 + 8 + 8 - 1);
  EXPECT_THAT(line, HasSubstr("K_1_3"));
  while (std::getline(csv, line)) rows += !line.empty();
  EXPECT_EQ(rows, 3);
  fs::remove_all(dir.parent_path());
}

// gains.h compiles with the system C compiler and interpolates like GainTable::GainAt.
TEST(GainTableTest, CHeaderCompilesAndMatchesTheCppInterpolation) {
  if (std::system("cc --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no system cc";
  const GainTable t = SyntheticTable();
  const fs::path dir = TempDir("cheader");
  WriteFileAtomic((dir / "gains.h").string(), GainTableCHeader(t));
  // A unit that includes it without using it must compile too (no unused warnings).
  {
    std::ofstream(dir / "unused.c")
        << "#include \"gains.h\"\nint unused_unit(void) { return GYROSYN_N; }\n";
  }
  {
    std::ofstream c(dir / "main.c");
    c << R"(#include <stdio.h>
#include "gains.h"
int main(int argc, char** argv) {
  double K[GYROSYN_NU][GYROSYN_N], L[GYROSYN_N][GYROSYN_NY], xh[GYROSYN_N], y[GYROSYN_NY];
  double u[GYROSYN_NU], dxh[GYROSYN_N];
  double p;
  int i, j;
  if (argc < 2 || sscanf(argv[1], "%lf", &p) != 1) return 2;
  gyrosyn_gain_at(p, K, L);
  for (i = 0; i < GYROSYN_NU; ++i)
    for (j = 0; j < GYROSYN_N; ++j) printf("%.17g\n", K[i][j]);
  for (i = 0; i < GYROSYN_N; ++i)
    for (j = 0; j < GYROSYN_NY; ++j) printf("%.17g\n", L[i][j]);
  for (i = 0; i < GYROSYN_N; ++i) xh[i] = 1.0;
  for (i = 0; i < GYROSYN_NY; ++i) y[i] = 0.0;
  gyrosyn_controller(p, xh, y, u, dxh);
  for (i = 0; i < GYROSYN_NU; ++i) printf("%.17g\n", u[i]);
  for (i = 0; i < GYROSYN_N; ++i) printf("%.17g\n", dxh[i]);
  return 0;
}
)";
  }
  const std::string cc = "cc -std=c99 -Wall -Wextra -pedantic -Werror -I" + dir.string();
  const std::string log = (dir / "cc.log").string();
  ASSERT_EQ(std::system((cc + " -c " + (dir / "unused.c").string() + " -o " +
                         (dir / "unused.o").string() + " > " + log + " 2>&1")
                            .c_str()),
            0)
      << Slurp(log);
  ASSERT_EQ(std::system((cc + " " + (dir / "main.c").string() + " -o " + (dir / "main").string() +
                         " > " + log + " 2>&1")
                            .c_str()),
            0)
      << Slurp(log);

  for (double p : {0.0, 785.5, 1571.0, 300.0, 1200.25, -10.0, 2000.0}) {
    const std::string out = (dir / "out.txt").string();
    char arg[64];
    std::snprintf(arg, sizeof arg, "%.17g", p);
    ASSERT_EQ(std::system(((dir / "main").string() + " " + arg + " > " + out).c_str()), 0);
    std::istringstream values(Slurp(out));
    const Eigen::MatrixXd K = t.GainAt(p), L = t.ObserverGainAt(p);
    const bool at_row = p == 0.0 || p == 785.5 || p == 1571.0;
    double v;
    for (int i = 0; i < K.rows(); ++i) {
      for (int j = 0; j < K.cols(); ++j) {
        ASSERT_TRUE(values >> v);
        if (at_row) {
          EXPECT_EQ(v, K(i, j)) << "p = " << p;  // exact at the table speeds
        } else {
          EXPECT_NEAR(v, K(i, j), 1e-13 * (1 + std::abs(K(i, j)))) << "p = " << p;
        }
      }
    }
    for (int i = 0; i < L.rows(); ++i) {
      for (int j = 0; j < L.cols(); ++j) {
        ASSERT_TRUE(values >> v);
        EXPECT_NEAR(v, L(i, j), 1e-13 * (1 + std::abs(L(i, j)))) << "p = " << p;
      }
    }
    // u = K 1, dxh = A(p) 1 + B u − L C 1 (y = 0).
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(t.states());
    const Eigen::VectorXd u = K * ones;
    const Eigen::VectorXd dx = t.plant.A(p) * ones + t.plant.B * u - L * t.plant.C * ones;
    for (int i = 0; i < u.size(); ++i) {
      ASSERT_TRUE(values >> v);
      EXPECT_NEAR(v, u(i), 1e-12 * (1 + u.cwiseAbs().sum()));
    }
    for (int i = 0; i < dx.size(); ++i) {
      ASSERT_TRUE(values >> v);
      EXPECT_NEAR(v, dx(i), 1e-11 * (1 + std::abs(dx(i)) + L.cwiseAbs().sum()));
    }
  }
  fs::remove_all(dir);
}

// The finer output grid takes K from the Lyapunov solution: K(p) = Y(θ) X(θ)⁻¹.
TEST(GainTableTest, RefinedOutputGridUsesTheLyapunovSolution) {
  GainTable t = SyntheticTable();
  // A plant whose observer Riccati equation is solvable: stable, observable diagonal plant.
  t.plant.A0 = -Eigen::MatrixXd::Identity(4, 4);
  t.plant.A0(1, 0) = 0.5;
  t.plant.A1.setZero();
  std::string why;
  ASSERT_TRUE(RefineOutputGrid(5, &t, &why)) << why;
  ASSERT_EQ(t.speeds.size(), 5u);
  EXPECT_EQ(t.speeds.front(), 0.0);
  EXPECT_EQ(t.speeds.back(), t.plant.pmax);
  EXPECT_EQ(t.grid.size(), 3u);  // synthesis grid kept
  for (size_t k = 0; k < t.speeds.size(); ++k) {
    const double theta = t.speeds[k] / t.plant.pmax;
    const Eigen::MatrixXd X = t.solution.X0 + theta * t.solution.XP;
    const Eigen::MatrixXd Y = t.solution.Y0 + theta * t.solution.YP;
    EXPECT_TRUE(t.K[k].isApprox(Y * X.inverse(), 1e-10)) << "row " << k;
    EXPECT_EQ(t.L[k].rows(), 4);
  }
  EXPECT_NO_THROW(t.Validate("refined"));
}

}  // namespace
}  // namespace gyrosyn::synthesis
