// Reward calibration: does "the episode earned stabilized reward" agree
// with "the simulator says the task succeeded"? And the one procedure that
// picks the stabilization window W and offset b (and the scale a) for any
// raw score kind (logit cosine, softmax) from whole scored episodes.
//
// An episode earns stabilized reward exactly when some trailing mean of its
// raw scores exceeds b (Eq. 2: d_t = a * max(mean_t - b, 0) > 0, and the
// first positive d_t is always a new record), so the decision depends on
// one number per episode and window: MaxTrailingMean(raw, W).
//
// CalibrateStabilization, given episodes with their raw per-step scores (the
// score of step t's window ending at s_{t+1}, as the reward server computes
// it) and the simulator's success label:
//   1. for each W in options.windows, every midpoint between consecutive
//      distinct MaxTrailingMean values is a candidate b;
//   2. each (W, b) is scored per task: recall = rewarded successes /
//      successes, precision = rewarded successes / rewarded episodes;
//   3. the chosen (W, b) meets both targets on the most tasks, ties broken by
//      the mean over tasks of F1, then by the smaller W;
//   4. a = options.target_return / the median stabilized return (a = 1) of
//      the rewarded successful episodes, so a success is worth about
//      target_return whatever the score kind's scale.
// Labels are never rewards: the simulator only judges the calibration.
// Plain C++, no torch, no threads.
#pragma once

#include <string>
#include <vector>

#include "lift/reward/stabilization.h"

namespace lift::reward {

// Confusion counts of "earned stabilized reward" vs "succeeded".
struct Agreement {
  int rewarded_successes = 0;    // true positives
  int rewarded_failures = 0;     // false positives
  int unrewarded_successes = 0;  // false negatives
  int unrewarded_failures = 0;   // true negatives

  void Add(bool rewarded, bool success);
  void Merge(const Agreement& other);
  int episodes() const;
  int successes() const { return rewarded_successes + unrewarded_successes; }
  int rewarded() const { return rewarded_successes + rewarded_failures; }
  // NaN when undefined (no successes / nothing rewarded).
  double recall() const;
  double precision() const;
  // Harmonic mean of recall and precision; 0 when either is 0 or undefined.
  double f1() const;
};

// max over t of mean(raw[max(0, t-W+1) .. t]); -inf for an empty episode.
double MaxTrailingMean(const std::vector<float>& raw, int window);
// The same maximum and the first t that reaches it (-1 for an empty episode).
struct TrailingMeanPeak {
  double value;
  int index;
};
TrailingMeanPeak PeakTrailingMean(const std::vector<float>& raw, int window);

// True when the stabilized rewards of the episode pay anything (> 0).
bool EarnsReward(const std::vector<float>& stabilized);

struct ScoredEpisode {
  int task = 0;            // 0..num_tasks-1 (lift::world::Setup order)
  bool success = false;    // the simulator's check fired at some step
  std::vector<float> raw;  // raw score of each step
  std::string source;      // "prior", "demo", "near-miss", "play", ...
};

struct CalibrationOptions {
  std::vector<int> windows = {4, 8, 16, 32, 50};
  double target_recall = 0.8;
  double target_precision = 0.7;
  int num_tasks = 8;
  double target_return = 1.0;  // stabilized return of a typical success
};

struct CalibrationCandidate {
  int window = 0;
  double b = 0;
  int tasks_meeting_targets = 0;
  double mean_f1 = 0;
  double mean_recall = 0;     // over tasks with a success (NaN-free mean)
  double mean_precision = 0;  // over tasks with a rewarded episode
};

struct CalibrationResult {
  StabilizationOptions options;  // the chosen window, b and a (enabled)
  CalibrationCandidate chosen;
  std::vector<Agreement> per_task;  // at the chosen values, all episodes
  Agreement all;
  // The best candidate of every window, for the report.
  std::vector<CalibrationCandidate> best_per_window;
};

// Agreement per task of the episodes under `options` (Eq. 2 applied).
std::vector<Agreement> MeasureAgreement(const std::vector<ScoredEpisode>& episodes, const StabilizationOptions& options,
                                        int num_tasks);

// Throws std::invalid_argument when there is no episode, no success, a task
// out of range, or an invalid window.
CalibrationResult CalibrateStabilization(const std::vector<ScoredEpisode>& episodes, const CalibrationOptions& options);

}  // namespace lift::reward
