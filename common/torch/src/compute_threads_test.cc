#include "lift/common/compute_threads.h"

#include <gtest/gtest.h>

namespace lift {
namespace {

TEST(ComputeThreads, OneSettingReachesTorchAndTheBlas) {
  const int saved = ComputeThreads();
  SetComputeThreads(1);
  EXPECT_EQ(ComputeThreads(), 1);
  // 0: a BLAS other than OpenBLAS, which follows its own settings.
  if (BlasThreads() != 0) {
    EXPECT_EQ(BlasThreads(), 1);
  }
  SetComputeThreads(2);
  EXPECT_EQ(ComputeThreads(), 2);
  if (BlasThreads() != 0) {
    EXPECT_EQ(BlasThreads(), 2);
  }
  SetComputeThreads(1, 2);  // torch and the BLAS apart
  EXPECT_EQ(ComputeThreads(), 1);
  if (BlasThreads() != 0) {
    EXPECT_EQ(BlasThreads(), 2);
  }
  SetComputeThreads(0);  // clamped: at least one thread
  EXPECT_EQ(ComputeThreads(), 1);
  SetComputeThreads(saved);
}

}  // namespace
}  // namespace lift
