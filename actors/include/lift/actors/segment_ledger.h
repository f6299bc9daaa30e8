// What an actor built, written down as it goes: a Sink<wire::Trajectory>
// in front of the actor's transport that keeps, per env, the segments
// built (the stream's next seq), written and refused, in a small text file
// rewritten in place before and after every write. Nothing is fsynced: the
// file survives the process (SIGKILL included), not the machine. With the
// learner's stream table (learner-streams.csv, lift/learner/arrivals.h) it
// closes the accounting across crashes: per stream (actor, env,
// incarnation) the learner saw, built = last seq received + 1 + the tail
// built after it (in flight when the actor died, or after the learner
// stopped); docs/reliability.md.
//
// File (<run_dir>/metrics/actor-<id>-<incarnation, 16 hex>.segments):
//   actor <id> incarnation <16 hex> envs <K>
//   <env> <built> <written> <failed>        (one line per env, fixed width)
// A file that cannot be opened or written is logged once and the ledger
// stops keeping it; the actor goes on either way.
// Thread-safe (one mutex); the inner sink is called outside it.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "lift/common/ports.h"
#include "lift/common/status.h"
#include "lift/dds/wire.h"

namespace lift::actors {

struct LedgerEnv {
  uint64_t built = 0;  // the stream's next seq: every seq below it was built
  uint64_t written = 0;
  uint64_t failed = 0;  // Writes the transport refused (the actor counts them dropped)
};

struct Ledger {
  uint32_t actor_id = 0;
  uint64_t incarnation = 0;
  std::vector<LedgerEnv> envs;
};

// "<dir>/actor-<id>-<incarnation as 16 hex digits>.segments".
std::string LedgerPath(const std::string& dir, uint32_t actor_id, uint64_t incarnation);
// Parses a ledger file's text; InvalidArgument naming the line on a bad one.
Result<Ledger> ParseLedger(const std::string& text);

class SegmentLedger : public Sink<wire::Trajectory> {
 public:
  // `inner` outlives this object. Creates (truncates) the file at `path`.
  SegmentLedger(Sink<wire::Trajectory>& inner, std::string path, uint32_t actor_id, uint64_t incarnation, int num_envs);
  ~SegmentLedger() override;
  SegmentLedger(const SegmentLedger&) = delete;
  SegmentLedger& operator=(const SegmentLedger&) = delete;

  Status Write(const wire::Trajectory& item, std::chrono::nanoseconds deadline) override;
  Ledger Snapshot() const;

 private:
  void Persist();  // REQUIRES mutex_

  Sink<wire::Trajectory>& inner_;
  std::string path_;
  mutable std::mutex mutex_;
  Ledger ledger_;
  int fd_ = -1;  // -1: not kept (open or write failed)
};

}  // namespace lift::actors
