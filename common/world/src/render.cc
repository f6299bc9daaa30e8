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
#include <limits>

#include "sprites.h"
#include "world_state.h"

namespace lift::world {
namespace {

constexpr float kHFovDeg = 90.0f;  // horizontal field of view (all sizes)
constexpr float kVFovDeg = 70.0f;  // vertical field of view (Minecraft default)
constexpr int kMaxSprites = kMaxEntities + kMaxItems + kMaxParticles;
constexpr int kMaxWords = 4;  // 256 rows

enum FaceKind {
  kFaceTop = 0,
  kFaceSideZ,
  kFaceSideX,
  kFaceBottom,
  kFaceStripZ,
  kFaceStripX,
  kFaceStripeZ,
  kFaceStripeX,
  kNumFaceKinds
};
constexpr int kTintLevels = 4;
constexpr int kFogLevels = 16;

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
  float fog_scale;                 // fog levels per block beyond fog_start
  float top_rise[kSizeY + 1];      // (ey - top) * fy per column top, +inf for 0
  bool top_above_eye[kSizeY + 1];  // top > ey
  const uint32_t (*palette)[kNumFaceKinds][kTintLevels][kFogLevels];
  uint8_t* rgb;
  size_t stride;  // bytes per row
  const WorldState* s;
};

struct SpriteInst {
  float depth;
  float left;      // screen x of the left edge
  float width;     // pixels
  float top, bot;  // screen rows
  int c0, c1;      // inclusive column range
  const Sprite* sprite;
  bool flip;
  uint8_t tint;    // 0 none, 1 hurt red, 2 dying red
  uint32_t solid;  // != 0: draw a solid colour (particles)
  Color light;
};

// W = 64-row words (compile-time, so that a 64-row frame keeps its whole
// mask in one word with no loops over words).
template <int W>
struct ColumnMask {
  uint64_t bits[W];
  int h;
  int max_free;  // largest free row, -1 when full

  void Init(int rows) {
    h = rows;
    for (int i = 0; i < W; ++i) bits[i] = 0;
    // Rows >= h count as filled.
    const int extra = W * 64 - rows;
    if (extra > 0) bits[W - 1] = ~0ULL << (64 - extra);
    max_free = rows - 1;
  }
  bool Free(int r) const { return !((bits[r >> 6] >> (r & 63)) & 1ULL); }
  void Set(int r) { bits[r >> 6] |= 1ULL << (r & 63); }
  void UpdateMaxFree() {
    if constexpr (W == 1) {
      const uint64_t inv = ~bits[0];
      max_free = inv != 0 ? 63 - __builtin_clzll(inv) : -1;
      return;
    }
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

// Rows [lo, hi) of one word, 0 <= lo < hi <= 64.
inline uint64_t RangeBits(int lo, int hi) { return (hi >= 64 ? ~0ULL : ((1ULL << hi) - 1)) & (~0ULL << lo); }

inline uint8_t ToByte(float v) {
  return static_cast<uint8_t>(v <= 0 ? 0 : (v >= 255 ? 255 : static_cast<int>(v + 0.5f)));
}

inline uint32_t Pack(const Color& c) {
  return (static_cast<uint32_t>(ToByte(c.r)) << 16) | (static_cast<uint32_t>(ToByte(c.g)) << 8) | ToByte(c.b);
}

// Fills the free rows of [ra, rb) with one packed 0xRRGGBB colour (pointers
// in locals: the byte stores may alias anything reached through f or m).
template <int W>
inline void FillSpan(const Frame& f, ColumnMask<W>& m, int col, int ra, int rb, uint32_t packed) {
  if (ra < 0) ra = 0;
  if (rb > f.h) rb = f.h;
  if (ra >= rb) return;
  const uint8_t r = static_cast<uint8_t>(packed >> 16), g = static_cast<uint8_t>(packed >> 8),
                b = static_cast<uint8_t>(packed);
  uint8_t* const column = f.rgb + static_cast<size_t>(col) * 3;
  const size_t stride = f.stride;
  bool wrote = false;
  const int first_word = W == 1 ? 0 : ra >> 6, last_word = W == 1 ? 0 : (rb - 1) >> 6;
  for (int w = first_word; w <= last_word; ++w) {
    const uint64_t range = RangeBits(std::max(ra - w * 64, 0), std::min(rb - w * 64, 64));
    uint64_t free = range & ~m.bits[w];
    if (free == 0) continue;
    m.bits[w] |= range;
    wrote = true;
    uint8_t* const word_rows = column + static_cast<size_t>(w) * 64 * stride;
    while (free) {
      uint8_t* p = word_rows + static_cast<size_t>(__builtin_ctzll(free)) * stride;
      free &= free - 1;
      p[0] = r;
      p[1] = g;
      p[2] = b;
    }
  }
  // Rows only fill up: the largest free row moves only when it was covered.
  if (wrote && m.max_free >= ra && m.max_free < rb) m.UpdateMaxFree();
}

template <int W>
inline bool AnyFree(const ColumnMask<W>& m, int ra, int rb) {
  if (ra < 0) ra = 0;
  if (rb > m.h) rb = m.h;
  if (ra >= rb || ra > m.max_free) return false;
  if constexpr (W == 1) return (RangeBits(ra, rb) & ~m.bits[0]) != 0;
  for (int w = ra >> 6; w <= (rb - 1) >> 6; ++w) {
    const uint64_t range = RangeBits(std::max(ra - w * 64, 0), std::min(rb - w * 64, 64));
    if (range & ~m.bits[w]) return true;
  }
  return false;
}

// First pixel row whose centre is at or below y: ceil(y - 0.5), clamped to a
// safe range (fast: no libm call on baseline x86-64).
inline int RowStart(float y) {
  y = y < -8192.0f ? -8192.0f : (y > 8192.0f ? 8192.0f : y);
  return static_cast<int>(y + 16384.5f) - 16384;
}

void SkyColor(bool night, float elev, Color* c) {
  const float t = std::clamp(elev / 0.7f, 0.0f, 1.0f);
  if (night) {
    *c = {22 + (6 - 22) * t, 26 + (8 - 26) * t, 56 + (28 - 56) * t};
  } else {
    *c = {182 + (112 - 182) * t, 208 + (160 - 208) * t, 240 + (236 - 240) * t};
  }
}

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

// Precomputed terrain colours: [night][block][face][tint][fog].

struct TerrainPalette {
  uint32_t c[2][kNumBlocks][kNumFaceKinds][kTintLevels][kFogLevels];
  TerrainPalette() {
    for (int night = 0; night < 2; ++night) {
      const Color light = night ? Color{0.30f, 0.34f, 0.52f} : Color{1, 1, 1};
      Color fog;
      SkyColor(night != 0, 0, &fog);
      for (int b = 0; b < kNumBlocks; ++b) {
        const Block block = static_cast<Block>(b);
        const float amp = block == Block::kLeaves ? 0.30f : (block == Block::kWater ? 0.04f : 0.12f);
        for (int face = 0; face < kNumFaceKinds; ++face) {
          Color base;
          float k;
          switch (face) {
            case kFaceTop:
              base = BlockTop(block);
              k = 1.0f;
              break;
            case kFaceSideZ:
              base = BlockSide(block);
              k = 0.86f;
              break;
            case kFaceSideX:
              base = BlockSide(block);
              k = 0.74f;
              break;
            case kFaceBottom:
              base = BlockSide(block);
              k = 0.55f;
              break;
            case kFaceStripZ:
              base = BlockTop(block);
              k = 0.86f;
              break;
            case kFaceStripX:
              base = BlockTop(block);
              k = 0.74f;
              break;
            case kFaceStripeZ:
              base = {78, 58, 34};
              k = 0.86f;
              break;
            default:
              base = {78, 58, 34};
              k = 0.74f;
              break;
          }
          for (int t = 0; t < kTintLevels; ++t) {
            const float tint = 1.0f - amp * 0.5f + amp * t / (kTintLevels - 1.0f);
            for (int q = 0; q < kFogLevels; ++q) {
              const float fq = q / (kFogLevels - 1.0f);
              Color c{base.r * k * tint * light.r, base.g * k * tint * light.g, base.b * k * tint * light.b};
              c.r += (fog.r - c.r) * fq;
              c.g += (fog.g - c.g) * fq;
              c.b += (fog.b - c.b) * fq;
              this->c[night][b][face][t][q] = Pack(c);
            }
          }
        }
      }
    }
  }
};

const TerrainPalette& Palette() {
  static const TerrainPalette* palette = new TerrainPalette();
  return *palette;
}

inline int TintLevel(int x, int y, int z) { return static_cast<int>(Hash3(x, y, z, 77u) >> 30); }

inline int FogLevel(const Frame& f, float depth) {
  if (depth <= f.fog_start) return 0;
  const int q = static_cast<int>((depth - f.fog_start) * f.fog_scale);
  return q >= kFogLevels ? kFogLevels - 1 : q;
}

inline uint32_t TerrainColor(const Frame& f, Block b, int face, int tint, int fog) {
  return f.palette[static_cast<int>(b)][face][tint][fog];
}

template <int W>
void DrawSprite(const Frame& f, ColumnMask<W>& m, int col, const SpriteInst& si) {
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
  // Integer light and fog for this sprite: c' = (c * lit >> 8) * (256 - fog) + fog_c * fog.
  float fogt = 0;
  if (si.depth > f.fog_start) fogt = std::min(1.0f, (si.depth - f.fog_start) / (f.view - f.fog_start));
  const int fog = static_cast<int>(fogt * 256.0f), keep = 256 - fog;
  const int lr = static_cast<int>(si.light.r * 256.0f), lg = static_cast<int>(si.light.g * 256.0f),
            lb = static_cast<int>(si.light.b * 256.0f);
  const int fr = static_cast<int>(f.fog.r) * fog, fg = static_cast<int>(f.fog.g) * fog,
            fb = static_cast<int>(f.fog.b) * fog;
  bool wrote = false;
  for (int r = ra; r < rb; ++r) {
    if (!m.Free(r)) continue;
    int ty = static_cast<int>((r + 0.5f - si.top) * inv_h);
    if (ty < 0) ty = 0;
    if (ty >= sp.h) ty = sp.h - 1;
    const uint32_t t = si.solid != 0 ? si.solid : sp.At(tx, ty);
    if (t == 0) continue;
    int cr = (t >> 16) & 255, cg = (t >> 8) & 255, cb = t & 255;
    if (si.tint != 0) {
      // Hurt / dying: towards red.
      const int k = si.tint == 1 ? 141 : 115;  // /256
      cr += ((255 - cr) * k) >> 8;
      cg -= (cg * k) >> 8;
      cb -= (cb * k) >> 8;
    }
    uint8_t* p = f.rgb + (static_cast<size_t>(r) * f.w + col) * 3;
    if ((t >> 24) == kEmissiveAlpha) {
      p[0] = static_cast<uint8_t>(cr);
      p[1] = static_cast<uint8_t>(cg);
      p[2] = static_cast<uint8_t>(cb);
    } else {
      p[0] = static_cast<uint8_t>(std::min(255, (((cr * lr) >> 8) * keep + fr) >> 8));
      p[1] = static_cast<uint8_t>(std::min(255, (((cg * lg) >> 8) * keep + fg) >> 8));
      p[2] = static_cast<uint8_t>(std::min(255, (((cb * lb) >> 8) * keep + fb) >> 8));
    }
    m.Set(r);
    wrote = true;
  }
  if (wrote) m.UpdateMaxFree();
}

// Plant billboard at the cell centre, facing the camera.
template <int W>
void DrawPlant(const Frame& f, ColumnMask<W>& m, int col, int ix, int iz, const Run& run, float t, float dirx,
               float dirz) {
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

template <int W>
void DrawFront(const Frame& f, ColumnMask<W>& m, int col, int ix, int iz, const Run& seg, const uint8_t* voxels,
               float t0, float inv_t0, bool side_x, float hit, int fog) {
  const WorldState& s = *f.s;
  const int face = side_x ? kFaceSideX : kFaceSideZ;
  // Texture coordinate across the face (world coordinates are >= 0 here).
  const float hit_u = hit - static_cast<float>(static_cast<int>(hit));
  const float scale = f.fy * inv_t0;
  for (int v = seg.y1 - 1; v >= seg.y0; --v) {
    const float top = f.horizon - (v + 1 - f.ey) * scale;
    const int ra = RowStart(top);
    if (ra > m.max_free || ra >= f.h) break;  // this and all lower voxels are hidden
    const int rb = RowStart(top + scale);
    if (rb <= 0) continue;
    if (!AnyFree(m, ra, rb)) continue;
    const Block block = static_cast<Block>(voxels[v]);
    const int tint = TintLevel(ix, v, iz);
    if (block == Block::kGrassBlock && v == seg.y1 - 1) {
      FillSpan(f, m, col, ra, RowStart(top + scale * 0.28f),
               TerrainColor(f, block, side_x ? kFaceStripX : kFaceStripZ, tint, fog));
    }
    const bool stripe =
        block == Block::kLog && hit_u * 4.0f - static_cast<float>(static_cast<int>(hit_u * 4.0f)) < 0.3f;
    const uint32_t color = TerrainColor(f, block, stripe ? (side_x ? kFaceStripeX : kFaceStripeZ) : face, tint, fog);
    const bool dug = s.dig_progress > 0 && s.dig_x == ix && s.dig_y == v && s.dig_z == iz;
    if (dug) {
      // Crack overlay: darken the crack texels of the current stage.
      const Sprite& crack = CrackSprite(1 + (s.dig_progress * 4 - 1) / std::max(1, World::DigHitsNeeded(block)));
      const int tx = std::min(7, static_cast<int>(hit_u * 8));
      const uint32_t dark = (color >> 2) & 0x3F3F3Fu;
      const int a = std::max(ra, 0), b = std::min(rb, f.h);
      for (int r = a; r < b; ++r) {
        if (!m.Free(r)) continue;
        const int ty = std::clamp(static_cast<int>((r + 0.5f - top) / scale * 8), 0, 7);
        const uint32_t c = crack.At(tx, ty) != 0 ? dark : color;
        uint8_t* p = f.rgb + (static_cast<size_t>(r) * f.w + col) * 3;
        p[0] = static_cast<uint8_t>(c >> 16);
        p[1] = static_cast<uint8_t>(c >> 8);
        p[2] = static_cast<uint8_t>(c);
        m.Set(r);
      }
      m.UpdateMaxFree();
      continue;
    }
    FillSpan(f, m, col, ra, rb, color);
  }
}

// only_entity >= 0: just that entity (for ProjectEntity).
void BuildSprites(const Frame& f, SpriteInst* out, int* n, int only_entity = -1) {
  const WorldState& s = *f.s;
  int count = 0;
  auto add = [&](float wx, float wy, float wz, float width, float height, const Sprite* sp, bool flip, uint8_t tint,
                 uint32_t solid, const Color& light) {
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
  for (size_t ei = 0; ei < s.entities.size(); ++ei) {
    const EntityState& e = s.entities[ei];
    if (e.removed()) continue;
    if (only_entity >= 0 && static_cast<int>(ei) != only_entity) continue;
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
  if (only_entity >= 0) {
    *n = count;
    return;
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
      case 0:
        color = 0xFFE0E0E0u;
        size = 0.16f + 0.02f * p.age;
        break;  // smoke
      case 1:
        color = 0xFF5A3E22u;
        size = 0.12f;
        break;  // wood bits
      default:
        color = 0xFFF8F8F8u;
        size = 0.10f;
        break;  // milk
    }
    // World-square particles (pixels are not square at every size).
    add(p.x, p.y, p.z, size, size * f.fx / f.fy, &PuffSprite(), false, 0, color, f.ent_light);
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

// One screen column's ray: its occlusion mask and the sprites it crosses,
// front to back.
template <int W>
struct ColumnRay {
  ColumnMask<W> m;
  int col;
  float dirx, dirz;
  const SpriteInst* sprites;
  int list[kMaxSprites];
  int num_listed;
  int next;
  float next_depth;

  void DrawSpritesBefore(const Frame& f, float t) {
    while (next_depth < t) {
      DrawSprite(f, m, col, sprites[list[next++]]);
      next_depth = next < num_listed ? sprites[list[next]].depth : 1e30f;
    }
  }
};

// A visible block column between depths t0 and t1: front faces, the sprites
// in the cell, plants, then top and bottom faces. Out of line, so that the
// march over the (mostly hidden) cells keeps its state in registers.
template <int W>
__attribute__((noinline)) void DrawCell(const Frame& f, ColumnRay<W>& ray, int ix, int iz, float t0, float t1,
                                        float inv_t0, float inv_t1, bool side_x) {
  const WorldState& s = *f.s;
  ColumnMask<W>& m = ray.m;
  const int col = ray.col;
  const size_t ci = static_cast<size_t>(ix) * kSizeZ + iz;
  const Column& c = s.columns[ci];
  const float tc0 = t0 > 0.02f ? t0 : 0.02f;
  const int fog = FogLevel(f, tc0);
  const uint8_t* voxels = &s.blocks[ci * kSizeY];
  if (t0 > 0.0f) {
    const float hit = side_x ? f.ez + ray.dirz * t0 : f.ex + ray.dirx * t0;
    for (int r = c.num_segments - 1; r >= 0; --r) {
      DrawFront(f, m, col, ix, iz, c.segments[r], voxels, tc0, inv_t0, side_x, hit, fog);
    }
  }
  ray.DrawSpritesBefore(f, t1);
  for (int r = 0; r < c.num_plants; ++r) {
    DrawPlant(f, m, col, ix, iz, c.plants[r], 0.5f * (t0 + t1), ray.dirx, ray.dirz);
  }
  for (int r = c.num_segments - 1; r >= 0; --r) {
    const Run& seg = c.segments[r];
    if (f.ey > seg.y1) {
      const float d = (f.ey - seg.y1) * f.fy;
      const int ra = RowStart(f.horizon + d * inv_t1), rb = RowStart(f.horizon + d * inv_t0);
      if (ra < rb && ra <= m.max_free) {
        const Block b = static_cast<Block>(voxels[seg.y1 - 1]);
        FillSpan(f, m, col, ra, rb, TerrainColor(f, b, kFaceTop, TintLevel(ix, seg.y1 - 1, iz), fog));
      }
    } else if (f.ey < seg.y0) {
      const float d = (f.ey - seg.y0) * f.fy;
      const int ra = RowStart(f.horizon + d * inv_t0), rb = RowStart(f.horizon + d * inv_t1);
      if (AnyFree(m, ra, rb)) {
        const Block b = static_cast<Block>(voxels[seg.y0]);
        FillSpan(f, m, col, ra, rb, TerrainColor(f, b, kFaceBottom, TintLevel(ix, seg.y0, iz), fog));
      }
    }
  }
}

template <int W>
void RenderColumn(const Frame& f, int col, const SpriteInst* sprites, int num_sprites) {
  const WorldState& s = *f.s;
  ColumnRay<W> ray;
  ColumnMask<W>& m = ray.m;
  m.Init(f.h);
  ray.col = col;
  const float sx = (col + 0.5f - f.w * 0.5f) / f.fx;
  const float dirx = f.dfx + f.drx * sx, dirz = f.dfz + f.drz * sx;
  ray.dirx = dirx;
  ray.dirz = dirz;
  ray.sprites = sprites;
  ray.num_listed = 0;
  for (int i = 0; i < num_sprites; ++i) {
    if (col >= sprites[i].c0 && col <= sprites[i].c1) ray.list[ray.num_listed++] = i;
  }
  ray.next = 0;
  ray.next_depth = ray.num_listed > 0 ? sprites[ray.list[0]].depth : 1e30f;

  int ix = static_cast<int>(std::floor(f.ex)), iz = static_cast<int>(std::floor(f.ez));
  const int stx = dirx > 0 ? 1 : -1, stz = dirz > 0 ? 1 : -1;
  const float inf = 1e30f;
  const float tdx = dirx != 0 ? std::fabs(1.0f / dirx) : inf;
  const float tdz = dirz != 0 ? std::fabs(1.0f / dirz) : inf;
  float tmx = dirx != 0 ? (dirx > 0 ? (ix + 1 - f.ex) : (f.ex - ix)) * tdx : inf;
  float tmz = dirz != 0 ? (dirz > 0 ? (iz + 1 - f.ez) : (f.ez - iz)) * tdz : inf;
  float t0 = 0;
  float inv_t0 = 1.0f / 0.02f;
  bool side_x = false;
  // Rows above the eye level of the highest block anywhere (scaled by 1/t).
  const float max_rise = (static_cast<float>(s.max_top) - f.ey) * f.fy;
  const uint8_t* tops = s.tops.data();
  const float horizon = f.horizon, view = f.view;
  // The lowest free row relative to the horizon; changes only when drawing.
  float free_below = static_cast<float>(m.max_free) + 0.5f - horizon;
  int check = 0;
  for (;;) {
    const float t1 = tmx < tmz ? tmx : tmz;
    // Every cell: the division starts before the visibility branch below
    // (mispredicted often) and is ready when a visible cell needs it.
    const float inv_t1 = 1.0f / t1;
    const bool inside = static_cast<unsigned>(ix) < static_cast<unsigned>(kSizeX) &&
                        static_cast<unsigned>(iz) < static_cast<unsigned>(kSizeZ);
    if (inside) {
      const int top = tops[static_cast<size_t>(ix) * kSizeZ + iz];
      // Visible iff the highest screen row of the column, horizon + (ey -
      // top) * fy / t (t = t0 above the eye, t1 below), is at most the
      // lowest free row: division-free form (rise is +inf for empty columns).
      if (f.top_rise[top] <= free_below * (f.top_above_eye[top] ? t0 : t1)) {
        DrawCell(f, ray, ix, iz, t0, t1, inv_t0, inv_t1, side_x);
        free_below = static_cast<float>(m.max_free) + 0.5f - horizon;
      } else if (ray.next_depth < t1) {
        ray.DrawSpritesBefore(f, t1);
        free_below = static_cast<float>(m.max_free) + 0.5f - horizon;
      }
    } else {
      ray.DrawSpritesBefore(f, t1);
      // Outside the world: an endless sea at kSeaLevel.
      if (f.ey > kSeaLevel) {
        const float d = (f.ey - kSeaLevel) * f.fy;
        const float tc0 = t0 > 0.02f ? t0 : 0.02f;
        FillSpan(f, m, col, RowStart(horizon + d * inv_t1), RowStart(horizon + d * inv_t0),
                 TerrainColor(f, Block::kWater, kFaceTop, 1, FogLevel(f, tc0)));
      }
      free_below = static_cast<float>(m.max_free) + 0.5f - horizon;
    }
    if (m.max_free < 0 || t1 > view) break;
    // Nothing farther can reach a free row: beyond t1 every block projects
    // below horizon - max_rise / t1.
    if (++check == 4) {
      check = 0;
      if ((horizon - static_cast<float>(m.max_free) - 0.5f) * t1 > max_rise) break;
    }
    t0 = t1;
    inv_t0 = inv_t1;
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
  while (ray.next < ray.num_listed) DrawSprite(f, m, col, sprites[ray.list[ray.next++]]);
  // Stars in the free rows (the sky colour is already there, see RenderWorld);
  // elev falls with the row, so the first row at or below 0.08 ends the scan.
  if (m.max_free >= 0 && SetupIsNight(s.setup)) {
    const int ab = static_cast<int>((s.agent.yaw_deg + std::atan(sx) / kDegToRad) * 3.0f + 10000.0f);
    for (int w = 0; w <= (W == 1 ? 0 : m.max_free >> 6); ++w) {
      uint64_t free = ~m.bits[w];
      while (free) {
        const int r = w * 64 + __builtin_ctzll(free);
        free &= free - 1;
        const float elev = (f.horizon - r - 0.5f) / f.fy;
        if (elev <= 0.08f) return;
        const int eb = static_cast<int>(elev * 40.0f + 1000.0f);
        if (Hash3(ab, eb, 5, 991u) % 211u != 0) continue;
        uint8_t* p = f.rgb + (static_cast<size_t>(r) * f.w + col) * 3;
        p[0] = 0xD2;
        p[1] = 0xD2;
        p[2] = 0xE6;
      }
    }
  }
}

void Blend(const Frame& f, int row, int col, const Color& c, float a) {
  if (row < 0 || col < 0 || row >= f.h || col >= f.w) return;
  uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + col) * 3;
  const int ai = static_cast<int>(a * 256.0f);
  const int cr = static_cast<int>(c.r), cg = static_cast<int>(c.g), cb = static_cast<int>(c.b);
  p[0] = static_cast<uint8_t>(p[0] + (((cr - p[0]) * ai) >> 8));
  p[1] = static_cast<uint8_t>(p[1] + (((cg - p[1]) * ai) >> 8));
  p[2] = static_cast<uint8_t>(p[2] + (((cb - p[2]) * ai) >> 8));
}

// Blend over columns [c0, c1) of one row: the same arithmetic per pixel.
void BlendSpan(const Frame& f, int row, int c0, int c1, const Color& c, float a) {
  if (row < 0 || row >= f.h) return;
  c0 = std::max(c0, 0);
  c1 = std::min(c1, f.w);
  const int ai = static_cast<int>(a * 256.0f);
  const int cr = static_cast<int>(c.r), cg = static_cast<int>(c.g), cb = static_cast<int>(c.b);
  uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + c0) * 3;
  for (int x = c0; x < c1; ++x, p += 3) {
    p[0] = static_cast<uint8_t>(p[0] + (((cr - p[0]) * ai) >> 8));
    p[1] = static_cast<uint8_t>(p[1] + (((cg - p[1]) * ai) >> 8));
    p[2] = static_cast<uint8_t>(p[2] + (((cb - p[2]) * ai) >> 8));
  }
}

// Opaque texels (Blend at alpha 1 is a plain store).
void BlitIcon(const Frame& f, const Sprite& sp, int x0, int y0, int scale) {
  for (int y = 0; y < sp.h; ++y) {
    for (int x = 0; x < sp.w; ++x) {
      const uint32_t t = sp.At(x, y);
      if (t == 0) continue;
      for (int dy = 0; dy < scale; ++dy) {
        const int row = y0 + y * scale + dy;
        if (row < 0 || row >= f.h) continue;
        for (int dx = 0; dx < scale; ++dx) {
          const int col = x0 + x * scale + dx;
          if (col < 0 || col >= f.w) continue;
          uint8_t* p = f.rgb + (static_cast<size_t>(row) * f.w + col) * 3;
          p[0] = static_cast<uint8_t>(t >> 16);
          p[1] = static_cast<uint8_t>(t >> 8);
          p[2] = static_cast<uint8_t>(t);
        }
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
  const int bar_end = x0 + bar_w;
  for (int y = y0; y < f.h; ++y) {
    const int ly = y - y0;
    if (ly < sc || ly >= 7 * sc) {
      BlendSpan(f, y, x0, bar_end, border, 0.9f);
      continue;
    }
    // Each slot: a border of sc columns, then the interior.
    for (int xs = x0; xs < bar_end; xs += 7 * sc) {
      BlendSpan(f, y, xs, std::min(xs + sc, bar_end), border, 0.9f);
      BlendSpan(f, y, xs + sc, std::min(xs + 7 * sc, bar_end), inner, 0.55f);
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

Frame MakeFrame(const WorldState& s, uint8_t* rgb) {
  Frame f;
  f.s = &s;
  f.h = s.options.height;
  f.w = s.options.width;
  f.rgb = rgb;
  f.stride = static_cast<size_t>(f.w) * 3;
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
  f.fog_start = f.view * 0.5f;
  f.fog_scale = (kFogLevels - 1) / (f.view - f.fog_start);
  f.palette = Palette().c[night ? 1 : 0];
  for (int top = 0; top <= kSizeY; ++top) {
    f.top_rise[top] = top == 0 ? std::numeric_limits<float>::infinity() : (f.ey - static_cast<float>(top)) * f.fy;
    f.top_above_eye[top] = static_cast<float>(top) > f.ey;
  }
  return f;
}

}  // namespace

std::optional<std::array<int, 4>> ProjectEntity(const WorldState& s, int index) {
  const Frame f = MakeFrame(s, nullptr);
  SpriteInst sprites[kMaxSprites];
  int n = 0;
  BuildSprites(f, sprites, &n, index);
  if (n == 0) return std::nullopt;
  const SpriteInst& si = sprites[0];
  std::array<int, 4> box{std::max(0, static_cast<int>(std::floor(si.left))), std::max(0, RowStart(si.top)),
                         std::min(f.w, static_cast<int>(std::ceil(si.left + si.width))),
                         std::min(f.h, RowStart(si.bot))};
  if (box[0] >= box[2] || box[1] >= box[3]) return std::nullopt;
  return box;
}

std::optional<std::array<int, 2>> ProjectWorldPoint(const WorldState& s, float x, float y, float z) {
  const Frame f = MakeFrame(s, nullptr);
  const float vx = x - f.ex, vz = z - f.ez;
  const float depth = vx * f.dfx + vz * f.dfz;
  if (depth < 0.05f) return std::nullopt;
  const float lat = vx * f.drx + vz * f.drz;
  const float col = f.w * 0.5f + lat * f.fx / depth;
  const float row = f.horizon - (y - f.ey) * f.fy / depth;
  return std::array<int, 2>{static_cast<int>(std::floor(col)), static_cast<int>(std::floor(row))};
}

void RenderWorld(const WorldState& s, uint8_t* rgb) {
  Frame f = MakeFrame(s, rgb);
  const AgentState& ag = s.agent;
  const bool night = SetupIsNight(s.setup);
  for (int r = 0; r < f.h; ++r) {
    Color c;
    SkyColor(night, (f.horizon - r - 0.5f) / f.fy, &c);
    // Sky first: the columns write each pixel they draw exactly once, over it.
    const uint32_t packed = Pack(c);
    uint8_t eight[24];  // 8 pixels, copied in fixed-size blocks
    for (int i = 0; i < 24; i += 3) {
      eight[i] = static_cast<uint8_t>(packed >> 16);
      eight[i + 1] = static_cast<uint8_t>(packed >> 8);
      eight[i + 2] = static_cast<uint8_t>(packed);
    }
    uint8_t* row = rgb + static_cast<size_t>(r) * f.w * 3;
    int x = 0;
    for (; x + 8 <= f.w; x += 8) std::memcpy(row + x * 3, eight, 24);
    std::memcpy(row + x * 3, eight, (f.w - x) * 3);
  }
  SpriteInst sprites[kMaxSprites];
  int num_sprites = 0;
  BuildSprites(f, sprites, &num_sprites);
  switch ((f.h + 63) >> 6) {
    case 1:
      for (int col = 0; col < f.w; ++col) RenderColumn<1>(f, col, sprites, num_sprites);
      break;
    case 2:
      for (int col = 0; col < f.w; ++col) RenderColumn<2>(f, col, sprites, num_sprites);
      break;
    case 3:
      for (int col = 0; col < f.w; ++col) RenderColumn<3>(f, col, sprites, num_sprites);
      break;
    default:
      for (int col = 0; col < f.w; ++col) RenderColumn<kMaxWords>(f, col, sprites, num_sprites);
      break;
  }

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
    // The agent was hurt: a red vignette, strongest at the border.
    const int band = std::max(2, std::min(f.h, f.w) / 12);
    for (int r = 0; r < f.h; ++r) {
      for (int c = 0; c < f.w; ++c) {
        const int d = std::min(std::min(r, f.h - 1 - r), std::min(c, f.w - 1 - c));
        if (d < band) Blend(f, r, c, {230, 20, 20}, 0.6f * (band - d) / band);
      }
    }
  }
}

}  // namespace lift::world
