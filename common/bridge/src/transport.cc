#include "lift/bridge/transport.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

namespace lift::bridge {
namespace {

std::string Errno(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

int RemainingMs(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return left.count() <= 0 ? 0 : static_cast<int>(std::min<int64_t>(left.count(), 1 << 30));
}

// Waits until fd is ready for `events` or the deadline passes.
Status WaitReady(int fd, short events, Clock::time_point deadline, const char* what) {
  while (true) {
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, RemainingMs(deadline));
    if (n > 0) {
      if ((p.revents & POLLNVAL) != 0) return Status::Internal(std::string(what) + ": not an open socket");
      return Status::Ok();  // ready, hung up or in error: the send/recv says which
    }
    if (n == 0) return Status::Timeout(std::string(what) + ": no answer before the deadline");
    if (errno != EINTR) return Status::Internal(Errno("poll"));
  }
}

Status WriteAll(int fd, const char* data, size_t size, Clock::time_point deadline) {
  size_t done = 0;
  while (done < size) {
    if (Status s = WaitReady(fd, POLLOUT, deadline, "write"); !s.ok()) return s;
    const ssize_t n = ::send(fd, data + done, size - done, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) {
      if (errno == EPIPE || errno == ECONNRESET) return Status::Closed("the environment closed the connection");
      return Status::Internal(Errno("send"));
    }
  }
  return Status::Ok();
}

Status ReadAll(int fd, char* data, size_t size, Clock::time_point deadline, bool first) {
  size_t done = 0;
  while (done < size) {
    if (Status s = WaitReady(fd, POLLIN, deadline, "read"); !s.ok()) return s;
    const ssize_t n = ::recv(fd, data + done, size - done, MSG_DONTWAIT);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n == 0) {
      if (first && done == 0) return Status::Closed("the environment closed the connection");
      return Status::InvalidArgument("message cut off after " + std::to_string(done) + " of " + std::to_string(size) +
                                     " bytes");
    } else if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) {
      if (errno == ECONNRESET) return Status::Closed("the environment reset the connection");
      return Status::Internal(Errno("recv"));
    }
  }
  return Status::Ok();
}

}  // namespace

void Fd::Reset() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status WriteMessage(int fd, const google::protobuf::MessageLite& message, Clock::time_point deadline) {
  std::string body;
  if (!message.SerializeToString(&body)) return Status::Internal("cannot serialize " + message.GetTypeName());
  if (body.size() > kMaxMessageBytes)
    return Status::InvalidArgument("message of " + std::to_string(body.size()) + " bytes");
  const uint32_t n = static_cast<uint32_t>(body.size());
  const char header[4] = {static_cast<char>(n & 0xff), static_cast<char>((n >> 8) & 0xff),
                          static_cast<char>((n >> 16) & 0xff), static_cast<char>((n >> 24) & 0xff)};
  if (Status s = WriteAll(fd, header, 4, deadline); !s.ok()) return s;
  return WriteAll(fd, body.data(), body.size(), deadline);
}

Status ReadMessage(int fd, google::protobuf::MessageLite* message, Clock::time_point deadline) {
  unsigned char header[4];
  if (Status s = ReadAll(fd, reinterpret_cast<char*>(header), 4, deadline, true); !s.ok()) return s;
  const uint32_t n = header[0] | (header[1] << 8) | (header[2] << 16) | (static_cast<uint32_t>(header[3]) << 24);
  if (n > kMaxMessageBytes) {
    return Status::InvalidArgument("a message length of " + std::to_string(n) + " bytes (max " +
                                   std::to_string(kMaxMessageBytes) + "): not a framed message");
  }
  std::string body(n, '\0');
  if (Status s = ReadAll(fd, body.data(), n, deadline, false); !s.ok()) return s;
  if (!message->ParseFromString(body)) {
    return Status::InvalidArgument("a " + std::to_string(n) + "-byte body that is no " + message->GetTypeName());
  }
  return Status::Ok();
}

ChildProcess::ChildProcess(const std::string& command) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    throw std::runtime_error(Errno("environment bridge: socketpair"));
  }
  Fd parent(sv[0]);
  Fd child(sv[1]);
  // Everything the child needs, prepared before fork (only async-signal-safe
  // calls after it: this process has threads).
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "LIFT_BRIDGE_FD=", 15) != 0) env_strings.emplace_back(*e);
  }
  env_strings.emplace_back("LIFT_BRIDGE_FD=3");
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::string sh = "/bin/sh", dash_c = "-c", cmd = command;
  char* argv[] = {sh.data(), dash_c.data(), cmd.data(), nullptr};
  const pid_t parent_pid = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(Errno("environment bridge: fork"));
  if (pid == 0) {
    ::setpgid(0, 0);
    // SIGKILL when the forking thread ends (the actor's Run thread, which
    // outlives its environments) or the process dies.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent_pid) ::_exit(126);  // the parent is already gone
    // dup2 clears FD_CLOEXEC on 3; when the socket already is fd 3, clear it by hand.
    if (child.get() == 3 ? ::fcntl(3, F_SETFD, 0) < 0 : ::dup2(child.get(), 3) < 0) ::_exit(126);
    ::execve(argv[0], argv, envp.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);  // also here: no race with a kill before the child ran
  pid_ = pid;
  socket_ = std::move(parent);
}

ChildProcess::~ChildProcess() { Stop(); }

bool ChildProcess::WaitExited(std::chrono::milliseconds timeout, std::string* description) {
  const auto until = Clock::now() + timeout;
  while (!Exited(description) && Clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return Exited(description);
}

bool ChildProcess::Exited(std::string* description) {
  if (!reaped_ && pid_ > 0) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      if (WIFEXITED(status)) exit_ = "exit code " + std::to_string(WEXITSTATUS(status));
      if (WIFSIGNALED(status)) exit_ = "killed by signal " + std::to_string(WTERMSIG(status));
    }
  }
  if (reaped_ && description) *description = exit_;
  return reaped_;
}

void ChildProcess::Stop(std::chrono::milliseconds grace) {
  socket_.Reset();  // a well-behaved environment exits on EOF
  if (pid_ <= 0 || Exited(nullptr)) return;
  ::kill(-pid_, SIGTERM);
  const auto until = Clock::now() + grace;
  while (Clock::now() < until) {
    if (Exited(nullptr)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(-pid_, SIGKILL);  // the group: what the environment started too
  if (!Exited(nullptr)) {
    int status = 0;
    ::waitpid(pid_, &status, 0);  // SIGKILL cannot be ignored: this returns
    reaped_ = true;
    exit_ = "killed by signal 9";
  }
}

Result<Fd> ConnectUnix(const std::string& path, Clock::time_point deadline) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof(addr.sun_path)) return Status::InvalidArgument("socket path too long: " + path);
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  std::string last;
  do {
    Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd.valid()) return Status::Internal(Errno("socket"));
    if (::connect(fd.get(), reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) return Result<Fd>(std::move(fd));
    last = Errno(("connect " + path).c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (Clock::now() < deadline);
  return Status::Unavailable(last + " (until the deadline)");
}

}  // namespace lift::bridge
