// Internal: a minimal fork-join helper for the thread-parallel Newton/Schur matrix assembly.
//
// Determinism is the caller's business and is obtained by OWNERSHIP, never by reduction: every
// output entry is written by exactly one task, and the order of the additions into it does not
// depend on how many threads run (see structured_lmi_barrier.cpp and barrier_sdp.cpp). With
// that rule the result is bit-identical for any thread count, which the tests check.
#pragma once

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace gyrosyn::solvers::internal {

/// Runs task(0), …, task(count − 1), each exactly once, on min(threads, count) threads
/// (threads ≤ 1: in the calling thread, in order). Blocks until all are done. The first
/// exception a task throws is rethrown in the caller after every thread has joined.
inline void RunTasks(int threads, int count, const std::function<void(int)>& task) {
  if (count <= 0) return;
  const int workers = std::max(1, std::min(threads, count));
  if (workers == 1) {
    for (int k = 0; k < count; ++k) task(k);
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<size_t>(workers));
  auto run = [&](int worker) {
    try {
      for (int k = worker; k < count; k += workers) task(k);
    } catch (...) {
      errors[worker] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) pool.emplace_back(run, w);
  run(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace gyrosyn::solvers::internal
