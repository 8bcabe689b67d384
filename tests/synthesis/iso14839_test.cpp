// ISO 14839-3 sensitivity peaks (gyrosyn/synthesis/iso14839.h) checked independently: a small
// two-mass AMB plant with an LQG controller, its peak against a brute-force dense sweep of
// (I + K_n G)⁻¹ (K_n = −C_K, the negative-feedback controller; the loop broken at the actuator
// input) built from the state-space matrices, and against Octave's H∞ norm (octave-control).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "gyrosyn/model/lpv_plant.h"
#include "gyrosyn/model/state_space.h"
#include "gyrosyn/synthesis/iso14839.h"
#include "gyrosyn/synthesis/sampled_data.h"
#include "gyrosyn/synthesis/verification.h"

namespace gyrosyn::synthesis {
namespace {

using Complex = std::complex<double>;

// Two masses (0.5 kg) on AMBs (negative stiffness kx = 2e4 N/m, ki = 10 N/A), coupled by a
// lightly damped spring (1e6 N/m, 0.2 N·s/m): a rigid mode pair and a flexible mode near
// 2000 rad/s with ζ ≈ 1e-4.
struct SmallLoop {
  model::LpvPlant plant;
  Eigen::MatrixXd K, L;
};

SmallLoop MakeSmallLoop(double weight_flexible) {
  const double m = 0.5, kx = 2e4, ki = 10.0, kc = 1e6, cc = 0.2;
  Eigen::Matrix2d M = m * Eigen::Matrix2d::Identity();
  Eigen::Matrix2d Kk;
  Kk << kc - kx, -kc, -kc, kc - kx;
  Eigen::Matrix2d Cc;
  Cc << cc, -cc, -cc, cc;
  SmallLoop s;
  model::LpvPlant& p = s.plant;
  p.A0 = Eigen::MatrixXd::Zero(4, 4);
  p.A0.topRightCorner(2, 2).setIdentity();
  p.A0.bottomLeftCorner(2, 2) = -M.inverse() * Kk;
  p.A0.bottomRightCorner(2, 2) = -M.inverse() * Cc;
  p.A1 = Eigen::MatrixXd::Zero(4, 4);
  p.B = Eigen::MatrixXd::Zero(4, 2);
  p.B.bottomRows(2) = M.inverse() * ki;
  p.C = Eigen::MatrixXd::Zero(2, 4);
  p.C.leftCols(2).setIdentity();
  p.pmax = 1.0;
  p.ki = ki;
  // LQR on displacements (the flexible coordinate weighted lightly) and a Kalman filter.
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(4, 4);
  Q(0, 0) = Q(1, 1) = 1e8;
  Eigen::Vector4d d(1.0, -1.0, 0.0, 0.0);
  Q += weight_flexible * d * d.transpose();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(2, 2);
  const model::CareResult reg = model::SolveCare(p.A0, p.B, Q, R);
  EXPECT_TRUE(reg.ok) << reg.message;
  s.K = reg.K;
  const Eigen::MatrixXd W = p.B * p.B.transpose() / (ki * ki);
  const Eigen::MatrixXd V = 1e-10 * Eigen::MatrixXd::Identity(2, 2);
  const model::CareResult filt = model::SolveCare(p.A0.transpose(), p.C.transpose(), W, V);
  EXPECT_TRUE(filt.ok) << filt.message;
  s.L = -filt.K.transpose();
  return s;
}

SensitivityLoop LoopOf(const SmallLoop& s) {
  return ObserverSensitivityLoop(ObserverClosedLoop(s.plant, 0.0, s.plant, 0.0, s.K, s.L),
                                 s.plant.B, s.K);
}

// (I + K_n G)⁻¹ at jω from the plant and controller matrices separately.
Eigen::Matrix2cd BruteSensitivity(const SmallLoop& s, double w) {
  const Complex jw(0.0, w);
  const Eigen::MatrixXcd A = s.plant.A0.cast<Complex>();
  const Eigen::MatrixXcd I4 = Eigen::MatrixXcd::Identity(4, 4);
  const Eigen::MatrixXcd G =
      s.plant.C.cast<Complex>() * (jw * I4 - A).lu().solve(s.plant.B.cast<Complex>());
  const Eigen::MatrixXd Ak = s.plant.A0 + s.plant.B * s.K - s.L * s.plant.C;
  const Eigen::MatrixXcd Ck =
      s.K.cast<Complex>() * (jw * I4 - Ak.cast<Complex>()).lu().solve(s.L.cast<Complex>());
  const Eigen::MatrixXcd Kn = -Ck;
  return (Eigen::Matrix2cd::Identity() + Kn * G).inverse();
}

TEST(Iso14839, ZonesAndNames) {
  EXPECT_EQ(IsoZoneOf(2.99), IsoZone::kA);
  EXPECT_EQ(IsoZoneOf(3.0), IsoZone::kB);
  EXPECT_EQ(IsoZoneOf(3.99), IsoZone::kB);
  EXPECT_EQ(IsoZoneOf(4.5), IsoZone::kC);
  EXPECT_EQ(IsoZoneOf(5.0), IsoZone::kD);
  EXPECT_EQ(IsoZoneOf(std::numeric_limits<double>::infinity()), IsoZone::kD);
  EXPECT_EQ(IsoZoneOf(std::nan("")), IsoZone::kD);
  EXPECT_EQ(ParseIsoZone("C"), IsoZone::kC);
  EXPECT_THROW(ParseIsoZone("E"), std::invalid_argument);
  EXPECT_EQ(AxisName(0, 4), "h1");
  EXPECT_EQ(AxisName(3, 4), "v2");
}

TEST(Iso14839, PeakMatchesDenseBruteForceSweep) {
  for (double wf : {0.0, 1e10}) {
    const SmallLoop s = MakeSmallLoop(wf);
    const SensitivityPeaks peaks = SensitivityPeak(LoopOf(s));
    ASSERT_TRUE(peaks.stable);
    // Dense log sweep 1 … 1e5 rad/s, 400 000 points (ratio 1.0000288 between points).
    double brute[2] = {0.0, 0.0}, brute_w[2] = {0.0, 0.0};
    const int n = 400000;
    for (int k = 0; k <= n; ++k) {
      const double w = std::pow(10.0, 5.0 * k / n);
      const Eigen::Matrix2cd S = BruteSensitivity(s, w);
      for (int j = 0; j < 2; ++j) {
        if (std::abs(S(j, j)) > brute[j]) {
          brute[j] = std::abs(S(j, j));
          brute_w[j] = w;
        }
      }
    }
    for (int j = 0; j < 2; ++j) {
      SCOPED_TRACE("axis " + std::to_string(j) + ", flexible weight " + std::to_string(wf));
      // The refined peak is the true maximum: never below the sweep, and the sweep (dense but
      // finite) comes within 1e-4 of it.
      EXPECT_GE(peaks.axes[j].peak, brute[j] * (1.0 - 1e-12))
          << (peaks.axes[j].peak / brute[j] - 1.0) << " at " << peaks.axes[j].frequency << " vs "
          << brute_w[j];
      EXPECT_LE(peaks.axes[j].peak, brute[j] * (1.0 + 1e-4));
      EXPECT_NEAR(peaks.axes[j].frequency, brute_w[j], 1e-3 * brute_w[j]);
      // The state-space loop agrees with the brute-force formula pointwise.
      const Eigen::MatrixXcd S = SensitivityAt(LoopOf(s), brute_w[j]);
      EXPECT_NEAR(std::abs(S(j, j)), brute[j], 1e-9 * brute[j]);
    }
  }
}

TEST(Iso14839, PeakDoesNotDependOnTheUnitsOfTheStates) {
  // A stable 10-state loop with 2 inputs (fixed pseudo-random entries, eigenvalues shifted into
  // the left half plane), and the same loop in badly chosen units (states scaled over 16
  // decades): S is unchanged, and the balanced coordinates keep the modal form usable where the
  // raw eigenvectors would be singular to working precision.
  const int m = 10, nu = 2;
  unsigned state = 12345u;
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / static_cast<double>(1u << 24) - 0.5;
  };
  SensitivityLoop loop;
  loop.A.resize(m, m);
  loop.B.resize(m, nu);
  loop.C.resize(nu, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) loop.A(i, j) = 10.0 * next();
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < nu; ++j) loop.B(i, j) = next(), loop.C(j, i) = next();
  const double shift = Eigen::EigenSolver<Eigen::MatrixXd>(loop.A).eigenvalues().real().maxCoeff();
  loop.A.diagonal().array() -= shift + 1.0;
  Eigen::VectorXd t(m);
  for (int i = 0; i < m; ++i) t(i) = std::pow(10.0, -8.0 + 16.0 * i / (m - 1));
  SensitivityLoop ugly = loop;
  ugly.A = t.cwiseInverse().asDiagonal() * loop.A * t.asDiagonal();
  ugly.B = t.cwiseInverse().asDiagonal() * loop.B;
  ugly.C = loop.C * t.asDiagonal();
  const SensitivityPeaks a = SensitivityPeak(loop), b = SensitivityPeak(ugly);
  ASSERT_TRUE(a.stable && b.stable);
  EXPECT_FALSE(a.direct);
  EXPECT_FALSE(b.direct);
  for (int j = 0; j < nu; ++j) {
    EXPECT_NEAR(b.axes[j].peak, a.axes[j].peak, 1e-9 * a.axes[j].peak) << "axis " << j;
    EXPECT_NEAR(b.axes[j].frequency, a.axes[j].frequency, 1e-4 * a.axes[j].frequency);
  }
  const double w = a.axes[0].frequency;
  EXPECT_LT((SensitivityAt(ugly, w) - SensitivityAt(loop, w)).norm(),
            1e-9 * SensitivityAt(loop, w).norm());
}

TEST(Iso14839, HessenbergSolveMatchesAComplexLu) {
  // A non-normal 30-state loop with 4 inputs: the Hessenberg elimination (pivoting between
  // adjacent rows) against a full complex LU of λI − A, continuous and sampled, near and away
  // from the eigenvalues.
  std::srand(7);
  SensitivityLoop loop;
  loop.A = Eigen::MatrixXd::Random(30, 30) * 40.0;
  loop.A.diagonal().array() -= 200.0;
  loop.B = Eigen::MatrixXd::Random(30, 4);
  loop.C = Eigen::MatrixXd::Random(4, 30);
  const Eigen::VectorXcd poles = loop.A.eigenvalues();
  for (double Ts : {0.0, 1e-4}) {
    loop.sample_time = Ts;
    std::vector<double> omegas = {
        0.0, 1.0, 37.0, 1e3, 2e4, std::abs(poles(0).imag()), std::abs(poles(5).imag())};
    for (double w : omegas) {
      const Complex lambda = Ts > 0.0 ? std::polar(1.0, w * Ts) : Complex(0.0, w);
      Eigen::MatrixXcd M = -loop.A.cast<Complex>();
      M.diagonal().array() += lambda;
      Eigen::MatrixXcd ref = loop.C.cast<Complex>() * M.lu().solve(loop.B.cast<Complex>());
      ref.diagonal().array() += 1.0;
      const Eigen::MatrixXcd S = SensitivityAt(loop, w);
      EXPECT_LE((S - ref).norm(), 1e-11 * ref.norm()) << "Ts " << Ts << ", ω " << w;
    }
    const std::vector<double> mag = SensitivityMagnitude(loop, 2, omegas);
    for (size_t k = 0; k < omegas.size(); ++k) {
      EXPECT_DOUBLE_EQ(mag[k], std::abs(SensitivityAt(loop, omegas[k])(2, 2)));
    }
  }
}

TEST(Iso14839, PeakResolvesAVeryLightlyDampedMode) {
  // The flexible mode (ζ ≈ 1e-4) is hardly controlled: |S| has a narrow resonance there that
  // a plain 20-points-per-decade grid would miss.
  const SmallLoop s = MakeSmallLoop(0.0);
  const SensitivityLoop loop = LoopOf(s);
  const SensitivityPeaks peaks = SensitivityPeak(loop);
  double coarse = 0.0;
  for (int k = 0; k <= 100; ++k) {
    const double w = std::pow(10.0, 5.0 * k / 100);
    coarse = std::max(coarse, std::abs(SensitivityAt(loop, w)(0, 0)));
  }
  EXPECT_GT(peaks.axes[0].peak, coarse * (1.0 + 1e-3));
}

TEST(Iso14839, PeakMatchesOctave) {
  if (std::system("command -v octave > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "octave not found on PATH: the Octave cross-check was not run";
  }
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("gyrosyn_iso_octave_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const SmallLoop s = MakeSmallLoop(1e10);
  auto mat = [](const Eigen::MatrixXd& m) {
    std::ostringstream o;
    o.precision(17);
    o << "[";
    for (int i = 0; i < m.rows(); ++i) {
      for (int j = 0; j < m.cols(); ++j) o << m(i, j) << (j + 1 < m.cols() ? " " : "");
      o << (i + 1 < m.rows() ? "; " : "");
    }
    return o.str() + "]";
  };
  std::ofstream script(dir / "peak.m");
  script << "pkg load control;\n"
         << "A = " << mat(s.plant.A0) << ";\nB = " << mat(s.plant.B) << ";\nC = " << mat(s.plant.C)
         << ";\nK = " << mat(s.K) << ";\nL = " << mat(s.L) << ";\n"
         << "P = ss(A, B, C, zeros(2));\nCk = ss(A + B*K - L*C, L, K, zeros(2));\n"
         << "Si = feedback(ss(eye(2)), -Ck*P);\n"
         << "for j = 1:2\n  [g, w] = norm(Si(j, j), Inf, 1e-12);\n  printf('%.15g %.15g\\n', g, "
            "w);\nend\n";
  script.close();
  const std::string out = (dir / "out.txt").string();
  const std::string cmd = "cd '" + dir.string() +
                          "' && timeout 120 octave --no-gui --quiet peak.m > '" + out + "' 2>&1";
  if (std::system(cmd.c_str()) != 0 || std::system(("grep -q . '" + out + "'").c_str()) != 0) {
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove_all(dir);
    if (text.str().find("control") != std::string::npos &&
        text.str().find("not") != std::string::npos) {
      GTEST_SKIP() << "octave-control not available: " << text.str();
    }
    FAIL() << "octave failed: " << text.str();
  }
  std::ifstream in(out);
  const SensitivityPeaks peaks = SensitivityPeak(LoopOf(s));
  for (int j = 0; j < 2; ++j) {
    double g = 0.0, w = 0.0;
    ASSERT_TRUE(in >> g >> w) << "axis " << j;
    EXPECT_NEAR(peaks.axes[j].peak, g, 1e-6 * g) << "axis " << j;
    // A broad maximum: its frequency is less sharply defined than its value.
    EXPECT_NEAR(peaks.axes[j].frequency, w, 1e-2 * w) << "axis " << j;
  }
  fs::remove_all(dir);
}

TEST(Iso14839, UnstableLoopIsZoneD) {
  SmallLoop s = MakeSmallLoop(0.0);
  s.K *= 0.01;  // far too little stiffness against kx
  const SensitivityPeaks peaks = SensitivityPeak(LoopOf(s));
  EXPECT_FALSE(peaks.stable);
  EXPECT_EQ(IsoZoneOf(peaks.peak), IsoZone::kD);
}

TEST(Iso14839, SampledLoopConvergesToTheContinuousOneForSmallTs) {
  const SmallLoop s = MakeSmallLoop(1e10);
  const SensitivityPeaks cont = SensitivityPeak(LoopOf(s));
  ContinuousObserverTable table;
  table.speeds = {0.0};
  table.A = {s.plant.A0};
  table.K = {s.K};
  table.L = {s.L};
  table.B = s.plant.B;
  table.C = s.plant.C;
  double previous_error = std::numeric_limits<double>::infinity();
  for (double ts : {1e-5, 1e-6}) {
    const DiscreteController c = DiscretiseObserverController(table, ts);
    const ZohDiscretisation truth = ZohDiscretise(s.plant.A0, s.plant.B, ts);
    const SensitivityPeaks sampled =
        SensitivityPeak(SampledSensitivityLoop(truth, s.plant.C, c, 0.0));
    ASSERT_TRUE(sampled.stable) << ts;
    const double error = std::abs(sampled.peak - cont.peak) / cont.peak;
    EXPECT_LT(error, previous_error) << ts;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.02);
}

TEST(SampledData, ZohMatchesTheSeriesForAScalarSystem) {
  Eigen::MatrixXd A(1, 1), B(1, 1);
  A << -3.0;
  B << 2.0;
  const ZohDiscretisation z = ZohDiscretise(A, B, 0.1);
  EXPECT_NEAR(z.Phi(0, 0), std::exp(-0.3), 1e-15);
  EXPECT_NEAR(z.Gamma(0, 0), 2.0 * (1.0 - std::exp(-0.3)) / 3.0, 1e-15);
}

}  // namespace
}  // namespace gyrosyn::synthesis
