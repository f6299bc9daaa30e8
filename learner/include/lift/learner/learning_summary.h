// The "did it learn?" line at the end of a training run: the mean of the
// first and of the last iterations' reward and training success, side by
// side. Plain C++, no threads.
//
//   LearningSummary s;
//   s.Add({raw, stabilized_return, success});     // once per iteration
//   Log()->info("{}", s.ToString());
//   // "learning: iterations 1-10 vs 51-60 | reward raw -3.64 -> -3.22 | ...
//   //  | reward recall 0.42 -> 0.81 precision 0.50 -> 0.77"
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lift::learner {

struct IterationOutcome {
  double raw_reward = 0;         // mean raw VLM score per step
  double stabilized_return = 0;  // mean stabilized return per episode
  double success = 0;            // fraction of episodes whose simulator check fired
  // Does "earned stabilized reward" agree with "succeeded"? Episode counts
  // (summed, not averaged, over a window): recall = rewarded_successes /
  // successes, precision = rewarded_successes / rewarded.
  int rewarded_successes = 0;
  int successes = 0;
  int rewarded = 0;
};

class LearningSummary {
 public:
  // first_iteration: the number of the first iteration added (1, or the
  // resumed iteration + 1), only for the printed range.
  explicit LearningSummary(uint64_t first_iteration = 1) : first_iteration_(first_iteration) {}

  void Add(const IterationOutcome& outcome) { outcomes_.push_back(outcome); }
  size_t size() const { return outcomes_.size(); }

  // The window compared: a quarter of the iterations, 1..10.
  size_t Window() const;
  // Means over the first and the last Window() iterations (the same
  // iterations twice when there are fewer than 2 windows' worth).
  IterationOutcome First() const;
  IterationOutcome Last() const;
  // One line; "learning: no iterations" when none were added.
  std::string ToString() const;

 private:
  IterationOutcome Mean(size_t begin, size_t end) const;

  uint64_t first_iteration_;
  std::vector<IterationOutcome> outcomes_;
};

}  // namespace lift::learner
