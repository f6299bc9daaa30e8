// Turning one start state's scene into a proposal: prompt -> backend ->
// parser, with retries, the builtin fallback, and the run's cache.
//
//   Resolve(scene):
//     current proposal has this scene, or repropose is off, or the
//       request may not repropose, or the start state already has
//       max_reproposals + 1 proposed scenes                    -> kUnchanged
//     the cache has this backend's proposal for this scene   -> kCached (revision + 1)
//     else Propose(): ask, parse; rejected or failed -> ask again up to
//       reply_retries times; then the builtin answers (fallback) or kFailed.
//       A rejected reply is logged (warn) with its reason and the raw reply
//       (ReplyExcerpt, kLoggedReplyBytes) and counted rejected.<reason>.
//     a new or re-used proposal is appended to the cache before it is returned.
//
// Counters (Status values): requests, successes, retries,
// rejected.<empty|nothing|too_long|refusal|question|no_action|no_target>
// (RejectReason, parser.h), backend_error.<reason>,
// fallbacks, failed, cache_hits, unchanged, changed_kept (a changed scene
// not re-proposed because of the bound). Thread-safe; callers must not
// resolve the same start state on two threads at once (the service queue
// guarantees it) or revisions may repeat.
#pragma once

#include <memory>
#include <string>

#include "lift/common/counters.h"
#include "lift/proposer/backend.h"
#include "lift/proposer/store.h"

namespace lift::proposer {

struct ProposerOptions {
  ParseOptions parse;
  int reply_retries = 2;
  bool fallback_to_builtin = true;
  bool repropose_changed_scenes = true;
  int max_reproposals = 1;
};

struct StartStateScene {
  std::string start_state;  // "<setup>/<world_seed>"
  std::string setup;
  uint32_t world_seed = 0;
  SceneText scene;
  // false: a changed scene never replaces the current proposal (the
  // service sets it for an actor's later, episode-start scenes).
  bool may_repropose = true;
};

struct Resolution {
  enum class Outcome { kUnchanged, kCached, kProposed, kFailed } outcome = Outcome::kFailed;
  Proposal proposal;  // valid unless kFailed
  Status status;      // why, when kFailed
};
const char* OutcomeName(Resolution::Outcome outcome);

class Proposer {
 public:
  // store and counters are borrowed and must outlive the Proposer.
  Proposer(std::unique_ptr<Backend> backend, const BuiltinOptions& fallback, const ProposerOptions& options,
           ProposalStore* store, Counters* counters);

  // Asks the backend (retries, fallback); does not touch the cache.
  // Unavailable when every attempt failed and fallback is off.
  Result<Proposal> Propose(const StartStateScene& request);
  // The cache-aware path (see above).
  Resolution Resolve(const StartStateScene& request);

  Backend& backend() { return *backend_; }
  ProposalStore& store() { return *store_; }
  void Cancel() { backend_->Cancel(); }

 private:
  std::unique_ptr<Backend> backend_;
  BuiltinBackend fallback_;
  ProposerOptions options_;
  ProposalStore* store_;
  Counters* counters_;
};

// How much of a rejected reply the log shows.
constexpr size_t kLoggedReplyBytes = 300;

// A reply for one log line: newlines as "\n", cut after max_bytes (at a
// UTF-8 boundary) with the full size noted.
std::string ReplyExcerpt(const std::string& reply, size_t max_bytes);

}  // namespace lift::proposer
