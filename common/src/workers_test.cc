#include "lift/common/workers.h"

#include <atomic>
#include <chrono>
#include <stdexcept>

#include <gtest/gtest.h>

namespace lift {
namespace {

using std::chrono::milliseconds;

TEST(WorkerThreads, CleanWorkersJoinWithoutError) {
  StopToken stop;
  WorkerThreads workers(stop);
  std::atomic<int> ran{0};
  for (int i = 0; i < 3; ++i) workers.Spawn("w" + std::to_string(i), [&] { ++ran; });
  EXPECT_NO_THROW(workers.Join());
  EXPECT_EQ(ran.load(), 3);
  EXPECT_FALSE(stop.requested());
  EXPECT_EQ(workers.first_failure(), "");
}

TEST(WorkerThreads, AFailureStopsTheOthersAndIsRethrownByTheOwner) {
  StopToken stop;
  WorkerThreads workers(stop);
  std::atomic<bool> loop_saw_stop{false};
  workers.Spawn("loop", [&] {
    // Bounded: 5 s at most, far longer than the failure takes.
    loop_saw_stop = stop.SleepFor(milliseconds(5000));
  });
  workers.Spawn("intake", [] { throw std::invalid_argument("bad sample size"); });
  try {
    workers.Join();
    FAIL() << "Join did not rethrow";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "bad sample size");  // the type survives: exit codes hold
  }
  EXPECT_TRUE(loop_saw_stop.load());
  EXPECT_TRUE(stop.requested());
  EXPECT_EQ(workers.first_failure(), "intake");
}

TEST(WorkerThreads, OnlyTheFirstFailureIsKept) {
  StopToken stop;
  WorkerThreads workers(stop);
  workers.Spawn("second", [&] {
    stop.SleepFor(milliseconds(5000));  // until the first failure stops it
    throw std::runtime_error("second");
  });
  workers.Spawn("first", [] { throw std::runtime_error("first"); });
  try {
    workers.Join();
    FAIL() << "Join did not rethrow";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "first");
  }
  EXPECT_EQ(workers.first_failure(), "first");
}

TEST(WorkerThreads, DestructorStopsAndJoins) {
  StopToken stop;
  std::atomic<bool> ended{false};
  {
    WorkerThreads workers(stop);
    workers.Spawn("loop", [&] {
      stop.SleepFor(milliseconds(5000));
      ended = true;
    });
  }
  EXPECT_TRUE(ended.load());
  EXPECT_TRUE(stop.requested());
}

TEST(RunOnThreads, RunsEveryWorkerAndRethrows) {
  std::atomic<int> mask{0};
  RunOnThreads(4, [&](int w) { mask |= 1 << w; });
  EXPECT_EQ(mask.load(), 0b1111);
  std::atomic<int> ran{0};
  EXPECT_THROW(RunOnThreads(3,
                            [&](int w) {
                              ++ran;
                              if (w == 1) throw std::out_of_range("worker 1");
                            }),
               std::out_of_range);
  EXPECT_EQ(ran.load(), 3);                          // the others still ran to the end
  RunOnThreads(0, [&](int w) { EXPECT_EQ(w, 0); });  // at least one
}

TEST(StopToken, SleepForReturnsEarlyOnStop) {
  StopToken stop;
  EXPECT_FALSE(stop.SleepFor(milliseconds(30)));
  stop.Request();
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(stop.SleepFor(milliseconds(5000)));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, milliseconds(1000));
}

}  // namespace
}  // namespace lift
