// BridgeEnvironments: K environments in another process (MineDojo through
// tools/bridge/minedojo_bridge.py, the test environment of tests/bridge/),
// stepped over the environment bridge protocol (msgs/bridge.proto, version
// kProtocolVersion; docs/bridge.md) as lift::world::Environments.
//
// Data flow: Reset(k) -> Request{reset} -> Observation (frame, counters,
// scene); Step(actions) -> lift's flat actions mapped through the table the
// environment sent at hello -> Request{step} (the active envs, batched) ->
// one Observation each.
//
// Failure handling (every wait has a deadline, options.timeout_s):
// - an Observation that is malformed (frame of the wrong size, counters of
//   the wrong length, another env's index) fails that env's step: counted
//   bridge.malformed_frame, logged, the env's episode is lost (EnvOutcome::
//   failed), the other envs go on;
// - the environment died, hung past the deadline, sent bytes that are no
//   Reply, a reply out of sequence or an error: counted bridge.died /
//   bridge.timeout / bridge.malformed_reply / bridge.error, then the bridge
//   is restarted (bridge.restarts; a command: the process group is killed
//   and started again; a socket: reconnected) and handshaken again; every
//   running episode is lost (failed at its next Step);
// - more than options.max_restarts restarts in a row without one good reply
//   in between, or a handshake the actor cannot accept (another protocol
//   version, frame size, env count, an invalid action mapping, unknown
//   counter names), throw std::runtime_error naming the cause.
// Thread-safety: none; one thread drives it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lift/common/counters.h"
#include "lift/world/environment.h"

namespace lift::bridge {

inline constexpr uint32_t kProtocolVersion = 1;

struct BridgeOptions {
  // Started under /bin/sh with the socket as fd 3 (LIFT_BRIDGE_FD=3).
  std::string command;
  // Or: a Unix socket an environment server listens on (no restart of the
  // server; a reconnect). Exactly one of command and socket.
  std::string socket;
  double timeout_s = 30;         // per request (reset, step)
  double start_timeout_s = 120;  // start + hello (MineDojo boots a JVM)
  int max_restarts = 3;          // in a row, without a good reply between
  int num_envs = 1;
  int height = 64;
  int width = 64;
  int max_steps = 200;  // truncated at it, whatever the environment says
};

// lift's flat action -> the environment's action vector, from the
// HelloReply's action space. Throws std::runtime_error naming the bad entry.
class ActionTable {
 public:
  ActionTable() = default;
  // `space` is a serialized lift.bridge.ActionSpace (keeps protobuf types
  // out of this header).
  static ActionTable FromActionSpace(const std::string& space);
  const std::vector<uint32_t>& Map(uint16_t flat_action) const { return table_.at(flat_action); }
  size_t components() const { return sizes_.size(); }
  // "move=forward -> forward_back=1 ..." for one action (logs, docs).
  std::string Describe(uint16_t flat_action) const;

 private:
  std::vector<uint32_t> sizes_;
  std::vector<std::string> names_;
  std::vector<std::vector<uint32_t>> table_;  // [NumActions()][components]
};

class BridgeEnvironments : public world::Environments {
 public:
  // Starts (or connects to) the environment and handshakes. counters is
  // borrowed (the actor's; bridge.* counts land there). Throws
  // std::runtime_error when that fails.
  BridgeEnvironments(const BridgeOptions& options, Counters* counters);
  ~BridgeEnvironments() override;

  int num_envs() const override { return options_.num_envs; }
  int height() const override { return options_.height; }
  int width() const override { return options_.width; }
  int max_steps() const override { return options_.max_steps; }
  std::string Name() const override;
  void Reset(int env, world::Setup setup, uint32_t world_seed, uint64_t episode_seed) override;
  void Step(const std::vector<uint16_t>& actions, const std::vector<bool>& active,
            std::vector<world::EnvOutcome>* out) override;
  const uint8_t* frame(int env) const override;
  const world::Counters& counters(int env) const override;
  world::SceneDescription scene(int env) const override;
  world::SceneDescription DescribeStartState(world::Setup setup, uint32_t world_seed) override;

  const ActionTable& action_table() const;
  int restarts() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  BridgeOptions options_;
};

}  // namespace lift::bridge
