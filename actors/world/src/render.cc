// First-person renderer: a per-column voxel raycaster.
//
// For every screen column one horizontal ray walks the 2-D grid of block
// columns front to back (2-D DDA, depth-normalised so the ray parameter is the
// perpendicular depth). Each visited column draws the front faces of its
// block runs, then the sprites (entities, items, particles) whose depth falls
// in the cell, then top/bottom faces and plants. A per-column bit mask of
// filled rows gives front-to-back occlusion; a column whose top projects
// below every free row is skipped after one compare. Pitch is a y-shear.
// Fixed-size stack scratch: no heap allocation per frame.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "sprites.h"
#include "world_state.h"

namespace lift::world {
namespace {

constexpr float kHFovDeg = 90.0f;  // horizontal field of view (all sizes)
constexpr float kVFovDeg = 70.0f;  // vertical field of view (Minecraft default)
constexpr int kMaxSprites = kMaxEntities + kMaxItems + kMaxParticles;
constexpr int kMaxWords = 4;  // 256 rows

struct Color {
  float r, g, b;
};

struct Frame {
  int h, w;
  float fx, fy;
  float horizon;
  float ex, ey, ez;
  float dfx, dfz, drx, drz;  // forward and right (horizontal)
  Color light;               // terrain light
  Color ent_light;           // entity light
  Color fog;                 // fog colour (sky at the horizon)
  float view;
  float fog_start;
  uint8_t* rgb;
  const WorldState* s;
};

struct SpriteInst {
  float depth;
  float left;     // screen x of the left edge
  float width;    // pixels
  float top, bot; // screen rows
  int c0, c1;     // inclusive column range
  const Sprite* sprite;
  bool flip;
  uint8_t tint;   // 0 none, 1 hurt red, 2 dying red
  uint32_t solid; // != 0: draw a solid colour (particles)
  Color light;
};

struct ColumnMask {
  uint64_t bits[kMaxWords];
  int words;
  int h;
  int max_free;  // largest free row, -1 when full

  void Init(int rows) {
    h = rows;
    words = (rows + 63) >> 6;
    for (int i = 0; i < kMaxWords; ++i) bits[i] = 0;
    // Rows >= h count as filled.
    const int extra = words * 64 - rows;
    if (extra > 0) bits[words - 1] = ~0ULL << (64 - extra);
    max_free = rows - 1;
  }
  bool Free(int r) const { return !((bits[r >> 6] >> (r & 63)) & 1ULL); }
  void Set(int r) { bits[r >> 6] |= 1ULL << (r & 63); }
  void UpdateMaxFree() {
    for (int w = (max_free >> 6); w >= 0; --w) {
      const uint64_t inv = ~bits[w];
      if (inv != 0) {
        max_free = w * 64 + 63 - __builtin_clzll(inv);
        return;
      }
    }
    max_free = -1;
  }
};

inline uint8_t ToByte(float v) {
  return static_cast<uint8_t>(v <= 0 ? 0 : (v >= 255 ? 255 : static_cast<int>(v + 0.5f)));
}

inline void Put(const Frame& f, int row, int col, const Color& c) {
  uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + col) * 3;
  p[0] = ToByte(c.r);
  p[1] = ToByte(c.g);
  p[2] = ToByte(c.b);
}

inline Color Shade(const Frame& f, Color c, float k, float depth, const Color& light) {
  c.r *= k * light.r;
  c.g *= k * light.g;
  c.b *= k * light.b;
  if (depth > f.fog_start) {
    float t = (depth - f.fog_start) / (f.view - f.fog_start);
    t = t > 1 ? 1 : t;
    c.r += (f.fog.r - c.r) * t;
    c.g += (f.fog.g - c.g) * t;
    c.b += (f.fog.b - c.b) * t;
  }
  return c;
}

// Fills the free rows of [ra, rb) with one colour.
inline void FillSpan(const Frame& f, ColumnMask& m, int col, int ra, int rb, const Color& c) {
  if (ra < 0) ra = 0;
  if (rb > f.h) rb = f.h;
  if (ra >= rb) return;
  const uint8_t r = ToByte(c.r), g = ToByte(c.g), b = ToByte(c.b);
  bool wrote = false;
  for (int w = ra >> 6; w <= (rb - 1) >> 6; ++w) {
    const int lo = std::max(ra - w * 64, 0), hi = std::min(rb - w * 64, 64);
    const uint64_t range = (hi >= 64 ? ~0ULL : ((1ULL << hi) - 1)) & (~0ULL << lo);
    uint64_t free = range & ~m.bits[w];
    if (free == 0) continue;
    m.bits[w] |= range;
    wrote = true;
    while (free) {
      const int row = w * 64 + __builtin_ctzll(free);
      free &= free - 1;
      uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + col) * 3;
      p[0] = r;
      p[1] = g;
      p[2] = b;
    }
  }
  if (wrote) m.UpdateMaxFree();
}

inline bool AnyFree(const ColumnMask& m, int ra, int rb) {
  if (ra < 0) ra = 0;
  if (rb > m.h) rb = m.h;
  if (ra >= rb || ra > m.max_free) return false;
  for (int w = ra >> 6; w <= (rb - 1) >> 6; ++w) {
    const int lo = std::max(ra - w * 64, 0), hi = std::min(rb - w * 64, 64);
    const uint64_t range = (hi >= 64 ? ~0ULL : ((1ULL << hi) - 1)) & (~0ULL << lo);
    if (range & ~m.bits[w]) return true;
  }
  return false;
}

inline int RowStart(float y) { return static_cast<int>(std::ceil(y - 0.5f)); }

Color BlockTop(Block b) {
  switch (b) {
    case Block::kGrassBlock: return {92, 158, 54};
    case Block::kDirt: return {134, 96, 67};
    case Block::kStone: return {128, 128, 128};
    case Block::kSand: return {222, 210, 162};
    case Block::kWater: return {46, 90, 212};
    case Block::kLog: return {172, 138, 86};
    case Block::kLeaves: return {54, 126, 38};
    default: return {255, 0, 255};
  }
}

Color BlockSide(Block b) {
  switch (b) {
    case Block::kGrassBlock: return {134, 96, 67};
    case Block::kLog: return {104, 78, 46};
    case Block::kWater: return {40, 80, 196};
    default: return BlockTop(b);
  }
}

inline float Tint(int x, int y, int z, Block b) {
  const uint32_t h = Hash3(x, y, z, 77u) >> 24;  // 0..255
  const float amp = b == Block::kLeaves ? 0.30f : (b == Block::kWater ? 0.04f : 0.12f);
  return 1.0f - amp * 0.5f + amp * (static_cast<float>(h) / 255.0f);
}

void DrawSprite(const Frame& f, ColumnMask& m, int col, const SpriteInst& si) {
  const float u = (col + 0.5f - si.left) / si.width;
  if (u < 0 || u >= 1) return;
  const Sprite& sp = *si.sprite;
  int tx = static_cast<int>(u * sp.w);
  if (tx >= sp.w) tx = sp.w - 1;
  if (si.flip) tx = sp.w - 1 - tx;
  int ra = RowStart(si.top), rb = RowStart(si.bot);
  if (ra < 0) ra = 0;
  if (rb > f.h) rb = f.h;
  if (rb > m.max_free + 1) rb = m.max_free + 1;
  if (ra >= rb) return;
  const float inv_h = sp.h / (si.bot - si.top);
  bool wrote = false;
  for (int r = ra; r < rb; ++r) {
    if (!m.Free(r)) continue;
    int ty = static_cast<int>((r + 0.5f - si.top) * inv_h);
    if (ty < 0) ty = 0;
    if (ty >= sp.h) ty = sp.h - 1;
    const uint32_t t = si.solid != 0 ? si.solid : sp.At(tx, ty);
    if (t == 0) continue;
    Color c{static_cast<float>((t >> 16) & 255), static_cast<float>((t >> 8) & 255),
            static_cast<float>(t & 255)};
    const bool emissive = (t >> 24) == kEmissiveAlpha;
    if (si.tint != 0) {
      const float k = si.tint == 1 ? 0.55f : 0.45f;
      c.r += (255 - c.r) * k;
      c.g *= 1 - k;
      c.b *= 1 - k;
    }
    if (!emissive) c = Shade(f, c, 1.0f, si.depth, si.light);
    Put(f, r, col, c);
    m.Set(r);
    wrote = true;
  }
  if (wrote) m.UpdateMaxFree();
}

// Plant billboard at the cell centre, facing the camera.
void DrawPlant(const Frame& f, ColumnMask& m, int col, int ix, int iz, const Run& run, float t,
               float dirx, float dirz) {
  const float px = f.ex + dirx * t - (ix + 0.5f), pz = f.ez + dirz * t - (iz + 0.5f);
  const float u = px * f.drx + pz * f.drz + 0.5f;
  if (u < 0 || u >= 1 || t < 0.2f) return;
  float height;
  switch (run.block) {
    case Block::kTallGrass: height = 0.8f; break;
    case Block::kFlower: height = 0.75f; break;
    case Block::kWheat: height = 0.9f; break;
    default: height = 1.9f; break;  // sunflower, two blocks
  }
  if (run.block == Block::kSunflower && run.y1 - run.y0 < 2) return;
  const float inv_t = 1.0f / t;
  const float top = f.horizon - (run.y0 + height - f.ey) * f.fy * inv_t;
  const float bot = f.horizon - (run.y0 - f.ey) * f.fy * inv_t;
  SpriteInst si{};
  si.depth = t;
  si.left = col + 0.5f - u * 1.0f;  // makes DrawSprite's u equal to `u`
  si.width = 1.0f;
  si.top = top;
  si.bot = bot;
  si.sprite = &PlantSprite(run.block);
  si.flip = false;
  si.tint = 0;
  si.solid = 0;
  si.light = f.light;
  DrawSprite(f, m, col, si);
}

void DrawFront(const Frame& f, ColumnMask& m, int col, int ix, int iz, const Run& run, float t0,
               float inv_t0, bool side_x, float hit_u) {
  const WorldState& s = *f.s;
  const float k = side_x ? 0.74f : 0.86f;
  for (int v = run.y1 - 1; v >= run.y0; --v) {
    const float top = f.horizon - (v + 1 - f.ey) * f.fy * inv_t0;
    const float bot = f.horizon - (v - f.ey) * f.fy * inv_t0;
    const int ra = RowStart(top), rb = RowStart(bot);
    if (ra > m.max_free || ra >= f.h) break;  // this and all lower voxels are hidden
    if (rb <= 0) continue;
    if (!AnyFree(m, ra, rb)) continue;
    const float tint = Tint(ix, v, iz, run.block);
    const bool dug = s.dig_progress > 0 && s.dig_x == ix && s.dig_y == v && s.dig_z == iz;
    if (run.block == Block::kGrassBlock && v == run.y1 - 1) {
      const float split = top + (bot - top) * 0.28f;
      FillSpan(f, m, col, ra, RowStart(split), Shade(f, BlockTop(run.block), k * tint, t0, f.light));
    }
    Color c = BlockSide(run.block);
    if (run.block == Block::kLog) {
      const float stripe = hit_u * 4.0f - std::floor(hit_u * 4.0f);
      if (stripe < 0.3f) c = {78, 58, 34};
    }
    if (dug) {
      // Crack overlay: darken the crack texels of the current stage.
      const Sprite& crack =
          CrackSprite(1 + (s.dig_progress * 4 - 1) / std::max(1, World::DigHitsNeeded(run.block)));
      const int tx = std::min(7, static_cast<int>(hit_u * 8));
      const Color base = Shade(f, c, k * tint, t0, f.light);
      const Color dark = Shade(f, {c.r * 0.25f, c.g * 0.25f, c.b * 0.25f}, k, t0, f.light);
      const int a = std::max(ra, 0), b = std::min(rb, f.h);
      for (int r = a; r < b; ++r) {
        if (!m.Free(r)) continue;
        const int ty = std::clamp(static_cast<int>((r + 0.5f - top) / (bot - top) * 8), 0, 7);
        Put(f, r, col, crack.At(tx, ty) != 0 ? dark : base);
        m.Set(r);
      }
      m.UpdateMaxFree();
      continue;
    }
    FillSpan(f, m, col, ra, rb, Shade(f, c, k * tint, t0, f.light));
  }
}

void BuildSprites(const Frame& f, SpriteInst* out, int* n) {
  const WorldState& s = *f.s;
  int count = 0;
  auto add = [&](float wx, float wy, float wz, float width, float height, const Sprite* sp,
                 bool flip, uint8_t tint, uint32_t solid, const Color& light) {
    if (count >= kMaxSprites) return;
    const float vx = wx - f.ex, vz = wz - f.ez;
    const float depth = vx * f.dfx + vz * f.dfz;
    if (depth < 0.25f || depth > f.view) return;
    const float lat = vx * f.drx + vz * f.drz;
    const float inv = 1.0f / depth;
    const float cx = f.w * 0.5f + lat * f.fx * inv;
    const float wpx = width * f.fx * inv;
    SpriteInst& si = out[count];
    si.depth = depth;
    si.left = cx - wpx * 0.5f;
    si.width = wpx;
    si.top = f.horizon - (wy + height - f.ey) * f.fy * inv;
    si.bot = f.horizon - (wy - f.ey) * f.fy * inv;
    si.c0 = std::max(0, static_cast<int>(std::floor(si.left)));
    si.c1 = std::min(f.w - 1, static_cast<int>(std::ceil(si.left + wpx)));
    if (si.c0 > si.c1 || si.bot < 0 || si.top > f.h) return;
    si.sprite = sp;
    si.flip = flip;
    si.tint = tint;
    si.solid = solid;
    si.light = light;
    ++count;
  };
  for (const EntityState& e : s.entities) {
    if (e.removed()) continue;
    const EntityLook& look = LookOf(e.species, e.sheared);
    const float vx = e.x - f.ex, vz = e.z - f.ez;
    const float len = std::sqrt(vx * vx + vz * vz) + 1e-6f;
    const float yr = e.yaw_deg * kDegToRad;
    const float ex = std::sin(yr), ez = std::cos(yr);
    const float facing_cam = -(ex * vx + ez * vz) / len;  // 1: looks at the camera
    const bool front = std::fabs(facing_cam) > 0.72f;
    const bool flip = (ex * f.drx + ez * f.drz) < 0;
    const bool dying = !e.alive;
    const bool lying = dying && e.death_timer >= 2;
    const Sprite* sp;
    float w, h;
    if (front) {
      sp = lying ? look.front_lying : look.front;
      w = look.front_width;
    } else {
      sp = lying ? look.side_lying : look.side;
      w = look.side_width;
    }
    h = look.height;
    if (lying) std::swap(w, h);
    const uint8_t tint = dying ? 2 : (e.hurt_timer > 0 ? 1 : 0);
    add(e.x, e.y, e.z, w, h, sp, front ? false : flip, tint, 0, f.ent_light);
  }
  for (const ItemEntity& it : s.items) {
    const float bob = 0.12f + 0.06f * std::sin(it.age * 0.6f);
    add(it.x, it.y + bob, it.z, 0.4f, 0.4f, &ItemIcon(it.item), false, 0, 0, f.ent_light);
  }
  for (const Particle& p : s.particles) {
    if (p.life == 0) continue;
    uint32_t color;
    float size;
    switch (p.kind) {
      case 0: color = 0xFFD8D8D8u; size = 0.22f + 0.03f * p.age; break;  // smoke
      case 1: color = 0xFF5A3E22u; size = 0.14f; break;                   // wood bits
      default: color = 0xFFF8F8F8u; size = 0.12f; break;                  // milk
    }
    add(p.x, p.y, p.z, size, size, &ItemIcon(Item::kNone), false, 0, color, f.ent_light);
  }
  // Front to back (insertion sort: n is small).
  for (int i = 1; i < count; ++i) {
    SpriteInst v = out[i];
    int j = i - 1;
    while (j >= 0 && out[j].depth > v.depth) {
      out[j + 1] = out[j];
      --j;
    }
    out[j + 1] = v;
  }
  *n = count;
}

void SkyColor(bool night, float elev, Color* c) {
  const float t = std::clamp(elev / 0.7f, 0.0f, 1.0f);
  if (night) {
    *c = {22 + (6 - 22) * t, 26 + (8 - 26) * t, 56 + (28 - 56) * t};
  } else {
    *c = {182 + (112 - 182) * t, 208 + (160 - 208) * t, 240 + (236 - 240) * t};
  }
}

void RenderColumn(const Frame& f, int col, const SpriteInst* sprites, int num_sprites,
                  const Color* sky) {
  const WorldState& s = *f.s;
  ColumnMask m;
  m.Init(f.h);
  const float sx = (col + 0.5f - f.w * 0.5f) / f.fx;
  const float dirx = f.dfx + f.drx * sx, dirz = f.dfz + f.drz * sx;
  // Sprites covering this column, front to back.
  int list[kMaxSprites];
  int nl = 0;
  for (int i = 0; i < num_sprites; ++i) {
    if (col >= sprites[i].c0 && col <= sprites[i].c1) list[nl++] = i;
  }
  int next = 0;

  int ix = static_cast<int>(std::floor(f.ex)), iz = static_cast<int>(std::floor(f.ez));
  const int stx = dirx > 0 ? 1 : -1, stz = dirz > 0 ? 1 : -1;
  const float inf = 1e30f;
  const float tdx = dirx != 0 ? std::fabs(1.0f / dirx) : inf;
  const float tdz = dirz != 0 ? std::fabs(1.0f / dirz) : inf;
  float tmx = dirx != 0 ? (dirx > 0 ? (ix + 1 - f.ex) : (f.ex - ix)) * tdx : inf;
  float tmz = dirz != 0 ? (dirz > 0 ? (iz + 1 - f.ez) : (f.ez - iz)) * tdz : inf;
  float t0 = 0;
  bool side_x = false;
  const float max_top = static_cast<float>(s.max_top);
  while (m.max_free >= 0) {
    const float t1 = std::min(tmx, tmz);
    const bool inside = ix >= 0 && iz >= 0 && ix < kSizeX && iz < kSizeZ;
    const float tc0 = std::max(t0, 0.02f);
    const float inv_t0 = 1.0f / tc0, inv_t1 = 1.0f / t1;
    if (inside) {
      const Column& c = s.ColumnAt(ix, iz);
      const float top = c.top;
      // Highest screen row any block of this column can reach.
      const float hi_row = f.horizon - (top - f.ey) * f.fy * (top > f.ey ? inv_t0 : inv_t1);
      const bool visible = c.num_runs > 0 && RowStart(hi_row) <= m.max_free;
      if (visible && t0 > 0.0f) {
        const float hx = f.ex + dirx * t0, hz = f.ez + dirz * t0;
        const float hit_u = side_x ? hz - std::floor(hz) : hx - std::floor(hx);
        for (int r = c.num_runs - 1; r >= 0; --r) {
          const Run& run = c.runs[r];
          if (IsPlant(run.block)) continue;
          DrawFront(f, m, col, ix, iz, run, tc0, inv_t0, side_x, hit_u);
        }
      }
      while (next < nl && sprites[list[next]].depth < t1) DrawSprite(f, m, col, sprites[list[next++]]);
      if (visible) {
        for (int r = c.num_runs - 1; r >= 0; --r) {
          const Run& run = c.runs[r];
          if (IsPlant(run.block)) {
            DrawPlant(f, m, col, ix, iz, run, 0.5f * (t0 + t1), dirx, dirz);
            continue;
          }
          if (f.ey > run.y1) {
            const float a = f.horizon - (run.y1 - f.ey) * f.fy * inv_t1;
            const float b = f.horizon - (run.y1 - f.ey) * f.fy * inv_t0;
            const int ra = RowStart(a), rb = RowStart(b);
            if (AnyFree(m, ra, rb)) {
              FillSpan(f, m, col, ra, rb,
                       Shade(f, BlockTop(run.block), Tint(ix, run.y1 - 1, iz, run.block), tc0, f.light));
            }
          } else if (f.ey < run.y0) {
            const float a = f.horizon - (run.y0 - f.ey) * f.fy * inv_t0;
            const float b = f.horizon - (run.y0 - f.ey) * f.fy * inv_t1;
            const int ra = RowStart(a), rb = RowStart(b);
            if (AnyFree(m, ra, rb)) {
              FillSpan(f, m, col, ra, rb,
                       Shade(f, BlockSide(run.block), 0.55f * Tint(ix, run.y0, iz, run.block), tc0,
                             f.light));
            }
          }
        }
      }
    } else {
      while (next < nl && sprites[list[next]].depth < t1) DrawSprite(f, m, col, sprites[list[next++]]);
      // Outside the world: an endless sea at kSeaLevel.
      if (f.ey > kSeaLevel) {
        const float a = f.horizon - (kSeaLevel - f.ey) * f.fy * inv_t1;
        const float b = f.horizon - (kSeaLevel - f.ey) * f.fy * inv_t0;
        FillSpan(f, m, col, RowStart(a), RowStart(b), Shade(f, BlockTop(Block::kWater), 1.0f, tc0, f.light));
      }
    }
    if (t1 > f.view) break;
    // Nothing beyond can reach a free row: everything farther projects
    // between the horizon and the projection of max_top at t1.
    if (max_top > f.ey) {
      const float far_hi = f.horizon - (max_top - f.ey) * f.fy * inv_t1;
      if (RowStart(far_hi) > m.max_free) break;
    } else if (RowStart(f.horizon) > m.max_free) {
      break;
    }
    t0 = t1;
    if (tmx < tmz) {
      tmx += tdx;
      ix += stx;
      side_x = true;
    } else {
      tmz += tdz;
      iz += stz;
      side_x = false;
    }
  }
  while (next < nl) DrawSprite(f, m, col, sprites[list[next++]]);
  // Sky in the free rows.
  if (m.max_free >= 0) {
    const bool night = SetupIsNight(s.setup);
    for (int r = 0; r <= m.max_free; ++r) {
      if (!m.Free(r)) continue;
      Color c = sky[r];
      if (night) {
        const float az = s.agent.yaw_deg + std::atan(sx) / kDegToRad;
        const int ab = static_cast<int>(az * 3.0f + 10000.0f);
        const float elev = (f.horizon - r - 0.5f) / f.fy;
        const int eb = static_cast<int>(elev * 40.0f + 1000.0f);
        if (elev > 0.08f && Hash3(ab, eb, 5, 991u) % 211u == 0) c = {210, 210, 230};
      }
      Put(f, r, col, c);
    }
  }
}

void Blend(const Frame& f, int row, int col, const Color& c, float a) {
  if (row < 0 || col < 0 || row >= f.h || col >= f.w) return;
  uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + col) * 3;
  p[0] = ToByte(p[0] + (c.r - p[0]) * a);
  p[1] = ToByte(p[1] + (c.g - p[1]) * a);
  p[2] = ToByte(p[2] + (c.b - p[2]) * a);
}

void BlitIcon(const Frame& f, const Sprite& sp, int x0, int y0, int scale) {
  for (int y = 0; y < sp.h; ++y) {
    for (int x = 0; x < sp.w; ++x) {
      const uint32_t t = sp.At(x, y);
      if (t == 0) continue;
      const Color c{static_cast<float>((t >> 16) & 255), static_cast<float>((t >> 8) & 255),
                    static_cast<float>(t & 255)};
      for (int dy = 0; dy < scale; ++dy) {
        for (int dx = 0; dx < scale; ++dx) Blend(f, y0 + y * scale + dy, x0 + x * scale + dx, c, 1.0f);
      }
    }
  }
}

void DrawHud(const Frame& f) {
  const WorldState& s = *f.s;
  const AgentState& ag = s.agent;
  const int sc = std::max(1, std::min(f.h, f.w) / 64);
  // Hotbar: 9 slots of 7*sc (6*sc interior), 8*sc high, at the bottom.
  const int bar_w = 9 * 7 * sc + sc;
  const int x0 = (f.w - bar_w) / 2, y0 = f.h - 8 * sc;
  const Color border{118, 118, 118}, sel{245, 245, 245}, inner{30, 30, 30};
  for (int y = y0; y < f.h; ++y) {
    for (int x = x0; x < x0 + bar_w; ++x) {
      const int lx = (x - x0) % (7 * sc), ly = y - y0;
      const bool edge = lx < sc || ly < sc || ly >= 7 * sc;
      if (edge) {
        Blend(f, y, x, border, 0.9f);
      } else {
        Blend(f, y, x, inner, 0.55f);
      }
    }
  }
  for (int i = 0; i < kHotbarSlots; ++i) {
    const int sx = x0 + i * 7 * sc;
    if (i == ag.selected_slot) {
      for (int y = y0; y < y0 + 8 * sc; ++y) {
        for (int x = sx; x < sx + 8 * sc; ++x) {
          const bool edge = x - sx < sc || x - sx >= 7 * sc || y - y0 < sc || y - y0 >= 7 * sc;
          if (edge) Blend(f, y, x, sel, 1.0f);
        }
      }
    }
    const Item item = ag.hotbar[i].item;
    if (item == Item::kNone) continue;
    if (sc == 1) {
      BlitIcon(f, ItemIconSmall(item), sx + 1, y0 + 1, 1);
    } else {
      BlitIcon(f, ItemIcon(item), sx + sc, y0 + sc, sc / 2);
    }
  }
  // Health: 10 hearts of 2*sc above the hotbar, left aligned.
  const Color full{225, 25, 25}, empty{70, 12, 12};
  for (int i = 0; i < 10; ++i) {
    const int hx = x0 + i * 3 * sc, hy = y0 - 3 * sc;
    for (int y = 0; y < 2 * sc; ++y) {
      for (int x = 0; x < 2 * sc; ++x) {
        const int hp = 2 * i + (x < sc ? 1 : 2);
        Blend(f, hy + y, hx + x, ag.health >= hp ? full : empty, 1.0f);
      }
    }
  }
  // Held item (or the bare hand), lower right, swinging on attack/use.
  static const int kSwingX[5] = {0, -1, -3, -4, -2};
  static const int kSwingY[5] = {0, -1, -3, -4, -2};
  const int phase = std::clamp(ag.swing_timer, 0, 4);
  const Item held = ag.held();
  const Sprite& hs = held == Item::kNone ? HandSprite() : ItemIcon(held);
  const int hx = f.w - 14 * sc + kSwingX[phase] * sc;
  const int hy = y0 - 13 * sc + kSwingY[phase] * sc;
  BlitIcon(f, hs, hx, hy, sc);
  // Crosshair.
  const int cx = f.w / 2, cy = f.h / 2;
  const Color ch{235, 235, 235};
  for (int d = -sc; d <= sc; ++d) {
    Blend(f, cy, cx + d, ch, 0.6f);
    if (d != 0) Blend(f, cy + d, cx, ch, 0.6f);
  }
}

}  // namespace

void RenderWorld(const WorldState& s, uint8_t* rgb) {
  Frame f;
  f.s = &s;
  f.h = s.options.height;
  f.w = s.options.width;
  f.rgb = rgb;
  f.fx = (f.w * 0.5f) / std::tan(kHFovDeg * 0.5f * kDegToRad);
  f.fy = (f.h * 0.5f) / std::tan(kVFovDeg * 0.5f * kDegToRad);
  const AgentState& ag = s.agent;
  f.horizon = f.h * 0.5f + std::tan(ag.pitch_deg * kDegToRad) * f.fy;
  f.ex = ag.x;
  f.ey = ag.y + kEyeHeight;
  f.ez = ag.z;
  const float yr = ag.yaw_deg * kDegToRad;
  f.dfx = std::sin(yr);
  f.dfz = std::cos(yr);
  f.drx = std::cos(yr);
  f.drz = -std::sin(yr);
  const bool night = SetupIsNight(s.setup);
  f.light = night ? Color{0.30f, 0.34f, 0.52f} : Color{1, 1, 1};
  f.ent_light = night ? Color{0.80f, 0.82f, 0.95f} : Color{1, 1, 1};
  SkyColor(night, 0, &f.fog);
  f.view = s.options.view_distance;
  f.fog_start = f.view * 0.55f;

  Color sky[256];
  for (int r = 0; r < f.h; ++r) SkyColor(night, (f.horizon - r - 0.5f) / f.fy, &sky[r]);
  SpriteInst sprites[kMaxSprites];
  int num_sprites = 0;
  BuildSprites(f, sprites, &num_sprites);
  for (int col = 0; col < f.w; ++col) RenderColumn(f, col, sprites, num_sprites, sky);

  // Eye under water: blue tint.
  const Block eye_block = s.GetBlock(static_cast<int>(std::floor(f.ex)), static_cast<int>(std::floor(f.ey)),
                                     static_cast<int>(std::floor(f.ez)));
  if (eye_block == Block::kWater) {
    for (int r = 0; r < f.h; ++r) {
      for (int c = 0; c < f.w; ++c) Blend(f, r, c, {30, 60, 200}, 0.5f);
    }
  }
  if (s.options.render_hud) DrawHud(f);
  if (ag.hurt_timer > 0) {
    for (int r = 0; r < f.h; ++r) {
      for (int c = 0; c < f.w; ++c) Blend(f, r, c, {230, 20, 20}, 0.3f);
    }
  }
}

}  // namespace lift::world
