#include "gyrosyn/model/blas_threads.h"

#include <dlfcn.h>

#include <cstdlib>
#include <mutex>

namespace gyrosyn::model {

void UseSingleThreadedBlas() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (std::getenv("OPENBLAS_NUM_THREADS") != nullptr) return;
    using SetThreads = void (*)(int);
    if (auto set =
            reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) {
      set(1);
    }
  });
}

}  // namespace gyrosyn::model
