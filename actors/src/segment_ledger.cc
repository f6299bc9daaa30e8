#include "lift/actors/segment_ledger.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <utility>

#include "lift/common/logging.h"

namespace lift::actors {

std::string LedgerPath(const std::string& dir, uint32_t actor_id, uint64_t incarnation) {
  char name[64];
  std::snprintf(name, sizeof(name), "actor-%u-%016" PRIx64 ".segments", actor_id, incarnation);
  return dir + "/" + name;
}

Result<Ledger> ParseLedger(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  Ledger l;
  std::string word_actor, word_incarnation, word_envs, hex;
  size_t envs = 0;
  if (!std::getline(in, line)) return Status::InvalidArgument("ledger: empty");
  {
    std::istringstream head(line);
    if (!(head >> word_actor >> l.actor_id >> word_incarnation >> hex >> word_envs >> envs) || word_actor != "actor" ||
        word_incarnation != "incarnation" || word_envs != "envs" || envs > 4096) {
      return Status::InvalidArgument("ledger line 1: expected 'actor ID incarnation HEX envs K', got '" + line + "'");
    }
    l.incarnation = std::strtoull(hex.c_str(), nullptr, 16);
  }
  l.envs.resize(envs);
  for (size_t k = 0; k < envs; ++k) {
    if (!std::getline(in, line))
      return Status::InvalidArgument("ledger: " + std::to_string(envs) + " envs, fewer lines");
    std::istringstream row(line);
    size_t env = 0;
    LedgerEnv e;
    if (!(row >> env >> e.built >> e.written >> e.failed) || env != k) {
      return Status::InvalidArgument("ledger line " + std::to_string(k + 2) + ": expected 'ENV BUILT WRITTEN FAILED'");
    }
    l.envs[k] = e;
  }
  return l;
}

SegmentLedger::SegmentLedger(Sink<wire::Trajectory>& inner, std::string path, uint32_t actor_id, uint64_t incarnation,
                             int num_envs)
    : inner_(inner), path_(std::move(path)) {
  ledger_.actor_id = actor_id;
  ledger_.incarnation = incarnation;
  ledger_.envs.resize(static_cast<size_t>(std::max(0, num_envs)));
  fd_ = ::open(path_.c_str(), O_CREAT | O_WRONLY | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    Log()->warn("segment ledger {} not kept: {}", path_, std::strerror(errno));
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  Persist();
}

SegmentLedger::~SegmentLedger() {
  if (fd_ >= 0) ::close(fd_);
}

Status SegmentLedger::Write(const wire::Trajectory& item, std::chrono::nanoseconds deadline) {
  const size_t env = item.env_id;
  {
    // Before the write: a segment the learner may receive is always in the
    // file, even if the process dies right after the write.
    std::lock_guard<std::mutex> lock(mutex_);
    if (env < ledger_.envs.size()) {
      ledger_.envs[env].built = std::max(ledger_.envs[env].built, item.seq + 1);
      Persist();
    }
  }
  Status s = inner_.Write(item, deadline);
  std::lock_guard<std::mutex> lock(mutex_);
  if (env < ledger_.envs.size()) {
    ++(s.ok() ? ledger_.envs[env].written : ledger_.envs[env].failed);
    Persist();
  }
  return s;
}

Ledger SegmentLedger::Snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ledger_;
}

void SegmentLedger::Persist() {
  if (fd_ < 0) return;
  // Fixed-width numbers: the file's length never changes, so one pwrite
  // at offset 0 replaces it whole (no truncation a kill could cut short).
  std::string text;
  char buf[96];
  std::snprintf(buf, sizeof(buf), "actor %u incarnation %016" PRIx64 " envs %zu\n", ledger_.actor_id,
                ledger_.incarnation, ledger_.envs.size());
  text += buf;
  for (size_t k = 0; k < ledger_.envs.size(); ++k) {
    const LedgerEnv& e = ledger_.envs[k];
    std::snprintf(buf, sizeof(buf), "%4zu %20" PRIu64 " %20" PRIu64 " %20" PRIu64 "\n", k, e.built, e.written,
                  e.failed);
    text += buf;
  }
  if (::pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    Log()->warn("segment ledger {} not kept from now on: {}", path_, std::strerror(errno));
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace lift::actors
