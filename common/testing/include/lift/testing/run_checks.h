// Checks the multi-process suites make on a finished (or running) training
// run, from what the processes leave on disk: the learner's metrics CSV and
// the closing lines of the learner's and the actors' logs. The Expect*
// functions add GoogleTest failures naming the row; the Parse* functions
// return nullopt when the line is not (yet) there.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace lift::testing {

using MetricsRow = std::map<std::string, double>;

// The learner's metrics CSV as rows of column -> value (a partial last line
// is skipped).
std::vector<MetricsRow> ReadMetricsCsv(const std::string& path);

// Every row: received = used + dropped + pending, and the dropped reasons
// add up to dropped. Returns the segments used over all rows.
double ExpectRowsBalance(const std::vector<MetricsRow>& rows);

// Exactly steps 1..n, each once and in order, with policy_version == step
// (a run whose learner never lost a version).
void ExpectEveryStepOnce(const std::vector<MetricsRow>& rows, size_t n);

// The learner's closing accounting line ("segments: received R used U
// dropped D pending P | sequence gaps G before first F"), the last in LOG.
struct LearnerTotals {
  double received = 0, used = 0, dropped = 0, pending = 0, seq_gaps = 0, before_first = 0;
};
std::optional<LearnerTotals> ParseLearnerTotals(const std::string& log);

// An actor's closing line ("stopped: ... E episodes, S segments, D
// dropped"), summed over every such line in LOG (one per process start).
struct ActorTotals {
  double segments_written = 0, segments_dropped = 0;
  int stops = 0;
};
ActorTotals ParseActorTotals(const std::string& log);

}  // namespace lift::testing
