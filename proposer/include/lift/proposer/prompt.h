// The paper's task-proposal prompt (LiFT appendix "Full Prompt") and the
// scene it is built from.
//
// BuildPrompt is exact: the Alpaca-style preamble, the instruction, the
// guidelines, the horse example, a separator, then the scene:
//   You see objects of <objects, comma-separated | nothing>.
//   You face entities of <entities | nothing>.
//   You have <item with article | nothing> in your hand.
//   <empty line>
//   Response:
//   Target Task:
// (the example input uses "blocks of", the template "objects of": both as in
// the paper). Pure functions, thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lift::proposer {

// What the proposer sees of one start state (display names, e.g.
// "grass block", "wood", "cow", "diamond sword"; item "" = empty hand).
struct SceneText {
  std::vector<std::string> objects;
  std::vector<std::string> entities;
  std::string item;
  bool operator==(const SceneText& o) const { return objects == o.objects && entities == o.entities && item == o.item; }
  bool operator!=(const SceneText& o) const { return !(*this == o); }
};

// "objects=grass,wheat;entities=cow;item=bucket" (keys in any order, each
// optional; "blocks" is an alias of "objects"; '_' reads as a space, so
// machine names like diamond_sword work). Throws std::invalid_argument on
// an unknown key or a malformed part.
SceneText ParseSceneSpec(const std::string& spec);
// Canonical spec of a scene (inverse of ParseSceneSpec for display names);
// used as the cache key of a scene.
std::string SceneSpec(const SceneText& scene);

// "a bucket", "an egg", "shears" (plural and mass nouns take no article),
// "nothing" for "". Text already starting with an article is kept.
std::string ItemPhrase(const std::string& item);

// The full prompt for a scene.
std::string BuildPrompt(const SceneText& scene);

// Hash64 of the prompt text (Task.prompt_hash).
uint64_t PromptHash(const std::string& prompt);

}  // namespace lift::proposer
