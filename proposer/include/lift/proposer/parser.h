// Parsing LLM replies to the proposal prompt into a target task and
// negative tasks, robust to what local servers (llama.cpp, vLLM, Ollama)
// really return.
//
// Cleaned first: <think>...</think> blocks; chat-template and
// end-of-sequence tokens anywhere (</s>, <s>, <|eot_id|>, <|im_end|>,
// <|im_start|>assistant, <|end|>, <|endoftext|>, <end_of_turn>, [INST] and
// [/INST], any <|name|>; an unknown <name_with_underscores> or closing
// tag; a "_token" suffix as in Cohere's <|END_OF_TURN_TOKEN|>), also one cut
// off at the end ("milk a cow</s", "<end_of_utt"). Names are classified by
// shape, not only by table: "end_of_*", "eos*", "eot*" end the answer;
// user/system/human open a prompt turn, assistant/chatbot/model an answer.
// Prompt turns of an echoed template are dropped and the answer ends at the
// first end-of-turn token after it (text after it is a turn the server
// failed to stop at).
//
// Accepted shapes (any mix): the paper's "Target Task: x.\nNegative Tasks:
// a, b, c." anywhere in the reply; a completion that continues right after
// the prompt's "Target Task:" (first line = target); "Target Skill:",
// "Task:", "Task 1:", "Option 2:", "Answer:" labels, followed by ':', or,
// leading the line, by '-', '=', '->' or a dash ("Target task - shear a
// sheep"), or by "is"/"are"/"be" ("The target task for this scene is: x",
// "the best task would be to x");
// a heading "**Target Task**" with the answer below; markdown bold, quotes,
// numbering and bullets; trailing explanations ("milk a cow - because ...");
// several candidates ("milk a cow, shear a sheep", "1. ... 2. ...", "milk a
// cow or shear a sheep"); a suggestion's lead-in ("I think you should ...",
// "I would suggest to ...", "Let's ...", "You could ..."), removed unless the
// text is a refusal or question; "USER:"/"Human:" after the answer (a turn
// the server did not stop at) ends it; a JSON object {"target": ...,
// "negatives": [...]} or {"tasks": [...]}. A reply over kMaxReplyBytes is
// rejected (too_long) unread.
//
// Normal form of a task: lower case, single spaces, no surrounding quotes
// or final punctuation. A candidate target is rejected (reason key first):
//   empty      nothing is left ("", "...", only tokens)
//   nothing    it says nothing ("(nothing)", "none", "n/a")
//   too_long   more than max_words words or max_chars characters
//   refusal    it declines ("I'm sorry", "I cannot", "As an AI language model")
//   question   it asks back ("Could you clarify ...?", "What do you mean")
//   no_action  not an action on an object: it starts with an article,
//              pronoun, auxiliary or interjection ("the cow", "there is a
//              cow"), is a single word other than a stand-alone action
//              ("cow"; "explore" passes), or is a statement ("milking is fun")
//   no_target  the reply has no candidate target at all
// The target is the first accepted candidate. When none is accepted, a
// refusal or question anywhere in the reply is the reason, else the first
// candidate's. The action check is a word-list heuristic, not a grammar: a
// bare noun phrase ("bucket of milk") passes. A negative that fails a check
// is dropped; negatives are deduplicated and never equal to the target.
// Pure functions, thread-safe.
#pragma once

#include <string>
#include <vector>

#include "lift/common/status.h"

namespace lift::proposer {

// A reply longer than this is rejected as too_long unread: the proposal
// prompt asks for a few words, and the parse stays cheap.
inline constexpr size_t kMaxReplyBytes = 256 * 1024;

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

// Reason key of a rejection (see above: "empty", "nothing", "too_long",
// "refusal", "question", "no_action", "no_target"); "other" for any other
// status.
std::string RejectReason(const Status& status);

// Normal form of one task text (see above); "" when nothing is left.
std::string NormalizeTask(const std::string& text);

// Checks one normalized task for emptiness and length; Ok or
// InvalidArgument("<empty|nothing|too_long>: ..."). The file backend's
// verbatim proposals get only this check.
Status CheckTask(const std::string& task, const ParseOptions& options);

// Checks that one normalized task reads as an instruction; Ok or
// InvalidArgument("<refusal|question|no_action>: ...").
Status CheckTaskShape(const std::string& task);

// {"target": ..., "negatives": [...]} on one line.
std::string ToJson(const ParsedReply& reply);

}  // namespace lift::proposer
