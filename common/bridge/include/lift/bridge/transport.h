// The environment bridge's transport (docs/bridge.md): length-prefixed
// protobuf messages over a stream socket, every read and write under a
// deadline, and the child process that serves them.
//
//   Framing: 4-byte little-endian length, then the serialized message.
//   A length above kMaxMessageBytes, a short read or an unparsable body is
//   InvalidArgument; a closed peer is Closed; a passed deadline is Timeout.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <string>

#include <google/protobuf/message_lite.h>

#include "lift/common/status.h"

namespace lift::bridge {

using Clock = std::chrono::steady_clock;

// 256x256 RGB frames for 256 envs plus headroom; anything larger is garbage.
inline constexpr uint32_t kMaxMessageBytes = 64u << 20;

// An owned file descriptor (closed on destruction).
class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { Reset(); }
  Fd(Fd&& o) noexcept : fd_(o.Release()) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) {
      Reset();
      fd_ = o.Release();
    }
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  int Release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void Reset();

 private:
  int fd_ = -1;
};

// Writes one framed message before `deadline`.
Status WriteMessage(int fd, const google::protobuf::MessageLite& message, Clock::time_point deadline);
// Reads one framed message before `deadline` into `message`.
Status ReadMessage(int fd, google::protobuf::MessageLite* message, Clock::time_point deadline);

// A child process running `command` under /bin/sh, in its own process
// group (so a stop reaches what it started: MineDojo's Minecraft JVM), with
// one end of a Unix socketpair as fd 3 and LIFT_BRIDGE_FD=3 in its
// environment; stdout/stderr are inherited (the environment's own logs).
// The child gets SIGKILL if this process dies (PR_SET_PDEATHSIG).
class ChildProcess {
 public:
  // Throws std::runtime_error when the socketpair or fork fails. A command
  // that cannot run shows as an early exit (the shell's 127).
  explicit ChildProcess(const std::string& command);
  // Stop(): SIGTERM to the group, up to 2 s, then SIGKILL.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  int socket() const { return socket_.get(); }
  pid_t pid() const { return pid_; }
  // True once the child exited; `description` then says how ("exit code 1",
  // "killed by signal 9").
  bool Exited(std::string* description);
  // The same, waiting up to `timeout` for the exit (the socket closes a
  // moment before the process can be reaped).
  bool WaitExited(std::chrono::milliseconds timeout, std::string* description);
  void Stop(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));

 private:
  Fd socket_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  std::string exit_;
};

// Connects to a listening Unix socket at `path`, retrying until deadline.
Result<Fd> ConnectUnix(const std::string& path, Clock::time_point deadline);

}  // namespace lift::bridge
