#include "lift/common/ports.h"

#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace lift {
namespace {

using std::chrono::milliseconds;

std::vector<int> TakeAll(MemorySource<int>& source, milliseconds timeout, int max_items) {
  std::vector<int> got;
  auto n = source.Take([&](int&& v) { got.push_back(v); }, timeout, max_items);
  EXPECT_TRUE(n.ok());
  EXPECT_EQ(*n, static_cast<int>(got.size()));
  return got;
}

TEST(MemorySource, HandsItemsOldestFirstAtMostMaxItems) {
  MemorySource<int> source;
  for (int i = 0; i < 5; ++i) source.Push(i);
  EXPECT_EQ(TakeAll(source, milliseconds(0), 3), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(source.pending(), 2u);
  EXPECT_EQ(TakeAll(source, milliseconds(0), 3), (std::vector<int>{3, 4}));
  EXPECT_TRUE(TakeAll(source, milliseconds(0), 3).empty());  // a poll on an empty source
}

TEST(MemorySource, WaitsUpToTheTimeoutForTheFirstItem) {
  MemorySource<int> source;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(TakeAll(source, milliseconds(50), 1).empty());
  EXPECT_GE(std::chrono::steady_clock::now() - start, milliseconds(45));
  std::thread producer([&] {
    std::this_thread::sleep_for(milliseconds(20));
    source.Push(7);
  });
  EXPECT_EQ(TakeAll(source, milliseconds(5000), 1), std::vector<int>{7});  // woken, not timed out
  producer.join();
}

TEST(MemorySink, KeepsWritesAndFailsTheInjectedOnes) {
  MemorySink<int> sink;
  sink.FailNext(2, Status::Timeout("full"));
  EXPECT_TRUE(sink.Write(1, milliseconds(0)).IsTimeout());
  EXPECT_TRUE(sink.Write(2, milliseconds(0)).IsTimeout());
  EXPECT_TRUE(sink.Write(3, milliseconds(0)).ok());
  EXPECT_EQ(sink.items(), std::vector<int>{3});
}

}  // namespace
}  // namespace lift
