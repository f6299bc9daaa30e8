// A child process with its stdout (and optionally stderr) on a pipe, read
// line by line with deadlines; killed and reaped on destruction. For the
// benchmark and the multi-process tests (which must never hang).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace lift::dds::probe {

class Subprocess {
 public:
  // argv[0] is the program path. `env` entries are added to the environment.
  // stderr goes to `stderr_path` when non-empty, else it is inherited.
  Subprocess(const std::vector<std::string>& argv, const std::map<std::string, std::string>& env = {},
             const std::string& stderr_path = "");
  ~Subprocess();
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  // Next stdout line, or nullopt at EOF or when `timeout` passes.
  std::optional<std::string> ReadLine(std::chrono::milliseconds timeout);
  // Reads lines until one contains `needle` (returned) or the timeout passes.
  std::optional<std::string> WaitForLine(const std::string& needle, std::chrono::milliseconds timeout);
  // Every line read so far.
  const std::vector<std::string>& lines() const { return lines_; }
  // Waits for exit up to `timeout`, then kills. Returns the exit code, or
  // 128+signal, or -1 if it had to be killed.
  int Wait(std::chrono::milliseconds timeout);
  void Kill(int signal);
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffer_;
  bool eof_ = false;
  bool reaped_ = false;
  int exit_code_ = -1;
  std::vector<std::string> lines_;
};

}  // namespace lift::dds::probe
