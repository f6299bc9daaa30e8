// World simulation: determinism, errors, setups, counters, scene description.
#include "lift/world/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lift/world/scripted_agent.h"

namespace lift::world {
namespace {

bool Contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

std::string TargetName(world::Setup s) {
  switch (s) {
    case Setup::kMilkCow:
    case Setup::kKillCow: return "cow";
    case Setup::kShearSheep:
    case Setup::kKillSheep: return "sheep";
    case Setup::kHuntChicken: return "chicken";
    case Setup::kKillSpider: return "spider";
    case Setup::kKillZombie: return "zombie";
    case Setup::kCollectLogs: return "";
  }
  return "";
}

TEST(World, SameSeedsAndActionsGiveIdenticalFramesCountersAndEvents) {
  for (world::Setup setup : {Setup::kKillCow, Setup::kKillZombie, Setup::kCollectLogs}) {
    World a, b;
    a.Reset(setup, 177048, 5);
    b.Reset(setup, 177048, 5);
    ScriptedAgent pa(AgentKind::kDemo, setup, 9), pb(AgentKind::kDemo, setup, 9);
    EXPECT_EQ(a.RenderFrame(), b.RenderFrame());
    for (int i = 0; i < 120 && !a.done(); ++i) {
      const uint16_t act = pa.Act(a);
      ASSERT_EQ(act, pb.Act(b));
      auto ra = a.Step(act);
      auto rb = b.Step(act);
      ASSERT_TRUE(ra.ok() && rb.ok());
      ASSERT_EQ(ra->events, rb->events);
      ASSERT_EQ(a.RenderFrame(), b.RenderFrame()) << "step " << i;
    }
    EXPECT_EQ(a.counters(), b.counters());
    EXPECT_TRUE(a.Success(setup)) << SetupName(setup);
  }
}

TEST(World, ResetReproducesAndEpisodeSeedMovesEntitiesOnly) {
  World w;
  w.Reset(Setup::kMilkCow, 167223, 1);
  const auto frame1 = w.RenderFrame();
  const float x1 = w.entities()[w.target_entity()].x;
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(w.Step(EncodeAction({1, 0, 1, 0, 1})).ok());
  w.Reset(Setup::kMilkCow, 167223, 1);
  EXPECT_EQ(w.RenderFrame(), frame1);
  EXPECT_EQ(w.step(), 0);
  EXPECT_EQ(w.counters(), Counters{});
  // Another episode seed: same terrain, other placement.
  World v;
  v.Reset(Setup::kMilkCow, 167223, 2);
  EXPECT_NE(v.entities()[v.target_entity()].x, x1);
  for (int x = 0; x < World::SizeX(); x += 7) {
    for (int z = 0; z < World::SizeZ(); z += 7) EXPECT_EQ(v.SurfaceHeight(x, z), w.SurfaceHeight(x, z));
  }
  // Another world seed: other terrain.
  World u;
  u.Reset(Setup::kMilkCow, 159010, 1);
  int differ = 0;
  for (int x = 0; x < World::SizeX(); x += 3) {
    for (int z = 0; z < World::SizeZ(); z += 3) differ += u.SurfaceHeight(x, z) != w.SurfaceHeight(x, z);
  }
  EXPECT_GT(differ, 50);
}

// The entities the scene of a start state names (what a task is proposed
// from) are there in every episode of that start state.
TEST(World, TheSecondCandidatesSpeciesIsAPropertyOfTheStartState) {
  for (world::Setup setup : AllSetups()) {
    for (uint32_t world_seed : TrainingWorldSeeds(1, setup)) {
      World w;
      w.Reset(setup, world_seed, 0);
      ASSERT_GE(w.entities().size(), setup == Setup::kCollectLogs ? 1u : 2u);
      const size_t second = setup == Setup::kCollectLogs ? 0 : 1;
      const Species first_episode = w.entities()[second].species;
      for (uint64_t episode_seed = 1; episode_seed < 12; ++episode_seed) {
        w.Reset(setup, world_seed, episode_seed);
        ASSERT_GT(w.entities().size(), second);
        EXPECT_EQ(w.entities()[second].species, first_episode)
            << SetupName(setup) << " world seed " << world_seed << " episode seed " << episode_seed;
      }
    }
  }
}

TEST(World, CopyIsIndependent) {
  World a;
  a.Reset(Setup::kShearSheep, 148055, 3);
  World b = a;
  ASSERT_TRUE(a.Step(EncodeAction({1, 0, 0, 0, 0})).ok());
  EXPECT_EQ(b.step(), 0);
  EXPECT_EQ(a.step(), 1);
  World c = std::move(b);
  EXPECT_EQ(c.step(), 0);
}

TEST(World, BadActionIsAnErrorAndChangesNothing) {
  World w;
  w.Reset(Setup::kKillSheep, 171529, 0);
  ASSERT_TRUE(w.Step(EncodeAction({1, 0, 0, 0, 0})).ok());
  const auto before = w.RenderFrame();
  const AgentState agent = w.agent();
  Result<StepResult> r = w.Step(static_cast<uint16_t>(NumActions()));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsInvalidArgument());
  EXPECT_EQ(w.step(), 1);
  EXPECT_EQ(w.RenderFrame(), before);
  EXPECT_EQ(w.agent().x, agent.x);
  EXPECT_FALSE(w.Step(60000).ok());
}

TEST(World, TimeLimitTruncatesThenStepIsClosed) {
  WorldOptions o;
  o.max_steps = 5;
  World w(o);
  w.Reset(Setup::kMilkCow, 171529, 0);
  for (int i = 0; i < 4; ++i) {
    auto r = w.Step(kNoopAction);
    ASSERT_TRUE(r.ok());
    EXPECT_FALSE(r->truncated);
  }
  auto r = w.Step(kNoopAction);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->truncated);
  EXPECT_FALSE(r->terminal);
  EXPECT_TRUE(w.done());
  auto after = w.Step(kNoopAction);
  ASSERT_FALSE(after.ok());
  EXPECT_TRUE(after.status().IsClosed());
}

TEST(World, OptionsAreValidated) {
  WorldOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.height = 8;
  EXPECT_THROW(World{o}, std::invalid_argument);
  o.height = 64;
  o.width = 300;
  EXPECT_FALSE(o.Validate().ok());
  o.width = 64;
  o.max_steps = 0;
  EXPECT_FALSE(o.Validate().ok());
  EXPECT_THROW(World{o}, std::invalid_argument);
}

TEST(World, SetupsPlaceTheTargetInFrontWithThePapersItem) {
  for (world::Setup setup : AllSetups()) {
    for (uint32_t seed : TrainingWorldSeeds(1, setup)) {
      for (uint64_t ep : {0u, 1u, 2u}) {
        World w;
        w.Reset(setup, seed, ep);
        const AgentState& ag = w.agent();
        EXPECT_EQ(w.IsNight(), SetupIsNight(setup));
        EXPECT_EQ(ag.yaw_deg, 0.0f);
        const Item held = ag.held();
        switch (setup) {
          case Setup::kMilkCow: EXPECT_EQ(held, Item::kBucket); break;
          case Setup::kShearSheep: EXPECT_EQ(held, Item::kShears); break;
          case Setup::kCollectLogs: EXPECT_EQ(held, Item::kNone); break;
          default: EXPECT_EQ(held, Item::kDiamondSword); break;
        }
        float rx, rz;
        if (setup == Setup::kCollectLogs) {
          ASSERT_TRUE(w.target_tree().has_value());
          const auto t = *w.target_tree();
          EXPECT_EQ(w.BlockAt(t[0], t[1], t[2]), Block::kLog);
          rx = t[0] + 0.5f - ag.x;
          rz = t[2] + 0.5f - ag.z;
          EXPECT_EQ(w.BiomeAt(static_cast<int>(ag.x), static_cast<int>(ag.z)), Biome::kForest);
        } else {
          ASSERT_GE(w.target_entity(), 0);
          const EntityState& e = w.entities()[w.target_entity()];
          EXPECT_EQ(SpeciesName(e.species), TargetName(setup));
          rx = e.x - ag.x;  // yaw 0: agent frame == world frame
          rz = e.z - ag.z;
        }
        EXPECT_GE(rx, -4.0f);
        EXPECT_LE(rx, 4.0f);
        EXPECT_GE(rz, 5.0f - 1e-4f);
        EXPECT_LE(rz, 8.0f);
      }
    }
  }
}

TEST(World, SceneDescriptionNamesTheTargetAndTheItem) {
  std::vector<uint32_t> seeds = TrainingWorldSeeds(1, Setup::kMilkCow);
  for (uint32_t s : EvaluationWorldSeeds(5, 11)) seeds.push_back(s);
  for (world::Setup setup : AllSetups()) {
    for (size_t i = 0; i < seeds.size(); ++i) {
      World w;
      w.Reset(setup, seeds[i], i);
      const SceneDescription d = w.DescribeScene();
      EXPECT_EQ(d.night, SetupIsNight(setup));
      ASSERT_EQ(d.entities_faced.size(), d.entity_distances.size());
      if (setup == Setup::kCollectLogs) {
        EXPECT_TRUE(Contains(d.blocks_seen, "wood")) << d.ToPrompt();
        EXPECT_EQ(d.item_in_hand, "");
      } else {
        EXPECT_TRUE(Contains(d.entities_faced, TargetName(setup)))
            << SetupName(setup) << " seed " << seeds[i] << ": " << d.ToPrompt();
      }
      EXPECT_TRUE(Contains(d.blocks_seen, "grass block")) << d.ToPrompt();
      if (setup == Setup::kMilkCow) {
        EXPECT_EQ(d.item_in_hand, "bucket");
      }
      if (setup == Setup::kShearSheep) {
        EXPECT_EQ(d.item_in_hand, "shears");
      }
      if (setup == Setup::kKillZombie) {
        EXPECT_EQ(d.item_in_hand, "diamond sword");
      }
    }
  }
}

TEST(World, ScenePromptFormat) {
  SceneDescription d;
  d.blocks_seen = {"grass block", "wood"};
  d.entities_faced = {"cow"};
  d.item_in_hand = "bucket";
  EXPECT_EQ(d.ToPrompt(),
            "You see blocks of grass block, wood.\nYou face entities of cow.\nYou have a bucket in your hand.");
  d.entities_faced.clear();
  d.item_in_hand = "";
  EXPECT_EQ(d.ToPrompt(),
            "You see blocks of grass block, wood.\nYou face entities of nothing.\nYou have nothing in your hand.");
  d.item_in_hand = "shears";
  EXPECT_NE(d.ToPrompt().find("You have shears in your hand."), std::string::npos);
}

TEST(Counters, FlatNamesMatchFlattenAndSuccessChecks) {
  Counters c;
  EXPECT_EQ(c.Flatten().size(), Counters::FlatNames().size());
  EXPECT_EQ(Counters::FlatNames()[0], "inventory.bucket");
  for (world::Setup s : AllSetups()) EXPECT_FALSE(TaskSuccess(s, c));
  c.inventory[static_cast<int>(Item::kMilkBucket)] = 1;
  EXPECT_TRUE(TaskSuccess(Setup::kMilkCow, c));
  EXPECT_FALSE(TaskSuccess(Setup::kShearSheep, c));
  c.kill_entity[static_cast<int>(Species::kZombie)] = 1;
  EXPECT_TRUE(TaskSuccess(Setup::kKillZombie, c));
  EXPECT_FALSE(TaskSuccess(Setup::kKillSpider, c));
  EXPECT_EQ(c.Get("kill_entity", "zombie"), 1);
  EXPECT_EQ(c.Get("inventory", "milk_bucket"), 1);
  EXPECT_THROW(c.Get("kills", "zombie"), std::invalid_argument);
  EXPECT_THROW(c.Get("inventory", "gold"), std::invalid_argument);
}

// Drives the demonstrator until an event of `kind` on `object` happens.
std::vector<Event> RunUntil(World& w, world::Setup task, const std::string& kind, const std::string& object) {
  ScriptedAgent agent(AgentKind::kDemo, task, 1);
  std::vector<Event> all;
  while (!w.done()) {
    auto r = w.Step(agent.Act(w));
    EXPECT_TRUE(r.ok());
    all.insert(all.end(), r->events.begin(), r->events.end());
    for (const Event& e : r->events) {
      if (e.kind == kind && e.object == object) return all;
    }
  }
  ADD_FAILURE() << "no event " << kind << " " << object;
  return all;
}

TEST(Interactions, BucketOnCowGivesMilkBucket) {
  World w;
  w.Reset(Setup::kMilkCow, 171529, 0);
  RunUntil(w, Setup::kMilkCow, "use", "cow");
  EXPECT_EQ(w.agent().held(), Item::kMilkBucket);
  EXPECT_EQ(w.counters().UseItem(Item::kBucket), 1);
  EXPECT_EQ(w.counters().Inventory(Item::kBucket), -1);
  EXPECT_EQ(w.counters().Inventory(Item::kMilkBucket), 1);
  EXPECT_TRUE(w.entities()[w.target_entity()].alive);  // the cow stays
  EXPECT_TRUE(w.Success(Setup::kMilkCow));
}

TEST(Interactions, ShearsLeaveTheSheepShearedAndWoolIsPickedUp) {
  World w;
  w.Reset(Setup::kShearSheep, 171529, 0);
  RunUntil(w, Setup::kShearSheep, "use", "sheep");
  EXPECT_TRUE(w.entities()[w.target_entity()].sheared);
  EXPECT_FALSE(w.Success(Setup::kShearSheep));  // wool still on the ground
  RunUntil(w, Setup::kShearSheep, "pickup", "");
  EXPECT_GT(w.counters().Inventory(Item::kWool), 0);
  EXPECT_TRUE(w.Success(Setup::kShearSheep));
}

TEST(Interactions, SwordKillsACowInTwoHitsAndItDropsBeef) {
  World w;
  w.Reset(Setup::kKillCow, 171529, 0);
  const auto events = RunUntil(w, Setup::kKillCow, "kill", "cow");
  int hits = 0;
  for (const Event& e : events) hits += e.kind == "hit" && e.object == "cow";
  EXPECT_EQ(hits, 1);
  const EntityState& cow = w.entities()[w.target_entity()];
  EXPECT_FALSE(cow.alive);
  EXPECT_FALSE(cow.removed());  // death animation running
  bool beef = false;
  for (const ItemEntity& it : w.items()) beef |= it.item == Item::kBeef;
  EXPECT_TRUE(beef);
  EXPECT_EQ(w.counters().KillEntity(Species::kCow), 1);
  for (int i = 0; i < kDeathFrames; ++i) ASSERT_TRUE(w.Step(kNoopAction).ok());
  EXPECT_TRUE(w.entities()[w.target_entity()].removed());
}

TEST(Interactions, AttackingALogBreaksItAfterSeveralHits) {
  World w;
  w.Reset(Setup::kCollectLogs, 171529, 0);
  const auto events = RunUntil(w, Setup::kCollectLogs, "collect", "log");
  int digs = 0;
  for (const Event& e : events) digs += e.kind == "dig" && e.object == "log";
  EXPECT_EQ(digs, World::DigHitsNeeded(Block::kLog) - 1);
  EXPECT_EQ(w.counters().MineBlock(Block::kLog), 1);
  RunUntil(w, Setup::kCollectLogs, "pickup", "");
  EXPECT_EQ(w.counters().Inventory(Item::kLog), 1);
}

TEST(Interactions, HostilesAttackAtNight) {
  World w;
  w.Reset(Setup::kKillZombie, 171529, 0);
  bool hurt = false;
  for (int i = 0; i < 150 && !w.done() && !hurt; ++i) {
    auto r = w.Step(kNoopAction);
    ASSERT_TRUE(r.ok());
    for (const Event& e : r->events) hurt |= e.kind == "hurt";
  }
  EXPECT_TRUE(hurt);
  EXPECT_LT(w.agent().health, 20);
}

TEST(Interactions, CrosshairAndScreenBox) {
  World w;
  w.Reset(Setup::kKillSheep, 171529, 0);
  const auto box = w.EntityScreenBox(w.target_entity());
  ASSERT_TRUE(box.has_value());
  EXPECT_LT((*box)[0], (*box)[2]);
  EXPECT_LT((*box)[1], (*box)[3]);
  EXPECT_FALSE(w.EntityScreenBox(-1).has_value());
  EXPECT_FALSE(w.EntityScreenBox(1000).has_value());
  // Looking straight down at spawn the crosshair hits the ground block.
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(w.Step(EncodeAction({0, 0, 0, 2, 0})).ok());
  const CrosshairHit hit = w.Crosshair();
  EXPECT_EQ(hit.kind, CrosshairHit::Kind::kBlock);
}

}  // namespace
}  // namespace lift::world
