// Support for the multi-process tests: child processes of the real
// binaries with their output in a log file, shell commands, small file
// helpers. Test code only (linked by tests, never by a binary).
//
//   lift::testing::Child learner("learner", {bin + "/lift-learner", "--config", cfg}, dir + "/learner.log");
//   ...
//   EXPECT_TRUE(learner.Stop(SIGTERM, std::chrono::seconds(20)));
//   EXPECT_EQ(learner.ExitCode(), 0) << lift::testing::Tail(learner.log());
//
// Every wait is bounded by the caller's timeout; a Child still running at
// destruction is killed (SIGKILL) and reaped, so a failing test leaks nothing.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace lift::testing {

// The environment variable, or "" when unset.
std::string Env(const char* name);
// Where the project's binaries are: $LIFT_BIN_DIR (set by lift_add_test),
// else the directory of the running test executable (tests and binaries
// both land in build/bin).
std::string BinDir();
// The whole file ("" when it cannot be read).
std::string ReadFile(const std::string& path);
// The last `bytes` bytes of a file (for failure messages).
std::string Tail(const std::string& path, size_t bytes = 3000);
bool Exists(const std::string& path);

struct ShellResult {
  int rc = -1;      // exit code; 128 + signal when killed
  std::string out;  // stdout (and stderr, when folded in)
};
// Runs `command` through /bin/sh; stderr is folded into the output unless
// with_stderr is false (then it goes to the test's own stderr).
ShellResult Shell(const std::string& command, bool with_stderr = true);

// A child process running argv[0] (a path, no PATH lookup) with stdout and
// stderr in `log` (appended to, or truncated when append is false).
class Child {
 public:
  Child(std::string name, const std::vector<std::string>& argv, std::string log, bool append = true);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  bool Running();
  // Sends `sig` (unless it has exited already) and waits up to `timeout`
  // for the exit; true when it exited.
  bool Stop(int sig, std::chrono::milliseconds timeout);
  // Waits up to `timeout` for it to exit by itself; true when it did.
  bool WaitExit(std::chrono::milliseconds timeout);
  // The exit code when it exited normally, -1 otherwise.
  int ExitCode() const;
  bool Signaled() const;
  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }
  const std::string& log() const { return log_; }
  std::string LogText() const { return ReadFile(log_); }

 private:
  std::string name_;
  std::string log_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

}  // namespace lift::testing
