// World: reset, simulation step, interactions, crosshair ray.
#include "lift/world/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lift/common/check.h"
#include "world_state.h"

namespace lift::world {
namespace {

struct SpeciesInfo {
  int health;
  float half_width;
  float height;
  float walk_speed;
  float run_speed;  // flee (passive) or chase (hostile)
  int damage;       // hostile attack damage
  float range;      // hostile attack range
};

const SpeciesInfo& Info(Species s) {
  static const SpeciesInfo kInfo[kNumSpecies] = {
      {10, 0.45f, 1.4f, 0.045f, 0.16f, 0, 0},    // cow
      {8, 0.45f, 1.3f, 0.045f, 0.16f, 0, 0},     // sheep
      {4, 0.22f, 0.7f, 0.04f, 0.17f, 0, 0},      // chicken
      {10, 0.45f, 0.9f, 0.045f, 0.16f, 0, 0},    // pig
      {15, 0.65f, 1.6f, 0.05f, 0.2f, 0, 0},      // horse
      {16, 0.7f, 0.9f, 0.05f, 0.12f, 2, 1.7f},   // spider
      {20, 0.3f, 1.95f, 0.04f, 0.09f, 3, 1.4f},  // zombie
  };
  return kInfo[static_cast<int>(s)];
}

constexpr float kAgentHalfWidth = 0.3f;
constexpr float kAgentHeight = 1.8f;
constexpr float kWalkSpeed = 0.22f;
constexpr int kHurtFrames = 5;
constexpr int kCenterBlock = kSizeX / 2;

float WrapDeg(float d) {
  d = std::fmod(d, 360.0f);
  if (d < 0) d += 360.0f;
  return d;
}

Item SetupItem(Setup setup) {
  switch (setup) {
    case Setup::kMilkCow: return Item::kBucket;
    case Setup::kShearSheep: return Item::kShears;
    case Setup::kCollectLogs: return Item::kNone;
    default: return Item::kDiamondSword;
  }
}

Species SetupTarget(Setup setup) {
  switch (setup) {
    case Setup::kMilkCow:
    case Setup::kKillCow: return Species::kCow;
    case Setup::kShearSheep:
    case Setup::kKillSheep: return Species::kSheep;
    case Setup::kHuntChicken: return Species::kChicken;
    case Setup::kKillSpider: return Species::kSpider;
    case Setup::kKillZombie: return Species::kZombie;
    case Setup::kCollectLogs: return Species::kCow;  // unused
  }
  return Species::kCow;
}

// Highest standable y (top of a solid or water block) at or below from_y + 1.
// Sets *water when that block is water.
int StandY(const WorldState& s, int x, int z, float from_y, bool* water) {
  int y = std::min(kSizeY - 1, static_cast<int>(std::floor(from_y)) + 1);
  for (; y >= 0; --y) {
    const Block b = s.GetBlock(x, y, z);
    if (IsSolid(b) || b == Block::kWater) {
      if (water != nullptr) *water = b == Block::kWater;
      return y + 1;
    }
  }
  if (water != nullptr) *water = false;
  return 0;
}

bool AgentBoxFree(const WorldState& s, float x, float y, float z) {
  const float hw = kAgentHalfWidth;
  if (x - hw < 0.5f || z - hw < 0.5f || x + hw > kSizeX - 0.5f || z + hw > kSizeZ - 0.5f) return false;
  const int x0 = static_cast<int>(std::floor(x - hw)), x1 = static_cast<int>(std::floor(x + hw));
  const int z0 = static_cast<int>(std::floor(z - hw)), z1 = static_cast<int>(std::floor(z + hw));
  const int y0 = static_cast<int>(std::floor(y)), y1 = static_cast<int>(std::floor(y + kAgentHeight - 0.001f));
  if (y0 < 0) return false;
  for (int bx = x0; bx <= x1; ++bx) {
    for (int bz = z0; bz <= z1; ++bz) {
      for (int by = y0; by <= y1; ++by) {
        if (s.SolidAt(bx, by, bz)) return false;
      }
    }
  }
  return true;
}

bool OverlapsEntity(const WorldState& s, float x, float y, float z) {
  for (const EntityState& e : s.entities) {
    if (!e.alive) continue;
    const float r = e.half_width + kAgentHalfWidth;
    if (std::fabs(e.x - x) < r && std::fabs(e.z - z) < r && y < e.y + e.box_height && e.y < y + kAgentHeight) {
      return true;
    }
  }
  return false;
}

void SpawnParticles(WorldState& s, float x, float y, float z, uint8_t kind, int n, int life) {
  for (Particle& p : s.particles) {
    if (n == 0) break;
    if (p.life != 0) continue;
    p.x = x + s.rng.Range(-0.3f, 0.3f);
    p.y = y + s.rng.Range(0.0f, 0.4f);
    p.z = z + s.rng.Range(-0.3f, 0.3f);
    p.vy = kind == 0 ? 0.05f : 0.02f;
    p.age = 0;
    p.life = life;
    p.kind = kind;
    --n;
  }
}

void DropItem(WorldState& s, Item item, int count, float x, float y, float z) {
  if (item == Item::kNone || count <= 0) return;
  if (s.items.size() >= static_cast<size_t>(kMaxItems)) s.items.erase(s.items.begin());
  ItemEntity it;
  it.item = item;
  it.count = count;
  it.x = std::clamp(x + s.rng.Range(-0.25f, 0.25f), 0.5f, kSizeX - 0.5f);
  it.y = y;
  it.z = std::clamp(z + s.rng.Range(-0.25f, 0.25f), 0.5f, kSizeZ - 0.5f);
  it.age = 0;
  s.items.push_back(it);
}

// Adds to the hotbar (existing stack first, then the first empty slot).
// Returns false when there is no room.
bool AddToInventory(WorldState& s, Item item, int count) {
  auto& bar = s.agent.hotbar;
  int slot = -1;
  for (int i = 0; i < kHotbarSlots; ++i) {
    if (bar[i].item == item && bar[i].count + count <= 64) {
      slot = i;
      break;
    }
  }
  if (slot < 0) {
    for (int i = 0; i < kHotbarSlots; ++i) {
      if (bar[i].item == Item::kNone) {
        slot = i;
        break;
      }
    }
  }
  if (slot < 0) return false;
  bar[slot].item = item;
  bar[slot].count += count;
  s.counters.inventory[static_cast<int>(item)] += count;
  return true;
}

// Replaces one of the held item by `to` (bucket -> milk bucket).
void ConvertHeld(WorldState& s, Item to) {
  InventorySlot& held = s.agent.hotbar[s.agent.selected_slot];
  const Item from = held.item;
  s.counters.inventory[static_cast<int>(from)] -= 1;
  if (held.count == 1) {
    held.item = to;
    s.counters.inventory[static_cast<int>(to)] += 1;
  } else {
    held.count -= 1;
    if (!AddToInventory(s, to, 1)) DropItem(s, to, 1, s.agent.x, s.agent.y + 1, s.agent.z);
  }
}

std::string HeldName(const WorldState& s) {
  const Item held = s.agent.held();
  return held == Item::kNone ? "hand" : ItemName(held);
}

void KillDrops(WorldState& s, const EntityState& src) {
  Rng& r = s.rng;
  // Drops pop out towards the agent, in front of the carcass.
  EntityState e = src;
  {
    const float dx = s.agent.x - e.x, dz = s.agent.z - e.z;
    const float d = std::max(0.01f, std::sqrt(dx * dx + dz * dz));
    const float k = std::min(0.7f, d * 0.4f) / d;
    e.x += dx * k;
    e.z += dz * k;
  }
  const float y = e.y + 0.3f;
  switch (e.species) {
    case Species::kCow:
      DropItem(s, Item::kBeef, 1 + r.Int(3), e.x, y, e.z);
      DropItem(s, Item::kLeather, r.Int(3), e.x, y, e.z);
      break;
    case Species::kSheep:
      DropItem(s, Item::kMutton, 1 + r.Int(2), e.x, y, e.z);
      if (!e.sheared) DropItem(s, Item::kWool, 1, e.x, y, e.z);
      break;
    case Species::kChicken:
      DropItem(s, Item::kRawChicken, 1, e.x, y, e.z);
      DropItem(s, Item::kFeather, r.Int(3), e.x, y, e.z);
      break;
    case Species::kPig: DropItem(s, Item::kPorkchop, 1 + r.Int(3), e.x, y, e.z); break;
    case Species::kHorse: DropItem(s, Item::kLeather, r.Int(3), e.x, y, e.z); break;
    case Species::kSpider:
      DropItem(s, Item::kString, r.Int(3), e.x, y, e.z);
      DropItem(s, Item::kSpiderEye, r.Int(2), e.x, y, e.z);
      break;
    case Species::kZombie: DropItem(s, Item::kRottenFlesh, r.Int(3), e.x, y, e.z); break;
  }
}

Item BlockDrop(WorldState& s, Block b) {
  switch (b) {
    case Block::kLog: return Item::kLog;
    case Block::kGrassBlock:
    case Block::kDirt: return Item::kDirt;
    case Block::kSand: return Item::kSand;
    case Block::kFlower:
    case Block::kSunflower: return Item::kFlower;
    case Block::kWheat: return Item::kWheat;
    case Block::kTallGrass: return s.rng.Chance(0.25f) ? Item::kWheatSeeds : Item::kNone;
    default: return Item::kNone;
  }
}

void RemoveBlock(WorldState& s, int x, int y, int z) {
  const Block b = s.GetBlock(x, y, z);
  s.SetRaw(x, y, z, Block::kAir);
  if (b == Block::kSunflower) {
    if (s.GetBlock(x, y + 1, z) == Block::kSunflower) s.SetRaw(x, y + 1, z, Block::kAir);
    if (s.GetBlock(x, y - 1, z) == Block::kSunflower) s.SetRaw(x, y - 1, z, Block::kAir);
  }
  // Plants lose their support.
  int py = y + 1;
  while (py < kSizeY && IsPlant(s.GetBlock(x, py, z))) {
    s.SetRaw(x, py, z, Block::kAir);
    ++py;
  }
  RebuildColumn(s, x, z);
}

void Attack(WorldState& s, std::vector<Event>* events) {
  const CrosshairHit hit = CastCrosshair(s);
  const bool sword = s.agent.held() == Item::kDiamondSword;
  if (hit.kind == CrosshairHit::Kind::kEntity) {
    EntityState& e = s.entities[hit.entity];
    EntityAi& ai = s.ai[hit.entity];
    if (e.hurt_timer > 0) return;  // invulnerable while flashing
    e.health -= sword ? 7 : 1;
    e.hurt_timer = kHurtFrames;
    float dx = e.x - s.agent.x, dz = e.z - s.agent.z;
    const float d = std::max(0.01f, std::sqrt(dx * dx + dz * dz));
    dx /= d;
    dz /= d;
    ai.vx = dx * 0.45f;
    ai.vz = dz * 0.45f;
    if (!IsHostile(e.species)) e.flee_timer = 60;
    if (e.health <= 0) {
      e.health = 0;
      e.alive = false;
      e.death_timer = 0;
      s.counters.kill_entity[static_cast<int>(e.species)] += 1;
      KillDrops(s, e);
      events->push_back({s.step, "kill", HeldName(s), SpeciesName(e.species)});
    } else {
      events->push_back({s.step, "hit", HeldName(s), SpeciesName(e.species)});
    }
    return;
  }
  if (hit.kind != CrosshairHit::Kind::kBlock) return;
  const int need = World::DigHitsNeeded(hit.block);
  if (need == 0) return;
  if (s.dig_progress == 0 || s.dig_x != hit.bx || s.dig_y != hit.by || s.dig_z != hit.bz) {
    s.dig_x = hit.bx;
    s.dig_y = hit.by;
    s.dig_z = hit.bz;
    s.dig_progress = 0;
  }
  s.dig_progress += 1;
  s.dig_idle = 0;
  if (s.dig_progress < need) {
    events->push_back({s.step, "dig", HeldName(s), BlockName(hit.block)});
    return;
  }
  s.dig_progress = 0;
  RemoveBlock(s, hit.bx, hit.by, hit.bz);
  s.counters.mine_block[static_cast<int>(hit.block)] += 1;
  const Item drop = BlockDrop(s, hit.block);
  DropItem(s, drop, 1, hit.bx + 0.5f, hit.by + 0.3f, hit.bz + 0.5f);
  SpawnParticles(s, hit.bx + 0.5f, hit.by + 0.3f, hit.bz + 0.5f, 1, 5, 5);
  events->push_back({s.step, "collect", HeldName(s), BlockName(hit.block)});
}

void Use(WorldState& s, std::vector<Event>* events) {
  const CrosshairHit hit = CastCrosshair(s);
  const Item held = s.agent.held();
  if (hit.kind == CrosshairHit::Kind::kEntity) {
    EntityState& e = s.entities[hit.entity];
    if (held == Item::kBucket && e.species == Species::kCow) {
      ConvertHeld(s, Item::kMilkBucket);
      s.counters.use_item[static_cast<int>(Item::kBucket)] += 1;
      s.use_flash = 6;
      SpawnParticles(s, e.x, e.y + 0.6f, e.z, 2, 3, 5);
      events->push_back({s.step, "use", "bucket", "cow"});
    } else if (held == Item::kShears && e.species == Species::kSheep && !e.sheared) {
      e.sheared = true;
      s.counters.use_item[static_cast<int>(Item::kShears)] += 1;
      DropItem(s, Item::kWool, 1 + s.rng.Int(3), e.x, e.y + 0.8f, e.z);
      s.use_flash = 6;
      events->push_back({s.step, "use", "shears", "sheep"});
    }
    return;
  }
  if (hit.kind == CrosshairHit::Kind::kBlock && hit.block == Block::kWater && held == Item::kBucket) {
    ConvertHeld(s, Item::kWaterBucket);
    s.counters.use_item[static_cast<int>(Item::kBucket)] += 1;
    s.use_flash = 6;
    events->push_back({s.step, "use", "bucket", "water"});
  }
}

void MoveAgent(WorldState& s, const Action& a) {
  AgentState& ag = s.agent;
  if (a.yaw == kYawLeft) ag.yaw_deg = WrapDeg(ag.yaw_deg - kYawStepDeg);
  if (a.yaw == kYawRight) ag.yaw_deg = WrapDeg(ag.yaw_deg + kYawStepDeg);
  if (a.pitch == kPitchUp) ag.pitch_deg = std::min(kMaxPitchDeg, ag.pitch_deg + kPitchStepDeg);
  if (a.pitch == kPitchDown) ag.pitch_deg = std::max(-kMaxPitchDeg, ag.pitch_deg - kPitchStepDeg);
  const float yr = ag.yaw_deg * kDegToRad;
  const float fx = std::sin(yr), fz = std::cos(yr);
  const float rx = std::cos(yr), rz = -std::sin(yr);
  float mx = 0, mz = 0;
  switch (a.move) {
    case kMoveForward:
      mx = fx;
      mz = fz;
      break;
    case kMoveBack:
      mx = -fx;
      mz = -fz;
      break;
    case kMoveLeft:
      mx = -rx;
      mz = -rz;
      break;
    case kMoveRight:
      mx = rx;
      mz = rz;
      break;
    default: break;
  }
  const bool in_water = s.GetBlock(static_cast<int>(std::floor(ag.x)), static_cast<int>(std::floor(ag.y)),
                                   static_cast<int>(std::floor(ag.z))) == Block::kWater;
  const float speed = kWalkSpeed * (in_water ? 0.6f : 1.0f);
  mx *= speed;
  mz *= speed;
  if (mx != 0 && AgentBoxFree(s, ag.x + mx, ag.y, ag.z) && !OverlapsEntity(s, ag.x + mx, ag.y, ag.z)) {
    ag.x += mx;
  }
  if (mz != 0 && AgentBoxFree(s, ag.x, ag.y, ag.z + mz) && !OverlapsEntity(s, ag.x, ag.y, ag.z + mz)) {
    ag.z += mz;
  }
  if (a.jump && ag.on_ground) ag.vy = 0.42f;
  if (a.jump && in_water) ag.vy = 0.12f;
  const float ny = ag.y + ag.vy;
  if (AgentBoxFree(s, ag.x, ny, ag.z)) {
    ag.y = ny;
  } else if (ag.vy < 0) {
    const float snapped = std::floor(ny) + 1.0f;
    if (snapped <= ag.y + 1e-4f && AgentBoxFree(s, ag.x, snapped, ag.z)) ag.y = snapped;
    ag.vy = 0;
  } else {
    ag.vy = 0;
  }
  ag.on_ground = !AgentBoxFree(s, ag.x, ag.y - 0.05f, ag.z);
  if (ag.on_ground && ag.vy < 0) ag.vy = 0;
  if (!ag.on_ground) ag.vy = std::max(-1.0f, (ag.vy - (in_water ? 0.02f : 0.08f)) * 0.98f);
}

// Moves an entity horizontally if the destination is walkable.
bool TryMove(WorldState& s, EntityState& e, float nx, float nz) {
  if (nx < 1.0f || nz < 1.0f || nx > kSizeX - 1.0f || nz > kSizeZ - 1.0f) return false;
  const int cx = static_cast<int>(std::floor(nx)), cz = static_cast<int>(std::floor(nz));
  bool water = false;
  const int ny = StandY(s, cx, cz, e.y + 0.5f, &water);
  if (water || ny > e.y + 1.01f || ny < e.y - 3.0f) return false;
  if (s.SolidAt(cx, ny, cz) || (e.box_height > 1.0f && s.SolidAt(cx, ny + 1, cz))) return false;
  const float adx = nx - s.agent.x, adz = nz - s.agent.z;
  const float r = e.half_width + kAgentHalfWidth + 0.05f;
  if (std::fabs(adx) < r && std::fabs(adz) < r && e.y < s.agent.y + kAgentHeight && s.agent.y < e.y + e.box_height) {
    // Would overlap the agent: allow only moves that increase the distance.
    const float odx = e.x - s.agent.x, odz = e.z - s.agent.z;
    if (adx * adx + adz * adz <= odx * odx + odz * odz) return false;
  }
  e.x = nx;
  e.z = nz;
  e.y = static_cast<float>(ny);
  return true;
}

void FaceTowards(EntityState& e, float dx, float dz) {
  if (dx * dx + dz * dz < 1e-8f) return;
  e.yaw_deg = WrapDeg(std::atan2(dx, dz) / kDegToRad);
}

void UpdateEntities(WorldState& s, std::vector<Event>* events) {
  const bool night = SetupIsNight(s.setup);
  for (size_t i = 0; i < s.entities.size(); ++i) {
    EntityState& e = s.entities[i];
    EntityAi& ai = s.ai[i];
    if (e.hurt_timer > 0) --e.hurt_timer;
    if (!e.alive) {
      if (e.death_timer < kDeathFrames) {
        ++e.death_timer;
        if (e.death_timer == 6) SpawnParticles(s, e.x, e.y + 0.2f, e.z, 0, 4, 6);
      }
      continue;
    }
    // Knockback.
    if (std::fabs(ai.vx) + std::fabs(ai.vz) > 0.01f) {
      if (!TryMove(s, e, e.x + ai.vx, e.z + ai.vz)) {
        ai.vx = ai.vz = 0;
      }
      ai.vx *= 0.5f;
      ai.vz *= 0.5f;
    }
    const SpeciesInfo& info = Info(e.species);
    const float dx = s.agent.x - e.x, dz = s.agent.z - e.z;
    const float dist = std::sqrt(dx * dx + dz * dz);
    if (IsHostile(e.species) && night && dist < 16.0f) {
      FaceTowards(e, dx, dz);
      if (ai.attack_cooldown > 0) --ai.attack_cooldown;
      if (dist > info.range * 0.7f) {
        const float sp = info.run_speed;
        if (!TryMove(s, e, e.x + dx / dist * sp, e.z + dz / dist * sp)) {
          // Blocked: try sideways.
          TryMove(s, e, e.x + dz / dist * sp, e.z - dx / dist * sp);
        }
      }
      if (dist < info.range && ai.attack_cooldown == 0 && s.agent.health > 0 && std::fabs(s.agent.y - e.y) < 2.0f) {
        s.agent.health = std::max(0, s.agent.health - info.damage);
        s.agent.hurt_timer = 4;
        ai.attack_cooldown = 20;
        const float kx = -dx / std::max(dist, 0.01f) * 0.35f;
        const float kz = -dz / std::max(dist, 0.01f) * 0.35f;
        AgentState& ag = s.agent;
        if (AgentBoxFree(s, ag.x - kx, ag.y, ag.z - kz)) {
          ag.x -= kx;
          ag.z -= kz;
        }
        events->push_back({s.step, "hurt", SpeciesName(e.species), "agent"});
      }
      continue;
    }
    if (e.flee_timer > 0) {
      --e.flee_timer;
      if (dist > 0.01f) {
        const float jitter = s.rng.Range(-0.4f, 0.4f);
        float fx = -dx / dist, fz = -dz / dist;
        const float c = std::cos(jitter), sn = std::sin(jitter);
        const float rx = fx * c - fz * sn, rz = fx * sn + fz * c;
        FaceTowards(e, rx, rz);
        if (!TryMove(s, e, e.x + rx * info.run_speed, e.z + rz * info.run_speed)) {
          TryMove(s, e, e.x + rz * info.run_speed, e.z - rx * info.run_speed);
        }
      }
      continue;
    }
    // Wander / idle.
    if (ai.timer <= 0) {
      ai.walking = s.rng.Chance(0.55f);
      ai.timer = 15 + s.rng.Int(40);
      const float ang = s.rng.Range(0.0f, 2.0f * kPi);
      ai.dir_x = std::sin(ang);
      ai.dir_z = std::cos(ang);
      ai.speed = info.walk_speed * s.rng.Range(0.7f, 1.2f);
    }
    --ai.timer;
    if (ai.walking) {
      FaceTowards(e, ai.dir_x, ai.dir_z);
      if (!TryMove(s, e, e.x + ai.dir_x * ai.speed, e.z + ai.dir_z * ai.speed)) ai.timer = 0;
    }
  }
}

void UpdateItems(WorldState& s, std::vector<Event>* events) {
  const AgentState& ag = s.agent;
  for (size_t i = 0; i < s.items.size();) {
    ItemEntity& it = s.items[i];
    ++it.age;
    bool water = false;
    const float ground = static_cast<float>(
        StandY(s, static_cast<int>(std::floor(it.x)), static_cast<int>(std::floor(it.z)), it.y, &water));
    if (it.y > ground) it.y = std::max(ground, it.y - 0.15f);
    if (it.age >= kPickupDelay && ag.health > 0) {
      const float dx = ag.x - it.x, dy = (ag.y + 0.6f) - it.y, dz = ag.z - it.z;
      const float d = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d < 0.9f) {
        if (AddToInventory(s, it.item, it.count)) {
          events->push_back({s.step, "pickup", ItemName(it.item), ""});
          s.items[i] = s.items.back();
          s.items.pop_back();
          continue;
        }
      } else if (d < 3.5f) {
        const float step = std::min(0.3f, d);
        it.x += dx / d * step;
        it.y += dy / d * step;
        it.z += dz / d * step;
      }
    }
    ++i;
  }
}

void UpdateParticles(WorldState& s) {
  for (Particle& p : s.particles) {
    if (p.life == 0) continue;
    ++p.age;
    p.y += p.vy;
    if (p.age >= p.life) p.life = 0;
  }
}

// Picks a spawn position for an entity; returns false if none found.
bool FindSpot(WorldState& s, float x0, float x1, float z0, float z1, float avoid_x, float avoid_z, float min_dist,
              float* ox, float* oy, float* oz) {
  for (int tries = 0; tries < 30; ++tries) {
    const float x = s.rng.Range(x0, x1), z = s.rng.Range(z0, z1);
    if (x < 2 || z < 2 || x > kSizeX - 2 || z > kSizeZ - 2) continue;
    const float dx = x - avoid_x, dz = z - avoid_z;
    if (dx * dx + dz * dz < min_dist * min_dist) continue;
    const int cx = static_cast<int>(std::floor(x)), cz = static_cast<int>(std::floor(z));
    bool water = false;
    const int y = StandY(s, cx, cz, kSizeY - 2, &water);
    if (water || s.SolidAt(cx, y, cz) || s.SolidAt(cx, y + 1, cz)) continue;
    // Not under a tree canopy.
    bool covered = false;
    for (int yy = y + 2; yy < kSizeY; ++yy) {
      if (s.GetBlock(cx, yy, cz) != Block::kAir) covered = true;
    }
    if (covered) continue;
    *ox = x;
    *oy = static_cast<float>(y);
    *oz = z;
    return true;
  }
  return false;
}

int SpawnEntity(WorldState& s, Species sp, float x, float y, float z) {
  if (s.entities.size() >= static_cast<size_t>(kMaxEntities)) return -1;
  EntityState e;
  e.species = sp;
  e.x = x;
  e.y = y;
  e.z = z;
  e.yaw_deg = s.rng.Range(0.0f, 360.0f);
  const SpeciesInfo& info = Info(sp);
  e.health = info.health;
  e.half_width = info.half_width;
  e.box_height = info.height;
  s.entities.push_back(e);
  EntityAi ai;
  ai.timer = s.rng.Int(30);
  s.ai.push_back(ai);
  return static_cast<int>(s.entities.size()) - 1;
}

}  // namespace

// ---------------------------------------------------------------------------

bool EntityState::removed() const { return !alive && death_timer >= kDeathFrames; }

Status WorldOptions::Validate() const {
  if (height < 16 || height > 256) {
    return Status::InvalidArgument("height must be in [16, 256], got " + std::to_string(height));
  }
  if (width < 16 || width > 256) {
    return Status::InvalidArgument("width must be in [16, 256], got " + std::to_string(width));
  }
  if (max_steps < 1) return Status::InvalidArgument("max_steps must be >= 1");
  if (!(view_distance >= 4 && view_distance <= 64)) {
    return Status::InvalidArgument("view_distance must be in [4, 64]");
  }
  return Status::Ok();
}

void EyeDirection(const AgentState& a, float* dx, float* dy, float* dz) {
  const float yr = a.yaw_deg * kDegToRad, pr = a.pitch_deg * kDegToRad;
  *dx = std::sin(yr) * std::cos(pr);
  *dy = std::sin(pr);
  *dz = std::cos(yr) * std::cos(pr);
}

CrosshairHit CastCrosshair(const WorldState& s) {
  CrosshairHit hit;
  const AgentState& a = s.agent;
  const float ox = a.x, oy = a.y + kEyeHeight, oz = a.z;
  float dx, dy, dz;
  EyeDirection(a, &dx, &dy, &dz);
  const Ray ray{ox, oy, oz, dx, dy, dz};
  const BlockRayHit block = CastBlockRay(s, ray, kBlockReach);
  if (block.hit) {
    hit.kind = CrosshairHit::Kind::kBlock;
    hit.bx = block.x;
    hit.by = block.y;
    hit.bz = block.z;
    hit.block = block.block;
    hit.distance = block.t;
  }
  const EntityRayHit entity = CastEntityRay(s, ray, block.hit ? std::min(block.t, kEntityReach) : kEntityReach);
  if (entity.entity >= 0) {
    hit.kind = CrosshairHit::Kind::kEntity;
    hit.entity = entity.entity;
    hit.block = Block::kAir;
    hit.distance = entity.t;
  }
  return hit;
}

World::World(const WorldOptions& options) : state_(std::make_unique<WorldState>()) {
  const Status st = options.Validate();
  if (!st.ok()) throw std::invalid_argument("WorldOptions: " + st.message());
  state_->options = options;
  state_->entities.reserve(kMaxEntities);
  state_->ai.reserve(kMaxEntities);
  state_->items.reserve(kMaxItems);
  Reset(Setup::kMilkCow, TrainingWorldSeeds(1, Setup::kMilkCow)[0], 0);
}

World::~World() = default;
World::World(const World& other) : state_(std::make_unique<WorldState>(*other.state_)) {
  state_->entities.reserve(kMaxEntities);
  state_->ai.reserve(kMaxEntities);
  state_->items.reserve(kMaxItems);
}
World& World::operator=(const World& other) {
  if (this != &other) {
    *state_ = *other.state_;
    state_->entities.reserve(kMaxEntities);
    state_->ai.reserve(kMaxEntities);
    state_->items.reserve(kMaxItems);
  }
  return *this;
}
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::Reset(Setup setup, uint32_t world_seed, uint64_t episode_seed) {
  (void)SetupName(setup);  // validates
  WorldState& s = *state_;
  s.setup = setup;
  s.world_seed = world_seed;
  s.episode_seed = episode_seed;
  s.step = 0;
  s.terminal = false;
  s.truncated = false;
  s.rng = Rng(episode_seed * 0x9E3779B97F4A7C15ULL ^ (static_cast<uint64_t>(world_seed) << 20) ^
              (static_cast<uint64_t>(setup) + 1) * 0xD1B54A32D192ED03ULL);
  GenerateTerrain(s, SetupBiome(setup), world_seed);
  s.entities.clear();
  s.ai.clear();
  s.items.clear();
  for (Particle& p : s.particles) p = Particle{};
  s.counters = Counters{};
  s.dig_progress = 0;
  s.dig_idle = 0;
  s.use_flash = 0;
  s.target_entity = -1;
  s.target_tree.reset();

  AgentState& ag = s.agent;
  ag = AgentState{};
  ag.x = kCenterBlock + 0.5f;
  ag.z = kCenterBlock + 0.5f;
  ag.y = static_cast<float>(StandY(s, kCenterBlock, kCenterBlock, kSizeY - 2, nullptr));
  ag.yaw_deg = 0;
  ag.pitch_deg = 0;
  ag.hotbar[0].item = SetupItem(setup);
  ag.hotbar[0].count = ag.hotbar[0].item == Item::kNone ? 0 : 1;

  // The target in the paper's spawn region [-4,1,5]..[4,1,8] (agent frame).
  const float cx = ag.x, cz = ag.z;
  float tx = cx, tz = cz + 6;
  if (setup == Setup::kCollectLogs) {
    const int bx = kCenterBlock + s.rng.Int(7) - 3;
    const int bz = kCenterBlock + 5 + s.rng.Int(3);
    const int by = StandY(s, bx, bz, kSizeY - 2, nullptr);
    // Clear plants around the trunk, then grow the tree.
    PlaceTree(s, bx, by, bz, 5, world_seed ^ static_cast<uint32_t>(episode_seed));
    for (int x = bx - 2; x <= bx + 2; ++x) {
      for (int z = bz - 2; z <= bz + 2; ++z) RebuildColumn(s, x, z);
    }
    s.target_tree = std::array<int, 3>{bx, by, bz};
    tx = bx + 0.5f;
    tz = bz + 0.5f;
  } else {
    const Species target = SetupTarget(setup);
    float x, y, z;
    if (!FindSpot(s, cx - 4, cx + 4, cz + 5, cz + 8, cx, cz, 0, &x, &y, &z)) {
      x = cx;
      z = cz + 6;
      y = static_cast<float>(StandY(s, static_cast<int>(x), static_cast<int>(z), kSizeY - 2, nullptr));
    }
    s.target_entity = SpawnEntity(s, target, x, y, z);
    tx = x;
    tz = z;
  }
  const bool night = SetupIsNight(setup);
  const Species day_pool[] = {Species::kCow, Species::kSheep, Species::kChicken, Species::kPig, Species::kHorse};
  auto random_passive_from = [&](Rng& rng, Species avoid) {
    for (;;) {
      const Species sp = day_pool[rng.Int(5)];
      if (sp != avoid) return sp;
    }
  };
  auto random_passive = [&](Species avoid) { return random_passive_from(s.rng, avoid); };
  const Species target_species = setup == Setup::kCollectLogs ? Species::kZombie /* none */ : SetupTarget(setup);
  // One more candidate in the spawn region (not necessarily the target). Its
  // species is a property of the start state (world seed and setup), not of
  // the episode: the scene a task was proposed from holds in every episode
  // of that start state. The episode generator still draws as before, so the
  // rest of the episode's randomness is unchanged.
  {
    auto pick = [&](Rng& rng) {
      if (night) {
        return rng.Chance(0.5f) ? (target_species == Species::kSpider ? Species::kZombie : Species::kSpider)
                                : random_passive_from(rng, target_species);
      }
      return random_passive_from(rng, target_species);
    };
    pick(s.rng);
    Rng start_state_rng(0xC0FFEE123ULL ^ (static_cast<uint64_t>(world_seed) << 8) ^ static_cast<uint64_t>(setup));
    const Species sp = pick(start_state_rng);
    float x, y, z;
    if (FindSpot(s, cx - 4, cx + 4, cz + 5, cz + 8, tx, tz, 2.5f, &x, &y, &z)) SpawnEntity(s, sp, x, y, z);
  }
  // Ambient mobs further away.
  for (int i = 0; i < 5; ++i) {
    Species sp = random_passive(night ? Species::kSpider : target_species);
    if (night && i == 0) sp = s.rng.Chance(0.5f) ? Species::kZombie : Species::kSpider;
    const float ang = s.rng.Range(0.0f, 2.0f * kPi);
    const float r = s.rng.Range(14.0f, 30.0f);
    const float px = cx + std::sin(ang) * r, pz = cz + std::cos(ang) * r;
    float x, y, z;
    if (FindSpot(s, px - 2, px + 2, pz - 2, pz + 2, cx, cz, 12.0f, &x, &y, &z)) SpawnEntity(s, sp, x, y, z);
  }
}

Result<StepResult> World::Step(uint16_t flat_action) {
  WorldState& s = *state_;
  Result<Action> decoded = DecodeAction(flat_action);
  if (!decoded.ok()) return decoded.status();
  if (s.terminal || s.truncated) {
    return Status::Closed("episode is over at step " + std::to_string(s.step) + "; call Reset");
  }
  const Action a = *decoded;
  StepResult result;
  ++s.step;
  AgentState& ag = s.agent;
  if (ag.swing_timer > 0) --ag.swing_timer;
  if (ag.hurt_timer > 0) --ag.hurt_timer;
  if (s.use_flash > 0) --s.use_flash;
  MoveAgent(s, a);
  if (a.functional == kFunctionalAttack) {
    ag.swing_timer = 4;
    Attack(s, &result.events);
  } else if (a.functional == kFunctionalUse) {
    ag.swing_timer = 4;
    Use(s, &result.events);
  }
  if (a.functional != kFunctionalAttack && s.dig_progress > 0 && ++s.dig_idle > 10) s.dig_progress = 0;
  UpdateEntities(s, &result.events);
  UpdateItems(s, &result.events);
  UpdateParticles(s);
  if (ag.health <= 0) {
    s.terminal = true;
    result.events.push_back({s.step, "death", "agent", ""});
  }
  if (s.step >= s.options.max_steps) s.truncated = true;
  result.terminal = s.terminal;
  result.truncated = s.truncated;
  return result;
}

void World::Render(uint8_t* rgb) const { RenderWorld(*state_, rgb); }

std::vector<uint8_t> World::RenderFrame() const {
  std::vector<uint8_t> out(static_cast<size_t>(height()) * width() * 3);
  Render(out.data());
  return out;
}

SceneDescription World::DescribeScene() const { return Describe(*state_); }
const Counters& World::counters() const { return state_->counters; }
bool World::Success(Setup task) const { return TaskSuccess(task, state_->counters); }
bool World::done() const { return state_->terminal || state_->truncated; }
int World::step() const { return state_->step; }
Setup World::setup() const { return state_->setup; }
uint32_t World::world_seed() const { return state_->world_seed; }
uint64_t World::episode_seed() const { return state_->episode_seed; }
int World::height() const { return state_->options.height; }
int World::width() const { return state_->options.width; }
const WorldOptions& World::options() const { return state_->options; }
const AgentState& World::agent() const { return state_->agent; }
const std::vector<EntityState>& World::entities() const { return state_->entities; }
const std::vector<ItemEntity>& World::items() const { return state_->items; }
Block World::BlockAt(int x, int y, int z) const { return state_->GetBlock(x, y, z); }
int World::SurfaceHeight(int x, int z) const { return SurfaceY(*state_, x, z); }
int World::SizeX() { return kSizeX; }
int World::SizeY() { return kSizeY; }
int World::SizeZ() { return kSizeZ; }
bool World::IsNight() const { return SetupIsNight(state_->setup); }
Biome World::BiomeAt(int x, int z) const {
  if (x < 0 || z < 0 || x >= kSizeX || z >= kSizeZ) return SetupBiome(state_->setup);
  return static_cast<Biome>(state_->biomes[static_cast<size_t>(x) * kSizeZ + z]);
}
int World::AddEntity(Species species, float x, float z, float yaw_deg) {
  WorldState& s = *state_;
  if (!(x >= 1 && z >= 1 && x <= kSizeX - 1 && z <= kSizeZ - 1)) return -1;
  const int y = StandY(s, static_cast<int>(std::floor(x)), static_cast<int>(std::floor(z)), kSizeY - 2, nullptr);
  const int i = SpawnEntity(s, species, x, static_cast<float>(y), z);
  if (i >= 0) s.entities[i].yaw_deg = WrapDeg(yaw_deg);
  return i;
}
int World::target_entity() const { return state_->target_entity; }
std::optional<std::array<int, 3>> World::target_tree() const { return state_->target_tree; }
CrosshairHit World::Crosshair() const { return CastCrosshair(*state_); }
std::optional<std::array<int, 2>> World::ProjectPoint(float x, float y, float z) const {
  return ProjectWorldPoint(*state_, x, y, z);
}
std::optional<std::array<int, 4>> World::EntityScreenBox(int index) const {
  if (index < 0 || index >= static_cast<int>(state_->entities.size())) return std::nullopt;
  return ProjectEntity(*state_, index);
}
std::array<float, 3> World::Eye() const {
  const AgentState& a = state_->agent;
  return {a.x, a.y + kEyeHeight, a.z};
}
int World::dig_progress() const { return state_->dig_progress; }

int World::DigHitsNeeded(Block block) {
  switch (block) {
    case Block::kLog: return 6;
    case Block::kLeaves: return 1;
    case Block::kGrassBlock:
    case Block::kDirt: return 4;
    case Block::kSand: return 3;
    case Block::kFlower:
    case Block::kTallGrass:
    case Block::kWheat:
    case Block::kSunflower: return 1;
    default: return 0;
  }
}

}  // namespace lift::world
