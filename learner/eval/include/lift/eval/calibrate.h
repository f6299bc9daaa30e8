// `lift-eval calibrate`: the reward calibration of a run, measured on whole
// episodes of the kind the learner sees (they run to the time limit; success
// does not end them) and scored as the reward server scores them.
//
// Episodes per setup, on the run's training world seeds (never evaluation
// seeds): rollouts of the behaviour prior (the policy PPO starts from) and
// scripted episodes that keep acting after success (demonstrators), that
// never succeed (near-misses) and task-agnostic play. Every step's raw score
// is the score of the H-frame window ending at s_{t+1} (frame 0 replicated in
// front, as the actors' first segment) against the setup's instruction, for
// the configured reward.score (logit, or softmax against the other setups'
// instructions). lift::reward::CalibrateStabilization then picks W, b and a;
// the report gives recall and precision per task on the prior's rollouts
// (the target: recall >= 0.8, precision >= 0.7) and on every source.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lift/reward/calibration.h"
#include "lift/world/world.h"

namespace lift::config {
class RunConfig;
}

namespace lift::eval {

struct CalibrationRunOptions {
  std::string prior_path;               // behaviour prior blob (lift-prior train)
  int prior_episodes_per_setup = 24;    // rollouts of the prior
  int scripted_episodes_per_setup = 3;  // of each scripted kind
  int parallel_envs = 8;
  uint64_t seed = 1;
  std::string out_dir;  // report.md, calibration.textproto, episodes.csv
  // Per task, up to this many of the prior's rollouts where the reward and
  // the simulator disagree at the chosen values (missed successes first,
  // then rewarded failures) are written to <out_dir>/disagreements/: the
  // whole episode as a GIF and a PNG sheet of the 24 frames around its key
  // step (the first success, or the peak of the trailing mean). 0: none
  // (keeping the frames costs ~2.4 MB per prior rollout).
  int disagreements_per_task = 0;
  // Writes <out_dir>/scores.csv: every step of every episode scored (logit)
  // against every setup's instruction, for offline study of the scores.
  bool write_scores = false;
};

struct CalibrationRun {
  lift::reward::CalibrationResult result;      // fitted on every episode
  std::vector<lift::reward::Agreement> prior;  // per task, the prior's rollouts only
  std::vector<lift::reward::ScoredEpisode> episodes;
  std::string report_path;
  std::string snippet_path;  // reward { stabilization { ... } }
};

// Records, scores and calibrates; writes the report. Throws
// std::runtime_error / std::invalid_argument on missing models or bad options.
CalibrationRun RunCalibration(const lift::config::RunConfig& cfg, const CalibrationRunOptions& o);

// The prior's rollouts per task under the given stabilization (recall and
// precision of the values a run would use).
std::vector<lift::reward::Agreement> PriorAgreement(const std::vector<lift::reward::ScoredEpisode>& episodes,
                                                    const lift::reward::StabilizationOptions& options);

}  // namespace lift::eval
