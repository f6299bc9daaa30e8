// The embedded world: a small Minecraft-like voxel world with first-person
// RGB frames, the paper's 8 setups, MineDojo-style counters and success
// checks, and a lidar-style scene description. See docs/world.md.
//
// Coordinates: x east, y up, z north; a block (x, y, z) fills the unit cube
// [x, x+1) x [y, y+1) x [z, z+1). Yaw 0 looks along +z, yaw grows clockwise
// seen from above (yaw 90 looks along +x). Agent-local frame: +z forward,
// +x right, +y up. Pitch > 0 looks up.
//
// Thread-safety: a World is a plain value owned by one thread; distinct
// worlds share nothing (run K of them on K threads freely).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/world/action.h"
#include "lift/world/items.h"
#include "lift/world/setup.h"

namespace lift::world {

struct WorldOptions {
  int height = 64;           // frame height in pixels, 16..256 (160 for MineCLIP)
  int width = 64;            // frame width in pixels, 16..256 (256 for MineCLIP)
  int max_steps = 200;       // time limit: Step() reports truncated at this step
  bool render_hud = true;    // hotbar, held-item sprite, health, crosshair
  float view_distance = 20;  // blocks (the paper's lidar range); fog towards it
  // InvalidArgument naming the field when a value is out of range.
  Status Validate() const;
};

// MineDojo-style per-episode statistics, all deltas since Reset.
struct Counters {
  std::array<int32_t, kNumItems> inventory{};      // net change of the count held
  std::array<int32_t, kNumSpecies> kill_entity{};  // kills per species
  std::array<int32_t, kNumItems> use_item{};       // effective uses per item
  std::array<int32_t, kNumBlocks> mine_block{};    // blocks broken per type

  int32_t Inventory(Item item) const { return inventory[static_cast<int>(item)]; }
  int32_t KillEntity(Species s) const { return kill_entity[static_cast<int>(s)]; }
  int32_t UseItem(Item item) const { return use_item[static_cast<int>(item)]; }
  int32_t MineBlock(Block b) const { return mine_block[static_cast<int>(b)]; }
  // By machine name, e.g. Get("inventory", "milk_bucket"), Get("kill_entity",
  // "cow"), Get("use_item", "bucket"), Get("mine_block", "log"). Throws
  // std::invalid_argument on an unknown group or name.
  int32_t Get(const std::string& group, const std::string& name) const;
  // All counters in the order of FlatNames(): inventory.<item> for every item
  // but none, kill_entity.<species>, use_item.<item> (every item but none),
  // mine_block.<block> (every block but air).
  std::vector<int32_t> Flatten() const;
  static const std::vector<std::string>& FlatNames();
  bool operator==(const Counters& o) const;
};

// The 8 success checks, from counters alone (MineDojo semantics):
// milk_cow: milk_bucket gained; shear_sheep: wool gained; hunt_chicken:
// raw_chicken gained; collect_logs: log gained; kill_X: kill_entity X >= 1.
bool TaskSuccess(Setup task, const Counters& counters);

// What the proposer sees (paper: lidar rays over yaw and pitch +-45 degrees,
// range 20). Names are display names (the prompt's words).
struct SceneDescription {
  std::vector<std::string> blocks_seen;     // most rays first, e.g. "grass block", "wood"
  std::vector<std::string> entities_faced;  // nearest first, unique species, e.g. "cow"
  std::vector<float> entity_distances;      // parallel to entities_faced, blocks
  std::string item_in_hand;                 // "" when the hand is empty
  bool night = false;
  // The three input lines of the paper's prompt:
  // "You see blocks of grass block, wood.\nYou face entities of cow.\nYou have
  // a bucket in your hand." ("nothing" for empty lists / an empty hand).
  std::string ToPrompt() const;
};

// Something that happened during a step; captions are made from these.
//   kind       subject          object       when
//   "use"      item             target       bucket->cow, shears->sheep, bucket->water
//   "hit"      held item/"hand" species      an attack damaged a living entity
//   "kill"     held item/"hand" species      an attack killed it
//   "dig"      held item/"hand" block        an attack damaged a block (crack grows)
//   "collect"  held item/"hand" block        the block broke (its item drops)
//   "pickup"   item             ""           the agent picked an item up
//   "hurt"     species          "agent"      a hostile hit the agent
//   "death"    "agent"          ""           the agent died (terminal)
struct Event {
  int step = 0;  // the step that produced it (1 = the first Step after Reset)
  std::string kind;
  std::string subject;
  std::string object;
  bool operator==(const Event& o) const {
    return step == o.step && kind == o.kind && subject == o.subject && object == o.object;
  }
};

struct StepResult {
  bool terminal = false;   // the agent died
  bool truncated = false;  // step() reached max_steps
  std::vector<Event> events;
};

struct InventorySlot {
  Item item = Item::kNone;
  int count = 0;
};
inline constexpr int kHotbarSlots = 9;

struct AgentState {
  float x = 0, y = 0, z = 0;  // feet position
  float yaw_deg = 0;          // [0, 360)
  float pitch_deg = 0;        // [-kMaxPitchDeg, kMaxPitchDeg]
  float vy = 0;               // vertical velocity (jumps)
  bool on_ground = true;
  int health = 20;        // 0..20; 0 = dead
  int selected_slot = 0;  // the held item is hotbar[selected_slot]
  std::array<InventorySlot, kHotbarSlots> hotbar{};
  int swing_timer = 0;  // > 0 while the hand swings (attack / use)
  int hurt_timer = 0;   // > 0 while the screen flashes red
  Item held() const { return hotbar[selected_slot].item; }
};
inline constexpr float kEyeHeight = 1.62f;
inline constexpr float kEntityReach = 3.0f;  // attack / use range for entities
inline constexpr float kBlockReach = 4.5f;   // attack / use range for blocks

struct EntityState {
  Species species = Species::kCow;
  float x = 0, y = 0, z = 0;  // feet centre
  float yaw_deg = 0;          // facing
  int health = 0;
  bool alive = true;        // false from the killing blow on
  bool sheared = false;     // sheep only
  int hurt_timer = 0;       // > 0: red flash, invulnerable
  int death_timer = 0;      // counts up from the killing blow; removed at kDeathFrames
  int flee_timer = 0;       // > 0: passive mob runs from the agent
  float half_width = 0.5f;  // bounding box half size in x and z
  float box_height = 1.0f;
  bool removed() const;  // dead and the death animation is over
};
inline constexpr int kDeathFrames = 10;

struct ItemEntity {
  Item item = Item::kNone;
  int count = 0;
  float x = 0, y = 0, z = 0;
  int age = 0;  // steps since dropped; picked up only when age >= kPickupDelay
};
inline constexpr int kPickupDelay = 6;

// What the crosshair ray hits within reach.
struct CrosshairHit {
  enum class Kind { kNothing, kEntity, kBlock } kind = Kind::kNothing;
  int entity = -1;             // index into entities() when kEntity
  int bx = 0, by = 0, bz = 0;  // block coordinates when kBlock
  Block block = Block::kAir;
  float distance = 0;
};

struct WorldState;  // internal

class World {
 public:
  // Throws std::invalid_argument when options.Validate() fails. The world
  // starts Reset(kMilkCow, TrainingWorldSeeds(1, kMilkCow)[0], 0).
  explicit World(const WorldOptions& options = {});
  ~World();
  World(const World& other);
  World& operator=(const World& other);
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;

  // world_seed -> terrain (biome from the setup); episode_seed -> entity
  // placement and all randomness of the episode. Deterministic.
  void Reset(Setup setup, uint32_t world_seed, uint64_t episode_seed);
  // InvalidArgument on flat_action >= NumActions() (world unchanged);
  // Closed when the episode is over (terminal or truncated; call Reset).
  // Allocates nothing unless it reports events.
  Result<StepResult> Step(uint16_t flat_action);
  // Writes height()*width()*3 bytes, RGB, row-major (top row first). No
  // allocation.
  void Render(uint8_t* rgb) const;
  std::vector<uint8_t> RenderFrame() const;  // convenience: allocates
  SceneDescription DescribeScene() const;
  const Counters& counters() const;
  bool Success(Setup task) const;  // TaskSuccess(task, counters())
  bool done() const;               // terminal or truncated

  int step() const;
  Setup setup() const;
  uint32_t world_seed() const;
  uint64_t episode_seed() const;
  int height() const;
  int width() const;
  const WorldOptions& options() const;

  // Spawns an extra living entity standing on the ground at (x, z), facing
  // yaw_deg (custom scenes, tools, tests). Returns its index, or -1 when the
  // entity table is full (16) or (x, z) is outside the world.
  int AddEntity(Species species, float x, float z, float yaw_deg);

  // Read access for scripted agents and tests.
  const AgentState& agent() const;
  const std::vector<EntityState>& entities() const;  // alive, dying and removed
  const std::vector<ItemEntity>& items() const;      // dropped items on the ground
  Block BlockAt(int x, int y, int z) const;          // kAir outside the world
  int SurfaceHeight(int x, int z) const;             // y of the first air above the top solid block
  static int SizeX();
  static int SizeY();
  static int SizeZ();
  bool IsNight() const;
  Biome BiomeAt(int x, int z) const;
  // Index of the entity spawned as this setup's target (-1 for collect_logs).
  int target_entity() const;
  // Block (x, y, z) of the target tree's lowest log (collect_logs), else nullopt.
  std::optional<std::array<int, 3>> target_tree() const;
  CrosshairHit Crosshair() const;
  // Screen rectangle {x0, y0, x1, y1} (pixels, exclusive end, clipped to the
  // frame) where entity `index` is drawn before occlusion; nullopt when it is
  // removed, behind the camera, beyond the view distance or off screen.
  std::optional<std::array<int, 4>> EntityScreenBox(int index) const;
  // Pixel {column, row} where the world point (x, y, z) projects (may lie
  // outside the frame); nullopt behind the camera.
  std::optional<std::array<int, 2>> ProjectPoint(float x, float y, float z) const;
  // Eye position.
  std::array<float, 3> Eye() const;
  // Breaking progress of the block being dug, 0 when none.
  int dig_progress() const;
  static int DigHitsNeeded(Block block);  // 0 = unbreakable by hand

 private:
  std::unique_ptr<WorldState> state_;
};

}  // namespace lift::world
