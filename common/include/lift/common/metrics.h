// Scalar metrics to TensorBoard event files and CSV, under one directory:
//   <dir>/events.out.tfevents.<time>.<host>.<role>   (TFRecord framing, CRC32C)
//   <dir>/<role>.csv                                  (step, wall_time, one column per tag)
// CSV columns are fixed by the first Write; later new tags go to TensorBoard
// only and are logged once. Not thread-safe: one writer per thread.
#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace lift {

class MetricsWriter {
 public:
  // Throws std::runtime_error if the directory cannot be created or written.
  MetricsWriter(const std::string& directory, const std::string& role);
  ~MetricsWriter();
  // Appends one row / one Event with all scalars at `step`; flushes.
  void Write(int64_t step, const std::map<std::string, double>& scalars);
  // A resumed run re-does the iterations after its checkpoint: drops the
  // CSV rows with a step above `step`, and the events above it from the
  // earlier processes' event files of this role (each rewritten
  // atomically; a record a killed process cut short goes too), so no step
  // appears twice in either. Returns the number of CSV rows dropped.
  int DropRowsAfter(int64_t step);
  const std::string& event_file() const { return event_path_; }
  const std::string& csv_file() const { return csv_path_; }

 private:
  void WriteRecord(const std::string& data);
  void TrimEarlierEventFiles(int64_t step);
  std::string role_;
  std::string event_path_;
  std::string csv_path_;
  std::ofstream events_;
  std::ofstream csv_;
  std::vector<std::string> csv_columns_;
  bool header_written_ = false;  // CSV header present (new file or reopened)
  bool warned_new_tag_ = false;
};

// Reads back every scalar of a TensorBoard event file (tests, plots):
// tag -> (step, value) in file order. Throws on a bad CRC or framing.
std::map<std::string, std::vector<std::pair<int64_t, double>>> ReadEventFile(const std::string& path);

// CRC32C (Castagnoli) and TFRecord's masked form.
uint32_t Crc32c(const void* data, size_t n);
uint32_t MaskedCrc32c(const void* data, size_t n);

}  // namespace lift
