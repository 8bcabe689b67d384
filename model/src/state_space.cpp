// Dense state-space numerics: SLICOT for Riccati, Lyapunov and balanced truncation; Eigen for
// eigenvalues and frequency responses. Numerical failure is a status (ok + message), never an
// exception.
#include "gyrosyn/model/state_space.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "slicot_decls.h"

namespace gyrosyn::model {
namespace {

constexpr std::size_t kOne = 1;  // hidden Fortran CHARACTER*1 length

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

std::string Dims(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

// Copies the leading rows×cols block of a column-major work array into an Eigen matrix.
Eigen::MatrixXd Leading(const Eigen::MatrixXd& work, int rows, int cols) {
  return work.topLeftCorner(rows, cols);
}

}  // namespace

namespace {

// The CARE Aᵀ X + X A − X G X + Q = 0 with G = B R⁻¹ Bᵀ, in one set of coordinates.
struct CareData {
  Eigen::MatrixXd A, B, Q, R, G;
};

// Symplectic diagonal balancing diag(D, D⁻¹) of the Hamiltonian [A G; Q −Aᵀ] (SLICOT MB04DD,
// scaling only), a time scale c and an input-weight scale β; D is a power of two, c and β are
// powers of four. See the header for the maps.
struct Balancing {
  Eigen::VectorXd d;  // state scaling D (MB04DD)
  double c = 1.0;     // time scale
  double beta = 1.0;  // input-weight scale: R̃ = R / β
};

// The even power of two 4^k nearest to x (in log scale), so that its square root is exact.
double PowerOfFourNear(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) return 1.0;
  return std::ldexp(1.0, 2 * static_cast<int>(std::lround(0.5 * std::log2(x))));
}

Balancing BalanceHamiltonian(const CareData& data) {
  const int n = static_cast<int>(data.A.rows());
  Balancing bal;
  Eigen::MatrixXd a = data.A;
  Eigen::MatrixXd qg = Eigen::MatrixXd::Zero(n, n + 1);
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) qg(i, j) = data.Q(i, j);       // tril(Q), columns 1..n
    for (int i = 0; i <= j; ++i) qg(i, j + 1) = data.G(i, j);  // triu(G), columns 2..n+1
  }
  int ilo = 1, info = 0;
  bal.d = Eigen::VectorXd::Ones(n);
  mb04dd_("S", &n, a.data(), &n, qg.data(), &n, &ilo, bal.d.data(), &info, kOne);
  if (info != 0 || !bal.d.allFinite() || !(bal.d.minCoeff() > 0.0)) bal.d.setOnes();
  // 1-norm of the balanced Hamiltonian [Ã G̃; Q̃ −Ãᵀ].
  const Eigen::VectorXd dinv = bal.d.cwiseInverse();
  const Eigen::MatrixXd ab = dinv.asDiagonal() * data.A * bal.d.asDiagonal();
  const Eigen::MatrixXd gb = dinv.asDiagonal() * data.G * dinv.asDiagonal();
  const Eigen::MatrixXd qb = bal.d.asDiagonal() * data.Q * bal.d.asDiagonal();
  const double left = (ab.cwiseAbs().colwise().sum() + qb.cwiseAbs().colwise().sum()).maxCoeff();
  const double right =
      (gb.cwiseAbs().colwise().sum() + ab.cwiseAbs().rowwise().sum().transpose()).maxCoeff();
  bal.c = PowerOfFourNear(std::max(left, right));
  bal.beta = PowerOfFourNear(data.R.stableNorm());
  return bal;
}

CareData Balanced(const CareData& data, const Balancing& bal) {
  const Eigen::VectorXd dinv = bal.d.cwiseInverse();
  CareData out;
  out.A = dinv.asDiagonal() * data.A * bal.d.asDiagonal() / bal.c;
  out.B = dinv.asDiagonal() * data.B / std::sqrt(bal.c * bal.beta);
  out.R = data.R / bal.beta;
  out.Q = bal.d.asDiagonal() * data.Q * bal.d.asDiagonal() / bal.c;
  out.G = dinv.asDiagonal() * data.G * dinv.asDiagonal() / bal.c;
  return out;
}

// One SLICOT solve: X in the coordinates it was given, or the INFO text.
struct Attempt {
  bool solved = false;
  std::string failure;
  Eigen::MatrixXd X;
};

// Generalised Schur method on the extended pencil (SB02OD, JOBB = 'B': B and R given).
Attempt RunSb02od(const CareData& data) {
  Attempt out;
  const int n = static_cast<int>(data.A.rows());
  const int m = static_cast<int>(data.B.cols());
  Eigen::MatrixXd a = data.A, b = data.B, q = data.Q, r = data.R;
  Eigen::MatrixXd l = Eigen::MatrixXd::Zero(1, 1);
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(n, n);
  const int two_n = 2 * n, ldst = 2 * n + m, ldl = 1;
  Eigen::VectorXd alfar(two_n), alfai(two_n), beta(two_n);
  Eigen::MatrixXd s(ldst, ldst), t(ldst, two_n), u(two_n, two_n);
  std::vector<int> iwork(std::max({1, m, two_n}));
  std::vector<int> bwork(two_n);
  const int ldwork = std::max({14 * n + 23, 16 * n, two_n + m, 3 * m, 6 * n}) + 64 * (two_n + m);
  std::vector<double> dwork(ldwork);
  double rcond = 0.0;
  const double tol = 0.0;
  int info = 0;
  const int ldr = std::max(1, m);
  sb02od_("C", "B", "N", "U", "Z", "S", &n, &m, &m, a.data(), &n, b.data(), &n, q.data(), &n,
          r.data(), &ldr, l.data(), &ldl, &rcond, x.data(), &n, alfar.data(), alfai.data(),
          beta.data(), s.data(), &ldst, t.data(), &ldst, u.data(), &two_n, &tol, iwork.data(),
          dwork.data(), &ldwork, bwork.data(), &info, kOne, kOne, kOne, kOne, kOne, kOne);
  if (info != 0) {
    static const char* const kReasons[] = {
        "",
        "the extended matrix pencil is singular",
        "the QZ algorithm failed",
        "reordering of the generalized eigenvalues failed",
        "roundoff changed the stability of reordered eigenvalues",
        "the stable deflating subspace does not have dimension n (no stabilising solution: "
        "check stabilisability and detectability)",
        "a singular matrix was met while computing X"};
    out.failure = "INFO = " + std::to_string(info);
    if (info > 0 && info <= 6) out.failure += std::string(" (") + kReasons[info] + ")";
    return out;
  }
  out.solved = true;
  out.X = 0.5 * (x + x.transpose());
  return out;
}

// Schur vector method on the Hamiltonian with SLICOT's norm scaling (SB02RD, JOB = 'X').
Attempt RunSb02rd(const CareData& data) {
  Attempt out;
  const int n = static_cast<int>(data.A.rows());
  const int two_n = 2 * n, one = 1;
  Eigen::MatrixXd a = data.A, g = data.G, q = data.Q, x = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd s(two_n, two_n);
  Eigen::VectorXd wr(two_n), wi(two_n);
  double tdummy = 0.0, vdummy = 0.0, sep = 0.0, rcond = 0.0, ferr = 0.0;
  std::vector<int> iwork(std::max(1, two_n));
  std::vector<int> bwork(two_n);
  const int ldwork = 5 + std::max(1, 4 * n * n + 8 * n) + 64 * two_n;
  std::vector<double> dwork(ldwork);
  int info = 0;
  sb02rd_("X", "C", "D", "N", "U", "G", "S", "N", "O", &n, a.data(), &n, &tdummy, &one, &vdummy,
          &one, g.data(), &n, q.data(), &n, x.data(), &n, &sep, &rcond, &ferr, wr.data(), wi.data(),
          s.data(), &two_n, iwork.data(), dwork.data(), &ldwork, bwork.data(), &info, kOne, kOne,
          kOne, kOne, kOne, kOne, kOne, kOne, kOne);
  if (info != 0) {
    static const char* const kReasons[] = {
        "",
        "",
        "the Hamiltonian cannot be reduced to real Schur form",
        "the real Schur form of the Hamiltonian cannot be ordered",
        "the Hamiltonian has fewer than n stable eigenvalues (no stabilising solution: check "
        "stabilisability and detectability)",
        "the linear system for X is singular to working precision",
        "the QR algorithm failed on the closed-loop matrix"};
    out.failure = "INFO = " + std::to_string(info);
    if (info >= 2 && info <= 6) out.failure += std::string(" (") + kReasons[info] + ")";
    return out;
  }
  out.solved = true;
  out.X = 0.5 * (x + x.transpose());
  return out;
}

// SB02RD's estimate of the reciprocal condition number of the CARE at the solution X
// (JOB = 'C'); 0 when the estimate fails.
double RiccatiRcond(const CareData& data, const Eigen::MatrixXd& X) {
  const int n = static_cast<int>(data.A.rows());
  const int one = 1;
  Eigen::MatrixXd a = data.A, g = data.G, q = data.Q, x = X, t(n, n), v(n, n);
  double sep = 0.0, rcond = 0.0, ferr = 0.0, wdummy = 0.0, sdummy = 0.0;
  std::vector<int> iwork(std::max(1, n * n));
  int bdummy = 0;
  const int ldwork = 5 + std::max({1, 5 * n, 2 * n * n}) + 64 * n;
  std::vector<double> dwork(ldwork);
  int info = 0;
  sb02rd_("C", "C", "D", "N", "U", "N", "S", "N", "O", &n, a.data(), &n, t.data(), &n, v.data(), &n,
          g.data(), &n, q.data(), &n, x.data(), &n, &sep, &rcond, &ferr, &wdummy, &wdummy, &sdummy,
          &one, iwork.data(), dwork.data(), &ldwork, &bdummy, &info, kOne, kOne, kOne, kOne, kOne,
          kOne, kOne, kOne, kOne);
  if ((info != 0 && info != 7) || !std::isfinite(rcond) || rcond < 0.0) return 0.0;
  return rcond;
}

// The acceptance test of the header, on the equation as given (`data`). The condition estimate
// is taken on `normalised`, the same equation with time, cost and input weight rescaled by
// powers of two (solution x_scale · X): the condition number is invariant under these
// scalings, SB02RD's estimator is not at extreme magnitudes (e.g. X ~ 1e-150).
struct Normalised {
  CareData data;
  double x_scale = 1.0;
};
// Scalar scalings only: D = δ I with ‖δ² Q‖ ≈ ‖G / δ²‖ (a cost scaling, X̃ = δ² X), then time
// by c ≈ the 1-norm of the result and the input weight by β ≈ ‖R‖.
Normalised NormaliseMagnitudes(const CareData& data) {
  const int n = static_cast<int>(data.A.rows());
  const double q_norm = data.Q.stableNorm(), g_norm = data.G.stableNorm();
  const double delta2 =
      q_norm > 0.0 && g_norm > 0.0 ? PowerOfFourNear(std::sqrt(g_norm / q_norm)) : 1.0;
  Balancing scalars;
  scalars.d = Eigen::VectorXd::Constant(n, std::sqrt(delta2));
  scalars.beta = PowerOfFourNear(data.R.stableNorm());
  const CareData cost_scaled = Balanced(data, scalars);  // δ² Q, G / δ², B / δ, R / β
  scalars.c = PowerOfFourNear(2.0 * cost_scaled.A.cwiseAbs().colwise().sum().maxCoeff() +
                              cost_scaled.Q.cwiseAbs().colwise().sum().maxCoeff() +
                              cost_scaled.G.cwiseAbs().colwise().sum().maxCoeff());
  Normalised out;
  out.data = Balanced(data, scalars);
  out.x_scale = delta2;
  return out;
}

struct Certificate {
  bool ok = false;
  std::string summary;  // "relative residual …, closed-loop max Re …"
  double relative_residual = 0.0, tolerance = 0.0, rcond = 0.0, closed_loop = 0.0;
};

Certificate Certify(const CareData& data, const Normalised& normalised, const Eigen::MatrixXd& X) {
  Certificate c;
  const int n = static_cast<int>(data.A.rows());
  if (!X.allFinite()) {
    c.summary = "solution is not finite";
    return c;
  }
  const Eigen::MatrixXd atx = data.A.transpose() * X;
  const Eigen::MatrixXd xgx = X * data.G * X;
  const Eigen::MatrixXd residual = atx + atx.transpose() - xgx + data.Q;
  // stableNorm: the Frobenius norm without overflow of the sum of squares.
  const double terms = 2.0 * atx.stableNorm() + xgx.stableNorm() + data.Q.stableNorm();
  const double residual_norm = residual.stableNorm();
  c.relative_residual =
      terms > 0.0 ? residual_norm / terms : (residual_norm == 0.0 ? 0.0 : INFINITY);
  c.closed_loop = MaxRealPart(data.A - data.G * X);
  c.rcond = RiccatiRcond(normalised.data, normalised.x_scale * X);
  const double eps = std::numeric_limits<double>::epsilon();
  const double kappa = c.rcond > 0.0 ? std::max(1.0, 1.0 / c.rcond) : INFINITY;
  c.tolerance = std::min(std::sqrt(eps), kCareResidualSafety * n * eps * kappa);
  std::ostringstream msg;
  msg << "relative residual " << c.relative_residual << " (tolerance " << c.tolerance
      << ", condition estimate rcond " << c.rcond << "), closed-loop max Re " << c.closed_loop;
  c.summary = msg.str();
  const bool residual_ok = std::isfinite(c.relative_residual) && c.relative_residual <= c.tolerance;
  const bool stable = c.closed_loop < 0.0;
  c.ok = residual_ok && stable;
  if (!stable) c.summary += " (not stabilising)";
  if (!residual_ok) c.summary += " (residual above tolerance)";
  return c;
}

struct Method {
  const char* name;
  Attempt (*run)(const CareData&);
  bool on_balanced;
};

Method Describe(CareMethod method) {
  switch (method) {
    case CareMethod::kGeneralisedSchur:
      return {"SB02OD", RunSb02od, true};
    case CareMethod::kSchur:
      return {"SB02RD", RunSb02rd, true};
    case CareMethod::kGeneralisedSchurUnbalanced:
      return {"SB02OD-unbalanced", RunSb02od, false};
  }
  assert(false && "unknown CareMethod");
  return {"SB02OD", RunSb02od, true};
}

}  // namespace

CareResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const CareOptions& options) {
  CareResult result;
  const int n = static_cast<int>(A.rows());
  const int m = static_cast<int>(B.cols());
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != m ||
      R.cols() != m) {
    result.message = "SolveCare: inconsistent sizes: A " + Dims(A) + ", B " + Dims(B) + ", Q " +
                     Dims(Q) + ", R " + Dims(R);
    return result;
  }
  if (!AllFinite(A) || !AllFinite(B) || !AllFinite(Q) || !AllFinite(R)) {
    result.message = "SolveCare: non-finite entries in A, B, Q or R";
    return result;
  }
  if (n == 0) {
    result.ok = true;
    result.P = Eigen::MatrixXd::Zero(0, 0);
    result.K = Eigen::MatrixXd::Zero(m, 0);
    result.method = "none (n = 0)";
    result.rcond = 1.0;
    return result;
  }
  if (options.methods.empty()) {
    result.message = "SolveCare: no method selected (CareOptions::methods is empty)";
    return result;
  }
  CareData data;
  data.A = A;
  data.B = B;
  data.Q = 0.5 * (Q + Q.transpose());
  data.R = 0.5 * (R + R.transpose());
  const Eigen::LLT<Eigen::MatrixXd> r_factor(data.R);
  if (r_factor.info() != Eigen::Success) {
    result.message = "SolveCare: R is not symmetric positive definite";
    return result;
  }
  {
    const Eigen::MatrixXd w = r_factor.matrixL().solve(B.transpose());  // L⁻¹ Bᵀ, R = L Lᵀ
    data.G = w.transpose() * w;
  }

  const Balancing bal = BalanceHamiltonian(data);
  const CareData balanced = Balanced(data, bal);
  const Normalised normalised = NormaliseMagnitudes(data);
  const Eigen::VectorXd dinv = bal.d.cwiseInverse();
  std::string log;
  for (const CareMethod choice : options.methods) {
    const Method method = Describe(choice);
    const Attempt attempt = method.run(method.on_balanced ? balanced : data);
    if (!log.empty()) log += "; ";
    log += method.name;
    if (!attempt.solved) {
      log += " failed: " + attempt.failure;
      continue;
    }
    const Eigen::MatrixXd X =
        method.on_balanced ? Eigen::MatrixXd(dinv.asDiagonal() * attempt.X * dinv.asDiagonal())
                           : attempt.X;
    const Certificate cert = Certify(data, normalised, X);
    result.method = method.name;
    result.relative_residual = cert.relative_residual;
    result.residual_tolerance = cert.tolerance;
    result.rcond = cert.rcond;
    result.closed_loop_max_real = cert.closed_loop;
    if (!cert.ok) {
      log += " rejected: " + cert.summary;
      continue;
    }
    result.P = X;
    result.K = -r_factor.solve(B.transpose() * X);
    result.ok = result.K.allFinite();
    if (!result.ok) {
      log += " rejected: the gain K is not finite";
      continue;
    }
    result.message = log + " accepted: " + cert.summary;
    return result;
  }
  result.P.resize(0, 0);
  result.K.resize(0, 0);
  result.message = "SolveCare: no method gave an accepted stabilising solution: " + log;
  return result;
}

LyapunovResult SolveLyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q) {
  LyapunovResult result;
  const int n = static_cast<int>(A.rows());
  if (A.cols() != n || Q.rows() != n || Q.cols() != n) {
    result.message = "SolveLyapunov: inconsistent sizes: A " + Dims(A) + ", Q " + Dims(Q);
    return result;
  }
  if (!AllFinite(A) || !AllFinite(Q)) {
    result.message = "SolveLyapunov: non-finite entries in A or Q";
    return result;
  }
  if (n == 0) {
    result.ok = true;
    result.X = Eigen::MatrixXd::Zero(0, 0);
    return result;
  }
  // op(A) = Aᵀ: A X + X Aᵀ = scale·C with C = −Q.
  Eigen::MatrixXd a = A, u(n, n), c = -0.5 * (Q + Q.transpose());
  Eigen::VectorXd wr(n), wi(n);
  std::vector<int> iwork(1);
  const int ldwork = std::max(n * n, 3 * n) + 64 * n;
  std::vector<double> dwork(ldwork);
  double scale = 1.0, sep = 0.0, ferr = 0.0;
  int info = 0;
  sb03md_("C", "X", "N", "T", &n, a.data(), &n, u.data(), &n, c.data(), &n, &scale, &sep, &ferr,
          wr.data(), wi.data(), iwork.data(), dwork.data(), &ldwork, &info, kOne, kOne, kOne, kOne);
  if (info != 0) {
    result.message = "SolveLyapunov: SLICOT SB03MD failed with INFO = " + std::to_string(info) +
                     (info == n + 1 ? ": A and -A' have (nearly) common eigenvalues"
                                    : ": the QR algorithm failed");
    return result;
  }
  if (!(scale > 0.0)) {
    result.message = "SolveLyapunov: SB03MD returned scale = 0 (solution overflows)";
    return result;
  }
  result.X = c / scale;
  result.X = 0.5 * (result.X + result.X.transpose());
  const Eigen::MatrixXd residual = A * result.X + result.X * A.transpose() + Q;
  const double rel = residual.norm() /
                     (2.0 * (A * result.X).norm() + Q.norm() + std::numeric_limits<double>::min());
  std::ostringstream msg;
  msg << "SB03MD: relative residual " << rel;
  result.message = msg.str();
  result.ok = std::isfinite(rel) && rel < 1e-8;
  if (!result.ok) result.message = "SolveLyapunov: solution rejected: " + result.message;
  return result;
}

namespace {

bool CheckSystem(const StateSpace& sys, int order, const char* who, std::string* error) {
  const int n = sys.states();
  const int m = static_cast<int>(sys.B.cols());
  const int p = static_cast<int>(sys.C.rows());
  if (sys.A.cols() != n || sys.B.rows() != n || sys.C.cols() != n) {
    *error = std::string(who) + ": inconsistent sizes: A " + Dims(sys.A) + ", B " + Dims(sys.B) +
             ", C " + Dims(sys.C);
    return false;
  }
  if (sys.D.size() != 0 && (sys.D.rows() != p || sys.D.cols() != m)) {
    *error = std::string(who) + ": D is " + Dims(sys.D) + ", expected " + std::to_string(p) + "x" +
             std::to_string(m) + " (or empty)";
    return false;
  }
  if (!AllFinite(sys.A) || !AllFinite(sys.B) || !AllFinite(sys.C) || !AllFinite(sys.D)) {
    *error = std::string(who) + ": non-finite entries in A, B, C or D";
    return false;
  }
  if (order < 0 || order > n) {
    *error = std::string(who) + ": requested order " + std::to_string(order) + " is outside 0.." +
             std::to_string(n);
    return false;
  }
  return true;
}

Eigen::MatrixXd DOrZero(const StateSpace& sys) {
  if (sys.D.size() != 0) return sys.D;
  return Eigen::MatrixXd::Zero(sys.C.rows(), sys.B.cols());
}

}  // namespace

ReductionResult BalancedTruncation(const StateSpace& sys, int order) {
  ReductionResult result;
  if (!CheckSystem(sys, order, "BalancedTruncation", &result.message)) return result;
  const int n = sys.states();
  const int m = static_cast<int>(sys.B.cols());
  const int p = static_cast<int>(sys.C.rows());
  Eigen::MatrixXd a = sys.A, b = sys.B;
  // LDC ≥ max(1, P); LDB ≥ max(1, N).
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(std::max(1, p), std::max(1, n));
  c.topLeftCorner(p, n) = sys.C;
  if (b.size() == 0) b = Eigen::MatrixXd::Zero(std::max(1, n), std::max(1, m));
  int nr = order, ns = 0, iwarn = 0, info = 0;
  const double alpha = 0.0, tol = 0.0;
  Eigen::VectorXd hsv = Eigen::VectorXd::Zero(std::max(1, n));
  std::vector<int> iwork(std::max(1, n));
  const int ldwork = std::max(1, n * (2 * n + std::max({n, m, p}) + 5) + n * (n + 1) / 2) + 64 * n;
  std::vector<double> dwork(ldwork);
  const int lda = std::max(1, n), ldb = std::max(1, n), ldc = std::max(1, p);
  ab09md_("C", "B", "S", "F", &n, &m, &p, &nr, &alpha, a.data(), &lda, b.data(), &ldb, c.data(),
          &ldc, &ns, hsv.data(), &tol, iwork.data(), dwork.data(), &ldwork, &iwarn, &info, kOne,
          kOne, kOne, kOne);
  if (info != 0) {
    static const char* const kReasons[] = {"", "the ordered real Schur form of A failed",
                                           "stable/unstable separation failed (close eigenvalues)",
                                           "the Hankel singular values failed"};
    result.message = "BalancedTruncation: SLICOT AB09MD failed with INFO = " + std::to_string(info);
    if (info > 0 && info <= 3) result.message += std::string(": ") + kReasons[info];
    return result;
  }
  result.reduced.A = Leading(a, nr, nr);
  result.reduced.B = Leading(b, nr, m);
  result.reduced.C = Leading(c, p, nr);
  result.reduced.D = DOrZero(sys);
  result.hsv = hsv.head(ns);
  const int nu = n - ns;
  std::ostringstream msg;
  msg << "AB09MD: " << nu << " unstable states kept, stable part " << ns << " -> " << (nr - nu);
  if (iwarn == 1) msg << " (order limited by the minimal realisation)";
  if (iwarn == 2)
    msg << " (requested order " << order << " is below the unstable part " << nu << ")";
  result.message = msg.str();
  result.ok = (nr == order);
  if (!result.ok)
    result.message = "BalancedTruncation: got order " + std::to_string(nr) + " instead of " +
                     std::to_string(order) + ": " + msg.str();
  return result;
}

ReductionResult CoprimeBalancedTruncation(const StateSpace& sys, int order) {
  ReductionResult result;
  if (!CheckSystem(sys, order, "CoprimeBalancedTruncation", &result.message)) return result;
  const int n = sys.states();
  const int m = static_cast<int>(sys.B.cols());
  const int p = static_cast<int>(sys.C.rows());
  // Left coprime factorisation G = R⁻¹ Q with inner denominator R, Balance & Truncate of the
  // stable extended system [Q R], G_r = R_r⁻¹ Q_r (SLICOT AB09FD). B is N×M, but AB09FD also
  // needs room for P columns in B (the extended system has M+P inputs), and C needs max(M,P) rows.
  const int maxmp = std::max(m, p);
  Eigen::MatrixXd a = sys.A;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(std::max(1, n), std::max(1, maxmp));
  b.topLeftCorner(n, m) = sys.B;
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(std::max(1, maxmp), std::max(1, n));
  c.topLeftCorner(p, n) = sys.C;
  int nr = order, nq = 0, iwarn = 0, info = 0;
  const double alpha = 0.0, tol1 = 0.0, tol2 = 0.0;
  Eigen::VectorXd hsv = Eigen::VectorXd::Zero(std::max(1, n));
  std::vector<int> iwork(std::max({1, n, m, p}));
  const int lwr = 2 * n * n + n * (std::max(n, m + p) + 5) + n * (n + 1) / 2;
  const int lw2 = n * (2 * maxmp + p) + maxmp * (maxmp + p) +
                  std::max(n * p + std::max({n * (n + 5), p * (p + 2), 4 * p, 4 * m}), lwr);
  const int ldwork = std::max(1, lw2) + 64 * (n + m + p);
  std::vector<double> dwork(ldwork);
  const int lda = std::max(1, n), ldb = std::max(1, n), ldc = std::max(1, maxmp);
  ab09fd_("C", "L", "I", "B", "S", "F", &n, &m, &p, &nr, &alpha, a.data(), &lda, b.data(), &ldb,
          c.data(), &ldc, &nq, hsv.data(), &tol1, &tol2, iwork.data(), dwork.data(), &ldwork,
          &iwarn, &info, kOne, kOne, kOne, kOne, kOne, kOne);
  if (info != 0) {
    static const char* const kReasons[] = {
        "", "the real Schur form of A failed", "reordering of the Schur form failed",
        "A has an observable or controllable eigenvalue on the imaginary axis",
        "the Hankel singular values failed"};
    result.message =
        "CoprimeBalancedTruncation: SLICOT AB09FD failed with INFO = " + std::to_string(info);
    if (info > 0 && info <= 4) result.message += std::string(": ") + kReasons[info];
    return result;
  }
  result.reduced.A = Leading(a, nr, nr);
  result.reduced.B = Leading(b, nr, m);
  result.reduced.C = Leading(c, p, nr);
  result.reduced.D = DOrZero(sys);
  result.hsv = hsv.head(nq);
  std::ostringstream msg;
  msg << "AB09FD: coprime factorisation order " << nq << " -> " << nr;
  if (iwarn % 10 == 1) msg << " (order limited by the minimal realisation)";
  if (iwarn >= 10) msg << " (" << iwarn / 10 << " pole-assignment stability warnings)";
  result.message = msg.str();
  result.ok = (nr == order);
  if (!result.ok)
    result.message = "CoprimeBalancedTruncation: got order " + std::to_string(nr) + " instead of " +
                     std::to_string(order) + ": " + msg.str();
  return result;
}

Eigen::VectorXcd Eigenvalues(const Eigen::MatrixXd& A) {
  assert(A.rows() == A.cols());
  const int n = static_cast<int>(A.rows());
  if (n == 0) return Eigen::VectorXcd();
  // LAPACK DGEEV balances (permutes and scales) first, which matters for FE models whose entries
  // span many decades (angles vs displacements); Eigen's EigenSolver does not.
  Eigen::MatrixXd a = A;
  Eigen::VectorXd wr(n), wi(n);
  double vdummy = 0.0, wquery = 0.0;
  const int one = 1;
  int info = 0, lwork = -1;
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), &vdummy, &one, &vdummy, &one, &wquery,
         &lwork, &info, kOne, kOne);
  lwork = std::max(4 * n, static_cast<int>(wquery));
  std::vector<double> work(lwork);
  dgeev_("N", "N", &n, a.data(), &n, wr.data(), wi.data(), &vdummy, &one, &vdummy, &one,
         work.data(), &lwork, &info, kOne, kOne);
  std::vector<std::complex<double>> v(n);
  if (info != 0) {
    // QR failed to converge (practically never): fall back to Eigen's unbalanced solver.
    Eigen::EigenSolver<Eigen::MatrixXd> solver(A, /*computeEigenvectors=*/false);
    for (int i = 0; i < n; ++i) v[i] = solver.eigenvalues()(i);
  } else {
    for (int i = 0; i < n; ++i) v[i] = {wr(i), wi(i)};
  }
  std::sort(v.begin(), v.end(), [](const std::complex<double>& x, const std::complex<double>& y) {
    if (x.real() != y.real()) return x.real() > y.real();
    return x.imag() > y.imag();
  });
  return Eigen::Map<Eigen::VectorXcd>(v.data(), n);
}

double MaxRealPart(const Eigen::MatrixXd& A) {
  if (A.rows() == 0) return -std::numeric_limits<double>::infinity();
  return Eigenvalues(A)(0).real();
}

Eigen::VectorXd BalancingScale(const Eigen::MatrixXd& A) {
  assert(A.rows() == A.cols());
  const int n = static_cast<int>(A.rows());
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n);
  if (n == 0) return scale;
  Eigen::MatrixXd a = A;
  int ilo = 0, ihi = 0, info = 0;
  dgebal_("S", &n, a.data(), &n, &ilo, &ihi, scale.data(), &info, kOne);
  if (info != 0 || !scale.allFinite()) return Eigen::VectorXd::Ones(n);
  return scale;
}

HessenbergEigen HessenbergAndEigen(const Eigen::MatrixXd& A, bool eigen) {
  assert(A.rows() == A.cols());
  const int n = static_cast<int>(A.rows());
  HessenbergEigen out;
  out.wr.resize(n);
  out.wi.resize(n);
  if (n == 0) {
    out.ok = true;
    out.H.resize(0, 0);
    out.Q.resize(0, 0);
    out.V.resize(0, 0);
    return out;
  }
  const int one = 1;
  int info = 0;
  // Workspace: one query per routine, the largest serves all.
  Eigen::MatrixXd a = A;
  Eigen::VectorXd tau(std::max(1, n - 1));
  double q_hrd = 0.0, q_ghr = 0.0, q_hqr = 0.0, q_trevc = 0.0;
  int lwork = -1;
  dgehrd_(&n, &one, &n, a.data(), &n, tau.data(), &q_hrd, &lwork, &info);
  dorghr_(&n, &one, &n, a.data(), &n, tau.data(), &q_ghr, &lwork, &info);
  int mm = n, m = 0;
  dhseqr_("S", "V", &n, &one, &n, a.data(), &n, out.wr.data(), out.wi.data(), a.data(), &n, &q_hqr,
          &lwork, &info, kOne, kOne);
  dtrevc3_("R", "B", nullptr, &n, a.data(), &n, nullptr, &one, a.data(), &n, &mm, &m, &q_trevc,
           &lwork, &info, kOne, kOne);
  lwork = std::max({n, static_cast<int>(q_hrd), static_cast<int>(q_ghr), static_cast<int>(q_hqr),
                    static_cast<int>(q_trevc), 3 * n});
  std::vector<double> work(static_cast<size_t>(lwork));

  dgehrd_(&n, &one, &n, a.data(), &n, tau.data(), work.data(), &lwork, &info);
  out.H = a.triangularView<Eigen::Upper>();
  for (int i = 0; i + 1 < n; ++i) out.H(i + 1, i) = a(i + 1, i);
  dorghr_(&n, &one, &n, a.data(), &n, tau.data(), work.data(), &lwork, &info);
  out.Q = std::move(a);
  if (!eigen) {
    out.ok = true;
    out.wr.resize(0);
    out.wi.resize(0);
    return out;
  }
  Eigen::MatrixXd t = out.H;
  out.V = out.Q;
  dhseqr_("S", "V", &n, &one, &n, t.data(), &n, out.wr.data(), out.wi.data(), out.V.data(), &n,
          work.data(), &lwork, &info, kOne, kOne);
  if (info != 0) return out;
  dtrevc3_("R", "B", nullptr, &n, t.data(), &n, nullptr, &one, out.V.data(), &n, &mm, &m,
           work.data(), &lwork, &info, kOne, kOne);
  out.ok = info == 0 && m == n;
  return out;
}

std::complex<double> FrequencyResponse(const StateSpace& sys, int output, int input, double omega) {
  const int n = sys.states();
  assert(input >= 0 && input < sys.B.cols());
  assert(output >= 0 && output < sys.C.rows());
  const std::complex<double> jw(0.0, omega);
  std::complex<double> d = 0.0;
  if (sys.D.size() != 0) d = sys.D(output, input);
  if (n == 0) return d;
  Eigen::MatrixXcd m = -sys.A.cast<std::complex<double>>();
  m.diagonal().array() += jw;
  const Eigen::VectorXcd x = m.partialPivLu().solve(sys.B.col(input).cast<std::complex<double>>());
  return (sys.C.row(output).cast<std::complex<double>>() * x)(0) + d;
}

}  // namespace gyrosyn::model
