#include "lift/common/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace lift {
namespace {

std::string Errno() { return std::strerror(errno); }

// Test seam: the countdown to an injected ENOSPC (0: none).
std::atomic<int> g_fail_write_in{0};

// fsync of the directory holding a renamed file: the rename itself survives
// a crash only once its directory entry is on disk.
void SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("cannot open directory '" + dir.string() + "': " + Errno());
  const int rc = ::fsync(fd);
  const std::string why = rc != 0 ? Errno() : "";
  ::close(fd);
  if (rc != 0) throw std::runtime_error("cannot fsync directory '" + dir.string() + "': " + why);
}

}  // namespace

void FailNthWriteForTesting(int n) { g_fail_write_in.store(n); }

void MakeDirs(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec && !std::filesystem::is_directory(path)) {
    throw std::runtime_error("cannot create directory '" + path + "': " + ec.message());
  }
}

void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  const std::filesystem::path target(path);
  if (target.has_parent_path()) MakeDirs(target.parent_path().string());
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot create '" + tmp + "': " + Errno());
  if (g_fail_write_in.load() > 0 && g_fail_write_in.fetch_sub(1) == 1) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(ENOSPC) + " (injected)");
  }
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = Errno();
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write '" + tmp + "': " + why);
    }
    done += static_cast<size_t>(n);
  }
  // fsync before rename: after a crash the file is either the old or the
  // complete new content, never a truncated one.
  if (::fsync(fd) != 0) {
    const std::string why = Errno();
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot fsync '" + tmp + "': " + why);
  }
  if (::close(fd) != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot close '" + tmp + "': " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = Errno();
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + why);
  }
  SyncDirectory(target.parent_path());
}

Result<std::string> ReadFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return Status::NotFound("no such file '" + path + "'");
    return Status::Internal("cannot open '" + path + "': " + Errno());
  }
  struct stat st {};
  std::string out;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) out.reserve(static_cast<size_t>(st.st_size));
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = Errno();
      ::close(fd);
      return Status::Internal("cannot read '" + path + "': " + why);
    }
    out.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  return out;
}

}  // namespace lift
