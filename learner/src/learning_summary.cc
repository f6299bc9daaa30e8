#include "lift/learner/learning_summary.h"

#include <algorithm>

#include <fmt/format.h>

namespace lift::learner {

size_t LearningSummary::Window() const { return std::clamp<size_t>(outcomes_.size() / 4, 1, 10); }

IterationOutcome LearningSummary::Mean(size_t begin, size_t end) const {
  IterationOutcome m;
  if (end <= begin) return m;
  for (size_t i = begin; i < end; ++i) {
    m.raw_reward += outcomes_[i].raw_reward;
    m.stabilized_return += outcomes_[i].stabilized_return;
    m.success += outcomes_[i].success;
    m.rewarded_successes += outcomes_[i].rewarded_successes;
    m.successes += outcomes_[i].successes;
    m.rewarded += outcomes_[i].rewarded;
  }
  const double n = static_cast<double>(end - begin);
  m.raw_reward /= n;
  m.stabilized_return /= n;
  m.success /= n;
  return m;
}

IterationOutcome LearningSummary::First() const { return Mean(0, std::min(Window(), outcomes_.size())); }

IterationOutcome LearningSummary::Last() const {
  const size_t w = std::min(Window(), outcomes_.size());
  return Mean(outcomes_.size() - w, outcomes_.size());
}

std::string LearningSummary::ToString() const {
  if (outcomes_.empty()) return "learning: no iterations";
  const size_t w = std::min(Window(), outcomes_.size());
  const uint64_t n = outcomes_.size();
  const IterationOutcome a = First();
  const IterationOutcome b = Last();
  auto ratio = [](int num, int den) { return den > 0 ? fmt::format("{:.2f}", double(num) / den) : std::string("n/a"); };
  return fmt::format(
      "learning: iterations {}-{} vs {}-{} | reward raw {:.3f} -> {:.3f} | stabilized return {:.4f} -> {:.4f} | "
      "success (train) {:.3f} -> {:.3f} | reward recall {} -> {} precision {} -> {}",
      first_iteration_, first_iteration_ + w - 1, first_iteration_ + n - w, first_iteration_ + n - 1, a.raw_reward,
      b.raw_reward, a.stabilized_return, b.stabilized_return, a.success, b.success,
      ratio(a.rewarded_successes, a.successes), ratio(b.rewarded_successes, b.successes),
      ratio(a.rewarded_successes, a.rewarded), ratio(b.rewarded_successes, b.rewarded));
}

}  // namespace lift::learner
