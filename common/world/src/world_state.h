// Internal state of a World (not part of the public API).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "lift/world/world.h"

namespace lift::world {

inline constexpr int kSizeX = 96;
inline constexpr int kSizeZ = 96;
inline constexpr int kSizeY = 32;
inline constexpr int kSeaLevel = 5;  // water surface: water blocks fill y < kSeaLevel
inline constexpr int kMaxSegments = 6;
inline constexpr int kMaxPlants = 3;
inline constexpr int kMaxEntities = 16;
inline constexpr int kMaxItems = 48;
inline constexpr int kMaxParticles = 32;
inline constexpr float kPi = 3.14159265358979f;
inline constexpr float kDegToRad = kPi / 180.0f;

// Deterministic RNG (splitmix64): no std distributions, identical everywhere.
struct Rng {
  uint64_t state = 0;
  explicit Rng(uint64_t seed = 0) : state(seed) {}
  uint64_t Next() {
    state += 0x9e3779b97f4a7c15ULL;
    uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // [0, 1)
  float Uniform() { return static_cast<float>(Next() >> 40) * (1.0f / 16777216.0f); }
  float Range(float lo, float hi) { return lo + (hi - lo) * Uniform(); }
  int Int(int n) { return static_cast<int>(Next() % static_cast<uint64_t>(n)); }
  bool Chance(float p) { return Uniform() < p; }
};

inline uint32_t Hash3(int x, int y, int z, uint32_t seed) {
  uint32_t h = seed * 0x9E3779B1u;
  h ^= static_cast<uint32_t>(x) * 0x85EBCA77u;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<uint32_t>(y) * 0xC2B2AE3Du;
  h = (h << 11) | (h >> 21);
  h ^= static_cast<uint32_t>(z) * 0x27D4EB2Fu;
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  h *= 0x297A2D39u;
  h ^= h >> 15;
  return h;
}

// A vertical run [y0, y1) in one column (for the renderer): a segment of
// contiguous opaque blocks (solid or water; the block of each voxel is read
// from WorldState::blocks) or one plant (block = the plant).
struct Run {
  uint8_t y0;
  uint8_t y1;
  Block block;
};

struct Column {
  uint8_t top = 0;  // max y1 of all runs (0 when empty)
  uint8_t num_segments = 0;
  uint8_t num_plants = 0;
  Run segments[kMaxSegments];  // bottom to top
  Run plants[kMaxPlants];
};

// Per-entity AI state beside the public EntityState.
struct EntityAi {
  float vx = 0, vz = 0;        // knockback velocity
  float dir_x = 0, dir_z = 0;  // wander direction
  float speed = 0;
  int timer = 0;  // wander / idle time left
  int attack_cooldown = 0;
  bool walking = false;
};

struct Particle {
  float x = 0, y = 0, z = 0;
  float vy = 0;
  int age = 0;
  int life = 0;      // 0 = unused
  uint8_t kind = 0;  // 0 smoke, 1 block bits (log), 2 milk splash
};

// Generated terrain of one (world seed, biome), shared between worlds.
struct Terrain {
  std::vector<uint8_t> blocks;
  std::vector<uint8_t> biomes;
  std::vector<Column> columns;
  std::vector<uint8_t> tops;
  int max_top = 0;
};

struct WorldState {
  WorldOptions options;
  Setup setup = Setup::kMilkCow;
  uint32_t world_seed = 0;
  uint64_t episode_seed = 0;
  int step = 0;
  bool terminal = false;
  bool truncated = false;
  Rng rng;

  std::vector<uint8_t> blocks;  // (x * kSizeZ + z) * kSizeY + y
  std::vector<Column> columns;  // x * kSizeZ + z
  std::vector<uint8_t> biomes;  // x * kSizeZ + z
  int max_top = 0;              // max column top over the world

  std::vector<uint8_t> tops;  // Column::top per column (renderer fast path)
  // The pristine terrain this world was reset from (shared, immutable).
  std::shared_ptr<const Terrain> terrain;
  uint64_t terrain_key = ~0ULL;

  AgentState agent;
  std::vector<EntityState> entities;  // capacity kMaxEntities
  std::vector<EntityAi> ai;           // parallel to entities
  std::vector<ItemEntity> items;      // capacity kMaxItems
  std::array<Particle, kMaxParticles> particles{};
  Counters counters;
  int target_entity = -1;
  std::optional<std::array<int, 3>> target_tree;

  // Block being dug.
  int dig_x = 0, dig_y = 0, dig_z = 0;
  int dig_progress = 0;
  int dig_idle = 0;
  // Screen feedback.
  int use_flash = 0;  // > 0 for a few frames after an effective use

  uint8_t Get(int x, int y, int z) const {
    if (x < 0 || z < 0 || y < 0 || x >= kSizeX || z >= kSizeZ || y >= kSizeY) return 0;
    return blocks[(static_cast<size_t>(x) * kSizeZ + z) * kSizeY + y];
  }
  Block GetBlock(int x, int y, int z) const { return static_cast<Block>(Get(x, y, z)); }
  void SetRaw(int x, int y, int z, Block b) {
    blocks[(static_cast<size_t>(x) * kSizeZ + z) * kSizeY + y] = static_cast<uint8_t>(b);
  }
  bool SolidAt(int x, int y, int z) const { return IsSolid(GetBlock(x, y, z)); }
  const Column& ColumnAt(int x, int z) const { return columns[static_cast<size_t>(x) * kSizeZ + z]; }
};

// terrain.cc
void GenerateTerrain(WorldState& s, Biome biome, uint32_t seed);
void RebuildColumn(WorldState& s, int x, int z);
void RebuildAllColumns(WorldState& s);
// Places a tree with its trunk base at (x, y, z); returns false if it does not fit.
bool PlaceTree(WorldState& s, int x, int y, int z, int trunk_height, uint32_t shape_seed);
// First y above the top solid-or-water block of the column (the surface).
int SurfaceY(const WorldState& s, int x, int z);

// render.cc
void RenderWorld(const WorldState& s, uint8_t* rgb);
std::optional<std::array<int, 4>> ProjectEntity(const WorldState& s, int index);
std::optional<std::array<int, 2>> ProjectWorldPoint(const WorldState& s, float x, float y, float z);

// scene.cc
SceneDescription Describe(const WorldState& s);

// ray.cc: a ray from (ox, oy, oz) along the unit direction (dx, dy, dz).
struct Ray {
  float ox, oy, oz, dx, dy, dz;
};
struct BlockRayHit {
  bool hit = false;
  int x = 0, y = 0, z = 0;
  Block block = Block::kAir;
  float t = 0;
};
// The first non-air block after the origin's cell within distance max_t.
BlockRayHit CastBlockRay(const WorldState& s, const Ray& r, float max_t);
struct EntityRayHit {
  int entity = -1;  // index into s.entities, -1: none
  float t = 0;
};
// The nearest live entity box the ray enters before max_t.
EntityRayHit CastEntityRay(const WorldState& s, const Ray& r, float max_t);

// world.cc: ray from the eye along the view direction.
CrosshairHit CastCrosshair(const WorldState& s);
void EyeDirection(const AgentState& a, float* dx, float* dy, float* dz);

}  // namespace lift::world
