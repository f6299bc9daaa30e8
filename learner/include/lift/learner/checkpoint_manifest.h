// The manifest of a learner checkpoint directory (msgs/checkpoint.proto) as
// read back from disk: parsed and checked before any file it names is
// opened, so a damaged or forged manifest cannot point the loader outside
// its directory or verify a checkpoint that lacks a file. Torch-free (the
// fuzzer links it alone); checkpoint.h writes and loads whole checkpoints.
#pragma once

#include <string>
#include <vector>

#include "checkpoint.pb.h"
#include "lift/common/status.h"

namespace lift::learner {

// The files every checkpoint lists: the policy, the optimizer, PPO's state.
inline constexpr const char* kCheckpointFiles[] = {"policy.blob", "ppo_optimizer.pt", "ppo_state.blob"};

// InvalidArgument when the text does not parse as a CheckpointManifest, a
// file path is empty, ".", "..", holds a '/' or a NUL, or repeats, or one of
// kCheckpointFiles is not listed.
Result<checkpoint::CheckpointManifest> ParseCheckpointManifest(const std::string& text);
// The same checks with only `required_files` required (the evaluator needs
// the policy alone).
Result<checkpoint::CheckpointManifest> ParseCheckpointManifest(const std::string& text,
                                                               const std::vector<std::string>& required_files);

}  // namespace lift::learner
