// Scripted agents: a demonstrator per task, task-agnostic play, and near-miss
// variants per task (they approach the target but never complete the task:
// the task's success check does not fire). Deterministic given the seed.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lift/world/world.h"

namespace lift::world {

enum class AgentKind { kDemo, kPlay, kNearMiss };
// How a task agent (demonstrator or near miss) meets its target. kWatchful
// stops 2.2 blocks from an entity; the demonstrator watches the result (the
// carcass, the drop) and a hostile's near miss backs off after its hits.
// kClose closes in to point-blank range (1.0-1.6 blocks, drawn per episode)
// and strikes only there; the demonstrator then looks around instead of
// watching the carcass and the near miss stays in the fight: how the
// behaviour prior and trained policies fight, where a dying body falls out
// of view. Play ignores it.
enum class AgentStyle { kWatchful, kClose };

// A scripted policy by name: "demo", "demo-close", "play", "near-miss",
// "near-miss-close".
struct ScriptedPolicy {
  AgentKind kind = AgentKind::kDemo;
  AgentStyle style = AgentStyle::kWatchful;
};
// Throws std::invalid_argument listing the valid names.
ScriptedPolicy ParseScriptedPolicy(const std::string& name);
// The inverse: AgentKindName, with "-close" for the close style of a task
// agent ("play" has no style).
std::string ScriptedPolicyName(AgentKind kind, AgentStyle style);
// "demo", "play", "near-miss" (also accepted by ParseAgentKind: "near_miss").
std::string AgentKindName(AgentKind kind);
// Throws std::invalid_argument listing the valid names.
AgentKind ParseAgentKind(const std::string& name);

class ScriptedAgent {
 public:
  // `task` selects the demonstrator / near-miss behaviour; play ignores it.
  ScriptedAgent(AgentKind kind, Setup task, uint64_t seed, AgentStyle style = AgentStyle::kWatchful);
  ~ScriptedAgent();
  ScriptedAgent(ScriptedAgent&&) noexcept;
  ScriptedAgent& operator=(ScriptedAgent&&) noexcept;
  // The next flat action for the current world state. Call once per step.
  uint16_t Act(const World& world);
  // "demo:milk_cow", "demo-close:kill_zombie", "play", "near-miss:kill_zombie",
  // "near-miss-close:kill_zombie".
  std::string Name() const;
  AgentKind kind() const;
  Setup task() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct EpisodeOptions {
  Setup setup = Setup::kMilkCow;  // the world setup
  Setup task = Setup::kMilkCow;   // the scripted agent's task (usually == setup)
  AgentKind kind = AgentKind::kDemo;
  AgentStyle agent_style = AgentStyle::kWatchful;
  uint32_t world_seed = 0;
  uint64_t episode_seed = 0;  // world randomness
  uint64_t agent_seed = 0;    // scripted agent randomness
  bool record_frames = true;
  // Stop this many steps after the task's first success (-1: run to the time
  // limit). The default keeps the success visible in the last 8 frames.
  int steps_after_success = 8;
  WorldOptions world;
};

struct EpisodeRecord {
  EpisodeOptions options;
  std::string agent_name;
  // frames[0] is the frame after Reset; frames[i] the frame after action i-1.
  // Each is height*width*3 RGB. Empty when record_frames is false.
  std::vector<std::vector<uint8_t>> frames;
  std::vector<uint16_t> actions;
  std::vector<Event> events;
  bool success = false;         // TaskSuccess(task) at the end
  int first_success_step = -1;  // step after which the task first succeeded
  bool terminal = false;
  bool truncated = false;
  Counters counters;
  SceneDescription initial_scene;
};

// Runs one episode of a scripted agent; deterministic.
EpisodeRecord RunEpisode(const EpisodeOptions& options);

}  // namespace lift::world
