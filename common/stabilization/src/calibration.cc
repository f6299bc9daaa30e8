#include "lift/reward/calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lift::reward {

void Agreement::Add(bool rewarded, bool success) {
  if (rewarded && success)
    ++rewarded_successes;
  else if (rewarded)
    ++rewarded_failures;
  else if (success)
    ++unrewarded_successes;
  else
    ++unrewarded_failures;
}

void Agreement::Merge(const Agreement& o) {
  rewarded_successes += o.rewarded_successes;
  rewarded_failures += o.rewarded_failures;
  unrewarded_successes += o.unrewarded_successes;
  unrewarded_failures += o.unrewarded_failures;
}

int Agreement::episodes() const {
  return rewarded_successes + rewarded_failures + unrewarded_successes + unrewarded_failures;
}

double Agreement::recall() const { return successes() ? double(rewarded_successes) / successes() : std::nan(""); }

double Agreement::precision() const { return rewarded() ? double(rewarded_successes) / rewarded() : std::nan(""); }

double Agreement::f1() const {
  const double r = recall(), p = precision();
  if (!(r > 0) || !(p > 0)) return 0.0;
  return 2 * r * p / (r + p);
}

TrailingMeanPeak PeakTrailingMean(const std::vector<float>& raw, int window) {
  TrailingMeanPeak peak{-std::numeric_limits<double>::infinity(), -1};
  double sum = 0;
  for (size_t t = 0; t < raw.size(); ++t) {
    sum += raw[t];
    if (t >= size_t(window)) sum -= raw[t - size_t(window)];
    const size_t n = std::min(t + 1, size_t(window));
    const double mean = sum / double(n);
    if (mean > peak.value) peak = {mean, int(t)};
  }
  return peak;
}

double MaxTrailingMean(const std::vector<float>& raw, int window) { return PeakTrailingMean(raw, window).value; }

bool EarnsReward(const std::vector<float>& stabilized) {
  return std::any_of(stabilized.begin(), stabilized.end(), [](float r) { return r > 0; });
}

std::vector<Agreement> MeasureAgreement(const std::vector<ScoredEpisode>& episodes, const StabilizationOptions& options,
                                        int num_tasks) {
  std::vector<Agreement> per_task(size_t(std::max(num_tasks, 0)));
  for (const ScoredEpisode& e : episodes) {
    if (e.task < 0 || e.task >= num_tasks) {
      throw std::invalid_argument("episode task " + std::to_string(e.task) + " outside 0.." +
                                  std::to_string(num_tasks - 1));
    }
    per_task[size_t(e.task)].Add(EarnsReward(StabilizeEpisode(e.raw, options)), e.success);
  }
  return per_task;
}

namespace {

// Scores one (W, b): the episodes' maxima for W are precomputed.
CalibrationCandidate Score(const std::vector<ScoredEpisode>& episodes, const std::vector<double>& maxima, int window,
                           double b, const CalibrationOptions& o) {
  std::vector<Agreement> per_task(size_t(o.num_tasks));
  for (size_t i = 0; i < episodes.size(); ++i) {
    per_task[size_t(episodes[i].task)].Add(maxima[i] > b, episodes[i].success);
  }
  CalibrationCandidate c;
  c.window = window;
  c.b = b;
  int with_success = 0, with_reward = 0;
  for (const Agreement& a : per_task) {
    if (a.successes() > 0) {
      ++with_success;
      c.mean_recall += a.recall();
      c.mean_f1 += a.f1();
      const bool precise = a.rewarded() > 0 && a.precision() >= o.target_precision;
      if (a.recall() >= o.target_recall && precise) ++c.tasks_meeting_targets;
    }
    if (a.rewarded() > 0) {
      ++with_reward;
      c.mean_precision += a.precision();
    }
  }
  if (with_success) {
    c.mean_recall /= with_success;
    c.mean_f1 /= with_success;
  }
  if (with_reward) c.mean_precision /= with_reward;
  return c;
}

bool Better(const CalibrationCandidate& x, const CalibrationCandidate& y) {
  if (x.tasks_meeting_targets != y.tasks_meeting_targets) {
    return x.tasks_meeting_targets > y.tasks_meeting_targets;
  }
  if (std::fabs(x.mean_f1 - y.mean_f1) > 1e-12) return x.mean_f1 > y.mean_f1;
  return x.window < y.window;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

CalibrationResult CalibrateStabilization(const std::vector<ScoredEpisode>& episodes, const CalibrationOptions& o) {
  if (episodes.empty()) throw std::invalid_argument("calibration needs scored episodes");
  if (o.windows.empty()) throw std::invalid_argument("calibration needs at least one window");
  bool any_success = false;
  for (const ScoredEpisode& e : episodes) {
    if (e.task < 0 || e.task >= o.num_tasks) {
      throw std::invalid_argument("episode task " + std::to_string(e.task) + " outside 0.." +
                                  std::to_string(o.num_tasks - 1));
    }
    any_success = any_success || e.success;
  }
  if (!any_success) throw std::invalid_argument("calibration needs at least one successful episode");

  CalibrationResult result;
  bool have = false;
  for (int w : o.windows) {
    if (w < 1) throw std::invalid_argument("calibration window must be >= 1");
    std::vector<double> maxima;
    maxima.reserve(episodes.size());
    for (const ScoredEpisode& e : episodes) maxima.push_back(MaxTrailingMean(e.raw, w));
    std::vector<double> sorted = maxima;
    std::sort(sorted.begin(), sorted.end());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    CalibrationCandidate best_w;
    bool have_w = false;
    for (size_t i = 0; i + 1 < sorted.size(); ++i) {
      if (!std::isfinite(sorted[i]) || !std::isfinite(sorted[i + 1])) continue;
      const CalibrationCandidate c = Score(episodes, maxima, w, 0.5 * (sorted[i] + sorted[i + 1]), o);
      if (!have_w || Better(c, best_w)) {
        best_w = c;
        have_w = true;
      }
    }
    if (!have_w) continue;  // every episode has the same maximum: nothing separates them
    result.best_per_window.push_back(best_w);
    if (!have || Better(best_w, result.chosen)) {
      result.chosen = best_w;
      have = true;
    }
  }
  if (!have) throw std::invalid_argument("no offset separates the episodes (all scores equal)");

  StabilizationOptions unit;
  unit.a = 1.0;
  unit.b = result.chosen.b;
  unit.window = result.chosen.window;
  unit.enabled = true;
  std::vector<double> returns;
  for (const ScoredEpisode& e : episodes) {
    if (!e.success) continue;
    double ret = 0;
    for (float r : StabilizeEpisode(e.raw, unit)) ret += r;
    if (ret > 0) returns.push_back(ret);
  }
  const double median = Median(returns);
  result.options = unit;
  result.options.a = median > 0 ? o.target_return / median : 1.0;
  result.per_task = MeasureAgreement(episodes, result.options, o.num_tasks);
  for (const Agreement& a : result.per_task) result.all.Merge(a);
  return result;
}

}  // namespace lift::reward
