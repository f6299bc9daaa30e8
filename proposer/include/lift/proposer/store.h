// The proposal cache of a run: one JSON object per line in
// <run_dir>/proposals.jsonl, appended (and fsynced) as proposals are made.
//
// Each line is a Proposal (field names as below). The current proposal of a
// start state is its last line with the running backend's key; lines of
// other backend configurations are kept but not used (a run restarted with
// another model proposes again, with a higher revision). A truncated last
// line (crash while appending) is skipped with a warning.
//
// Thread-safe.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/proposer/prompt.h"

namespace lift::proposer {

struct Proposal {
  std::string start_state;  // "<setup>/<world_seed>" (Task.task_id)
  std::string setup;
  uint32_t world_seed = 0;
  SceneText scene;
  std::string instruction;
  std::vector<std::string> negatives;
  std::string backend;      // who answered: "builtin", "openai", "file"
  std::string backend_key;  // the configured backend's Key() (also on fallback)
  uint64_t prompt_hash = 0;
  uint32_t revision = 0;
  bool fallback = false;  // the builtin answered for a failing backend
  int attempts = 0;       // backend asks it took
  std::string raw_reply;
  double unix_time = 0;
};

// One JSON line (no newline) and back; InvalidArgument on a bad line.
std::string ProposalToJson(const Proposal& p);
Result<Proposal> ProposalFromJson(const std::string& line);
// All proposals of a cache file in order; missing file = empty. Lines that
// do not parse are skipped and counted in *bad_lines (may be null).
std::vector<Proposal> ReadProposalFile(const std::string& path, int* bad_lines);

class ProposalStore {
 public:
  // Loads `path` (missing = empty) for backend `backend_key`; creates the
  // parent directory. Throws std::runtime_error when it cannot be read.
  ProposalStore(const std::string& path, const std::string& backend_key);

  // Current proposals (this backend key), sorted by start state.
  std::vector<Proposal> Current() const;
  std::optional<Proposal> CurrentFor(const std::string& start_state) const;
  // A proposal of this backend for exactly this scene and prompt.
  std::optional<Proposal> Find(const std::string& start_state, const SceneText& scene, uint64_t prompt_hash) const;
  // Distinct scenes this backend has proposals for, for the start state.
  int SceneCount(const std::string& start_state) const;
  // Highest revision of the start state over every backend (-1: none).
  int64_t MaxRevision(const std::string& start_state) const;
  // Appends and makes it current. Internal on an I/O failure.
  Status Append(const Proposal& proposal);

  const std::string& path() const { return path_; }
  const std::string& backend_key() const { return backend_key_; }
  int other_backend_lines() const { return other_backend_lines_; }
  int bad_lines() const { return bad_lines_; }

 private:
  static std::string SceneKey(const std::string& start_state, const SceneText& scene, uint64_t prompt_hash);
  void Index(const Proposal& p);

  std::string path_;
  std::string backend_key_;
  mutable std::mutex mutex_;
  std::map<std::string, Proposal> current_;
  std::map<std::string, Proposal> by_scene_;
  std::map<std::string, int64_t> max_revision_;
  std::map<std::string, int> scene_count_;
  int other_backend_lines_ = 0;
  int bad_lines_ = 0;
};

}  // namespace lift::proposer
