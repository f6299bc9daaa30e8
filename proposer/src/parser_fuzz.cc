// libFuzzer target: ParseReply, which reads whatever text an LLM (or
// anyone answering on its port) sends back.
//
// Properties: it never throws or crashes; a rejection names one of the
// documented reason keys; an accepted reply's target and negatives are in
// normal form, pass the task checks, and the negatives are distinct, at
// most max_negatives, and never the target.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "lift/proposer/parser.h"
#include "lift/testing/fuzz.h"

using lift::testing::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace lift::proposer;
  const std::string reply(reinterpret_cast<const char*>(data), size);
  const ParseOptions options;
  lift::Result<ParsedReply> parsed = ParseReply(reply, options);
  if (!parsed.ok()) {
    static const std::set<std::string> kReasons = {"empty",    "nothing",   "too_long", "refusal",
                                                   "question", "no_action", "no_target"};
    Require(kReasons.count(RejectReason(parsed.status())) == 1, "a rejection has a documented reason", reply);
    return 0;
  }
  const ParsedReply& p = *parsed;
  (void)ToJson(p);  // the JSON writer throws on invalid UTF-8: an accepted reply must print
  Require(!p.target.empty(), "an accepted reply has a target", reply);
  Require(NormalizeTask(p.target) == p.target, "the target is in normal form",
          reply + "\ntarget: " + p.target + "\nnormalized again: " + NormalizeTask(p.target));
  Require(CheckTask(p.target, options).ok() && CheckTaskShape(p.target).ok(), "the target passes the checks", reply);
  Require(static_cast<int>(p.negatives.size()) <= options.max_negatives, "at most max_negatives", reply);
  std::set<std::string> seen;
  for (const std::string& n : p.negatives) {
    Require(n != p.target, "no negative is the target", reply);
    Require(seen.insert(n).second, "negatives are distinct", reply);
    Require(CheckTask(n, options).ok(), "every negative passes the checks", reply);
  }
  return 0;
}
