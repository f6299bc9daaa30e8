// Proposal backends: where a reply to the prompt comes from.
//
//   builtin  BuiltinBackend   affordance table (builtin.h), never fails
//   openai   OpenAiBackend    an OpenAI-compatible HTTP server (openai_client.h)
//   file     FileBackend      fixed proposals (CSV or a proposal cache)
//
// Ask() is thread-safe for every backend and may block (openai: bounded by
// its deadline; Cancel() makes it return soon with Closed).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lift/common/status.h"
#include "lift/proposer/builtin.h"
#include "lift/proposer/parser.h"
#include "lift/proposer/prompt.h"

namespace lift::proposer {

struct ProposalRequest {
  std::string start_state;  // "<setup>/<world_seed>"
  std::string setup;
  uint32_t world_seed = 0;
  SceneText scene;
  std::string prompt;  // BuildPrompt(scene)
  int attempt = 0;     // 0 first, then 1, 2, ... after rejected replies
};

struct BackendReply {
  std::string text;  // the raw reply (logged, cached)
  // Set by backends whose proposals are taken verbatim (file): the parser
  // is not applied.
  std::optional<ParsedReply> fixed;
};

class Backend {
 public:
  virtual ~Backend() = default;
  // "builtin", "openai" or "file" (Task.backend).
  virtual std::string Name() const = 0;
  // Identity of the configuration (model, URL, file, seed) for the cache:
  // a cached proposal is reused only for the same key.
  virtual std::string Key() const = 0;
  virtual Result<BackendReply> Ask(const ProposalRequest& request) = 0;
  virtual void Cancel() {}
};

class BuiltinBackend : public Backend {
 public:
  explicit BuiltinBackend(const BuiltinOptions& options) : proposer_(options) {}
  std::string Name() const override { return "builtin"; }
  std::string Key() const override { return proposer_.Key(); }
  Result<BackendReply> Ask(const ProposalRequest& request) override;
  const BuiltinProposer& proposer() const { return proposer_; }

 private:
  BuiltinProposer proposer_;
};

// Fixed proposals. Formats (see ProposerFileConfig in
// msgs/proposer_config.proto): CSV "task,instruction[,negatives]" or
// "start_state,instruction[,negatives]" with a header line (negatives
// ';'-separated; RFC 4180 quoting), or a *.jsonl proposal cache (the last
// record per start state wins). A start state is looked up by its key,
// then by its setup; NotFound when neither is in the file.
class FileBackend : public Backend {
 public:
  // Throws std::runtime_error naming file:line on a malformed file.
  explicit FileBackend(const std::string& path);
  std::string Name() const override { return "file"; }
  std::string Key() const override { return key_; }
  Result<BackendReply> Ask(const ProposalRequest& request) override;
  size_t size() const { return by_state_.size() + by_setup_.size(); }

 private:
  std::string path_;
  std::string key_;
  std::map<std::string, ParsedReply> by_state_;
  std::map<std::string, ParsedReply> by_setup_;
};

// Splits one CSV line (RFC 4180 quotes, "" inside quotes). Throws
// std::invalid_argument on an unterminated quote.
std::vector<std::string> SplitCsvLine(const std::string& line);

}  // namespace lift::proposer
