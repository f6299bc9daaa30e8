// Aggregating evaluations as the paper reports them and writing them out.
//
// A method is trained with several training seeds; each seed's policy is
// evaluated at several checkpoints (the paper: after iterations 260, 280,
// 300). Per seed, the success rate of a task is the mean over its
// checkpoints; the method's number is the mean over seeds with the standard
// error (sample standard deviation / sqrt(seeds); 0 with one seed), per task
// and for the mean over tasks.
#pragma once

#include <string>
#include <vector>

#include "lift/eval/evaluator.h"

namespace lift::eval {

// The checkpoints of one training seed.
struct SeedRuns {
  std::string seed_label;       // e.g. "seed1"
  std::vector<RunResult> runs;  // one per checkpoint, same task list
};

struct Estimate {
  double mean = 0;
  double se = 0;
  int n = 0;
};

struct MethodSummary {
  std::string method;
  std::vector<std::string> tasks;
  std::vector<std::string> instructions;
  std::vector<std::vector<double>> seed_task_rate;  // [seed][task], mean over checkpoints
  std::vector<double> seed_mean;                    // [seed], mean over tasks
  std::vector<Estimate> task;                       // over seeds
  Estimate overall;                                 // over seeds of seed_mean
  int checkpoints = 0;                              // per seed (the most of any seed)
  int episodes = 0;                                 // per task and checkpoint
};

// Mean and standard error of values (se = 0 for fewer than two).
Estimate MeanSe(const std::vector<double>& values);

// Throws std::invalid_argument when seeds are empty or their task lists differ.
MethodSummary Summarize(const std::string& method, const std::vector<SeedRuns>& seeds);

// "0.50 ± 0.03" (two decimals; "0.50" alone when n < 2).
std::string FormatEstimate(const Estimate& e);

// Markdown: a per-task table (tasks as rows, one column per seed, then
// mean ± SE) and the overall line.
std::string FormatMarkdown(const MethodSummary& summary);

// CSV files in `dir` (created): episodes.csv (every episode of every
// checkpoint), per_task.csv (per checkpoint and task), summary.csv (per task
// and "mean": mean, se, seeds) and summary.md. Files are written atomically.
void WriteReport(const std::string& dir, const std::vector<SeedRuns>& seeds, const MethodSummary& summary);

// "Did training beat the prior?": two evaluations (directories written by
// WriteReport) compared episode by episode. Rates are over all episodes of
// a directory (tasks x episodes x checkpoints); the standard errors are
// binomial, sqrt(p (1 - p) / n), and the difference's is the two combined
// (independent episodes). Episodes both directories hold (same task,
// episode index and world seed) are also compared in pairs: lift-eval
// keys each episode's sampling by the episode, so two policies or wordings
// meet the same world and random numbers there, and the paired standard
// error is the one that says whether they differ.
struct Comparison {
  std::vector<std::string> tasks;
  std::vector<double> baseline_task, candidate_task;  // per task
  double baseline = 0, candidate = 0;                 // over all episodes
  int baseline_episodes = 0, candidate_episodes = 0;
  double baseline_se = 0, candidate_se = 0, difference_se = 0;
  int paired_episodes = 0;                      // episodes present in both
  int candidate_only = 0, baseline_only = 0;    // of those: succeeded for one side only
  double paired_difference = 0, paired_se = 0;  // mean and SE of candidate - baseline over them
  double difference() const { return candidate - baseline; }
  double ratio() const;  // candidate / baseline (inf when 0)
};
// Throws std::runtime_error on a missing or malformed episodes.csv.
Comparison CompareEvaluations(const std::string& baseline_dir, const std::string& candidate_dir);
// Markdown table per task plus verdict lines: candidate >= min_rate, >=
// min_ratio x baseline, difference > sigmas standard errors (each "yes" or
// "NO"); the paired difference when every episode is paired; with within >
// 0, whether |difference| <= within (a wording check), with the 95 %
// interval of the difference (paired when it can be).
std::string FormatComparison(const Comparison& c, const std::string& baseline_name, const std::string& candidate_name,
                             double min_rate = 0.35, double min_ratio = 2.0, double sigmas = 3.0, double within = 0);

}  // namespace lift::eval
