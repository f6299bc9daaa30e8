#include "lift/common/batch_queue.h"

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace lift {
namespace {

using std::chrono::milliseconds;
using Clock = BatchQueue<int>::Clock;

BatchOptions Options(size_t min_batch, size_t max_batch, int max_wait_ms, size_t capacity) {
  BatchOptions o;
  o.min_batch = min_batch;
  o.max_batch = max_batch;
  o.max_wait = milliseconds(max_wait_ms);
  o.capacity = capacity;
  return o;
}

TEST(BatchQueue, AFullBatchIsDueAtOnceInOrder) {
  BatchQueue<int> q(Options(1, 3, 60000, 10));
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(q.TryPush(i));
  auto a = q.TryPopBatch();
  ASSERT_TRUE(a.has_value());
  EXPECT_EQ(*a, (std::vector<int>{0, 1, 2}));
  auto b = q.TryPopBatch();
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(*b, (std::vector<int>{3, 4, 5}));
  EXPECT_FALSE(q.TryPopBatch().has_value());  // one item, its wait not over
  EXPECT_EQ(q.size(), 1u);
}

TEST(BatchQueue, APartialBatchIsDueWhenTheOldestHasWaited) {
  BatchQueue<int> q(Options(1, 8, 50, 10));
  const auto t0 = Clock::now();
  q.TryPush(1, t0);
  q.TryPush(2, t0 + milliseconds(30));
  EXPECT_FALSE(q.TryPopBatch(t0 + milliseconds(49)).has_value());
  ASSERT_TRUE(q.NextDue().has_value());
  EXPECT_EQ(*q.NextDue(), t0 + milliseconds(50));  // the oldest decides
  auto batch = q.TryPopBatch(t0 + milliseconds(50));
  ASSERT_TRUE(batch.has_value());
  EXPECT_EQ(*batch, (std::vector<int>{1, 2}));
  EXPECT_FALSE(q.NextDue().has_value());
}

TEST(BatchQueue, MinBatchHoldsBackASmallBatchPastTheDeadline) {
  BatchQueue<int> q(Options(2, 4, 10, 10));
  const auto t0 = Clock::now();
  q.TryPush(1, t0);
  EXPECT_FALSE(q.TryPopBatch(t0 + milliseconds(1000)).has_value());
  const auto w0 = Clock::now();
  EXPECT_FALSE(q.PopBatch(milliseconds(60)).has_value());  // waits the timeout, no spin-out early
  EXPECT_GE(Clock::now() - w0, milliseconds(55));
  q.TryPush(2, t0);
  auto batch = q.TryPopBatch(t0 + milliseconds(1000));
  ASSERT_TRUE(batch.has_value());
  EXPECT_EQ(batch->size(), 2u);
}

TEST(BatchQueue, BoundedPushFailsWhenFullAndWaitsForRoom) {
  BatchQueue<int> q(Options(1, 2, 0, 2));
  EXPECT_TRUE(q.TryPush(1));
  EXPECT_TRUE(q.TryPush(2));
  EXPECT_FALSE(q.TryPush(3));
  const auto t0 = Clock::now();
  EXPECT_FALSE(q.PushWait(3, milliseconds(40)));
  EXPECT_GE(Clock::now() - t0, milliseconds(35));
  // A consumer makes room: the waiting producer goes in.
  std::thread consumer([&] {
    std::this_thread::sleep_for(milliseconds(20));
    (void)q.PopBatch(milliseconds(1000));
  });
  EXPECT_TRUE(q.PushWait(3, milliseconds(2000)));
  consumer.join();
  EXPECT_EQ(q.size(), 1u);
}

TEST(BatchQueue, CloseDrainsWhatIsHeldAndRefusesMore) {
  BatchQueue<int> q(Options(3, 4, 60000, 10));
  q.TryPush(1);
  q.TryPush(2);
  EXPECT_FALSE(q.TryPopBatch().has_value());  // below min_batch, wait not over
  q.Close();
  EXPECT_FALSE(q.TryPush(3));
  auto rest = q.TryPopBatch();
  ASSERT_TRUE(rest.has_value());
  EXPECT_EQ(*rest, (std::vector<int>{1, 2}));
  const auto t0 = Clock::now();
  EXPECT_FALSE(q.PopBatch(milliseconds(5000)).has_value());  // closed and empty: at once
  EXPECT_LT(Clock::now() - t0, milliseconds(1000));
}

TEST(BatchQueue, ABlockedConsumerWakesForAFullBatchAndOnClose) {
  BatchQueue<int> q(Options(1, 2, 60000, 10));
  std::thread producer([&] {
    std::this_thread::sleep_for(milliseconds(20));
    q.TryPush(7);
    q.TryPush(8);
  });
  auto batch = q.PopBatch(milliseconds(5000));
  producer.join();
  ASSERT_TRUE(batch.has_value());
  EXPECT_EQ(*batch, (std::vector<int>{7, 8}));
  std::thread closer([&] {
    std::this_thread::sleep_for(milliseconds(20));
    q.Close();
  });
  const auto t0 = Clock::now();
  EXPECT_FALSE(q.PopBatch(milliseconds(5000)).has_value());
  EXPECT_LT(Clock::now() - t0, milliseconds(2000));
  closer.join();
}

TEST(BatchQueue, BadOptionsAreRefused) {
  EXPECT_THROW(BatchQueue<int>(Options(0, 2, 0, 4)), std::invalid_argument);
  EXPECT_THROW(BatchQueue<int>(Options(3, 2, 0, 4)), std::invalid_argument);
  EXPECT_THROW(BatchQueue<int>(Options(1, 8, 0, 4)), std::invalid_argument);
}

}  // namespace
}  // namespace lift
