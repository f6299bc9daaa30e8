// What the frames show: targets visible by day and night, item changes,
// hit flash, death animation, log breaking, both frame sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>

#include "lift/world/scripted_agent.h"
#include "lift/world/world.h"

namespace lift::world {
namespace {

struct Rgb {
  int r, g, b;
};

using Pred = std::function<bool(const uint8_t*)>;

int Count(const std::vector<uint8_t>& f, int w, int x0, int y0, int x1, int y1, const Pred& p) {
  int n = 0;
  for (int y = std::max(0, y0); y < y1; ++y) {
    for (int x = std::max(0, x0); x < std::min(w, x1); ++x) n += p(&f[(static_cast<size_t>(y) * w + x) * 3]);
  }
  return n;
}

Pred Near(Rgb c, int tol) {
  return [c, tol](const uint8_t* p) {
    return std::abs(p[0] - c.r) <= tol && std::abs(p[1] - c.g) <= tol && std::abs(p[2] - c.b) <= tol;
  };
}

// The renderer's entity light: day 1, night (0.80, 0.82, 0.95) in 1/256 steps.
Rgb Lit(Rgb c, bool night) {
  if (!night) return c;
  return {(c.r * 204) >> 8, (c.g * 209) >> 8, (c.b * 243) >> 8};
}

// One characteristic sprite colour per species (sprites.cc palette).
Rgb Signature(Species s) {
  switch (s) {
    case Species::kCow: return {78, 52, 34};       // dark brown hide
    case Species::kSheep: return {238, 238, 235};  // white wool
    case Species::kChicken: return {238, 238, 235};
    case Species::kPig: return {242, 150, 168};
    case Species::kHorse: return {176, 112, 56};
    case Species::kSpider: return {84, 72, 64};
    case Species::kZombie: return {30, 150, 160};  // cyan shirt
  }
  return {0, 0, 0};
}

bool Reddish(const uint8_t* p) { return p[0] > 120 && p[0] > 1.6 * p[1] && p[0] > 1.6 * p[2]; }

TEST(Render, BothSizesProduceFullFrames) {
  for (auto [h, w] : {std::pair{64, 64}, std::pair{160, 256}}) {
    WorldOptions o;
    o.height = h;
    o.width = w;
    World world(o);
    for (world::Setup setup : {Setup::kMilkCow, Setup::kKillSpider}) {
      world.Reset(setup, 171529, 0);
      const auto f = world.RenderFrame();
      ASSERT_EQ(f.size(), static_cast<size_t>(h) * w * 3);
      // Sky at the top: blue by day, dark by night.
      const uint8_t* top = &f[(static_cast<size_t>(2) * w + w / 2) * 3];
      if (SetupIsNight(setup)) {
        EXPECT_LT(top[0] + top[1] + top[2], 150);
      } else {
        EXPECT_GT(top[2], top[0]);
        EXPECT_GT(top[2], 200);
      }
      // Green ground below the horizon.
      const int greens =
          Count(f, w, 0, h / 2, w, h * 3 / 4, [](const uint8_t* p) { return p[1] > p[0] && p[1] > p[2]; });
      EXPECT_GT(greens, w * h / 16);
      // The hotbar's grey border at the bottom.
      const int sc = std::max(1, std::min(h, w) / 64);
      const int grey = Count(f, w, 0, h - 8 * sc, w, h, [](const uint8_t* p) {
        return std::abs(p[0] - p[1]) < 16 && std::abs(p[1] - p[2]) < 16 && p[0] > 90;
      });
      EXPECT_GT(grey, w) << h << "x" << w;
    }
  }
}

TEST(Render, HudCanBeTurnedOff) {
  WorldOptions o;
  o.render_hud = false;
  World a(o), b;
  a.Reset(Setup::kMilkCow, 171529, 0);
  b.Reset(Setup::kMilkCow, 171529, 0);
  EXPECT_NE(a.RenderFrame(), b.RenderFrame());
}

// The spawned target is visible in the first frame: pixels of its colour in
// its screen box, by day and by night, for every setup.
TEST(Render, TargetVisibleInTheFirstFrameDayAndNight) {
  std::vector<uint32_t> seeds = TrainingWorldSeeds(1, Setup::kMilkCow);
  for (uint32_t s : EvaluationWorldSeeds(5, 21)) seeds.push_back(s);
  for (auto [h, w] : {std::pair{64, 64}, std::pair{160, 256}}) {
    WorldOptions o;
    o.height = h;
    o.width = w;
    for (world::Setup setup : AllSetups()) {
      for (size_t i = 0; i < seeds.size(); ++i) {
        World world(o);
        world.Reset(setup, seeds[i], i);
        const auto f = world.RenderFrame();
        if (setup == Setup::kCollectLogs) {
          // The trunk's second log (eye height) is on screen and bark-coloured.
          const auto t = *world.target_tree();
          const auto px = world.ProjectPoint(t[0] + 0.5f, t[1] + 1.5f, t[2] + 0.5f);
          ASSERT_TRUE(px.has_value());
          ASSERT_GE((*px)[0], 0);
          ASSERT_LT((*px)[0], w);
          const int bark = Count(f, w, (*px)[0] - 2, (*px)[1] - 2, (*px)[0] + 3, (*px)[1] + 3, [](const uint8_t* p) {
            return p[0] > 45 && p[0] < 125 && p[0] > p[1] && p[1] > p[2] && p[0] - p[2] > 20;
          });
          EXPECT_GE(bark, 5) << "seed " << seeds[i];
          continue;
        }
        const int target = world.target_entity();
        const EntityState& e = world.entities()[target];
        const auto box = world.EntityScreenBox(target);
        ASSERT_TRUE(box.has_value()) << SetupName(setup) << " seed " << seeds[i];
        const bool night = SetupIsNight(setup);
        const int n =
            Count(f, w, (*box)[0], (*box)[1], (*box)[2], (*box)[3], Near(Lit(Signature(e.species), night), 8));
        EXPECT_GE(n, h == 64 ? 2 : 8) << SetupName(setup) << " seed " << seeds[i] << " " << h << "x" << w << " box "
                                      << (*box)[0] << "," << (*box)[1] << "-" << (*box)[2] << "," << (*box)[3];
        if (e.species == Species::kSpider && h > 64) {
          // Glowing red eyes, not darkened at night.
          const int eyes = Count(f, w, (*box)[0], (*box)[1], (*box)[2], (*box)[3], Near({255, 32, 32}, 8));
          EXPECT_GE(eyes, 1) << "seed " << seeds[i];
        }
      }
    }
  }
}

TEST(Render, SpeciesSignaturesAreDistinct) {
  for (int a = 0; a < kNumSpecies; ++a) {
    for (int b = a + 1; b < kNumSpecies; ++b) {
      if (a == static_cast<int>(Species::kSheep) && b == static_cast<int>(Species::kChicken)) continue;
      const Rgb x = Signature(static_cast<Species>(a)), y = Signature(static_cast<Species>(b));
      EXPECT_GT(std::abs(x.r - y.r) + std::abs(x.g - y.g) + std::abs(x.b - y.b), 50) << a << " vs " << b;
    }
  }
}

// Runs the demonstrator, recording frames, until an event happens.
struct DemoRun {
  World world;
  std::vector<std::vector<uint8_t>> frames;
  int event_step = -1;
};

void RunUntil(DemoRun* run, world::Setup task, const std::string& kind, const std::string& object, int extra_steps) {
  ScriptedAgent agent(AgentKind::kDemo, task, 3);
  run->frames.push_back(run->world.RenderFrame());
  while (!run->world.done()) {
    auto r = run->world.Step(agent.Act(run->world));
    ASSERT_TRUE(r.ok());
    run->frames.push_back(run->world.RenderFrame());
    for (const Event& e : r->events) {
      if (run->event_step < 0 && e.kind == kind && e.object == object) run->event_step = run->world.step();
    }
    if (run->event_step >= 0 && run->world.step() >= run->event_step + extra_steps) return;
  }
  FAIL() << "no " << kind << " " << object;
}

// White texels of the bucket's inside in the held-item sprite (64x64, no
// swing): sprite at x = 64 - 14, y = 64 - 8 - 13; inside rows 3-4, cols 2-9.
int BucketInsideWhite(const std::vector<uint8_t>& f) {
  return Count(f, 64, 50 + 2, 43 + 3, 50 + 10, 43 + 5,
               [](const uint8_t* p) { return p[0] >= 230 && p[1] >= 230 && p[2] >= 225; });
}

TEST(Render, BucketTurnsIntoMilkBucketInTheHand) {
  DemoRun run;
  run.world.Reset(world::Setup::kMilkCow, 171529, 0);
  EXPECT_EQ(BucketInsideWhite(run.world.RenderFrame()), 0);
  RunUntil(&run, world::Setup::kMilkCow, "use", "cow", 0);
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(run.world.Step(kNoopAction).ok());  // swing over
  EXPECT_EQ(run.world.agent().held(), Item::kMilkBucket);
  EXPECT_EQ(BucketInsideWhite(run.world.RenderFrame()), 8 + 6);
}

TEST(Render, HitFlashesRed) {
  DemoRun run;
  run.world.Reset(Setup::kKillSheep, 167223, 1);
  RunUntil(&run, Setup::kKillSheep, "hit", "sheep", 3);
  const int target = run.world.target_entity();
  // The flash lasts at least 3 frames after the hit.
  World probe = run.world;
  for (int k = 0; k < 3; ++k) {
    const auto& f = run.frames[run.event_step + k];
    const int red = Count(f, 64, 0, 0, 64, 54, Reddish);
    EXPECT_GE(red, 5) << "frame " << run.event_step + k;
  }
  EXPECT_EQ(Count(run.frames[run.event_step - 1], 64, 0, 0, 64, 54,
                  [&](const uint8_t* p) {
                    return Reddish(p) && p[1] > 60;  // pink-red of a flashing white sheep
                  }),
            0);
  (void)target;
}

TEST(Render, ShearedSheepLooksDifferent) {
  DemoRun run;
  run.world.Reset(Setup::kShearSheep, 171529, 0);
  RunUntil(&run, Setup::kShearSheep, "use", "sheep", 1);
  const Rgb skin{214, 182, 142};
  const int target = run.world.target_entity();
  const auto box = run.world.EntityScreenBox(target);
  ASSERT_TRUE(box.has_value());
  const auto& before = run.frames[run.event_step - 1];
  const auto& after = run.frames[run.event_step];
  EXPECT_EQ(Count(before, 64, 0, 0, 64, 56, Near(skin, 6)), 0);
  EXPECT_GE(Count(after, 64, (*box)[0], (*box)[1], (*box)[2], (*box)[3], Near(skin, 6)), 10);
}

TEST(Render, DeathAnimationAndDropStayVisible) {
  for (world::Setup task : {Setup::kKillCow, Setup::kHuntChicken, Setup::kKillSpider}) {
    DemoRun run;
    run.world.Reset(task, 171529, 0);
    const std::string species = task == Setup::kKillCow ? "cow" : (task == Setup::kHuntChicken ? "chicken" : "spider");
    RunUntil(&run, task, "kill", species, 0);
    // Step on (the demo watches) and check the next 4 frames.
    ScriptedAgent agent(AgentKind::kDemo, task, 3);
    for (int k = 0; k < 4; ++k) {
      const auto box = run.world.EntityScreenBox(run.world.target_entity());
      ASSERT_TRUE(box.has_value()) << SetupName(task) << " frame +" << k;
      const auto f = run.world.RenderFrame();
      EXPECT_GE(Count(f, 64, (*box)[0], (*box)[1], (*box)[2], (*box)[3], Reddish), 2)
          << SetupName(task) << " frame +" << k;
      EXPECT_FALSE(run.world.items().empty());
      ASSERT_TRUE(run.world.Step(agent.Act(run.world)).ok());
    }
  }
}

TEST(Render, LogBreakingShowsCracks) {
  DemoRun run;
  run.world.Reset(Setup::kCollectLogs, 171529, 0);
  RunUntil(&run, Setup::kCollectLogs, "dig", "log", 0);
  auto dark = [](const uint8_t* p) { return p[0] < 45 && p[1] < 45 && p[2] < 45; };
  const auto& before = run.frames[run.event_step - 1];
  EXPECT_EQ(Count(before, 64, 20, 16, 44, 48, dark), 0);
  // A few hits later the crack is larger.
  ScriptedAgent agent(AgentKind::kDemo, Setup::kCollectLogs, 3);
  int cracks = 0;
  for (int k = 0; k < 3 && run.world.dig_progress() > 0; ++k) {
    cracks = std::max(cracks, Count(run.world.RenderFrame(), 64, 20, 16, 44, 48, dark));
    ASSERT_TRUE(run.world.Step(agent.Act(run.world)).ok());
  }
  EXPECT_GE(cracks, 3);
}

// The exact pixels are part of the interface: the models in deploy/models/
// were trained on them. Random play through every setup at both frame sizes
// (HUD on and off) hashes to a pinned value; a renderer change that moves a
// single pixel fails here. Update the hash only for an intended visual change.
TEST(Render, FramesArePinned) {
  struct Case {
    int h, w;
    bool hud;
    int steps;
  };
  uint64_t hash = 1469598103934665603ULL;  // FNV-1a
  uint64_t rng = 12345;
  for (const Case& c : {Case{64, 64, true, 150}, Case{64, 64, false, 30}, Case{160, 256, true, 30}}) {
    WorldOptions o;
    o.height = c.h;
    o.width = c.w;
    o.render_hud = c.hud;
    World world(o);
    std::vector<uint8_t> frame(static_cast<size_t>(c.h) * c.w * 3);
    for (world::Setup setup : AllSetups()) {
      world.Reset(setup, TrainingWorldSeeds(1, setup)[0], 7);
      for (int i = 0; i < c.steps && !world.done(); ++i) {
        rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
        ASSERT_TRUE(world.Step(static_cast<uint16_t>((rng >> 33) % NumActions())).ok());
        world.Render(frame.data());
        for (uint8_t b : frame) hash = (hash ^ b) * 1099511628211ULL;
      }
    }
  }
  EXPECT_EQ(hash, 0xac839499b217933bULL) << std::hex << hash;
}

}  // namespace
}  // namespace lift::world
