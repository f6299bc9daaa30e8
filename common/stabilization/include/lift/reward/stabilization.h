// Reward stabilization: the LiFT paper's Eq. 2 with the reference
// implementation's semantics (see docs/reward.md):
//
//   mean_t = mean(raw_{max(0,t-W+1)} .. raw_t)     (shorter at episode start)
//   d_t    = a * max(mean_t - b, 0)
//   r_t    = d_t   if d_t > d_s for every earlier step s of the episode
//                  (strictly; step 0 is always paid d_0)
//          = 0     otherwise
//
// The return is the sum of record levels (the reference pays the level, not
// the improvement). State is per episode: Reset() at every episode start.
// With enabled = false (the paper's "w/o stabilization" ablation) the reward
// is a * raw_t: no mean, no offset, no new-max rule; `a` only rescales.
//
// Plain C++, no torch: the learner links it. Not thread-safe (one stabilizer
// per episode stream).
#pragma once

#include <deque>
#include <string>
#include <vector>

namespace lift::reward {

struct StabilizationOptions {
  double a = 0.005;
  double b = 5.0;   // raw-score units (exp(logit_scale) * cos), see reward_config.proto
  int window = 50;  // W >= 1
  bool enabled = true;
};

// Empty when valid, else the reason ("window must be >= 1", ...).
std::string ValidateStabilization(const StabilizationOptions& options);

class EpisodeStabilizer {
 public:
  // Throws std::invalid_argument when ValidateStabilization fails.
  explicit EpisodeStabilizer(const StabilizationOptions& options);
  // Starts a new episode.
  void Reset();
  // The stabilized reward of the next step of the episode given its raw
  // score. A non-finite raw score is replaced by the trailing mean so far
  // (0 at the start) and counted in non_finite().
  float Push(float raw);
  int steps() const { return steps_; }
  // The best d so far (the current record level); 0 before the first step.
  double best() const { return steps_ == 0 ? 0.0 : best_; }
  int non_finite() const { return non_finite_; }
  const StabilizationOptions& options() const { return options_; }

 private:
  StabilizationOptions options_;
  std::deque<double> recent_;
  double sum_ = 0;
  double best_ = 0;
  int steps_ = 0;
  int non_finite_ = 0;
};

// Stabilizes one whole episode's raw scores.
std::vector<float> StabilizeEpisode(const std::vector<float>& raw, const StabilizationOptions& options);

}  // namespace lift::reward
