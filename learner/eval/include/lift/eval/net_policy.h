// Network policies for lift-eval: a learner checkpoint or the behaviour
// prior (lift::policy::PolicyNet) acting through lift::policy::BatchedRollout,
// conditioned on the reward model's text embedding of each task's
// instruction (what the reward server would publish as TaskEmbedding).
//
// Checkpoint paths (LoadPolicyCheckpoint):
//   - a policy blob file (lift::policy::SavePolicy; lift-prior writes one);
//   - a learner checkpoint directory <dir>/iter_NNNNNN/ holding policy.blob
//     and manifest.textproto (msgs/checkpoint.proto): the blob's hash is
//     checked against the manifest;
//   - a learner checkpoint root holding `latest` (the directory it names).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "lift/eval/evaluator.h"
#include "lift/policy/policy.h"

namespace lift::config {
class RunConfig;
}

namespace lift::eval {

struct LoadedPolicy {
  lift::policy::PolicyNet net{nullptr};
  std::string path;        // the blob file that was loaded
  uint64_t iteration = 0;  // from the manifest (0 when none)
  std::map<std::string, std::string> meta;
};
// Throws std::runtime_error naming the path on any problem.
LoadedPolicy LoadPolicyCheckpoint(const std::string& path);

// task name -> instruction embedding (L2-normalized, D floats).
using InstructionEmbeddings = std::map<std::string, std::vector<float>>;

// Embeds every task's instruction with the reward model's text encoder
// (the file RewardModelPath names). Throws
// std::runtime_error when the model cannot be loaded.
InstructionEmbeddings EmbedWithRewardModel(const lift::config::RunConfig& cfg, const std::vector<TaskSpec>& tasks);
// How the reward model reads a rewording: for each task of `reworded`, the
// cosine of its embedding to the embedding of every task's instruction in
// `reference` (the paper's wording). A rewording nearer another task's
// instruction than its own is one the policy will likely take for that task.
struct WordingMatch {
  std::string task;
  double own_cosine = 0;      // to the same task's reference instruction
  std::string nearest_task;   // the reference instruction it is nearest to
  double nearest_cosine = 0;  // ... and its cosine
  bool nearest_is_own() const { return nearest_task == task; }
};
// One entry per task of `reworded` that `reference` also holds, by task
// name. Throws std::invalid_argument on embeddings of different
// sizes.
std::vector<WordingMatch> MatchWordings(const InstructionEmbeddings& reworded, const InstructionEmbeddings& reference);
// Zero vectors of size dim: only for the bare prior (its adapters are 0, so
// the instruction cannot change its output).
InstructionEmbeddings ZeroEmbeddings(const std::vector<TaskSpec>& tasks, int dim);
// The reward model path of a config: reward.model_path when set, else the
// model `./deploy/lift run` caches for this config,
// <run_dir>/../models/vlm-<lift::reward::VlmFingerprint>.pt, when it exists,
// else <run_dir>/../models/vlm.pt.
std::string RewardModelPath(const lift::config::RunConfig& cfg);

// Each evaluation thread gets its own copy of the network (loaded from
// `path`) acting in that thread's BatchedRollout. sample: the paper's
// stochastic evaluation. Its random numbers are a function of (seed, the
// episode's seed, the step) alone: an episode plays the same whatever the
// slot, batch, thread or episode count it runs with, and two networks
// evaluated with the same seed meet the same random numbers in each episode.
// reset_adapters: the `prior` method (g = 0 in every adapter).
PolicyFactory NetPolicyFactory(const std::string& path, InstructionEmbeddings embeddings, bool sample, uint64_t seed,
                               bool reset_adapters);

}  // namespace lift::eval
