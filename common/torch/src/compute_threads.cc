#include "lift/common/compute_threads.h"

#include <dlfcn.h>

#include <algorithm>

#include <torch/torch.h>

namespace lift {
namespace {

// Looked up at run time: the BLAS is whatever libtorch was linked with.
using SetThreadsFn = void (*)(int);
using GetThreadsFn = int (*)();

SetThreadsFn OpenBlasSetThreads() {
  static const auto fn = reinterpret_cast<SetThreadsFn>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return fn;
}
GetThreadsFn OpenBlasGetThreads() {
  static const auto fn = reinterpret_cast<GetThreadsFn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return fn;
}

}  // namespace

void SetComputeThreads(int threads, int blas_threads) {
  threads = std::max(1, threads);
  torch::set_num_threads(threads);
  if (SetThreadsFn set = OpenBlasSetThreads()) set(blas_threads > 0 ? blas_threads : threads);
}

int ComputeThreads() { return torch::get_num_threads(); }

int BlasThreads() {
  GetThreadsFn get = OpenBlasGetThreads();
  return get != nullptr ? get() : 0;
}

}  // namespace lift
