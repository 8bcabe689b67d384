// State-space numerics against analytic cases and independent (Kronecker) solves.
#include "gyrosyn/model/state_space.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

namespace gyrosyn::model {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A fixed pseudo-random matrix (LCG), so tests are deterministic without <random> portability
// concerns.
MatrixXd FixedRandom(int rows, int cols, unsigned seed) {
  MatrixXd m(rows, cols);
  unsigned state = seed;
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) {
      state = state * 1664525u + 1013904223u;
      m(i, j) = (static_cast<double>(state >> 8) / 16777216.0) * 2.0 - 1.0;
    }
  }
  return m;
}

TEST(SolveCareTest, ScalarMatchesClosedForm) {
  // ẋ = a x + b u, cost q x² + r u²: 2 a P − P² b² / r + q = 0.
  const double a = 1.0, b = 2.0, q = 3.0, r = 0.5;
  const double p_exact = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  const CareResult res = SolveCare(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b),
                                   MatrixXd::Constant(1, 1, q), MatrixXd::Constant(1, 1, r));
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_NEAR(res.P(0, 0), p_exact, 1e-12 * p_exact);
  EXPECT_NEAR(res.K(0, 0), -b * p_exact / r, 1e-12 * b * p_exact / r);
  EXPECT_LT(a + b * res.K(0, 0), 0.0);
}

TEST(SolveCareTest, DoubleIntegratorMatchesClosedForm) {
  // A = [[0,1],[0,0]], B = [0;1], Q = I, R = 1: P = [[√3, 1], [1, √3]], K = −[1, √3].
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const CareResult res = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_TRUE(res.ok) << res.message;
  const double s3 = std::sqrt(3.0);
  MatrixXd P(2, 2);
  P << s3, 1, 1, s3;
  EXPECT_LT((res.P - P).norm(), 1e-12);
  EXPECT_NEAR(res.K(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(res.K(0, 1), -s3, 1e-12);
}

TEST(SolveCareTest, RandomUnstableSystemResidualAndStability) {
  const int n = 8, m = 3;
  const MatrixXd A = FixedRandom(n, n, 7) + 0.5 * MatrixXd::Identity(n, n);  // unstable
  const MatrixXd B = FixedRandom(n, m, 11);
  const MatrixXd Cq = FixedRandom(2, n, 13);
  const MatrixXd Q = Cq.transpose() * Cq + 1e-3 * MatrixXd::Identity(n, n);
  MatrixXd R = FixedRandom(m, m, 17);
  R = R * R.transpose() + MatrixXd::Identity(m, m);
  ASSERT_GT(MaxRealPart(A), 0.0);
  const CareResult res = SolveCare(A, B, Q, R);
  ASSERT_TRUE(res.ok) << res.message;
  const MatrixXd residual =
      A.transpose() * res.P + res.P * A - res.P * B * R.inverse() * B.transpose() * res.P + Q;
  EXPECT_LT(residual.norm(), 1e-9 * (Q.norm() + res.P.norm()));
  EXPECT_LT((res.P - res.P.transpose()).norm(), 1e-14 * res.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(res.P).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(MaxRealPart(A + B * res.K), 0.0);
  // Filter form: (Aᵀ, Cᵀ, W, V) gives L = P Cᵀ V⁻¹ = −Kᵀ and a stable A − L C.
  const MatrixXd W = B * B.transpose() + 1e-3 * MatrixXd::Identity(n, n);
  const MatrixXd V = 0.01 * MatrixXd::Identity(2, 2);
  const CareResult filter = SolveCare(A.transpose(), Cq.transpose(), W, V);
  ASSERT_TRUE(filter.ok) << filter.message;
  const MatrixXd L = filter.P * Cq.transpose() * V.inverse();
  EXPECT_LT((L + filter.K.transpose()).norm(), 1e-9 * L.norm());
  EXPECT_LT(MaxRealPart(A - L * Cq), 0.0);
}

TEST(SolveCareTest, UnstabilisableSystemIsReportedNotThrown) {
  // The unstable mode x2 is not reachable from u: every method fails, and the message says so.
  MatrixXd A(2, 2), B(2, 1);
  A << -1, 0, 0, 1;
  B << 1, 0;
  const CareResult res = SolveCare(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_FALSE(res.ok);
  EXPECT_EQ(res.P.size(), 0);
  for (const char* method : {"SB02OD ", "SB02RD ", "SB02OD-unbalanced "})
    EXPECT_NE(res.message.find(method), std::string::npos) << method << " in: " << res.message;
}

TEST(SolveCareTest, UndetectableOscillatorHasNoStabilisingSolution) {
  // ẍ = −x with Q = 0: the Hamiltonian has eigenvalues ±j on the imaginary axis. Whatever a
  // method returns must not be accepted as the stabilising solution.
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, -1, 0;
  B << 0, 1;
  const CareResult res = SolveCare(A, B, MatrixXd::Zero(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_FALSE(res.ok) << res.message;
  EXPECT_FALSE(res.message.empty());
}

TEST(SolveCareTest, SizeMismatchIsReported) {
  const CareResult res = SolveCare(MatrixXd::Identity(2, 2), MatrixXd::Ones(3, 1),
                                   MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("sizes"), std::string::npos);
}

TEST(SolveCareTest, EmptyMethodListIsReported) {
  CareOptions options;
  options.methods.clear();
  const CareResult res = SolveCare(MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1),
                                   MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1), options);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("no method"), std::string::npos) << res.message;
}

// The unstable random system of the test above, as one struct.
struct CareCase {
  MatrixXd A, B, Q, R;
};
CareCase RandomCase() {
  const int n = 8, m = 3;
  CareCase c;
  c.A = FixedRandom(n, n, 7) + 0.5 * MatrixXd::Identity(n, n);
  c.B = FixedRandom(n, m, 11);
  const MatrixXd Cq = FixedRandom(2, n, 13);
  c.Q = Cq.transpose() * Cq + 1e-3 * MatrixXd::Identity(n, n);
  c.R = FixedRandom(m, m, 17);
  c.R = c.R * c.R.transpose() + MatrixXd::Identity(m, m);
  return c;
}

// ρ_X of the header, computed here independently of the implementation.
double RelativeResidual(const CareCase& c, const MatrixXd& X) {
  const MatrixXd G = c.B * c.R.inverse() * c.B.transpose();
  const MatrixXd res = c.A.transpose() * X + X * c.A - X * G * X + c.Q;
  return res.norm() /
         ((c.A.transpose() * X).norm() + (X * c.A).norm() + (X * G * X).norm() + c.Q.norm());
}

TEST(SolveCareTest, ReportsTheAcceptedMethodAndItsFigures) {
  const CareCase c = RandomCase();
  const int n = static_cast<int>(c.A.rows());
  const CareResult res = SolveCare(c.A, c.B, c.Q, c.R);
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_EQ(res.method, "SB02OD");
  EXPECT_NE(res.message.find("SB02OD accepted"), std::string::npos) << res.message;
  // The figures are those of the header's acceptance test.
  // Recomputed here (with R⁻¹ instead of a Cholesky factor): the same at rounding level.
  const double independent = RelativeResidual(c, res.P);
  EXPECT_LE(res.relative_residual, res.residual_tolerance);
  EXPECT_LE(independent, res.residual_tolerance);
  EXPECT_LT(std::abs(independent - res.relative_residual), 0.5 * res.relative_residual);
  EXPECT_LT(res.relative_residual, 1e3 * n * std::numeric_limits<double>::epsilon());
  ASSERT_GT(res.rcond, 0.0);
  ASSERT_LE(res.rcond, 1.0);
  const double eps = std::numeric_limits<double>::epsilon();
  EXPECT_DOUBLE_EQ(res.residual_tolerance,
                   std::min(std::sqrt(eps), kCareResidualSafety * n * eps / res.rcond));
  EXPECT_NEAR(res.closed_loop_max_real, MaxRealPart(c.A + c.B * res.K),
              1e-9 * std::abs(res.closed_loop_max_real));
  EXPECT_LT(res.closed_loop_max_real, 0.0);
}

TEST(SolveCareTest, EveryMethodAloneGivesTheSameSolution) {
  const CareCase c = RandomCase();
  const CareResult reference = SolveCare(c.A, c.B, c.Q, c.R);
  ASSERT_TRUE(reference.ok) << reference.message;
  const struct {
    CareMethod method;
    const char* name;
  } methods[] = {{CareMethod::kGeneralisedSchur, "SB02OD"},
                 {CareMethod::kSchur, "SB02RD"},
                 {CareMethod::kGeneralisedSchurUnbalanced, "SB02OD-unbalanced"}};
  for (const auto& m : methods) {
    CareOptions options;
    options.methods = {m.method};
    const CareResult res = SolveCare(c.A, c.B, c.Q, c.R, options);
    ASSERT_TRUE(res.ok) << m.name << ": " << res.message;
    EXPECT_EQ(res.method, m.name);
    EXPECT_LT((res.P - reference.P).norm(), 1e-11 * reference.P.norm()) << m.name;
    EXPECT_LT(RelativeResidual(c, res.P), 1e-12) << m.name;
  }
}

TEST(SolveCareTest, TimeCostAndStateScalingsMapTheSolution) {
  // Time t → t·c (A, Q, B Bᵀ → A/c, Q/c, B Bᵀ/c): X is unchanged. Cost (Q, R) → α (Q, R):
  // X → α X. States x̃ = T x: X̃ = T⁻¹ X T⁻¹. With c, α, T far from powers of two, these
  // are real perturbations of the floating-point problem, not exact ones; c and α down to
  // 1e-150 and up to 1e150 must neither overflow nor change the condition estimate, which is
  // invariant under time and cost scaling.
  const CareCase c = RandomCase();
  const int n = static_cast<int>(c.A.rows());
  const CareResult base = SolveCare(c.A, c.B, c.Q, c.R);
  ASSERT_TRUE(base.ok) << base.message;
  for (double tc : {3.7e3, 1e-150, 1e150}) {
    const CareResult timed = SolveCare(c.A / tc, c.B / std::sqrt(tc), c.Q / tc, c.R);
    ASSERT_TRUE(timed.ok) << "c = " << tc << ": " << timed.message;
    EXPECT_LT((timed.P - base.P).norm(), 1e-11 * base.P.norm()) << "c = " << tc;
    EXPECT_NEAR(timed.rcond, base.rcond, 1e-6 * base.rcond) << "c = " << tc;
  }
  for (double alpha : {6.1e-5, 1e-150, 1e150}) {
    const CareResult costed = SolveCare(c.A, c.B, alpha * c.Q, alpha * c.R);
    ASSERT_TRUE(costed.ok) << "α = " << alpha << ": " << costed.message;
    EXPECT_LT((costed.P - alpha * base.P).norm(), 1e-11 * alpha * base.P.norm()) << alpha;
    EXPECT_NEAR(costed.rcond, base.rcond, 1e-6 * base.rcond) << "α = " << alpha;
  }
  VectorXd t(n);
  for (int i = 0; i < n; ++i) t(i) = std::pow(10.0, 0.7 * (i - n / 2.0));  // 10^-2.8 .. 10^2.1
  const VectorXd tinv = t.cwiseInverse();
  const CareResult scaled =
      SolveCare(t.asDiagonal() * c.A * tinv.asDiagonal(), t.asDiagonal() * c.B,
                tinv.asDiagonal() * c.Q * tinv.asDiagonal(), c.R);
  ASSERT_TRUE(scaled.ok) << scaled.message;
  const MatrixXd back = t.asDiagonal() * scaled.P * t.asDiagonal();
  EXPECT_LT((back - base.P).norm(), 1e-11 * base.P.norm());
}

// A two-mass rotor-like model, one mass on a negative-stiffness (AMB-like) support, lightly
// damped, in consistent units: x = [x1, x2, v1, v2]. TwoMassIllScaled expresses the same model
// in mixed units, x̃ = T x with T = diag(1, 10^s, 10^−s, 10^(s/2)), so that X̃ = T⁻¹ X T⁻¹
// spans 10^(2s)·… orders of magnitude.
CareCase TwoMass() {
  CareCase c;
  const double k1 = -2.0, k2 = 50.0, damping = 0.02;
  c.A = MatrixXd(4, 4);
  c.A << 0, 0, 1, 0, 0, 0, 0, 1, -(k1 + k2), k2, -damping, 0, k2, -k2, 0, -damping;
  c.B = (MatrixXd(4, 1) << 0, 0, 1, 0).finished();
  c.Q = VectorXd((VectorXd(4) << 1, 1, 0.1, 0.1).finished()).asDiagonal();
  c.R = MatrixXd::Constant(1, 1, 1e-2);
  return c;
}
VectorXd IllScaling(double s) {
  return (VectorXd(4) << 1.0, std::pow(10.0, s), std::pow(10.0, -s), std::pow(10.0, s / 2))
      .finished();
}
CareCase Transformed(const CareCase& c, const VectorXd& t) {
  const VectorXd tinv = t.cwiseInverse();
  return {t.asDiagonal() * c.A * tinv.asDiagonal(), t.asDiagonal() * c.B,
          tinv.asDiagonal() * c.Q * tinv.asDiagonal(), c.R};
}
// max_ij |X_ij − Y_ij| / √(Y_ii Y_jj): the error in the units of each entry (Y ≥ 0).
double ScaledError(const MatrixXd& X, const MatrixXd& Y) {
  double worst = 0.0;
  for (int i = 0; i < Y.rows(); ++i)
    for (int j = 0; j < Y.cols(); ++j)
      worst = std::max(worst, std::abs(X(i, j) - Y(i, j)) / std::sqrt(Y(i, i) * Y(j, j)));
  return worst;
}

TEST(SolveCareTest, BalancingMakesTheSolutionIndependentOfUnits) {
  // The balanced methods give the same X̃ whatever the units (s up to 8, i.e. X̃ spanning 32
  // decades); SB02OD on the unbalanced data loses digits as s grows and fails outright at large
  // s (printed, not asserted: where exactly depends on the LAPACK build). With SB02OD-unbalanced
  // tried first, SolveCare falls back to SB02RD (balanced) when it fails.
  const CareCase base = TwoMass();
  const CareResult ref = SolveCare(base.A, base.B, base.Q, base.R);
  ASSERT_TRUE(ref.ok) << ref.message;
  for (double s : {2.0, 4.0, 6.0, 8.0}) {
    const VectorXd t = IllScaling(s);
    const CareCase c = Transformed(base, t);
    const MatrixXd expected = t.cwiseInverse().asDiagonal() * ref.P * t.cwiseInverse().asDiagonal();
    for (CareMethod method : {CareMethod::kGeneralisedSchur, CareMethod::kSchur}) {
      CareOptions options;
      options.methods = {method};
      const CareResult res = SolveCare(c.A, c.B, c.Q, c.R, options);
      ASSERT_TRUE(res.ok) << "s = " << s << ": " << res.message;
      EXPECT_LT(ScaledError(res.P, expected), 1e-12) << "s = " << s << ", " << res.method;
      EXPECT_LT(res.relative_residual, 1e-14) << "s = " << s << ", " << res.method;
    }
    CareOptions unbalanced_only;
    unbalanced_only.methods = {CareMethod::kGeneralisedSchurUnbalanced};
    const CareResult plain = SolveCare(c.A, c.B, c.Q, c.R, unbalanced_only);
    std::printf("s = %g: SB02OD-unbalanced alone: %s%s\n", s, plain.ok ? "" : "(failed) ",
                plain.message.c_str());
    CareOptions unbalanced_first;
    unbalanced_first.methods = {CareMethod::kGeneralisedSchurUnbalanced, CareMethod::kSchur};
    const CareResult fallback = SolveCare(c.A, c.B, c.Q, c.R, unbalanced_first);
    ASSERT_TRUE(fallback.ok) << fallback.message;
    EXPECT_LT(ScaledError(fallback.P, expected), plain.ok ? 1e-6 : 1e-12) << fallback.message;
    if (!plain.ok) {
      EXPECT_EQ(fallback.method, "SB02RD");
      EXPECT_EQ(fallback.message.rfind("SB02OD-unbalanced ", 0), 0u) << fallback.message;
      EXPECT_NE(fallback.message.find("; SB02RD accepted"), std::string::npos) << fallback.message;
    }
  }
}

TEST(SolveCareTest, RejectsTheInaccurateSolutionsOfANearlySingularR) {
  // R = diag(1, 1e-16): cond(CARE) ~ 1e15, no method resolves X to working accuracy, and the
  // residual test (τ ≤ √ε) says so instead of returning a meaningless gain.
  MatrixXd A(3, 3), B(3, 2);
  A << 1, 2, 0, -1, 0.5, 1, 0, 0.3, -2;
  B << 1, 0, 0, 1, 1, 1;
  MatrixXd R = MatrixXd::Identity(2, 2);
  R(1, 1) = 1e-16;
  const CareResult res = SolveCare(A, B, MatrixXd::Identity(3, 3), R);
  EXPECT_FALSE(res.ok) << res.message;
  EXPECT_NE(res.message.find("residual above tolerance"), std::string::npos) << res.message;
  EXPECT_LT(res.rcond, 1e-12);
  // The same system with R = diag(1, 1e-4) is fine.
  R(1, 1) = 1e-4;
  const CareResult fine = SolveCare(A, B, MatrixXd::Identity(3, 3), R);
  EXPECT_TRUE(fine.ok) << fine.message;
}

// --- independent check against Octave (octave-control's care) ---

std::string OctaveMatrix(const MatrixXd& m) {
  std::ostringstream s;
  s.precision(17);
  s << "[";
  for (int i = 0; i < m.rows(); ++i) {
    for (int j = 0; j < m.cols(); ++j) s << (j ? ", " : "") << m(i, j);
    s << (i + 1 < m.rows() ? "; " : "");
  }
  s << "]";
  return s.str();
}

// Runs an Octave script; returns false (and sets *why) when Octave or its control package is
// not available.
bool RunOctave(const std::string& script, std::string* output, std::string* why) {
  if (std::system("command -v octave > /dev/null 2>&1") != 0) {
    *why = "octave not found on PATH";
    return false;
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path();
  const std::string tag = "gyrosyn_care_octave_" + std::to_string(::getpid());
  const fs::path script_path = dir / (tag + ".m"), out_path = dir / (tag + ".out");
  {
    std::ofstream f(script_path);
    f << script;
  }
  const std::string cmd = "octave --no-gui --norc --quiet '" + script_path.string() + "' > '" +
                          out_path.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(out_path);
  std::ostringstream s;
  s << in.rdbuf();
  *output = s.str();
  fs::remove(script_path);
  fs::remove(out_path);
  if (output->find("NO_CONTROL_PACKAGE") != std::string::npos) {
    *why = "octave has no control package (octave-control)";
    return false;
  }
  if (status != 0 && output->find("END_OF_RESULTS") == std::string::npos) {
    *why = "octave failed: " + *output;
    return false;
  }
  return true;
}

// The numbers printed after `tag` in Octave's output (column-major for matrices).
std::vector<double> NumbersAfter(const std::string& output, const std::string& tag, int count) {
  std::vector<double> v;
  const std::size_t at = output.find(tag + ":");
  if (at == std::string::npos) return v;
  std::istringstream in(output.substr(at + tag.size() + 1));
  double x = 0.0;
  while (static_cast<int>(v.size()) < count && in >> x) v.push_back(x);
  return v;
}

TEST(SolveCareTest, IllScaledExampleMatchesOctaveCare) {
  // The two-mass model in mixed units (s = 4: X̃ spans ~16 decades). Reference: Octave's care on
  // the same model in consistent units, mapped to the mixed units (X̃ = T⁻¹ X T⁻¹), and the
  // closed-loop eigenvalues Octave returns. Octave's care on the mixed-unit data directly (SB02OD
  // without balancing, which loses digits to the units) is a looser cross-check of the data.
  const CareCase base = TwoMass();
  const VectorXd t = IllScaling(4.0);
  const CareCase c = Transformed(base, t);
  const int n = 4;
  std::ostringstream script;
  script << "try\n  pkg load control;\ncatch\n  disp('NO_CONTROL_PACKAGE'); exit(0);\nend\n"
         << "A0 = " << OctaveMatrix(base.A) << "; B0 = " << OctaveMatrix(base.B)
         << "; Q0 = " << OctaveMatrix(base.Q) << "; R = " << OctaveMatrix(base.R) << ";\n"
         << "T = diag(" << OctaveMatrix(t.transpose()) << ");\n"
         << "A = " << OctaveMatrix(c.A) << "; B = " << OctaveMatrix(c.B)
         << "; Q = " << OctaveMatrix(c.Q) << ";\n"
         << "[X0, L0] = care(A0, B0, Q0, R);\n"
         << "Xref = T \\ X0 / T;\n"
         << "Xdirect = care(A, B, Q, R);\n"
         << "printf('XREF:'); printf(' %.17g', Xref(:)); printf('\\n');\n"
         << "printf('XDIRECT:'); printf(' %.17g', Xdirect(:)); printf('\\n');\n"
         << "L0 = sort(real(L0));\n"
         << "printf('CLOSED_LOOP_RE:'); printf(' %.17g', L0); printf('\\n');\n"
         << "disp('END_OF_RESULTS');\n";
  std::string output, why;
  if (!RunOctave(script.str(), &output, &why)) GTEST_SKIP() << "skipped: " << why;
  const std::vector<double> xref = NumbersAfter(output, "XREF", n * n);
  const std::vector<double> xdirect = NumbersAfter(output, "XDIRECT", n * n);
  const std::vector<double> re = NumbersAfter(output, "CLOSED_LOOP_RE", n);
  ASSERT_EQ(xref.size(), static_cast<size_t>(n * n)) << output;
  ASSERT_EQ(xdirect.size(), static_cast<size_t>(n * n)) << output;
  ASSERT_EQ(re.size(), static_cast<size_t>(n)) << output;
  const MatrixXd Xref = Eigen::Map<const MatrixXd>(xref.data(), n, n);
  const MatrixXd Xdirect = Eigen::Map<const MatrixXd>(xdirect.data(), n, n);

  const CareResult res = SolveCare(c.A, c.B, c.Q, c.R);
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_LT(ScaledError(res.P, Xref), 1e-12) << "ours vs Octave (consistent units)";
  EXPECT_LT(ScaledError(res.P, Xdirect), 1e-6) << "ours vs Octave (mixed units)";
  std::printf(
      "scaled difference from Octave's care in consistent units: gyrosyn %.2g, Octave's care "
      "on the mixed-unit data %.2g\n",
      ScaledError(res.P, Xref), ScaledError(Xdirect, Xref));
  // Closed-loop spectrum: the same real parts (sorted), to working accuracy.
  const Eigen::VectorXcd ev = Eigenvalues(c.A + c.B * res.K);
  std::vector<double> ours;
  for (int i = 0; i < n; ++i) ours.push_back(ev(i).real());
  std::sort(ours.begin(), ours.end());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(ours[i], re[i], 1e-9 * std::abs(re[i])) << i;
}

TEST(SolveLyapunovTest, TwoByTwoMatchesKroneckerSolve) {
  MatrixXd A(2, 2), Q(2, 2);
  A << -1, 2, 0, -3;
  Q << 2, 0.5, 0.5, 1;
  const LyapunovResult res = SolveLyapunov(A, Q);
  ASSERT_TRUE(res.ok) << res.message;
  // Independent: (I ⊗ A + A ⊗ I) vec(X) = −vec(Q).
  const int n = 2;
  MatrixXd kron = MatrixXd::Zero(n * n, n * n);
  const MatrixXd I = MatrixXd::Identity(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) kron.block(i * n, j * n, n, n) += I(i, j) * A + A(i, j) * I;
  const VectorXd vecx = kron.lu().solve(-Eigen::Map<const VectorXd>(Q.data(), n * n));
  const MatrixXd X = Eigen::Map<const MatrixXd>(vecx.data(), n, n);
  EXPECT_LT((res.X - X).norm(), 1e-13 * X.norm());
  EXPECT_LT((A * res.X + res.X * A.transpose() + Q).norm(), 1e-13 * Q.norm());
}

TEST(SolveLyapunovTest, ControllabilityGramianOfFirstOrderSystem) {
  // ẋ = −a x + b u: Wc = b² / (2a).
  const LyapunovResult res =
      SolveLyapunov(MatrixXd::Constant(1, 1, -4.0), MatrixXd::Constant(1, 1, 9.0));
  ASSERT_TRUE(res.ok) << res.message;
  EXPECT_NEAR(res.X(0, 0), 9.0 / 8.0, 1e-15);
}

TEST(SolveLyapunovTest, SingularOperatorIsReported) {
  MatrixXd A(2, 2);
  A << 1, 0, 0, -1;  // λ = 1 and −λ = −1: A X + X Aᵀ is singular
  const LyapunovResult res = SolveLyapunov(A, MatrixXd::Identity(2, 2));
  EXPECT_FALSE(res.ok);
  EXPECT_FALSE(res.message.empty());
}

// Decoupled first-order channels: HSV_i = |b_i c_i| / (2 a_i).
StateSpace DiagonalSystem(const std::vector<double>& a, const std::vector<double>& b,
                          const std::vector<double>& c) {
  const int n = static_cast<int>(a.size());
  StateSpace sys;
  sys.A = MatrixXd::Zero(n, n);
  sys.B = MatrixXd::Zero(n, n);
  sys.C = MatrixXd::Zero(n, n);
  sys.D = MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    sys.A(i, i) = a[i];
    sys.B(i, i) = b[i];
    sys.C(i, i) = c[i];
  }
  return sys;
}

TEST(BalancedTruncationTest, KnownHankelSingularValues) {
  const std::vector<double> a = {-1.0, -2.0, -5.0, -10.0};
  const std::vector<double> b = {1.0, 3.0, 1.0, 2.0};
  const std::vector<double> c = {2.0, 1.0, 0.5, 1.0};
  // HSV = 1, 0.75, 0.05, 0.1 → sorted 1, 0.75, 0.1, 0.05.
  const StateSpace sys = DiagonalSystem(a, b, c);
  const ReductionResult res = BalancedTruncation(sys, 2);
  ASSERT_TRUE(res.ok) << res.message;
  ASSERT_EQ(res.hsv.size(), 4);
  const double expected[] = {1.0, 0.75, 0.1, 0.05};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(res.hsv(i), expected[i], 1e-13) << i;
  ASSERT_EQ(res.reduced.states(), 2);
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), -1.0, 1e-12);
  EXPECT_NEAR(ev(1).real(), -2.0, 1e-12);
  // The kept channels are exact, the dropped ones vanish: error = dropped DC gains.
  for (double w : {0.0, 1.0, 7.0}) {
    EXPECT_NEAR(std::abs(FrequencyResponse(res.reduced, 0, 0, w) - FrequencyResponse(sys, 0, 0, w)),
                0.0, 1e-12);
    EXPECT_NEAR(std::abs(FrequencyResponse(res.reduced, 3, 3, w)), 0.0, 1e-12);
  }
}

TEST(BalancedTruncationTest, UnstablePartKeptWholeAndErrorBounded) {
  // Unstable poles 1 and 2 (coupled to the stable part through B and C), plus a stable chain.
  const int n = 10;
  MatrixXd A = MatrixXd::Zero(n, n);
  A(0, 0) = 1.0;
  A(1, 1) = 2.0;
  A(0, 1) = 0.5;
  for (int i = 2; i < n; ++i) A(i, i) = -static_cast<double>(i * i) / 4.0;
  for (int i = 2; i + 1 < n; ++i) A(i, i + 1) = 0.3;
  StateSpace sys;
  sys.A = A;
  sys.B = FixedRandom(n, 2, 3);
  sys.C = FixedRandom(3, n, 5);
  sys.D = MatrixXd::Zero(3, 2);
  const int order = 5;
  const ReductionResult res = BalancedTruncation(sys, order);
  ASSERT_TRUE(res.ok) << res.message;
  ASSERT_EQ(res.reduced.states(), order);
  ASSERT_EQ(res.hsv.size(), n - 2);
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), 2.0, 1e-10);
  EXPECT_NEAR(ev(1).real(), 1.0, 1e-10);
  EXPECT_LT(ev(2).real(), 0.0);
  // ‖G − G_r‖∞ ≤ 2 Σ_{i > order − nu} σ_i, checked on a frequency grid for every channel.
  const double bound = 2.0 * res.hsv.tail(res.hsv.size() - (order - 2)).sum();
  double worst = 0.0;
  for (int k = 0; k <= 200; ++k) {
    const double w = std::pow(10.0, -2.0 + 4.0 * k / 200.0);
    MatrixXd err(3, 2);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j)
        err(i, j) =
            std::abs(FrequencyResponse(sys, i, j, w) - FrequencyResponse(res.reduced, i, j, w));
    worst = std::max(worst, err.maxCoeff());
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);
}

TEST(BalancedTruncationTest, OrderBelowUnstablePartIsReported) {
  StateSpace sys = DiagonalSystem({1.0, 2.0, -1.0}, {1, 1, 1}, {1, 1, 1});
  const ReductionResult res = BalancedTruncation(sys, 1);
  EXPECT_FALSE(res.ok);
  EXPECT_NE(res.message.find("unstable"), std::string::npos) << res.message;
  EXPECT_FALSE(BalancedTruncation(sys, 4).ok);  // above the full order
}

TEST(CoprimeBalancedTruncationTest, FullOrderReproducesTheSystem) {
  const int n = 6;
  MatrixXd A = FixedRandom(n, n, 21);
  A.diagonal().array() -= 0.2;
  StateSpace sys;
  sys.A = A;
  sys.B = FixedRandom(n, 2, 23);
  sys.C = FixedRandom(2, n, 29);
  ASSERT_GT(MaxRealPart(A), 0.0);
  const ReductionResult res = CoprimeBalancedTruncation(sys, n);
  ASSERT_TRUE(res.ok) << res.message;
  for (double w : {0.1, 1.0, 10.0}) {
    const auto h = FrequencyResponse(sys, 1, 0, w);
    EXPECT_LT(std::abs(FrequencyResponse(res.reduced, 1, 0, w) - h), 1e-9 * std::abs(h)) << w;
  }
  // Hankel singular values of the extended stable system [Q R]: positive, decreasing, and the
  // Hankel norm is at least that of the inner factor R (whose Hankel norm is ≤ 1 but > 0 here).
  ASSERT_EQ(res.hsv.size(), n);
  EXPECT_GT(res.hsv(n - 1), 0.0);
  for (int i = 1; i < res.hsv.size(); ++i) EXPECT_LE(res.hsv(i), res.hsv(i - 1));
}

TEST(CoprimeBalancedTruncationTest, TruncationKeepsDominantUnstableDynamics) {
  // Unstable pole 1 strongly coupled, a weak fast stable mode: truncating it moves the unstable
  // pole only slightly and leaves the low-frequency response almost unchanged.
  MatrixXd A(3, 3);
  A << 1.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, -200.0;
  StateSpace sys;
  sys.A = A;
  sys.B = (MatrixXd(3, 1) << 1.0, 1.0, 1e-3).finished();
  sys.C = (MatrixXd(1, 3) << 1.0, 1.0, 1e-3).finished();
  const ReductionResult res = CoprimeBalancedTruncation(sys, 2);
  ASSERT_TRUE(res.ok) << res.message;
  const Eigen::VectorXcd ev = Eigenvalues(res.reduced.A);
  EXPECT_NEAR(ev(0).real(), 1.0, 1e-4);
  const auto h = FrequencyResponse(sys, 0, 0, 0.5);
  EXPECT_LT(std::abs(FrequencyResponse(res.reduced, 0, 0, 0.5) - h), 1e-4 * std::abs(h));
}

TEST(EigenvaluesTest, SortedByRealPartDescending) {
  MatrixXd A(4, 4);
  A << -1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 3, 0, 0, -3, 0;  // −1, 2, ±3j
  const Eigen::VectorXcd ev = Eigenvalues(A);
  ASSERT_EQ(ev.size(), 4);
  EXPECT_NEAR(ev(0).real(), 2.0, 1e-14);
  EXPECT_NEAR(ev(1).imag(), 3.0, 1e-14);
  EXPECT_NEAR(ev(2).imag(), -3.0, 1e-14);
  EXPECT_NEAR(ev(3).real(), -1.0, 1e-14);
  EXPECT_NEAR(MaxRealPart(A), 2.0, 1e-14);
}

TEST(HessenbergAndEigenTest, OneReductionGivesHessenbergFormAndEigenpairs) {
  for (int n : {1, 2, 7, 40}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const MatrixXd A = FixedRandom(n, n, 17u + n);
    const HessenbergEigen he = HessenbergAndEigen(A);
    ASSERT_TRUE(he.ok);
    // A = Q H Qᵀ, Q orthogonal, H zero below the first subdiagonal.
    EXPECT_LT((he.Q * he.H * he.Q.transpose() - A).norm(), 1e-12 * A.norm() * n);
    EXPECT_LT((he.Q.transpose() * he.Q - MatrixXd::Identity(n, n)).norm(), 1e-13 * n);
    for (int j = 0; j < n; ++j)
      for (int i = j + 2; i < n; ++i) EXPECT_EQ(he.H(i, j), 0.0);
    // A V = V D in the real form, and the eigenvalues are those of DGEEV (Eigenvalues()).
    MatrixXd D = MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      D(i, i) = he.wr(i);
      if (he.wi(i) > 0.0) {
        ASSERT_LT(i + 1, n);
        EXPECT_EQ(he.wi(i + 1), -he.wi(i));
        D(i + 1, i + 1) = he.wr(i);
        D(i, i + 1) = he.wi(i);
        D(i + 1, i) = -he.wi(i);
        ++i;
      }
    }
    EXPECT_LT((A * he.V - he.V * D).norm(), 1e-11 * A.norm() * he.V.norm());
    std::vector<std::complex<double>> mine, lapack;
    for (int i = 0; i < n; ++i) mine.emplace_back(he.wr(i), he.wi(i));
    const Eigen::VectorXcd ref = Eigenvalues(A);
    for (int i = 0; i < n; ++i) lapack.push_back(ref(i));
    auto order = [](std::complex<double> x, std::complex<double> y) {
      return x.real() != y.real() ? x.real() > y.real() : x.imag() > y.imag();
    };
    std::sort(mine.begin(), mine.end(), order);
    for (int i = 0; i < n; ++i)
      EXPECT_LT(std::abs(mine[i] - lapack[i]), 1e-9 * (1.0 + std::abs(lapack[i])));
    // Without eigenpairs: the same H and Q.
    const HessenbergEigen h_only = HessenbergAndEigen(A, false);
    EXPECT_TRUE(h_only.ok);
    EXPECT_EQ(h_only.H, he.H);
    EXPECT_EQ(h_only.Q, he.Q);
  }
  const HessenbergEigen empty = HessenbergAndEigen(MatrixXd(0, 0));
  EXPECT_TRUE(empty.ok);
  EXPECT_EQ(empty.V.size(), 0);
}

TEST(BalancingScaleTest, UndoesAnIllScaledSimilarity) {
  // A well-scaled matrix in badly chosen units: T⁻¹ A T with T spanning 12 decades.
  const int n = 6;
  const MatrixXd A = FixedRandom(n, n, 5u);
  VectorXd t(n);
  for (int i = 0; i < n; ++i) t(i) = std::pow(10.0, -6.0 + 12.0 * i / (n - 1));
  const MatrixXd ugly = t.cwiseInverse().asDiagonal() * A * t.asDiagonal();
  const VectorXd d = BalancingScale(ugly);
  ASSERT_EQ(d.size(), n);
  for (int i = 0; i < n; ++i) {
    EXPECT_GT(d(i), 0.0);
    EXPECT_EQ(std::exp2(std::round(std::log2(d(i)))), d(i)) << "a power of 2";
  }
  const MatrixXd balanced = d.cwiseInverse().asDiagonal() * ugly * d.asDiagonal();
  EXPECT_LT(balanced.norm(), 1e-3 * ugly.norm());
  EXPECT_LT(balanced.norm(), 1e3 * A.norm());
  EXPECT_EQ(BalancingScale(MatrixXd(0, 0)).size(), 0);
}

TEST(FrequencyResponseTest, FirstAndSecondOrderSystems) {
  StateSpace first;
  first.A = MatrixXd::Constant(1, 1, -3.0);
  first.B = MatrixXd::Constant(1, 1, 2.0);
  first.C = MatrixXd::Constant(1, 1, 5.0);
  first.D = MatrixXd::Constant(1, 1, 0.25);
  for (double w : {0.0, 1.0, 100.0}) {
    const std::complex<double> expected = 10.0 / std::complex<double>(3.0, w) + 0.25;
    EXPECT_LT(std::abs(FrequencyResponse(first, 0, 0, w) - expected), 1e-14);
  }
  // Mass-spring-damper x'' + 2ζω x' + ω² x = u, y = x.
  const double wn = 50.0, zeta = 0.01;
  StateSpace second;
  second.A = (MatrixXd(2, 2) << 0, 1, -wn * wn, -2 * zeta * wn).finished();
  second.B = (MatrixXd(2, 1) << 0, 1).finished();
  second.C = (MatrixXd(1, 2) << 1, 0).finished();
  for (double w : {1.0, 49.0, 50.0, 200.0}) {
    const std::complex<double> s(0.0, w);
    const std::complex<double> expected = 1.0 / (s * s + 2 * zeta * wn * s + wn * wn);
    EXPECT_LT(std::abs(FrequencyResponse(second, 0, 0, w) - expected), 1e-12 * std::abs(expected));
  }
}

}  // namespace
}  // namespace gyrosyn::model
