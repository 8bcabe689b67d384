// Internal: declarations of the Ipopt 3.11 classes that a custom linear solver needs and that
// Debian's coinor-libipopt-dev does not install (IpAlgStrategy.hpp, IpAugSystemSolver.hpp,
// IpAlgBuilder.hpp, IpSymLinearSolver.hpp, IpTripletHelper.hpp). The classes themselves are in
// libipopt.so; only their interfaces are declared here, and they must match the library's ABI
// exactly (member layout, order of the virtual functions). They are stable from Ipopt 3.3 to
// 3.14; the static_assert below refuses any other major/minor version so that a different
// Ipopt is noticed at compile time rather than as a crash.
//
// Layout checked against libipopt.so.1.9.9 (3.11.9): AlgorithmBuilder is 24 bytes (vtable,
// reference count, custom solver), written by AlgorithmBuilder::AlgorithmBuilder at offsets
// 0, 8 and 16.
#pragma once

#include <string>
#include <vector>

#include <IpoptConfig.h>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpIpoptNLP.hpp>
#include <IpJournalist.hpp>
#include <IpMatrix.hpp>
#include <IpNLP.hpp>
#include <IpOptionsList.hpp>
#include <IpReferenced.hpp>
#include <IpSmartPtr.hpp>
#include <IpSymMatrix.hpp>
#include <IpVector.hpp>

static_assert(IPOPT_VERSION_MAJOR == 3 && IPOPT_VERSION_MINOR == 11,
              "ipopt_abi_internal.h declares Ipopt 3.11 internals; check them against this "
              "Ipopt version before changing this assertion");

namespace Ipopt {

/// Outcome of a linear solve (IpSymLinearSolver.hpp).
enum ESymSolverStatus {
  SYMSOLVER_SUCCESS,
  SYMSOLVER_SINGULAR,
  SYMSOLVER_WRONG_INERTIA,
  SYMSOLVER_CALL_AGAIN,
  SYMSOLVER_FATAL_ERROR
};

/// Base of every algorithm component (IpAlgStrategy.hpp). Initialize() is inline in Ipopt's
/// header and compiled into the library: the members below must keep this order and type.
class AlgorithmStrategyObject : public ReferencedObject {
 public:
  AlgorithmStrategyObject() : initialize_called_(false) {}
  virtual ~AlgorithmStrategyObject() {}
  AlgorithmStrategyObject(const AlgorithmStrategyObject&) = delete;
  void operator=(const AlgorithmStrategyObject&) = delete;

  bool Initialize(const Journalist& jnlst, IpoptNLP& ip_nlp, IpoptData& ip_data,
                  IpoptCalculatedQuantities& ip_cq, const OptionsList& options,
                  const std::string& prefix) {
    initialize_called_ = true;
    jnlst_ = &jnlst;
    ip_nlp_ = &ip_nlp;
    ip_data_ = &ip_data;
    ip_cq_ = &ip_cq;
    const bool ok = InitializeImpl(options, prefix);
    if (!ok) initialize_called_ = false;
    return ok;
  }

 protected:
  virtual bool InitializeImpl(const OptionsList& options, const std::string& prefix) = 0;

 private:
  SmartPtr<const Journalist> jnlst_;
  SmartPtr<IpoptNLP> ip_nlp_;
  SmartPtr<IpoptData> ip_data_;
  SmartPtr<IpoptCalculatedQuantities> ip_cq_;
  bool initialize_called_;
};

/// Solver of the augmented system (IpAugSystemSolver.hpp)
///   [W_factor·W + D_x + δ_x I, 0, J_cᵀ, J_dᵀ; 0, D_s + δ_s I, 0, −I; J_c, 0, D_c − δ_c I, 0;
///    J_d, −I, 0, D_d − δ_d I] · sol = rhs.
/// The virtual functions are in the library's vtable order; a subclass must override Solve (the
/// default MultiSolve calls it once per right-hand side).
class AugSystemSolver : public AlgorithmStrategyObject {
 public:
  AugSystemSolver() {}
  ~AugSystemSolver() override {}

  bool InitializeImpl(const OptionsList& options, const std::string& prefix) override = 0;

  virtual ESymSolverStatus Solve(const SymMatrix* W, double W_factor, const Vector* D_x,
                                 double delta_x, const Vector* D_s, double delta_s,
                                 const Matrix* J_c, const Vector* D_c, double delta_c,
                                 const Matrix* J_d, const Vector* D_d, double delta_d,
                                 const Vector& rhs_x, const Vector& rhs_s, const Vector& rhs_c,
                                 const Vector& rhs_d, Vector& sol_x, Vector& sol_s, Vector& sol_c,
                                 Vector& sol_d, bool check_NegEVals, Index numberOfNegEVals) = 0;

  virtual ESymSolverStatus MultiSolve(
      const SymMatrix* W, double W_factor, const Vector* D_x, double delta_x, const Vector* D_s,
      double delta_s, const Matrix* J_c, const Vector* D_c, double delta_c, const Matrix* J_d,
      const Vector* D_d, double delta_d, std::vector<SmartPtr<const Vector> >& rhs_xV,
      std::vector<SmartPtr<const Vector> >& rhs_sV, std::vector<SmartPtr<const Vector> >& rhs_cV,
      std::vector<SmartPtr<const Vector> >& rhs_dV, std::vector<SmartPtr<Vector> >& sol_xV,
      std::vector<SmartPtr<Vector> >& sol_sV, std::vector<SmartPtr<Vector> >& sol_cV,
      std::vector<SmartPtr<Vector> >& sol_dV, bool check_NegEVals, Index numberOfNegEVals) {
    ESymSolverStatus status = SYMSOLVER_SUCCESS;
    for (size_t i = 0; i < rhs_xV.size() && status == SYMSOLVER_SUCCESS; ++i) {
      status = Solve(W, W_factor, D_x, delta_x, D_s, delta_s, J_c, D_c, delta_c, J_d, D_d, delta_d,
                     *rhs_xV[i], *rhs_sV[i], *rhs_cV[i], *rhs_dV[i], *sol_xV[i], *sol_sV[i],
                     *sol_cV[i], *sol_dV[i], check_NegEVals, numberOfNegEVals);
    }
    return status;
  }

  virtual Index NumberOfNegEVals() const = 0;
  virtual bool ProvidesInertia() const = 0;
  virtual bool IncreaseQuality() = 0;
};

class IpoptAlgorithm;

/// Builds Ipopt's algorithm objects (IpAlgBuilder.hpp); with option linear_solver = "custom"
/// it uses `custom_solver` for every augmented system. Every member function is defined in
/// libipopt. The destructor is deliberately declared out of line: this header must not make the
/// compiler emit a vtable of its own for this class (an executable's copy would interpose the
/// library's, which has more entries).
class AlgorithmBuilder : public ReferencedObject {
 public:
  explicit AlgorithmBuilder(SmartPtr<AugSystemSolver> custom_solver);
  virtual ~AlgorithmBuilder();
  virtual void BuildIpoptObjects(const Journalist& jnlst, const OptionsList& options,
                                 const std::string& prefix, const SmartPtr<NLP>& nlp,
                                 SmartPtr<IpoptNLP>& ip_nlp, SmartPtr<IpoptData>& ip_data,
                                 SmartPtr<IpoptCalculatedQuantities>& ip_cq);
  virtual SmartPtr<IpoptAlgorithm> BuildBasicAlgorithm(const Journalist& jnlst,
                                                       const OptionsList& options,
                                                       const std::string& prefix);
  AlgorithmBuilder(const AlgorithmBuilder&) = delete;
  void operator=(const AlgorithmBuilder&) = delete;

 private:
  SmartPtr<AugSystemSolver> custom_solver_;
};

/// Conversion of Ipopt's matrices and vectors to triplets and arrays (IpTripletHelper.hpp).
/// Triplet indices are 1-based (Fortran style).
class TripletHelper {
 public:
  static Index GetNumberEntries(const Matrix& matrix);
  static void FillRowCol(Index n_entries, const Matrix& matrix, Index* iRow, Index* jCol,
                         Index row_offset = 0, Index col_offset = 0);
  static void FillValues(Index n_entries, const Matrix& matrix, Number* values);
  static void FillValuesFromVector(Index dim, const Vector& vector, Number* values);
  static void PutValuesInVector(Index dim, const Number* values, Vector& vector);
};

}  // namespace Ipopt
