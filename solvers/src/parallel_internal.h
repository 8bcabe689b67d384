// Internal: a minimal fork-join helper for the thread-parallel Newton/Schur matrix assembly and
// the per-block work of the primal-dual iteration.
//
// Determinism is the caller's business and is obtained by OWNERSHIP, never by reduction: every
// output entry is written by exactly one task, and the order of the additions into it does not
// depend on how many threads run (see structured_lmi_barrier.cpp and barrier_sdp.cpp). With
// that rule the result is bit-identical for any thread count, which the tests check.
//
// The helper threads are kept between calls (one process-wide pool, grown on demand): a solve
// makes a dozen fork-joins per iteration, some of a fraction of a millisecond, and starting a
// thread for each (about 50 µs, and its first touches of a new stack and malloc arena) cost
// more than the second core gave back. A call that finds the pool busy (another solve on
// another thread, or a task that itself calls RunTasks) starts its own threads instead.
#pragma once

#include <functional>

namespace gyrosyn::solvers::internal {

/// Runs task(0), …, task(count − 1), each exactly once, on min(threads, count) threads
/// (threads ≤ 1: in the calling thread, in order). The threads take the next task from a shared
/// counter, so blocks of unequal cost keep all busy; which thread runs a task never matters
/// (ownership). Blocks until all are done. The first exception a task throws is rethrown in the
/// caller after every thread has finished.
void RunTasks(int threads, int count, const std::function<void(int)>& task);

}  // namespace gyrosyn::solvers::internal
