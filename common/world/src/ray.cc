// Ray casts shared by the crosshair (world.cc) and the lidar scene
// description (scene.cc): a 3D DDA through the voxel grid and a slab test
// against entity boxes.
#include <algorithm>
#include <cmath>

#include "world_state.h"

namespace lift::world {

BlockRayHit CastBlockRay(const WorldState& s, const Ray& r, float max_t) {
  BlockRayHit hit;
  int ix = static_cast<int>(std::floor(r.ox)), iy = static_cast<int>(std::floor(r.oy)),
      iz = static_cast<int>(std::floor(r.oz));
  const int sx = r.dx > 0 ? 1 : -1, sy = r.dy > 0 ? 1 : -1, sz = r.dz > 0 ? 1 : -1;
  const float inf = 1e30f;
  const float tdx = r.dx != 0 ? std::fabs(1.0f / r.dx) : inf;
  const float tdy = r.dy != 0 ? std::fabs(1.0f / r.dy) : inf;
  const float tdz = r.dz != 0 ? std::fabs(1.0f / r.dz) : inf;
  float tmx = r.dx != 0 ? (r.dx > 0 ? (ix + 1 - r.ox) : (r.ox - ix)) * tdx : inf;
  float tmy = r.dy != 0 ? (r.dy > 0 ? (iy + 1 - r.oy) : (r.oy - iy)) * tdy : inf;
  float tmz = r.dz != 0 ? (r.dz > 0 ? (iz + 1 - r.oz) : (r.oz - iz)) * tdz : inf;
  float t = 0;
  while (t <= max_t) {
    const Block b = s.GetBlock(ix, iy, iz);
    if (b != Block::kAir && t > 0) {
      hit.hit = true;
      hit.x = ix;
      hit.y = iy;
      hit.z = iz;
      hit.block = b;
      hit.t = t;
      return hit;
    }
    if (tmx < tmy && tmx < tmz) {
      t = tmx;
      tmx += tdx;
      ix += sx;
    } else if (tmy < tmz) {
      t = tmy;
      tmy += tdy;
      iy += sy;
    } else {
      t = tmz;
      tmz += tdz;
      iz += sz;
    }
    // Outside the world everything is air: nothing more to hit.
    if (iy < 0 || iy >= kSizeY || ix < -1 || iz < -1 || ix > kSizeX || iz > kSizeZ) break;
  }
  return hit;
}

EntityRayHit CastEntityRay(const WorldState& s, const Ray& r, float max_t) {
  EntityRayHit hit;
  float best = max_t;
  const float o[3] = {r.ox, r.oy, r.oz}, d[3] = {r.dx, r.dy, r.dz};
  for (size_t i = 0; i < s.entities.size(); ++i) {
    const EntityState& e = s.entities[i];
    if (!e.alive) continue;
    const float lo[3] = {e.x - e.half_width, e.y, e.z - e.half_width};
    const float hi[3] = {e.x + e.half_width, e.y + e.box_height, e.z + e.half_width};
    float t0 = 0, t1 = best;
    bool miss = false;
    for (int k = 0; k < 3 && !miss; ++k) {
      if (std::fabs(d[k]) < 1e-8f) {
        if (o[k] < lo[k] || o[k] > hi[k]) miss = true;
        continue;
      }
      float ta = (lo[k] - o[k]) / d[k], tb = (hi[k] - o[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) miss = true;
    }
    if (miss || t0 >= best) continue;
    best = t0;
    hit.entity = static_cast<int>(i);
    hit.t = t0;
  }
  return hit;
}

}  // namespace lift::world
