// PPO on whole episodes for the adapter policy (common/policy), as the
// LiFT paper: clipped surrogate, value MSE, KL(pi || prior) with a
// coefficient decaying once per iteration, Adam, minibatches of
// contiguous episode segments, early stop at a target approx-KL.
//
// Contract:
// - Update(episodes) is one PPO iteration over exactly these episodes (one
//   per training task in the paper); it decays the KL coefficient once.
// - Every minibatch sees exactly the banded memory the actor saw: each
//   segment of `segment` loss steps carries policy.layers*(context-1) steps of
//   context before it (fewer at the episode start, where the actor had fewer).
// - Frame features are computed once per Update without grad (the encoder is
//   frozen); in no_prior mode they are recomputed with grad per minibatch and
//   the KL-to-prior term is off.
// - Never leaves a non-finite trainable parameter or Adam moment: an update
//   that would is undone, parameters and Adam state alike
//   (UpdateStats::rolled_back).
// - Deterministic given the network, the config, the episodes and the
//   iteration counter (with torch::set_num_threads fixed).
// - Save/Load: optimizer state, KL coefficient and iteration counter (the
//   network's trainable parameters are saved by the caller, e.g. with
//   PolicyNet::TrainableNamed()); a loaded trainer continues identically.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/policy/policy.h"
#include "lift/ppo/episode.h"
#include "policy_config.pb.h"

namespace lift::ppo {

struct UpdateStats {
  double policy_loss = 0;  // mean over minibatches run
  double value_loss = 0;
  double kl_old = 0;         // approx-KL to the behaviour policy, last minibatch run
  double kl_prior = 0;       // mean joint KL(pi || prior) per step
  double clip_fraction = 0;  // fraction of steps with |ratio - 1| > clip
  // ppo.behaviour_weight_clip > 0: mean per-step weight pi_start/pi_behaviour
  // (truncated) over the batch, and the fraction of steps truncated; 1 and 0
  // without the correction.
  double behaviour_weight = 1;
  double behaviour_weight_truncated = 0;
  double entropy = 0;             // mean joint entropy per step
  double kl_coefficient = 0;      // the coefficient used in this update
  double explained_variance = 0;  // of the value targets, before the update
  int epochs = 0;                 // epochs started
  int minibatches = 0;            // gradient steps taken
  int64_t steps = 0;              // env steps in the batch
  int64_t samples = 0;            // steps * passes actually trained (sum of minibatch sizes)
  double seconds = 0;             // wall time of Update
  double encode_seconds = 0;      // of which: frame features + no-grad prior/old pass
  int prepared_ahead = 0;         // episodes whose preparation came from PrepareEpisode
  bool early_stopped = false;
  bool no_reward = false;  // no reward in the batch: zero advantages (see BatchGae)
  // The update left a non-finite parameter or Adam moment: parameters and
  // optimizer state are back to what they were before it (the KL coefficient still decays
  // and the iteration counter still advances).
  bool rolled_back = false;
};

// Thrown by Update / Load on bad input (inconsistent episodes, wrong
// directory contents): std::invalid_argument with the reason.
// InvalidArgument "field: reason" for a bad PPO section.
Status ValidatePpoConfig(const lift::config::PpoConfig& cfg);

// The per-episode part of Update's preparation, computed ahead of Update:
// frame features (frozen encoder), the no-grad prior pass and, with
// recompute_old_policy, the old policy's log-probabilities and values. It
// reads the episode's frames, instruction and actions, never its rewards,
// so the learner computes it while the rest of the batch is still being
// acted. Opaque; made by PpoTrainer::PrepareEpisode.
struct PreparedEpisode;
using PreparedEpisodePtr = std::shared_ptr<const PreparedEpisode>;

class PpoTrainer {
 public:
  // Throws std::invalid_argument on a bad config (clip <= 0, minibatch 0, ...).
  PpoTrainer(lift::policy::PolicyNet net, const lift::config::PpoConfig& cfg);
  ~PpoTrainer();

  UpdateStats Update(const std::vector<Episode>& episodes);
  // The same update, with prepared[i] (may be null) standing in for the
  // preparation of episodes[i] where it still holds: made from the same
  // frames, instruction and actions (checked by content hash) and, when it
  // depends on the trainable parameters (recompute_old_policy, a trainable
  // encoder), at the same update count. Anything else is prepared here. The
  // results are bit for bit those of Update(episodes) with the same thread
  // settings. prepared is empty or episodes.size() long.
  UpdateStats Update(const std::vector<Episode>& episodes, const std::vector<PreparedEpisodePtr>& prepared);
  // Prepares one episode as Update would, on `threads` torch threads (0: the
  // preparation's, SetPhaseThreads; bit for bit the same as Update's where
  // the kernels do not depend on the thread count, lift-bench-ppo checks).
  // Throws std::invalid_argument on an inconsistent episode. Not concurrent
  // with Update or another PrepareEpisode on this trainer.
  PreparedEpisodePtr PrepareEpisode(const Episode& episode, int threads = 0);

  // Torch threads of each phase of Update (0: leave the process's setting):
  // the preparation (frame features and the prior pass over the whole batch,
  // large matmuls) and the epochs (80-step minibatches, where more threads
  // than one measured 3.6x slower on a 2-vCPU machine, docs/benchmarks.md).
  // The process's thread count is restored after Update.
  // epoch_blas_threads: the BLAS's threads during the epochs (0: as
  // epoch_threads); its GEMMs gain from cores torch's small kernels do not.
  void SetPhaseThreads(int prepare_threads, int epoch_threads, int epoch_blas_threads = 0);

  // Writes <dir>/ppo_optimizer.pt and <dir>/ppo_state.blob (temp + rename).
  void Save(const std::string& dir) const;
  // Throws std::runtime_error when the files are missing or corrupt.
  void Load(const std::string& dir);

  double kl_coefficient() const { return kl_coefficient_; }
  int64_t iteration() const { return iteration_; }
  const lift::config::PpoConfig& config() const { return cfg_; }
  lift::policy::PolicyNet& net() { return net_; }

  // Baseline of the learner benchmark: forward+backward of the trainable
  // model over the minibatches Update would build from these episodes
  // (built beforehand, untimed; no PPO bookkeeping, no optimizer step),
  // `passes` times. Returns the seconds of forward+backward only; *samples
  // receives the loss steps processed.
  double RawForwardBackward(const std::vector<Episode>& episodes, int passes, int64_t* samples);

 private:
  struct Prepared;
  struct Minibatch;
  std::unique_ptr<Prepared> Prepare(const std::vector<Episode>& episodes, const std::vector<PreparedEpisodePtr>& ahead,
                                    UpdateStats* stats);
  PreparedEpisodePtr PrepareOne(const Episode& e, const torch::Tensor& frames, uint64_t content);
  bool StillValid(const PreparedEpisode& ahead, uint64_t content) const;
  Minibatch Build(const Prepared& p, const std::vector<int>& segments) const;
  std::vector<std::vector<int>> Schedule(const Prepared& p, std::mt19937_64* rng) const;

  lift::policy::PolicyNet net_;
  lift::config::PpoConfig cfg_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  double kl_coefficient_;
  int64_t iteration_ = 0;
  int prepare_threads_ = 0;
  int epoch_threads_ = 0;
  int epoch_blas_threads_ = 0;
};

}  // namespace lift::ppo
