// Fortran prototypes of the SLICOT 5.0 (and LAPACK) routines used by gyrosyn (libslicot, gfortran
// ABI: trailing underscore, every argument by reference, column-major arrays, LOGICAL = int, and
// one hidden `size_t` length per CHARACTER argument appended at the end). Internal to
// gyrosyn_model: never include from a public header.
#pragma once

#include <cstddef>

extern "C" {

/// Continuous/discrete algebraic Riccati equation by the method of deflating subspaces.
void sb02od_(const char* dico, const char* jobb, const char* fact, const char* uplo,
             const char* jobl, const char* sort, const int* n, const int* m, const int* p,
             const double* a, const int* lda, const double* b, const int* ldb, const double* q,
             const int* ldq, const double* r, const int* ldr, const double* l, const int* ldl,
             double* rcond, double* x, const int* ldx, double* alfar, double* alfai, double* beta,
             double* s, const int* lds, double* t, const int* ldt, double* u, const int* ldu,
             const double* tol, int* iwork, double* dwork, const int* ldwork, int* bwork, int* info,
             std::size_t dico_len, std::size_t jobb_len, std::size_t fact_len, std::size_t uplo_len,
             std::size_t jobl_len, std::size_t sort_len);

/// Continuous/discrete algebraic Riccati equation (G form) by the Schur vector method with
/// optional scaling, plus condition and forward-error estimates (JOB = 'C' / 'E' / 'A').
void sb02rd_(const char* job, const char* dico, const char* hinv, const char* trana,
             const char* uplo, const char* scal, const char* sort, const char* fact,
             const char* lyapun, const int* n, const double* a, const int* lda, double* t,
             const int* ldt, double* v, const int* ldv, double* g, const int* ldg, double* q,
             const int* ldq, double* x, const int* ldx, double* sep, double* rcond, double* ferr,
             double* wr, double* wi, double* s, const int* lds, int* iwork, double* dwork,
             const int* ldwork, int* bwork, int* info, std::size_t job_len, std::size_t dico_len,
             std::size_t hinv_len, std::size_t trana_len, std::size_t uplo_len,
             std::size_t scal_len, std::size_t sort_len, std::size_t fact_len,
             std::size_t lyapun_len);

/// Symplectic balancing of a Hamiltonian matrix [A G; Q −Aᵀ] (permutation and/or diagonal
/// scaling by powers of the machine base); QG holds tril(Q) in columns 1..N and triu(G) in
/// columns 2..N+1.
void mb04dd_(const char* job, const int* n, double* a, const int* lda, double* qg, const int* ldqg,
             int* ilo, double* scale, int* info, std::size_t job_len);

/// Lyapunov equation op(A)ᵀ X + X op(A) = scale·C (continuous) by the Bartels–Stewart method.
void sb03md_(const char* dico, const char* job, const char* fact, const char* trana, const int* n,
             double* a, const int* lda, double* u, const int* ldu, double* c, const int* ldc,
             double* scale, double* sep, double* ferr, double* wr, double* wi, int* iwork,
             double* dwork, const int* ldwork, int* info, std::size_t dico_len, std::size_t job_len,
             std::size_t fact_len, std::size_t trana_len);

/// Balance & Truncate of the ALPHA-stable part, unstable part kept whole.
void ab09md_(const char* dico, const char* job, const char* equil, const char* ordsel, const int* n,
             const int* m, const int* p, int* nr, const double* alpha, double* a, const int* lda,
             double* b, const int* ldb, double* c, const int* ldc, int* ns, double* hsv,
             const double* tol, int* iwork, double* dwork, const int* ldwork, int* iwarn, int* info,
             std::size_t dico_len, std::size_t job_len, std::size_t equil_len,
             std::size_t ordsel_len);

/// Balance & Truncate of a stable coprime factorisation (left or right), for unstable systems.
void ab09fd_(const char* dico, const char* jobcf, const char* fact, const char* jobmr,
             const char* equil, const char* ordsel, const int* n, const int* m, const int* p,
             int* nr, const double* alpha, double* a, const int* lda, double* b, const int* ldb,
             double* c, const int* ldc, int* nq, double* hsv, const double* tol1,
             const double* tol2, int* iwork, double* dwork, const int* ldwork, int* iwarn,
             int* info, std::size_t dico_len, std::size_t jobcf_len, std::size_t fact_len,
             std::size_t jobmr_len, std::size_t equil_len, std::size_t ordsel_len);

/// LAPACK: eigenvalues (and optionally eigenvectors) of a general real matrix, with balancing.
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda,
            double* wr, double* wi, double* vl, const int* ldvl, double* vr, const int* ldvr,
            double* work, const int* lwork, int* info, std::size_t jobvl_len,
            std::size_t jobvr_len);

/// LAPACK: diagonal scaling and/or permutation that balances a general real matrix.
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t job_len);

/// LAPACK: reduction to upper Hessenberg form A = Q H Qᵀ (Householder, blocked), and Q itself.
void dgehrd_(const int* n, const int* ilo, const int* ihi, double* a, const int* lda, double* tau,
             double* work, const int* lwork, int* info);
void dorghr_(const int* n, const int* ilo, const int* ihi, double* a, const int* lda,
             const double* tau, double* work, const int* lwork, int* info);

/// LAPACK: real Schur form T = Zᵀ H Z of a Hessenberg matrix (COMPZ = 'V': Z accumulates onto
/// the Q given on entry).
void dhseqr_(const char* job, const char* compz, const int* n, const int* ilo, const int* ihi,
             double* h, const int* ldh, double* wr, double* wi, double* z, const int* ldz,
             double* work, const int* lwork, int* info, std::size_t job_len, std::size_t compz_len);

/// LAPACK: eigenvectors of a quasi-triangular T (HOWMNY = 'B': back-transformed by the Z given
/// in VR), blocked.
void dtrevc3_(const char* side, const char* howmny, int* select, const int* n, const double* t,
              const int* ldt, double* vl, const int* ldvl, double* vr, const int* ldvr,
              const int* mm, int* m, double* work, const int* lwork, int* info,
              std::size_t side_len, std::size_t howmny_len);

}  // extern "C"
