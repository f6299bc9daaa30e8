// Parsing LLM replies to the proposal prompt into a target task and
// negative tasks, robust to real LLM output.
//
// Accepted shapes (any mix): the paper's "Target Task: x.\nNegative Tasks:
// a, b, c." anywhere in the reply; a completion that continues right after
// the prompt's "Target Task:" (first line = target); "Target Skill:",
// "Task:", "Answer:" labels; markdown bold, quotes, numbering and bullets;
// trailing explanations ("milk a cow - because ..."); several candidates
// ("milk a cow, shear a sheep" or "1. ... 2. ..."); a JSON object
// {"target": ..., "negatives": [...]} or {"tasks": [...]}.
//
// Normal form of a task: lower case, single spaces, no surrounding quotes
// or final punctuation. A candidate is rejected when it is empty, says
// nothing ("(nothing)", "none", "n/a"), or is longer than max_words words
// or max_chars characters. The target is the first accepted candidate;
// negatives keep the accepted ones, deduplicated, never equal to the target.
// Pure functions, thread-safe.
#pragma once

#include <string>
#include <vector>

#include "lift/common/status.h"

namespace lift::proposer {

struct ParseOptions {
  int max_words = 8;
  int max_chars = 80;
  int max_negatives = 8;
};

struct ParsedReply {
  std::string target;
  std::vector<std::string> negatives;
  // Every candidate target seen, in order, accepted or not (diagnostics).
  std::vector<std::string> candidates;
};

// InvalidArgument when no acceptable target is in the reply; its message
// starts with the reason key (see RejectReason).
Result<ParsedReply> ParseReply(const std::string& reply, const ParseOptions& options = {});

// Reason key of a rejection: "empty", "nothing", "too_long" or "no_target".
std::string RejectReason(const Status& status);

// Normal form of one task text (see above); "" when nothing is left.
std::string NormalizeTask(const std::string& text);

// Checks one normalized task; Ok or InvalidArgument("<reason>: ...").
Status CheckTask(const std::string& task, const ParseOptions& options);

// {"target": ..., "negatives": [...]} on one line.
std::string ToJson(const ParsedReply& reply);

}  // namespace lift::proposer
