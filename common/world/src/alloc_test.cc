// Step and Render do not allocate (counts global operator new).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "lift/world/world.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// A sanitizer's runtime owns operator new (ThreadSanitizer's does not even
// link a second one): no counter there.
#ifndef LIFT_SANITIZED_MALLOC
void* operator new(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = std::malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace lift::world {
namespace {

TEST(Allocation, StepAndRenderDoNotAllocate) {
#ifdef LIFT_SANITIZED_MALLOC
  GTEST_SKIP() << "operator new is the sanitizer's here: allocations cannot be counted";
#endif
  for (auto [h, w] : {std::pair{64, 64}, std::pair{160, 256}}) {
    WorldOptions o;
    o.height = h;
    o.width = w;
    World world(o);
    world.Reset(world::Setup::kKillSheep, 171529, 0);
    std::vector<uint8_t> frame(static_cast<size_t>(h) * w * 3);
    world.Render(frame.data());  // first calls build the static sprite, palette and head tables
    (void)EncodeAction(Action{});
    uint64_t rng = 7;
    g_allocations = 0;
    g_counting = true;
    for (int i = 0; i < 150; ++i) {
      rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
      Action a;
      a.move = static_cast<uint8_t>((rng >> 33) % 5);
      a.jump = static_cast<uint8_t>((rng >> 40) % 2);
      a.yaw = static_cast<uint8_t>((rng >> 44) % 3);
      a.pitch = static_cast<uint8_t>((rng >> 50) % 3);
      // No attack/use: steps without events (an event carries strings).
      auto r = world.Step(EncodeAction(a));
      if (!r.ok()) break;
      world.Render(frame.data());
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << h << "x" << w;
  }
}

}  // namespace
}  // namespace lift::world
