#include "sparse_cholesky.h"

#include <cassert>
#include <cstring>

#include <cholmod.h>

namespace gyrosyn::solvers::internal {
namespace {

std::string StatusText(int status) {
  switch (status) {
    case CHOLMOD_OK:
      return "ok";
    case CHOLMOD_NOT_INSTALLED:
      return "CHOLMOD method not installed";
    case CHOLMOD_OUT_OF_MEMORY:
      return "CHOLMOD out of memory";
    case CHOLMOD_TOO_LARGE:
      return "CHOLMOD integer overflow (problem too large)";
    case CHOLMOD_INVALID:
      return "CHOLMOD invalid input";
    case CHOLMOD_NOT_POSDEF:
      return "matrix not positive definite";
    case CHOLMOD_DSMALL:
      return "tiny pivot in the factor";
    default:
      return "CHOLMOD status " + std::to_string(status);
  }
}

std::string OrderingName(int ordering) {
  switch (ordering) {
    case CHOLMOD_NATURAL:
      return "natural";
    case CHOLMOD_GIVEN:
      return "given";
    case CHOLMOD_AMD:
      return "amd";
    case CHOLMOD_METIS:
      return "metis";
    case CHOLMOD_NESDIS:
      return "nesdis";
    case CHOLMOD_COLAMD:
      return "colamd";
    case CHOLMOD_POSTORDERED:
      return "postordered";
    default:
      return "ordering " + std::to_string(ordering);
  }
}

// A cholmod_sparse view (no copy) of a compressed lower-triangle Eigen matrix.
cholmod_sparse View(const Eigen::SparseMatrix<double>& lower) {
  assert(lower.isCompressed());
  cholmod_sparse a;
  std::memset(&a, 0, sizeof(a));
  a.nrow = static_cast<size_t>(lower.rows());
  a.ncol = static_cast<size_t>(lower.cols());
  a.nzmax = static_cast<size_t>(lower.nonZeros());
  a.p = const_cast<int*>(lower.outerIndexPtr());
  a.i = const_cast<int*>(lower.innerIndexPtr());
  a.x = const_cast<double*>(lower.valuePtr());
  a.stype = -1;  // symmetric, lower triangle stored
  a.itype = CHOLMOD_INT;
  a.xtype = CHOLMOD_REAL;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

}  // namespace

struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_factor* factor = nullptr;
  bool factorized = false;

  Impl() {
    cholmod_start(&common);
    common.print = 0;                // never print: errors are returned as messages
    common.error_handler = nullptr;  // never abort: statuses are checked after every call
    common.supernodal = CHOLMOD_SUPERNODAL;
    common.final_ll = 1;
  }
  ~Impl() {
    if (factor != nullptr) cholmod_free_factor(&factor, &common);
    cholmod_finish(&common);
  }
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {}
SparseCholesky::~SparseCholesky() = default;

bool SparseCholesky::analyzed() const { return impl_->factor != nullptr; }

double SparseCholesky::peak_memory() const {
  return static_cast<double>(impl_->common.memory_usage);
}

bool SparseCholesky::Analyze(const Eigen::SparseMatrix<double>& lower) {
  Impl& s = *impl_;
  if (s.factor != nullptr) cholmod_free_factor(&s.factor, &s.common);
  s.factorized = false;
  cholmod_sparse a = View(lower);
  s.common.status = CHOLMOD_OK;
  s.factor = cholmod_analyze(&a, &s.common);
  if (s.factor == nullptr || s.common.status < CHOLMOD_OK) {
    message_ = "symbolic analysis failed: " + StatusText(s.common.status);
    if (s.factor != nullptr) cholmod_free_factor(&s.factor, &s.common);
    return false;
  }
  factor_nonzeros_ = s.common.lnz;
  flops_ = s.common.fl;
  ordering_ = OrderingName(s.factor->ordering);
  message_.clear();
  return true;
}

bool SparseCholesky::Factorize(const Eigen::SparseMatrix<double>& lower, double shift) {
  Impl& s = *impl_;
  assert(s.factor != nullptr);
  assert(static_cast<size_t>(lower.rows()) == s.factor->n);
  s.factorized = false;
  cholmod_sparse a = View(lower);
  double beta[2] = {shift, 0.0};
  s.common.status = CHOLMOD_OK;
  const int ok = cholmod_factorize_p(&a, beta, nullptr, 0, s.factor, &s.common);
  if (!ok || s.common.status < CHOLMOD_OK) {
    message_ = "factorisation failed: " + StatusText(s.common.status);
    failure_fatal_ = true;
    return false;
  }
  failure_fatal_ = false;
  if (s.common.status == CHOLMOD_NOT_POSDEF || s.factor->minor < s.factor->n) {
    message_ = "matrix not positive definite (pivot " + std::to_string(s.factor->minor) + ")";
    return false;
  }
  s.factorized = true;
  message_.clear();
  return true;
}

bool SparseCholesky::Solve(const Eigen::VectorXd& b, Eigen::VectorXd* x) {
  Impl& s = *impl_;
  if (!s.factorized || static_cast<size_t>(b.size()) != s.factor->n) {
    message_ = "solve without a factorisation";
    return false;
  }
  cholmod_dense rhs;
  std::memset(&rhs, 0, sizeof(rhs));
  rhs.nrow = static_cast<size_t>(b.size());
  rhs.ncol = 1;
  rhs.nzmax = rhs.nrow;
  rhs.d = rhs.nrow;
  rhs.x = const_cast<double*>(b.data());
  rhs.xtype = CHOLMOD_REAL;
  rhs.dtype = CHOLMOD_DOUBLE;
  s.common.status = CHOLMOD_OK;
  cholmod_dense* sol = cholmod_solve(CHOLMOD_A, s.factor, &rhs, &s.common);
  if (sol == nullptr || s.common.status < CHOLMOD_OK) {
    message_ = "solve failed: " + StatusText(s.common.status);
    if (sol != nullptr) cholmod_free_dense(&sol, &s.common);
    return false;
  }
  x->resize(b.size());
  std::memcpy(x->data(), sol->x, sizeof(double) * static_cast<size_t>(b.size()));
  cholmod_free_dense(&sol, &s.common);
  return true;
}

}  // namespace gyrosyn::solvers::internal
