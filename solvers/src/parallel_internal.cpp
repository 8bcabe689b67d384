#include "parallel_internal.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace gyrosyn::solvers::internal {
namespace {

// One batch of tasks shared by the caller and `helpers` pool threads.
struct Batch {
  const std::function<void(int)>* task = nullptr;
  int count = 0;
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> errors;  // [0] the caller's, [1 + h] helper h's

  void Work(int slot) {
    try {
      for (int k = next++; k < count; k = next++) (*task)(k);
    } catch (...) {
      errors[static_cast<size_t>(slot)] = std::current_exception();
      next = count;  // the others stop after their current task
    }
  }
};

// Helper threads that sleep on a condition variable between batches. Never destroyed: its
// threads block in wait() until the process exits, so no static destructor can race a solve.
class Pool {
 public:
  // Runs the batch on the caller and helpers − 1 pool threads, or returns false at once if the
  // pool is serving another batch.
  bool TryRun(int workers, Batch* batch) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (busy_) return false;
    busy_ = true;
    const int helpers = workers - 1;
    for (; started_ < helpers; ++started_) {
      std::thread([this, index = started_] { Serve(index); }).detach();
    }
    batch_ = batch;
    active_ = helpers;
    running_ = helpers;
    ++generation_;
    lock.unlock();
    wake_.notify_all();
    batch->Work(0);
    lock.lock();
    done_.wait(lock, [this] { return running_ == 0; });
    batch_ = nullptr;
    busy_ = false;
    return true;
  }

 private:
  void Serve(int index) {
    long seen = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (index >= active_) continue;  // this batch wants fewer helpers
      Batch* batch = batch_;
      lock.unlock();
      batch->Work(1 + index);
      lock.lock();
      if (--running_ == 0) done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  int started_ = 0;  // helper threads, detached, indices 0 … started_ − 1
  Batch* batch_ = nullptr;
  long generation_ = 0;
  int active_ = 0, running_ = 0;
  bool busy_ = false;
};

Pool& ThePool() {
  static Pool* pool = new Pool;  // intentionally leaked (see Pool)
  return *pool;
}

}  // namespace

void RunTasks(int threads, int count, const std::function<void(int)>& task) {
  if (count <= 0) return;
  const int workers = std::max(1, std::min(threads, count));
  if (workers == 1) {
    for (int k = 0; k < count; ++k) task(k);
    return;
  }
  Batch batch;
  batch.task = &task;
  batch.count = count;
  batch.errors.resize(static_cast<size_t>(workers));
  if (!ThePool().TryRun(workers, &batch)) {
    std::vector<std::thread> own;
    own.reserve(static_cast<size_t>(workers - 1));
    for (int w = 1; w < workers; ++w) own.emplace_back([&batch, w] { batch.Work(w); });
    batch.Work(0);
    for (std::thread& t : own) t.join();
  }
  for (const std::exception_ptr& e : batch.errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace gyrosyn::solvers::internal
