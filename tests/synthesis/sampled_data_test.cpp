// The sampled-data controllers end to end: `gyrosyn synth --sample-time` writes gains.h; the
// header is compiled with the system C compiler (cc -std=c99 -Wall -Werror), its gyrosyn_step
// and gyrosyn_lq_step run on a recorded input and match the library's DiscreteController::Step
// to 1e-12 relative; then the C controller runs in closed loop against the full model
// (discretised by ZOH at Ts) and the state decays. Also the sampled-loop checks in gains.json.
#include <limits>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "gyrosyn/formats/gain_files.h"
#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/rotor.h"
#include "gyrosyn/synthesis/deployment.h"
#include "gyrosyn/synthesis/sampled_data.h"

namespace gyrosyn::synthesis {
namespace {

namespace fs = std::filesystem;
using cli_test::RunGyrosyn;
using cli_test::ScopedTempDir;

constexpr double kTs = 1e-4;

std::string CArray(const Eigen::MatrixXd& m) {
  std::ostringstream o;
  o.precision(17);
  o << "{";
  for (int i = 0; i < m.rows(); ++i) {
    o << (i ? "," : "") << "{";
    for (int j = 0; j < m.cols(); ++j) o << (j ? "," : "") << m(i, j);
    o << "}";
  }
  return o.str() + "}";
}

bool CompileC(const fs::path& dir, const std::string& source, const std::string& exe,
              std::string* log) {
  const std::string cmd = "cd '" + dir.string() + "' && cc -std=c99 -Wall -Werror -O2 -o " + exe +
                          " " + source + " -lm > cc.log 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(dir / "cc.log");
  std::stringstream s;
  s << in.rdbuf();
  *log = s.str();
  return rc == 0;
}

class SampledDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScopedTempDir("sampled");
    const auto r =
        RunGyrosyn("sampled", "synth --grid 5 --sample-time 1e-4 --out '" + dir_->path() + "'",
                   "OMP_NUM_THREADS=1");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path Dir() { return fs::path(dir_->path()); }
  static ScopedTempDir* dir_;
};
ScopedTempDir* SampledDataTest::dir_ = nullptr;

TEST_F(SampledDataTest, GainsJsonHoldsTheDiscreteTablesAndTheirChecks) {
  std::ifstream in(Dir() / "gains.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("sampled"));
  EXPECT_DOUBLE_EQ(j["sampled"]["sample_time"].get<double>(), kTs);
  EXPECT_EQ(j["sampled"]["schedule"].size(), j["schedule"].size());
  EXPECT_TRUE(j["sampled"]["check"]["stable"].get<bool>());
  EXPECT_TRUE(j["sampled"]["lq"]["check"]["checked"].get<bool>());
  ASSERT_TRUE(j.contains("iso14839"));
  EXPECT_TRUE(j["iso14839"]["zone"].is_string());
  EXPECT_TRUE(j["iso14839"]["lq"]["checked"].get<bool>());
  EXPECT_EQ(j["iso14839"]["per_speed"].size(), j["verification"]["dense_points"].get<size_t>());
  ASSERT_TRUE(j.contains("perturbation"));
  EXPECT_EQ(j["perturbation"]["corners"].size(), 5u);
  // The stored discrete matrices are those the library derives from the continuous table.
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  ASSERT_FALSE(table.sampled.empty());
  for (size_t k = 0; k < table.sampled.gs.speeds.size(); ++k) {
    const auto& row = j["sampled"]["schedule"][k];
    for (int r = 0; r < table.states(); ++r) {
      for (int c = 0; c < table.states(); ++c) {
        EXPECT_EQ(row["Phi"][r][c].get<double>(), table.sampled.gs.Phi[k](r, c));
      }
    }
  }
  EXPECT_TRUE(fs::exists(Dir() / "iso14839.png"));
}

TEST_F(SampledDataTest, CHeaderStepMatchesTheLibraryController) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  ASSERT_FALSE(table.sampled.empty());
  const DiscreteController& gs = table.sampled.gs;
  const DiscreteController& lq = table.sampled.lq;
  const int n = table.states(), nu = table.inputs(), ny = table.outputs();
  // A recorded input: speed ramp through every table row (and past pmax: clamped), noisy
  // sensor signals of 10 µm.
  const int steps = 600;
  std::vector<double> ps;
  std::vector<Eigen::VectorXd> ys;
  unsigned state = 12345u;
  auto noise = [&state] {
    state = state * 1103515245u + 12345u;
    return ((state >> 8) & 0xffff) / 65535.0 - 0.5;
  };
  std::ofstream input(Dir() / "input.txt");
  input.precision(17);
  for (int k = 0; k < steps; ++k) {
    const double p = 1.1 * table.plant.pmax * k / (steps - 1);
    Eigen::VectorXd y(ny);
    for (int i = 0; i < ny; ++i) y(i) = 1e-5 * (std::sin(0.05 * k + i) + noise());
    ps.push_back(p);
    ys.push_back(y);
    input << p;
    for (int i = 0; i < ny; ++i) input << " " << y(i);
    input << "\n";
  }
  input.close();
  std::ofstream main_c(Dir() / "replay.c");
  main_c << "#include <stdio.h>\n#include \"gains.h\"\n"
         << "int main(void) {\n"
         << "  double s[GYROSYN_STATE] = {0}, q[GYROSYN_STATE] = {0}, y[GYROSYN_NY], p;\n"
         << "  double u[GYROSYN_NU], v[GYROSYN_NU];\n  int i;\n"
         << "  FILE* f = fopen(\"input.txt\", \"r\");\n  if (!f) return 3;\n"
         << "  while (fscanf(f, \"%lf\", &p) == 1) {\n"
         << "    for (i = 0; i < GYROSYN_NY; ++i) if (fscanf(f, \"%lf\", &y[i]) != 1) return 4;\n"
         << "    gyrosyn_step(s, y, p, u);\n    gyrosyn_lq_step(q, y, v);\n"
         << "    for (i = 0; i < GYROSYN_NU; ++i) printf(\"%.17g \", u[i]);\n"
         << "    for (i = 0; i < GYROSYN_NU; ++i) printf(\"%.17g \", v[i]);\n"
         << "    printf(\"\\n\");\n  }\n  fclose(f);\n  return 0;\n}\n";
  main_c.close();
  std::string log;
  ASSERT_TRUE(CompileC(Dir(), "replay.c", "replay", &log)) << log;
  ASSERT_EQ(std::system(("cd '" + Dir().string() + "' && ./replay > replay.txt").c_str()), 0);
  std::ifstream out(Dir() / "replay.txt");
  Eigen::VectorXd zs = Eigen::VectorXd::Zero(n + nu), zq = Eigen::VectorXd::Zero(n + nu);
  std::vector<Eigen::VectorXd> lib_gs, lib_lq, c_gs, c_lq;
  double scale_gs = 0.0, scale_lq = 0.0;
  for (int k = 0; k < steps; ++k) {
    Eigen::VectorXd u, v;
    gs.Step(&zs, ys[k], ps[k], &u);
    lq.Step(&zq, ys[k], lq.speeds.front(), &v);
    Eigen::VectorXd cu(nu), cv(nu);
    for (int i = 0; i < nu; ++i) ASSERT_TRUE(out >> cu(i)) << "step " << k;
    for (int i = 0; i < nu; ++i) ASSERT_TRUE(out >> cv(i)) << "step " << k;
    lib_gs.push_back(u);
    lib_lq.push_back(v);
    c_gs.push_back(cu);
    c_lq.push_back(cv);
    scale_gs = std::max(scale_gs, u.cwiseAbs().maxCoeff());
    scale_lq = std::max(scale_lq, v.cwiseAbs().maxCoeff());
  }
  ASSERT_GT(scale_gs, 0.0);
  ASSERT_GT(scale_lq, 0.0);
  double worst_gs = 0.0, worst_lq = 0.0;
  for (int k = 0; k < steps; ++k) {
    worst_gs = std::max(worst_gs, (lib_gs[k] - c_gs[k]).cwiseAbs().maxCoeff() / scale_gs);
    worst_lq = std::max(worst_lq, (lib_lq[k] - c_lq[k]).cwiseAbs().maxCoeff() / scale_lq);
  }
  EXPECT_LE(worst_gs, 1e-12);
  EXPECT_LE(worst_lq, 1e-12);
  // The commands are not trivially equal between the two controllers.
  EXPECT_GT((lib_gs.back() - lib_lq.back()).norm(), 0.0);
}

TEST_F(SampledDataTest, CControllerStabilisesTheFullModel) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::LpvPlant full = model::FullModel(model::AssembleRotor(model::DefaultRotorSpec()));
  const int nt = full.states();
  std::ostringstream c;
  c << "#include <stdio.h>\n#include <math.h>\n#include \"gains.h\"\n#define NT " << nt << "\n";
  const std::vector<double> speeds = {0.0, 0.6 * full.pmax, full.pmax};
  for (size_t i = 0; i < speeds.size(); ++i) {
    const ZohDiscretisation z = ZohDiscretise(full.A(speeds[i]), full.B, kTs);
    c << "static const double Phi" << i << "[NT][NT] = " << CArray(z.Phi) << ";\n"
      << "static const double Gam" << i << "[NT][GYROSYN_NU] = " << CArray(z.Gamma) << ";\n";
  }
  c << "static const double Ct[GYROSYN_NY][NT] = " << CArray(full.C) << ";\n"
    << "static double run(const double Phi[NT][NT], const double Gam[NT][GYROSYN_NU], double p) {\n"
    << "  double x[NT] = {0}, xn[NT], s[GYROSYN_STATE] = {0}, y[GYROSYN_NY], u[GYROSYN_NU];\n"
    << "  double n0, n1 = 0.0;\n  int k, i, j;\n"
    << "  x[0] = 1e-5;  /* 10 µm at the first displacement DOF */\n"
    << "  n0 = 1e-5;\n"
    << "  for (k = 0; k < 200000; ++k) {\n"
    << "    for (i = 0; i < GYROSYN_NY; ++i) { y[i] = 0; for (j = 0; j < NT; ++j) y[i] += Ct[i][j] "
       "* x[j]; }\n"
    << "    gyrosyn_step(s, y, p, u);\n"
    << "    for (i = 0; i < NT; ++i) { double a = 0; for (j = 0; j < NT; ++j) a += Phi[i][j] * "
       "x[j];\n"
    << "      for (j = 0; j < GYROSYN_NU; ++j) a += Gam[i][j] * u[j];\n"
    << "      xn[i] = a;\n    }\n"
    << "    for (i = 0; i < NT; ++i) x[i] = xn[i];\n"
    << "  }\n"
    << "  for (i = 0; i < NT / 2; ++i) n1 += x[i] * x[i];\n"
    << "  return sqrt(n1) / n0;\n}\n"
    << "int main(void) {\n";
  for (size_t i = 0; i < speeds.size(); ++i) {
    c << "  printf(\"%.17g\\n\", run(Phi" << i << ", Gam" << i << ", " << speeds[i] << "));\n";
  }
  c << "  return 0;\n}\n";
  std::ofstream(Dir() / "closed_loop.c") << c.str();
  std::string log;
  ASSERT_TRUE(CompileC(Dir(), "closed_loop.c", "closed_loop", &log)) << log;
  ASSERT_EQ(std::system(("cd '" + Dir().string() + "' && ./closed_loop > cl.txt").c_str()), 0);
  std::ifstream in(Dir() / "cl.txt");
  for (size_t i = 0; i < speeds.size(); ++i) {
    double ratio = 0.0;
    ASSERT_TRUE(in >> ratio) << i;
    // 20 s of closed loop (the slowest closed-loop mode decays at ≈ 0.7 1/s at p_max).
    EXPECT_TRUE(std::isfinite(ratio)) << "p = " << speeds[i];
    EXPECT_LT(ratio, 1e-3) << "p = " << speeds[i];
    // The library's eigenvalue check of the same loop agrees.
    const SampledCheck check = CheckSampledLoop(table.sampled.gs, true, full, {speeds[i]});
    EXPECT_TRUE(check.stable) << "p = " << speeds[i];
    EXPECT_LT(check.max_abs_eig, 1.0);
  }
}

TEST_F(SampledDataTest, MaxSampleTimeBracketsTheZoneBLimit) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::LpvPlant full = model::FullModel(model::AssembleRotor(model::DefaultRotorSpec()));
  const std::vector<double> speeds = {0.0, 0.5 * full.pmax, full.pmax};
  const MaxSampleTime r = FindMaxSampleTime(table, full, speeds, IsoZone::kB, 0.01);
  ASSERT_TRUE(r.found) << r.message;
  EXPECT_LE(r.failing / r.sample_time, 1.01 + 1e-12);
  auto passes = [&](double ts) {
    const SampledCheck c = CheckSampledLoop(DiscretiseGainTable(table, ts).gs, true, full, speeds);
    return c.stable && static_cast<int>(c.iso.zone) <= static_cast<int>(IsoZone::kB);
  };
  EXPECT_TRUE(passes(r.sample_time));
  EXPECT_FALSE(passes(r.failing));
  EXPECT_TRUE(r.at_limit.stable);
}

// The deployment checks share their speeds among threads; every speed is computed alone and
// combined in order, so the margins are the same bit for bit for 1, 2 and 5 threads, and the
// bearing box too.
TEST_F(SampledDataTest, ContinuousChecksAreTheSameForAnyThreadCount) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  const model::LpvPlant full = model::FullModel(rotor);
  std::vector<double> speeds;
  for (int k = 0; k <= 12; ++k) speeds.push_back(full.pmax * k / 12.0);
  const ContinuousCheck one =
      CheckContinuousLoop(table, full, ControllerKind::kGainScheduled, speeds, nullptr, 1);
  ASSERT_TRUE(one.iso.checked);
  ASSERT_EQ(one.iso.per_speed.size(), speeds.size());
  const PerturbationSummary box_one =
      CheckBearingBox(table, rotor, 0.1, 0.2, speeds, nullptr, nullptr, 1);
  for (int threads : {2, 5}) {
    SCOPED_TRACE(threads);
    const ContinuousCheck many =
        CheckContinuousLoop(table, full, ControllerKind::kGainScheduled, speeds, nullptr, threads);
    EXPECT_EQ(many.max_real, one.max_real);
    EXPECT_EQ(many.iso.peak, one.iso.peak);
    EXPECT_EQ(many.iso.worst_speed, one.iso.worst_speed);
    ASSERT_EQ(many.iso.per_speed.size(), one.iso.per_speed.size());
    for (size_t k = 0; k < speeds.size(); ++k) {
      EXPECT_EQ(many.iso.per_speed[k].peak, one.iso.per_speed[k].peak) << k;
      EXPECT_EQ(many.iso.per_speed[k].frequency, one.iso.per_speed[k].frequency) << k;
    }
    const PerturbationSummary box =
        CheckBearingBox(table, rotor, 0.1, 0.2, speeds, nullptr, nullptr, threads);
    ASSERT_EQ(box.corners.size(), box_one.corners.size());
    for (size_t c = 0; c < box.corners.size(); ++c) {
      EXPECT_EQ(box.corners[c].gs_iso.peak, box_one.corners[c].gs_iso.peak) << c;
      EXPECT_EQ(box.corners[c].lq_max_real, box_one.corners[c].lq_max_real) << c;
    }
    EXPECT_EQ(box.worst_gs, box_one.worst_gs);
  }
}

// Verification check 3 and the nominal deployment loops are the same matrices: computed once
// (NominalLoops), the full-model poles give the report that check 3 computes alone, to rounding
// (the ISO check balances the loop, check 3's DGEEV balances it its own way), and they are
// really used: poles on other speeds are ignored, a NaN entry is computed.
TEST_F(SampledDataTest, CheckThreeReadsThePolesOfTheNominalLoops) {
  const GainTable table = ReadGainTable((Dir() / "gains.json").string());
  const model::RotorModel rotor = model::AssembleRotor(model::DefaultRotorSpec());
  const model::LpvPlant full = model::FullModel(rotor);
  const NominalLoops nominal = CheckNominalLoops(table, full);
  ASSERT_TRUE(nominal.checked);
  const VerificationReport alone = VerifyGainTable(table, &full);
  FullModelPoles poles = nominal.poles();
  ASSERT_EQ(poles.speeds.size(), alone.points.size());
  ASSERT_EQ(poles.lq_max_real.size(), alone.points.size());
  VerificationOptions vopts;
  vopts.full_poles = &poles;
  const VerificationReport shared = VerifyGainTable(table, &full, vopts);
  ASSERT_EQ(shared.points.size(), alone.points.size());
  for (size_t k = 0; k < alone.points.size(); ++k) {
    EXPECT_EQ(shared.points[k].full_max_real, poles.gs_max_real[k]) << k;
    EXPECT_EQ(shared.points[k].lq_full_max_real, poles.lq_max_real[k]) << k;
    EXPECT_NEAR(shared.points[k].full_max_real, alone.points[k].full_max_real, 1e-7) << k;
    EXPECT_NEAR(shared.points[k].lq_full_max_real, alone.points[k].lq_full_max_real, 1e-7) << k;
  }
  EXPECT_EQ(shared.full_stable, alone.full_stable);
  EXPECT_EQ(shared.verdict(), alone.verdict());
  // A NaN entry is computed here; poles on other speeds are not used at all.
  poles.gs_max_real[3] = std::numeric_limits<double>::quiet_NaN();
  const VerificationReport patched = VerifyGainTable(table, &full, vopts);
  EXPECT_EQ(patched.points[3].full_max_real, alone.points[3].full_max_real);
  EXPECT_EQ(patched.points[4].full_max_real, poles.gs_max_real[4]);
  poles.speeds.back() *= 0.5;
  const VerificationReport other = VerifyGainTable(table, &full, vopts);
  for (size_t k = 0; k < alone.points.size(); ++k) {
    EXPECT_EQ(other.points[k].full_max_real, alone.points[k].full_max_real) << k;
  }
  // The deployment checks take the given loops: the same margins as computing them.
  GainTable given = table, own = table;
  DeploymentSettings settings;
  settings.perturb_ki = settings.perturb_kx = 0.0;
  ASSERT_TRUE(RunDeploymentChecks(settings, rotor, full, &given, nullptr, &nominal));
  ASSERT_TRUE(RunDeploymentChecks(settings, rotor, full, &own));
  EXPECT_EQ(given.iso_gs.peak, own.iso_gs.peak);
  EXPECT_EQ(given.iso_lq.peak, own.iso_lq.peak);
  EXPECT_EQ(given.iso_gs.worst_speed, own.iso_gs.worst_speed);
}

}  // namespace
}  // namespace gyrosyn::synthesis
