#include "lift/proposer/proposer.h"

#include <chrono>

#include "lift/common/logging.h"

namespace lift::proposer {
namespace {

double UnixNow() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

std::string ErrorReason(const Status& s) {
  // Messages of the openai client start with a reason key ("bad_json: ...").
  const std::string& m = s.message();
  const size_t colon = m.find(':');
  if (s.IsInvalidArgument() && colon != std::string::npos && colon < 20 && m.find(' ') > colon) {
    return m.substr(0, colon);
  }
  switch (s.code()) {
    case Status::Code::kTimeout: return "timeout";
    case Status::Code::kUnavailable: return "unavailable";
    case Status::Code::kNotFound: return "not_found";
    case Status::Code::kClosed: return "closed";
    default: return "other";
  }
}

}  // namespace

std::string ReplyExcerpt(const std::string& reply, size_t max_bytes) {
  std::string out;
  size_t i = 0;
  for (; i < reply.size() && out.size() < max_bytes; ++i) {
    const char c = reply[i];
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r' || c == '\t') {
      out += ' ';
    } else {
      out += c;
    }
  }
  // Never end inside a UTF-8 sequence: the log stays valid text.
  while (i < reply.size() && !out.empty() && (static_cast<unsigned char>(reply[i]) & 0xC0) == 0x80) {
    out.pop_back();
    --i;
  }
  if (i < reply.size()) out += "... (" + std::to_string(reply.size()) + " bytes)";
  return out;
}

const char* OutcomeName(Resolution::Outcome outcome) {
  switch (outcome) {
    case Resolution::Outcome::kUnchanged: return "unchanged";
    case Resolution::Outcome::kCached: return "cached";
    case Resolution::Outcome::kProposed: return "proposed";
    case Resolution::Outcome::kFailed: return "failed";
  }
  return "?";
}

Proposer::Proposer(std::unique_ptr<Backend> backend, const BuiltinOptions& fallback, const ProposerOptions& options,
                   ProposalStore* store, Counters* counters)
    : backend_(std::move(backend)), fallback_(fallback), options_(options), store_(store), counters_(counters) {}

Result<Proposal> Proposer::Propose(const StartStateScene& r) {
  ProposalRequest request;
  request.start_state = r.start_state;
  request.setup = r.setup;
  request.world_seed = r.world_seed;
  request.scene = r.scene;
  request.prompt = BuildPrompt(r.scene);

  Proposal p;
  p.start_state = r.start_state;
  p.setup = r.setup;
  p.world_seed = r.world_seed;
  p.scene = r.scene;
  p.backend_key = backend_->Key();
  p.prompt_hash = PromptHash(request.prompt);
  p.unix_time = UnixNow();

  Status last;
  for (int attempt = 0; attempt <= options_.reply_retries; ++attempt) {
    if (attempt > 0) counters_->Add("retries");
    request.attempt = attempt;
    counters_->Add("requests");
    ++p.attempts;
    Result<BackendReply> reply = backend_->Ask(request);
    if (!reply.ok()) {
      last = reply.status();
      counters_->Add("backend_error." + ErrorReason(last));
      Log()->warn("{}: {} backend failed (attempt {}): {}", r.start_state, backend_->Name(), attempt + 1,
                  last.ToString());
      if (last.IsClosed()) return last;
      continue;
    }
    Result<ParsedReply> parsed = Status::Internal("unset");
    if (reply->fixed.has_value()) {
      ParseOptions verbatim = options_.parse;
      verbatim.max_words = 64;  // fixed proposals are taken as written
      verbatim.max_chars = 255;
      const Status s = CheckTask(reply->fixed->target, verbatim);
      parsed = s.ok() ? Result<ParsedReply>(*reply->fixed) : Result<ParsedReply>(s);
    } else {
      parsed = ParseReply(reply->text, options_.parse);
    }
    if (!parsed.ok()) {
      last = parsed.status();
      counters_->Add("rejected." + RejectReason(last));
      Log()->warn("{}: rejected {} reply (attempt {}): {} | reply: '{}'", r.start_state, backend_->Name(), attempt + 1,
                  last.message(), ReplyExcerpt(reply->text, kLoggedReplyBytes));
      continue;
    }
    counters_->Add("successes");
    p.instruction = parsed->target;
    p.negatives = parsed->negatives;
    p.backend = backend_->Name();
    p.raw_reply = reply->text;
    return p;
  }
  if (!options_.fallback_to_builtin) {
    counters_->Add("failed");
    return Status::Unavailable("no valid proposal for " + r.start_state + " after " + std::to_string(p.attempts) +
                               " attempts: " + last.ToString());
  }
  counters_->Add("fallbacks");
  request.attempt = 0;
  Result<BackendReply> reply = fallback_.Ask(request);
  Result<ParsedReply> parsed = ParseReply(reply->text, options_.parse);
  if (!parsed.ok()) {  // the table always has "explore"; only a tiny max_words gets here
    counters_->Add("failed");
    return Status::Internal("builtin fallback reply rejected: " + parsed.status().message());
  }
  Log()->warn("{}: falling back to the builtin proposer: '{}'", r.start_state, parsed->target);
  p.instruction = parsed->target;
  p.negatives = parsed->negatives;
  p.backend = "builtin";
  p.fallback = true;
  p.raw_reply = reply->text;
  return p;
}

Resolution Proposer::Resolve(const StartStateScene& r) {
  Resolution out;
  const std::optional<Proposal> current = store_->CurrentFor(r.start_state);
  if (current && current->scene == r.scene) {
    counters_->Add("unchanged");
    out.outcome = Resolution::Outcome::kUnchanged;
    out.proposal = *current;
    return out;
  }
  if (current && (!options_.repropose_changed_scenes || !r.may_repropose ||
                  store_->SceneCount(r.start_state) > options_.max_reproposals)) {
    counters_->Add("changed_kept");
    out.outcome = Resolution::Outcome::kUnchanged;
    out.proposal = *current;
    return out;
  }
  const uint32_t revision = static_cast<uint32_t>(store_->MaxRevision(r.start_state) + 1);
  const uint64_t prompt_hash = PromptHash(BuildPrompt(r.scene));
  if (std::optional<Proposal> hit = store_->Find(r.start_state, r.scene, prompt_hash)) {
    counters_->Add("cache_hits");
    out.outcome = Resolution::Outcome::kCached;
    out.proposal = *hit;
  } else {
    Result<Proposal> p = Propose(r);
    if (!p.ok()) {
      out.outcome = Resolution::Outcome::kFailed;
      out.status = p.status();
      return out;
    }
    out.outcome = Resolution::Outcome::kProposed;
    out.proposal = std::move(p).value();
  }
  out.proposal.revision = revision;
  out.proposal.unix_time = UnixNow();
  const Status s = store_->Append(out.proposal);
  if (!s.ok()) {
    counters_->Add("cache_write_errors");
    Log()->error("proposal cache {}: {}", store_->path(), s.ToString());
  }
  return out;
}

}  // namespace lift::proposer
