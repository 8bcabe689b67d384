// The BLAS/LAPACK behind SLICOT, CHOLMOD and Ipopt is whatever libblas.so.3/liblapack.so.3 the
// system provides (OpenBLAS on the project's machines). A multi-threaded OpenBLAS that is called
// from several threads at once — gyrosyn's sweeps, job-service workers and tuning responses —
// returns wrong results (seen as rejected Riccati solutions), and each of its calls here is small
// anyway. Code that starts such threads calls UseSingleThreadedBlas() first.
#pragma once

namespace gyrosyn::model {

/// Sets OpenBLAS to one thread, unless the user set OPENBLAS_NUM_THREADS (their choice is kept) or
/// the BLAS is not OpenBLAS (nothing to do). Cheap and idempotent; safe to call from any thread
/// before the worker threads start.
void UseSingleThreadedBlas();

}  // namespace gyrosyn::model
