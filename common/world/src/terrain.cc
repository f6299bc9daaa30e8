// Terrain generation: value-noise height map, lakes, sand, trees and plants.
#include <algorithm>
#include <cmath>
#include <list>
#include <memory>
#include <mutex>
#include <utility>

#include "lift/common/check.h"
#include "world_state.h"

namespace lift::world {
namespace {

float Lattice(int x, int z, uint32_t seed) {
  return static_cast<float>(Hash3(x, 0, z, seed) >> 8) * (1.0f / 16777216.0f);
}

float Smooth(float t) { return t * t * (3.0f - 2.0f * t); }

// Value noise in [0, 1) with the given cell size.
float ValueNoise(float x, float z, float cell, uint32_t seed) {
  const float fx = x / cell, fz = z / cell;
  const int ix = static_cast<int>(std::floor(fx)), iz = static_cast<int>(std::floor(fz));
  const float tx = Smooth(fx - ix), tz = Smooth(fz - iz);
  const float a = Lattice(ix, iz, seed), b = Lattice(ix + 1, iz, seed);
  const float c = Lattice(ix, iz + 1, seed), d = Lattice(ix + 1, iz + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * tz;
}

float Fractal(float x, float z, uint32_t seed) {
  return 0.55f * ValueNoise(x, z, 20.0f, seed) + 0.3f * ValueNoise(x, z, 9.0f, seed + 1) +
         0.15f * ValueNoise(x, z, 4.0f, seed + 2);
}

size_t Idx(int x, int z) { return static_cast<size_t>(x) * kSizeZ + z; }

// The spawn area (agent at the world centre looking along +z) is flattened
// and kept free of water, trees and plants so the target is visible.
constexpr int kCenter = kSizeX / 2;

float SpawnWeight(int x, int z) {
  // 1 inside [c-8, c+8] x [c-4, c+12], falling to 0 over 5 blocks.
  const float dx = std::max({0.0f, static_cast<float>((kCenter - 8) - x), static_cast<float>(x - (kCenter + 8))});
  const float dz = std::max({0.0f, static_cast<float>((kCenter - 4) - z), static_cast<float>(z - (kCenter + 12))});
  const float d = std::sqrt(dx * dx + dz * dz);
  return std::clamp(1.0f - d / 5.0f, 0.0f, 1.0f);
}

bool InSpawnClearing(int x, int z) {
  return x >= kCenter - 7 && x <= kCenter + 7 && z >= kCenter - 3 && z <= kCenter + 11;
}

}  // namespace

int SurfaceY(const WorldState& s, int x, int z) {
  if (x < 0 || z < 0 || x >= kSizeX || z >= kSizeZ) return kSeaLevel;
  for (int y = kSizeY - 1; y >= 0; --y) {
    const Block b = s.GetBlock(x, y, z);
    if (IsSolid(b) || b == Block::kWater) return y + 1;
  }
  return 0;
}

void RebuildColumn(WorldState& s, int x, int z) {
  Column& c = s.columns[Idx(x, z)];
  c.num_segments = 0;
  c.num_plants = 0;
  c.top = 0;
  const uint8_t* col = &s.blocks[Idx(x, z) * kSizeY];
  int y = 0;
  while (y < kSizeY) {
    const Block b = static_cast<Block>(col[y]);
    if (b == Block::kAir) {
      ++y;
      continue;
    }
    int y1 = y + 1;
    if (IsPlant(b)) {
      while (y1 < kSizeY && col[y1] == col[y]) ++y1;
      if (c.num_plants < kMaxPlants) {
        c.plants[c.num_plants++] = Run{static_cast<uint8_t>(y), static_cast<uint8_t>(y1), b};
      }
    } else {
      while (y1 < kSizeY && col[y1] != 0 && !IsPlant(static_cast<Block>(col[y1]))) ++y1;
      if (c.num_segments == kMaxSegments) {
        // Too many segments: merge the two lowest (the gap becomes hidden).
        for (int i = 1; i < kMaxSegments; ++i) c.segments[i - 1] = c.segments[i];
        c.segments[0].y0 = 0;
        --c.num_segments;
      }
      c.segments[c.num_segments++] = Run{static_cast<uint8_t>(y), static_cast<uint8_t>(y1), b};
    }
    c.top = static_cast<uint8_t>(y1);
    y = y1;
  }
  s.tops[Idx(x, z)] = c.top;
  if (c.top > s.max_top) s.max_top = c.top;
}

void RebuildAllColumns(WorldState& s) {
  s.max_top = 0;
  s.columns.resize(static_cast<size_t>(kSizeX) * kSizeZ);
  s.tops.resize(static_cast<size_t>(kSizeX) * kSizeZ);
  for (int x = 0; x < kSizeX; ++x) {
    for (int z = 0; z < kSizeZ; ++z) RebuildColumn(s, x, z);
  }
}

bool PlaceTree(WorldState& s, int x, int y, int z, int trunk_height, uint32_t shape_seed) {
  if (x < 2 || z < 2 || x >= kSizeX - 2 || z >= kSizeZ - 2) return false;
  const int top = y + trunk_height;  // first voxel above the trunk
  if (top + 2 >= kSizeY) return false;
  // Leaves: two wide layers, one narrow, one cap.
  for (int ly = top - 2; ly <= top + 1; ++ly) {
    const int r = ly < top ? 2 : 1;
    for (int dx = -r; dx <= r; ++dx) {
      for (int dz = -r; dz <= r; ++dz) {
        const bool corner = std::abs(dx) == r && std::abs(dz) == r;
        if (ly == top + 1 && corner) continue;
        if (corner && (Hash3(x + dx, ly, z + dz, shape_seed) & 1u)) continue;
        if (s.GetBlock(x + dx, ly, z + dz) == Block::kAir || IsPlant(s.GetBlock(x + dx, ly, z + dz))) {
          s.SetRaw(x + dx, ly, z + dz, Block::kLeaves);
        }
      }
    }
  }
  for (int ty = y; ty < top; ++ty) s.SetRaw(x, ty, z, Block::kLog);
  if (y > 0 && s.GetBlock(x, y - 1, z) == Block::kGrassBlock) s.SetRaw(x, y - 1, z, Block::kDirt);
  return true;
}

namespace {

// Process-wide cache of generated terrain, shared by all worlds (training
// cycles through 40 start states; evaluation seeds miss and generate).
struct TerrainCache {
  std::mutex mu;
  std::list<std::pair<uint64_t, std::shared_ptr<const Terrain>>> lru;  // front = newest
};

TerrainCache& Cache() {
  static TerrainCache* cache = new TerrainCache();  // never destroyed: used from any thread
  return *cache;
}
constexpr size_t kTerrainCacheSize = 64;

void Generate(WorldState& s, Biome main_biome, uint32_t seed);

}  // namespace

void GenerateTerrain(WorldState& s, Biome main_biome, uint32_t seed) {
  const uint64_t key = (static_cast<uint64_t>(seed) << 8) | static_cast<uint64_t>(main_biome);
  std::shared_ptr<const Terrain> terrain;
  if (s.terrain && s.terrain_key == key) {
    terrain = s.terrain;
  } else {
    TerrainCache& cache = Cache();
    std::lock_guard<std::mutex> lock(cache.mu);
    for (auto it = cache.lru.begin(); it != cache.lru.end(); ++it) {
      if (it->first == key) {
        terrain = it->second;
        cache.lru.splice(cache.lru.begin(), cache.lru, it);
        break;
      }
    }
  }
  if (!terrain) {
    Generate(s, main_biome, seed);
    auto t = std::make_shared<Terrain>();
    t->blocks = s.blocks;
    t->biomes = s.biomes;
    t->columns = s.columns;
    t->tops = s.tops;
    t->max_top = s.max_top;
    terrain = t;
    TerrainCache& cache = Cache();
    std::lock_guard<std::mutex> lock(cache.mu);
    cache.lru.emplace_front(key, terrain);
    if (cache.lru.size() > kTerrainCacheSize) cache.lru.pop_back();
  } else {
    s.blocks = terrain->blocks;
    s.biomes = terrain->biomes;
    s.columns = terrain->columns;
    s.tops = terrain->tops;
    s.max_top = terrain->max_top;
  }
  s.terrain = terrain;
  s.terrain_key = key;
}

namespace {

void Generate(WorldState& s, Biome main_biome, uint32_t seed) {
  const size_t n = static_cast<size_t>(kSizeX) * kSizeZ;
  s.blocks.assign(n * kSizeY, 0);
  s.biomes.assign(n, static_cast<uint8_t>(main_biome));
  s.columns.assign(n, Column{});
  std::vector<int> height(n);
  const uint32_t hseed = seed * 7919u + 17u;
  // Height at the spawn point, kept above water.
  const int spawn_h = std::clamp(static_cast<int>(std::lround(3.5f + 7.0f * Fractal(kCenter, kCenter, hseed))),
                                 kSeaLevel + 2, kSeaLevel + 4);
  for (int x = 0; x < kSizeX; ++x) {
    for (int z = 0; z < kSizeZ; ++z) {
      const float f = Fractal(static_cast<float>(x), static_cast<float>(z), hseed);
      float h = 3.5f + 7.0f * f;  // about 4..10
      const float w = SpawnWeight(x, z);
      h = h * (1.0f - w) + spawn_h * w;
      height[Idx(x, z)] = std::clamp(static_cast<int>(std::lround(h)), 2, 14);
      // Sub-biome patches: plains inside sunflower plains or forest.
      const float b = ValueNoise(static_cast<float>(x), static_cast<float>(z), 16.0f, seed + 101);
      if (main_biome != Biome::kPlains && b > 0.72f && w == 0.0f)
        s.biomes[Idx(x, z)] = static_cast<uint8_t>(Biome::kPlains);
    }
  }
  // Columns.
  for (int x = 0; x < kSizeX; ++x) {
    for (int z = 0; z < kSizeZ; ++z) {
      const int h = height[Idx(x, z)];
      const bool near_water = h <= kSeaLevel;
      const int dirt_depth = 2 + static_cast<int>(Hash3(x, 1, z, seed) % 2);
      for (int y = 0; y < h; ++y) {
        Block b;
        if (y < h - dirt_depth) {
          b = Block::kStone;
        } else if (near_water) {
          b = Block::kSand;
        } else if (y == h - 1) {
          b = h >= 12 ? Block::kStone : Block::kGrassBlock;
        } else {
          b = Block::kDirt;
        }
        s.SetRaw(x, y, z, b);
      }
      for (int y = h; y < kSeaLevel; ++y) s.SetRaw(x, y, z, Block::kWater);
    }
  }
  // Trees.
  for (int x = 2; x < kSizeX - 2; ++x) {
    for (int z = 2; z < kSizeZ - 2; ++z) {
      const Biome biome = static_cast<Biome>(s.biomes[Idx(x, z)]);
      const uint32_t density = biome == Biome::kForest ? 100u : (biome == Biome::kPlains ? 6u : 4u);
      if (Hash3(x, 2, z, seed) % 1000u >= density) continue;
      if (InSpawnClearing(x, z) || (std::abs(x - kCenter) < 9 && z > kCenter - 6 && z < kCenter + 14)) {
        continue;
      }
      const int h = height[Idx(x, z)];
      if (h <= kSeaLevel || s.GetBlock(x, h - 1, z) != Block::kGrassBlock) continue;
      bool clear = true;
      for (int dx = -2; dx <= 2 && clear; ++dx) {
        for (int dz = -2; dz <= 2; ++dz) {
          if (s.GetBlock(x + dx, h, z + dz) == Block::kLog || s.GetBlock(x + dx, h + 1, z + dz) == Block::kLog) {
            clear = false;
            break;
          }
        }
      }
      if (!clear) continue;
      PlaceTree(s, x, h, z, 4 + static_cast<int>(Hash3(x, 3, z, seed) % 2), seed);
    }
  }
  // Plants on grass.
  for (int x = 0; x < kSizeX; ++x) {
    for (int z = 0; z < kSizeZ; ++z) {
      const int h = height[Idx(x, z)];
      if (h + 2 >= kSizeY) continue;
      if (s.GetBlock(x, h - 1, z) != Block::kGrassBlock || s.GetBlock(x, h, z) != Block::kAir) continue;
      if (InSpawnClearing(x, z)) continue;
      const Biome biome = static_cast<Biome>(s.biomes[Idx(x, z)]);
      const uint32_t r = Hash3(x, 4, z, seed) % 1000u;
      Block plant = Block::kAir;
      if (biome == Biome::kSunflowerPlains) {
        if (r < 40)
          plant = Block::kSunflower;
        else if (r < 80)
          plant = Block::kFlower;
        else if (r < 95)
          plant = Block::kWheat;
        else if (r < 230)
          plant = Block::kTallGrass;
      } else if (biome == Biome::kPlains) {
        if (r < 25)
          plant = Block::kFlower;
        else if (r < 40)
          plant = Block::kWheat;
        else if (r < 240)
          plant = Block::kTallGrass;
      } else {
        if (r < 20)
          plant = Block::kFlower;
        else if (r < 110)
          plant = Block::kTallGrass;
      }
      if (plant == Block::kAir) continue;
      s.SetRaw(x, h, z, plant);
      if (plant == Block::kSunflower) s.SetRaw(x, h + 1, z, Block::kSunflower);
    }
  }
  RebuildAllColumns(s);
}

}  // namespace

}  // namespace lift::world
