// Learner checkpoints: <dir>/iter_<NNNNNN>/ holding the whole policy
// (policy.blob: frozen prior + trainable part, lift::policy::SavePolicy),
// the PPO state (PpoTrainer::Save: optimizer, KL coefficient, iteration)
// and manifest.textproto (msgs/checkpoint.proto: counters, resolved config,
// file hashes). Every file goes through WriteFileAtomic (temp, fsync,
// rename, fsync of the directory) and the manifest last, then <dir>/latest
// names the directory: a crash or a write error at any point leaves the
// previous checkpoint intact, and loading falls back to it.
#pragma once

#include <cstdint>
#include <string>

#include "lift/common/status.h"
#include "lift/policy/policy.h"
#include "lift/ppo/ppo.h"

namespace lift::learner {

struct CheckpointState {
  std::string run_id;
  uint64_t iteration = 0;
  uint64_t policy_version = 0;
  uint64_t env_steps = 0;
  double kl_coefficient = 0;
  std::string config_textproto;
};

// Writes a checkpoint and deletes all but the newest `keep` (>= 1).
// Returns its directory. Throws std::runtime_error on I/O failure.
std::string WriteCheckpoint(const std::string& dir, const CheckpointState& state, policy::PolicyNet& net,
                            const ppo::PpoTrainer& trainer, int keep);

// The directory named by <dir>/latest; NotFound when there is none.
Result<std::string> LatestCheckpoint(const std::string& dir);

struct LoadedCheckpoint {
  CheckpointState state;
  policy::PolicyNet net{nullptr};
  std::string path;  // checkpoint directory (for PpoTrainer::Load)
};
// Reads and verifies (file hashes) the latest checkpoint; when it is missing
// or does not verify, the newest older iter_* that does (logged). The status
// of the latest's failure when none verifies.
Result<LoadedCheckpoint> LoadLatestCheckpoint(const std::string& dir);

}  // namespace lift::learner
