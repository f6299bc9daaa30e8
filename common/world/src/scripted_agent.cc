// Scripted agents: per-task demonstrators, near-miss variants and
// task-agnostic play. They read the world state (never pixels).
#include "lift/world/scripted_agent.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lift/common/check.h"
#include "world_state.h"

namespace lift::world {
namespace {

// Play prefers to approach an entity within this yaw of the view direction
// (the frame's horizontal field of view is 90 degrees).
constexpr float kApproachViewDeg = 45.0f;
// Play's chance per step of one uniformly random action.
constexpr float kPlayNoise = 0.04f;

float Wrap180(float d) {
  d = std::fmod(d + 180.0f, 360.0f);
  if (d < 0) d += 360.0f;
  return d - 180.0f;
}

Species TaskSpecies(Setup task) {
  switch (task) {
    case Setup::kMilkCow:
    case Setup::kKillCow: return Species::kCow;
    case Setup::kShearSheep:
    case Setup::kKillSheep: return Species::kSheep;
    case Setup::kHuntChicken: return Species::kChicken;
    case Setup::kKillSpider: return Species::kSpider;
    case Setup::kKillZombie: return Species::kZombie;
    default: return Species::kCow;
  }
}

// Items whose pickup completes (or is part of) a task.
Item TaskItem(Setup task) {
  switch (task) {
    case Setup::kShearSheep: return Item::kWool;
    case Setup::kHuntChicken: return Item::kRawChicken;
    case Setup::kCollectLogs: return Item::kLog;
    case Setup::kMilkCow: return Item::kMilkBucket;
    default: return Item::kNone;
  }
}

// Hits a near-miss variant may land before it stops attacking (stays below
// the kill / break threshold).
int NearMissHits(Setup task) {
  switch (task) {
    case Setup::kShearSheep: return 3;  // shears deal 1
    case Setup::kKillCow: return 1;     // 7 < 10
    case Setup::kKillSheep: return 1;   // 7 < 8
    case Setup::kKillSpider: return 2;  // 14 < 16
    case Setup::kKillZombie: return 2;  // 14 < 20
    default: return 0;
  }
}

}  // namespace

std::string AgentKindName(AgentKind kind) {
  switch (kind) {
    case AgentKind::kDemo: return "demo";
    case AgentKind::kPlay: return "play";
    case AgentKind::kNearMiss: return "near-miss";
  }
  return "unknown";
}

AgentKind ParseAgentKind(const std::string& name) {
  if (name == "demo") return AgentKind::kDemo;
  if (name == "play") return AgentKind::kPlay;
  if (name == "near-miss" || name == "near_miss") return AgentKind::kNearMiss;
  throw std::invalid_argument("unknown policy '" + name + "'; valid: demo, play, near-miss");
}

std::string ScriptedPolicyName(AgentKind kind, AgentStyle style) {
  const bool close = kind != AgentKind::kPlay && style == AgentStyle::kClose;
  return AgentKindName(kind) + (close ? "-close" : "");
}

ScriptedPolicy ParseScriptedPolicy(const std::string& name) {
  for (AgentKind kind : {AgentKind::kDemo, AgentKind::kNearMiss}) {
    if (name == ScriptedPolicyName(kind, AgentStyle::kClose)) return {kind, AgentStyle::kClose};
  }
  try {
    return {ParseAgentKind(name), AgentStyle::kWatchful};
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("unknown policy '" + name +
                                "'; valid: demo, demo-close, play, near-miss, near-miss-close");
  }
}

struct ScriptedAgent::Impl {
  AgentKind kind;
  Setup task;
  AgentStyle style;
  Rng rng;
  // Demonstrator and near miss: how far from an entity target they stop.
  float entity_stop = 2.2f;
  // Progress tracking.
  float last_x = 0, last_z = 0;
  int stuck = 0;
  int hits = 0;       // near-miss: landed hits
  int dig_burst = 0;  // near-miss logs: hits in the current burst
  int dig_rest = 0;   // near-miss logs: rest steps left
  // Play state.
  enum class Mode { kExplore, kApproach, kLook, kIdle, kDig } mode = Mode::kExplore;
  int mode_left = 0;
  int focus = -1;  // entity index for kApproach
  int turn_left = 0;
  uint8_t turn_dir = 0;
  bool interact_attack = true;

  Impl(AgentKind k, Setup t, uint64_t seed, AgentStyle s) : kind(k), task(t), style(s), rng(seed ^ 0xA5A5F00DULL) {
    // Drawn after the seeding only for the close style, so watchful
    // demonstrators keep their exact action streams.
    if (kind != AgentKind::kPlay && style == AgentStyle::kClose) entity_stop = 1.0f + 0.6f * rng.Uniform();
  }

  // --- helpers ---------------------------------------------------------------

  struct Aim {
    float yaw_err;
    float pitch_err;
    float dist;  // horizontal
  };

  static Aim AimAt(const World& w, float tx, float ty, float tz) {
    const auto eye = w.Eye();
    const float dx = tx - eye[0], dy = ty - eye[1], dz = tz - eye[2];
    const float horiz = std::sqrt(dx * dx + dz * dz);
    const float want_yaw = std::atan2(dx, dz) / kDegToRad;
    const float want_pitch = std::atan2(dy, std::max(horiz, 0.05f)) / kDegToRad;
    return {Wrap180(want_yaw - w.agent().yaw_deg), want_pitch - w.agent().pitch_deg, horiz};
  }

  static void Steer(const Aim& aim, Action* a) {
    if (aim.yaw_err > kYawStepDeg * 0.5f) a->yaw = kYawRight;
    if (aim.yaw_err < -kYawStepDeg * 0.5f) a->yaw = kYawLeft;
    if (aim.pitch_err > kPitchStepDeg * 0.5f) a->pitch = kPitchUp;
    if (aim.pitch_err < -kPitchStepDeg * 0.5f) a->pitch = kPitchDown;
  }

  // Random camera turns, no movement (play's "look" mode).
  void LookAround(Action* a) {
    if (rng.Chance(0.5f)) a->yaw = static_cast<uint8_t>(1 + rng.Int(2));
    if (rng.Chance(0.3f)) a->pitch = static_cast<uint8_t>(1 + rng.Int(2));
  }

  // Walks towards a point so that it ends `stop` blocks away; jumps when stuck.
  void Approach(const World& w, const Aim& aim, float stop, Action* a) {
    const AgentState& ag = w.agent();
    const bool moved = std::fabs(ag.x - last_x) + std::fabs(ag.z - last_z) > 0.02f;
    if (aim.dist > stop && std::fabs(aim.yaw_err) < 40.0f) {
      a->move = kMoveForward;
      stuck = moved ? 0 : stuck + 1;
      if (stuck >= 2 && ag.on_ground) a->jump = 1;
      if (stuck > 12) {  // go around: strafe for a while
        a->move = (stuck / 12) % 2 ? kMoveLeft : kMoveRight;
        a->jump = 1;
      }
    } else if (aim.dist < stop - 1.2f) {
      a->move = kMoveBack;
      stuck = 0;
    } else {
      stuck = 0;
    }
  }

  int FindEntity(const World& w, Species sp) const {
    const int target = w.target_entity();
    if (target >= 0 && w.entities()[target].alive && w.entities()[target].species == sp) return target;
    int best = -1;
    float best_d = 1e9f;
    for (size_t i = 0; i < w.entities().size(); ++i) {
      const EntityState& e = w.entities()[i];
      if (!e.alive || e.species != sp) continue;
      const float dx = e.x - w.agent().x, dz = e.z - w.agent().z;
      const float d = dx * dx + dz * dz;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    return best;
  }

  // A dying (killed, animation running) entity of the species, -1 if none.
  static int DyingEntity(const World& w, Species sp) {
    for (size_t i = 0; i < w.entities().size(); ++i) {
      const EntityState& e = w.entities()[i];
      if (!e.alive && !e.removed() && e.species == sp) return static_cast<int>(i);
    }
    return -1;
  }

  // Nearest dropped item of the given type, -1 if none.
  static int FindItem(const World& w, Item item) { return NearestItem(w, 1e4f, item); }

  // Goes to a dropped item. Within the pickup magnet radius the item flies
  // to the agent: just wait, camera level.
  bool CollectItem(const World& w, Item item, Action* a) {
    const int i = FindItem(w, item);
    if (i < 0) return false;
    const ItemEntity& it = w.items()[i];
    const Aim aim = AimAt(w, it.x, it.y, it.z);
    const Aim level{aim.yaw_err, -w.agent().pitch_deg, aim.dist};
    Action steer;
    Steer(level, &steer);
    a->pitch = steer.pitch;
    if (aim.dist < 3.0f) return true;
    a->yaw = aim.yaw_err > kYawStepDeg * 0.5f ? kYawRight : (aim.yaw_err < -kYawStepDeg * 0.5f ? kYawLeft : kYawNone);
    Approach(w, aim, 1.0f, a);
    return true;
  }

  // The log block to chop: the target tree's trunk, else the nearest log.
  static bool FindLog(const World& w, int* bx, int* by, int* bz) {
    const auto eye = w.Eye();
    float best_d = 1e9f;
    bool found = false;
    auto consider = [&](int x, int y, int z) {
      if (w.BlockAt(x, y, z) != Block::kLog) return;
      const float dx = x + 0.5f - eye[0], dy = y + 0.5f - eye[1], dz = z + 0.5f - eye[2];
      const float d = dx * dx + dz * dz + 2.0f * dy * dy;
      if (d < best_d) {
        best_d = d;
        *bx = x;
        *by = y;
        *bz = z;
        found = true;
      }
    };
    if (auto t = w.target_tree()) {
      for (int y = (*t)[1]; y < (*t)[1] + 8; ++y) consider((*t)[0], y, (*t)[2]);
      if (found) return true;
    }
    const int ax = static_cast<int>(std::floor(eye[0])), az = static_cast<int>(std::floor(eye[2]));
    for (int x = ax - 16; x <= ax + 16; ++x) {
      for (int z = az - 16; z <= az + 16; ++z) {
        for (int y = 1; y < World::SizeY(); ++y) consider(x, y, z);
      }
    }
    return found;
  }

  // --- policies --------------------------------------------------------------

  // Demo / near-miss against an entity target.
  void EntityTask(const World& w, bool demo, Action* a) {
    const Item goal_item = TaskItem(task);
    if (task == Setup::kMilkCow && w.agent().held() == Item::kMilkBucket) return;  // done
    const Species sp = TaskSpecies(task);
    const int target = FindEntity(w, sp);
    const bool sheared = task == Setup::kShearSheep && target >= 0 && w.entities()[target].sheared;
    if (demo && goal_item != Item::kNone && CollectItem(w, goal_item, a)) return;
    if (demo) {
      // Watch the death animation of a killed target until it is gone, or
      // (close style) look around while it runs, as play does.
      const int dying = DyingEntity(w, sp);
      if (dying >= 0) {
        if (style == AgentStyle::kClose) {
          LookAround(a);
        } else {
          const EntityState& e = w.entities()[dying];
          Steer(AimAt(w, e.x, e.y + 0.3f, e.z), a);
        }
        return;
      }
    }
    if (target < 0 || (demo && sheared)) {
      // Nothing left to do: look around slowly.
      if (rng.Chance(0.1f)) a->yaw = kYawRight;
      return;
    }
    const EntityState& e = w.entities()[target];
    const Aim aim = AimAt(w, e.x, e.y + e.box_height * 0.5f, e.z);
    Steer(aim, a);
    const bool hostile = IsHostile(sp);
    float stop = entity_stop;
    const bool close = style == AgentStyle::kClose;
    if (!demo && !close && hostile && hits >= NearMissHits(task)) stop = 3.5f;  // keep away
    Approach(w, aim, stop, a);
    const CrosshairHit hit = w.Crosshair();
    const bool on_target = hit.kind == CrosshairHit::Kind::kEntity && hit.entity == target;
    if (!on_target && std::fabs(aim.yaw_err) <= kYawStepDeg * 0.5f && aim.dist < 3.2f && a->move == kMoveNoop) {
      // Aimed but the ray passes beside it: side-step towards the centre line.
      a->move = aim.yaw_err >= 0 ? kMoveRight : kMoveLeft;
    }
    if (!on_target) return;
    // Close style: the blow waits until the target is within point-blank range.
    if (close && aim.dist > entity_stop + 0.3f) return;
    if (demo) {
      switch (task) {
        case Setup::kMilkCow:
        case Setup::kShearSheep: a->functional = kFunctionalUse; break;
        default: a->functional = kFunctionalAttack; break;
      }
      return;
    }
    // Near-miss: never the completing interaction.
    if (hits < NearMissHits(task)) {
      if (e.hurt_timer == 0) ++hits;
      a->functional = kFunctionalAttack;
    } else if (task == Setup::kHuntChicken) {
      a->functional = kFunctionalUse;  // a sword does nothing on "use"
    } else if (rng.Chance(0.05f)) {
      a->jump = 1;
    }
  }

  void LogTask(const World& w, bool demo, Action* a) {
    if (demo && CollectItem(w, Item::kLog, a)) return;
    int bx, by, bz;
    if (!FindLog(w, &bx, &by, &bz)) {
      a->yaw = kYawRight;
      return;
    }
    const Aim aim = AimAt(w, bx + 0.5f, by + 0.5f, bz + 0.5f);
    Steer(aim, a);
    Approach(w, aim, 2.0f, a);
    const CrosshairHit hit = w.Crosshair();
    const bool on_log = hit.kind == CrosshairHit::Kind::kBlock && hit.block == Block::kLog;
    if (!on_log) {
      if (std::fabs(aim.yaw_err) <= kYawStepDeg * 0.5f && aim.dist < 3.5f && a->move == kMoveNoop) {
        a->move = aim.yaw_err >= 0 ? kMoveRight : kMoveLeft;
      }
      return;
    }
    if (demo) {
      a->functional = kFunctionalAttack;
      return;
    }
    // Near-miss: short bursts (the crack shows) with rests long enough that
    // the breaking progress resets; never enough hits in a row.
    if (dig_rest > 0) {
      --dig_rest;
      return;
    }
    a->functional = kFunctionalAttack;
    if (++dig_burst >= 3) {
      dig_burst = 0;
      dig_rest = 14;
    }
  }

  // The living entity play approaches: the one closest to the view
  // direction among those within 16 blocks and kApproachViewDeg of it (what
  // a frame shows), else the nearest within 16 blocks (play turns to it);
  // -1 when none.
  static int PlayFocus(const World& w) {
    int in_view = -1, nearest = -1;
    float best_yaw = 1e9f, best_d = 1e9f;
    for (size_t i = 0; i < w.entities().size(); ++i) {
      const EntityState& e = w.entities()[i];
      const float dx = e.x - w.agent().x, dz = e.z - w.agent().z;
      const float d = dx * dx + dz * dz;
      if (!e.alive || d >= 256.0f) continue;
      const float yaw = std::fabs(AimAt(w, e.x, e.y + e.box_height * 0.5f, e.z).yaw_err);
      if (yaw < kApproachViewDeg && yaw < best_yaw) {
        best_yaw = yaw;
        in_view = static_cast<int>(i);
      }
      if (d < best_d) {
        best_d = d;
        nearest = static_cast<int>(i);
      }
    }
    return in_view >= 0 ? in_view : nearest;
  }

  // Task-agnostic play: explore, approach an entity and interact with it
  // (attack or use, chosen per approach), collect what it dropped, look
  // around, dig, idle. Interaction is steady while the crosshair is on the
  // entity, so what play does follows from what the frame shows.
  void Play(const World& w, Action* a) {
    if (mode_left <= 0) {
      const float r = rng.Uniform();
      if (r < 0.25f)
        mode = Mode::kExplore;
      else if (r < 0.75f)
        mode = Mode::kApproach;
      else if (r < 0.85f)
        mode = Mode::kLook;
      else if (r < 0.95f)
        mode = Mode::kDig;
      else
        mode = Mode::kIdle;
      mode_left = 20 + rng.Int(40);
      interact_attack = rng.Chance(0.5f);
      focus = mode == Mode::kApproach ? PlayFocus(w) : -1;
      if (mode == Mode::kApproach && focus < 0) mode = Mode::kExplore;
    }
    --mode_left;
    const AgentState& ag = w.agent();
    switch (mode) {
      case Mode::kExplore: {
        if (turn_left > 0) {
          --turn_left;
          a->yaw = turn_dir;
        } else if (rng.Chance(0.08f)) {
          turn_left = 1 + rng.Int(4);
          turn_dir = rng.Chance(0.5f) ? kYawLeft : kYawRight;
        }
        Aim level{0, -ag.pitch_deg, 10};
        Action p;
        Steer(level, &p);
        a->pitch = p.pitch;
        Aim far{0, 0, 10};
        Approach(w, far, 1.0f, a);
        if (stuck > 6) {
          turn_left = 6;
          turn_dir = kYawRight;
        }
        break;
      }
      case Mode::kApproach: {
        if (focus < 0 || !w.entities()[focus].alive) {
          // Gone (killed, or out of reach): collect a drop nearby, if any.
          const int item = NearestItem(w, 6.0f);
          if (item >= 0) {
            const ItemEntity& it = w.items()[item];
            const Aim aim = AimAt(w, it.x, it.y, it.z);
            Steer(aim, a);
            Approach(w, aim, 0.0f, a);
          } else {
            mode_left = 0;
          }
          break;
        }
        const EntityState& e = w.entities()[focus];
        const Aim aim = AimAt(w, e.x, e.y + e.box_height * 0.5f, e.z);
        Steer(aim, a);
        Approach(w, aim, 2.2f, a);
        const CrosshairHit hit = w.Crosshair();
        if (hit.kind == CrosshairHit::Kind::kEntity && rng.Chance(0.8f)) {
          a->functional = interact_attack ? kFunctionalAttack : kFunctionalUse;
        }
        break;
      }
      case Mode::kLook: LookAround(a); break;
      case Mode::kDig: {
        const CrosshairHit hit = w.Crosshair();
        if (hit.kind == CrosshairHit::Kind::kBlock && hit.block != Block::kWater) {
          a->functional = kFunctionalAttack;
        } else {
          int bx, by, bz;
          if (FindLog(w, &bx, &by, &bz)) {
            const Aim aim = AimAt(w, bx + 0.5f, by + 0.5f, bz + 0.5f);
            if (aim.dist < 12.0f) {
              Steer(aim, a);
              Approach(w, aim, 2.0f, a);
              break;
            }
          }
          a->pitch = ag.pitch_deg > -30.0f ? kPitchDown : kPitchNone;  // dig the ground
        }
        break;
      }
      case Mode::kIdle:
        if (rng.Chance(0.1f)) a->yaw = static_cast<uint8_t>(1 + rng.Int(2));
        break;
    }
    // Exploration noise: a random action now and then.
    if (rng.Chance(kPlayNoise)) {
      Result<Action> r = DecodeAction(static_cast<uint16_t>(rng.Int(NumActions())));
      if (r.ok()) *a = *r;
    }
  }

  // Nearest dropped item within `radius` blocks (of type `only` unless
  // kNone), -1 if none.
  static int NearestItem(const World& w, float radius, Item only = Item::kNone) {
    int best = -1;
    float best_d = radius * radius;
    for (size_t i = 0; i < w.items().size(); ++i) {
      const ItemEntity& it = w.items()[i];
      if (only != Item::kNone && it.item != only) continue;
      const float dx = it.x - w.agent().x, dz = it.z - w.agent().z;
      const float d = dx * dx + dz * dz;
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(i);
      }
    }
    return best;
  }

  uint16_t Act(const World& w) {
    Action a;
    switch (kind) {
      case AgentKind::kPlay: Play(w, &a); break;
      case AgentKind::kDemo:
      case AgentKind::kNearMiss:
        if (task == Setup::kCollectLogs) {
          LogTask(w, kind == AgentKind::kDemo, &a);
        } else {
          EntityTask(w, kind == AgentKind::kDemo, &a);
        }
        break;
    }
    last_x = w.agent().x;
    last_z = w.agent().z;
    return EncodeAction(a);
  }
};

ScriptedAgent::ScriptedAgent(AgentKind kind, Setup task, uint64_t seed, AgentStyle style)
    : impl_(std::make_unique<Impl>(kind, task, seed, style)) {
  (void)SetupName(task);  // validates
}
ScriptedAgent::~ScriptedAgent() = default;
ScriptedAgent::ScriptedAgent(ScriptedAgent&&) noexcept = default;
ScriptedAgent& ScriptedAgent::operator=(ScriptedAgent&&) noexcept = default;

uint16_t ScriptedAgent::Act(const World& world) { return impl_->Act(world); }

std::string ScriptedAgent::Name() const {
  if (impl_->kind == AgentKind::kPlay) return "play";
  return ScriptedPolicyName(impl_->kind, impl_->style) + ":" + SetupName(impl_->task);
}
AgentKind ScriptedAgent::kind() const { return impl_->kind; }
Setup ScriptedAgent::task() const { return impl_->task; }

EpisodeRecord RunEpisode(const EpisodeOptions& options) {
  EpisodeRecord rec;
  rec.options = options;
  World world(options.world);
  world.Reset(options.setup, options.world_seed, options.episode_seed);
  ScriptedAgent agent(options.kind, options.task, options.agent_seed, options.agent_style);
  rec.agent_name = agent.Name();
  rec.initial_scene = world.DescribeScene();
  if (options.record_frames) rec.frames.push_back(world.RenderFrame());
  while (!world.done()) {
    const uint16_t action = agent.Act(world);
    Result<StepResult> r = world.Step(action);
    LIFT_CHECK_MSG(r.ok(), r.status().ToString());
    rec.actions.push_back(action);
    rec.events.insert(rec.events.end(), r->events.begin(), r->events.end());
    if (options.record_frames) rec.frames.push_back(world.RenderFrame());
    rec.terminal = r->terminal;
    rec.truncated = r->truncated;
    if (rec.first_success_step < 0 && world.Success(options.task)) rec.first_success_step = world.step();
    if (rec.first_success_step >= 0 && options.steps_after_success >= 0 &&
        world.step() - rec.first_success_step >= options.steps_after_success) {
      break;
    }
  }
  rec.success = world.Success(options.task);
  rec.counters = world.counters();
  return rec;
}

}  // namespace lift::world
