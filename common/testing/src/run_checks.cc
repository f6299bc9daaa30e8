#include "lift/testing/run_checks.h"

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

namespace lift::testing {

std::vector<MetricsRow> ReadMetricsCsv(const std::string& path) {
  std::vector<MetricsRow> rows;
  std::ifstream f(path);
  std::string line;
  std::vector<std::string> header;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.empty()) continue;
    if (cells[0] == "step") {
      header = cells;
      continue;
    }
    if (header.empty() || cells.size() != header.size()) continue;  // partial line
    MetricsRow row;
    for (size_t i = 0; i < cells.size(); ++i) row[header[i]] = std::atof(cells[i].c_str());
    rows.push_back(row);
  }
  return rows;
}

double ExpectRowsBalance(const std::vector<MetricsRow>& rows) {
  double used = 0;
  for (const auto& row : rows) {
    EXPECT_EQ(row.at("segments/received"),
              row.at("segments/used") + row.at("segments/dropped") + row.at("segments/pending"))
        << "at step " << row.at("step");
    double reasons = 0;
    for (const auto& [k, v] : row) {
      if (k.rfind("dropped/", 0) == 0) reasons += v;
    }
    EXPECT_EQ(reasons, row.at("segments/dropped")) << "at step " << row.at("step");
    used += row.at("segments/used");
  }
  return used;
}

void ExpectEveryStepOnce(const std::vector<MetricsRow>& rows, size_t n) {
  ASSERT_EQ(rows.size(), n);
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("step"), static_cast<double>(i + 1)) << "a step twice or missing";
    EXPECT_EQ(rows[i].at("policy_version"), rows[i].at("step")) << "at step " << rows[i].at("step");
  }
}

std::optional<LearnerTotals> ParseLearnerTotals(const std::string& log) {
  static const std::regex line(
      "segments: received ([0-9]+) used ([0-9]+) dropped ([0-9]+) pending ([0-9]+) \\| sequence gaps ([0-9]+) "
      "before first ([0-9]+)");
  std::optional<LearnerTotals> last;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    LearnerTotals t;
    t.received = std::atof(m[1].str().c_str());
    t.used = std::atof(m[2].str().c_str());
    t.dropped = std::atof(m[3].str().c_str());
    t.pending = std::atof(m[4].str().c_str());
    t.seq_gaps = std::atof(m[5].str().c_str());
    t.before_first = std::atof(m[6].str().c_str());
    last = t;
  }
  return last;
}

ActorTotals ParseActorTotals(const std::string& log) {
  static const std::regex line("stopped: [0-9]+ env steps .*, ([0-9]+) episodes, ([0-9]+) segments, ([0-9]+) dropped");
  ActorTotals t;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator(); ++it) {
    t.segments_written += std::atof((*it)[2].str().c_str());
    t.segments_dropped += std::atof((*it)[3].str().c_str());
    ++t.stops;
  }
  return t;
}

}  // namespace lift::testing
