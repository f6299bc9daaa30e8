// Threads of the math libraries, set as one number.
//
// libtorch's intra-op pool (torch::set_num_threads) does not reach the BLAS
// it calls for matrix products: Debian's libtorch uses OpenBLAS, whose own
// pool starts one thread per core and, between calls, spins in
// sched_yield. A process told to use one thread then still runs its GEMMs on
// every core and burns the rest of a busy machine's time waiting (measured in
// docs/benchmarks.md). SetComputeThreads sets both.
//
// Contract:
// - SetComputeThreads(n, blas = 0), n >= 1: torch's intra-op threads to n
//   and, when the BLAS in the process is OpenBLAS, its threads to blas (0:
//   n). Process-wide, like both libraries' own settings: callers that change
//   it per phase restore it. (Two numbers because torch's own kernels and
//   the BLAS scale differently on small minibatches: docs/benchmarks.md.)
// - ComputeThreads(): torch's intra-op threads (what SetComputeThreads set).
// - BlasThreads(): OpenBLAS's threads, or 0 when the BLAS is another one
//   (MKL and others follow their own settings, e.g. MKL_NUM_THREADS).
#pragma once

namespace lift {

void SetComputeThreads(int threads, int blas_threads = 0);
int ComputeThreads();
int BlasThreads();

}  // namespace lift
