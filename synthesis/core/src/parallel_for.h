// Internal: fn(0), …, fn(count − 1) shared among `threads` threads by a counter (threads ≤ 1: in
// the caller, in order). Each index is computed alone into its own slot by the caller's fn, and
// the caller combines the slots in index order afterwards, so that results never depend on the
// thread count. `stop` (may be null) is polled before each index; the first exception any
// thread throws is rethrown in the caller after all have joined (never std::terminate).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace gyrosyn::synthesis::internal {

template <typename Fn>
void ParallelFor(int threads, size_t count, const std::atomic<bool>* stop, Fn&& fn) {
  std::atomic<size_t> next{0};
  std::atomic<bool> failed{false};
  auto work = [&] {
    for (size_t k = next++; k < count && !failed; k = next++) {
      if (stop != nullptr && stop->load()) return;
      fn(k);
    }
  };
  const int n = std::clamp(threads, 1, static_cast<int>(std::max<size_t>(1, count)));
  if (n == 1) {
    work();
    return;
  }
  std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
  auto guarded = [&](int t) {
    try {
      work();
    } catch (...) {
      errors[static_cast<size_t>(t)] = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace gyrosyn::synthesis::internal
