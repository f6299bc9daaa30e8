// Lidar-style scene description (the proposer's input).
//
// A fixed fan of rays from the eye, yaw and pitch offsets in
// [-45, +45] degrees around the view direction every kLidarStepDeg, range 20
// (the paper's MineDojo lidar). Each ray stops at the first non-air block or
// entity; a small entity between rays is missed, as in the paper.
#include <algorithm>
#include <array>
#include <cmath>

#include "world_state.h"

namespace lift::world {
namespace {

constexpr float kLidarRange = 20.0f;
constexpr float kLidarHalfAngleDeg = 45.0f;
constexpr float kLidarStepDeg = 2.5f;

struct RayHit {
  int entity = -1;
  Block block = Block::kAir;
  float t = 0;
};

// What one lidar ray sees: the nearer of the first block and the first entity.
RayHit CastRay(const WorldState& s, const Ray& ray) {
  RayHit hit;
  const BlockRayHit block = CastBlockRay(s, ray, kLidarRange);
  const EntityRayHit entity = CastEntityRay(s, ray, block.hit ? block.t : kLidarRange);
  if (entity.entity >= 0) {
    hit.entity = entity.entity;
    hit.t = entity.t;
  } else if (block.hit) {
    hit.block = block.block;
    hit.t = block.t;
  }
  return hit;
}

std::string WithArticle(const std::string& item) {
  if (item.empty()) return "nothing";
  if (item == "shears") return item;
  const char c = item[0];
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return (vowel ? "an " : "a ") + item;
}

std::string Join(const std::vector<std::string>& v) {
  if (v.empty()) return "nothing";
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

SceneDescription Describe(const WorldState& s) {
  SceneDescription d;
  const AgentState& a = s.agent;
  const float ox = a.x, oy = a.y + kEyeHeight, oz = a.z;
  std::array<int, kNumBlocks> block_rays{};
  std::array<float, kNumSpecies> species_dist;
  species_dist.fill(1e9f);
  const int n = static_cast<int>(std::lround(2 * kLidarHalfAngleDeg / kLidarStepDeg));
  for (int i = 0; i <= n; ++i) {
    const float yaw = (a.yaw_deg - kLidarHalfAngleDeg + i * kLidarStepDeg) * kDegToRad;
    for (int j = 0; j <= n; ++j) {
      const float pitch = std::clamp(a.pitch_deg - kLidarHalfAngleDeg + j * kLidarStepDeg, -89.0f, 89.0f) * kDegToRad;
      const float dx = std::sin(yaw) * std::cos(pitch), dy = std::sin(pitch), dz = std::cos(yaw) * std::cos(pitch);
      const RayHit h = CastRay(s, {ox, oy, oz, dx, dy, dz});
      if (h.entity >= 0) {
        const int sp = static_cast<int>(s.entities[h.entity].species);
        species_dist[sp] = std::min(species_dist[sp], h.t);
      } else if (h.block != Block::kAir) {
        ++block_rays[static_cast<int>(h.block)];
      }
    }
  }
  std::vector<int> blocks;
  for (int b = 1; b < kNumBlocks; ++b) {
    if (block_rays[b] > 0) blocks.push_back(b);
  }
  std::stable_sort(blocks.begin(), blocks.end(), [&](int x, int y) { return block_rays[x] > block_rays[y]; });
  for (int b : blocks) d.blocks_seen.push_back(BlockDisplayName(static_cast<Block>(b)));
  std::vector<int> species;
  for (int sp = 0; sp < kNumSpecies; ++sp) {
    if (species_dist[sp] < 1e8f) species.push_back(sp);
  }
  std::stable_sort(species.begin(), species.end(), [&](int x, int y) { return species_dist[x] < species_dist[y]; });
  for (int sp : species) {
    d.entities_faced.push_back(SpeciesName(static_cast<Species>(sp)));
    d.entity_distances.push_back(species_dist[sp]);
  }
  const Item held = a.held();
  d.item_in_hand = held == Item::kNone ? "" : ItemDisplayName(held);
  d.night = SetupIsNight(s.setup);
  return d;
}

std::string SceneDescription::ToPrompt() const {
  return "You see blocks of " + Join(blocks_seen) + ".\nYou face entities of " + Join(entities_faced) + ".\nYou have " +
         WithArticle(item_in_hand) + " in your hand.";
}

}  // namespace lift::world
