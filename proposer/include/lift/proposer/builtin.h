// The built-in proposer: answers the proposal prompt from an affordance
// table, in the same "Target Task: ... / Negative Tasks: ..." form an LLM
// uses (the reply goes through the same parser).
//
// Affordances pair the held item with what the scene offers, best first:
// a tool on an entity it is made for (bucket + cow -> "milk a cow", shears +
// sheep -> "shear a sheep"), the sword on any mob ("kill a zombie"), a tool
// on a block (bucket + water), an empty-handed entity interaction ("chase a
// pig"), a block ("chop a tree" for wood), the held item alone ("eat the
// beef"), else "explore". Nearer entities and more visible blocks come
// first. The target is the best affordance, the negatives the next ones.
//
// Deterministic: the reply depends only on (seed, key, attempt, scene).
// With infeasible_rate > 0 a reply is, with that probability, a task whose
// tool or target is absent from the scene (an off-target LLM failure).
// Thread-safe (const).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lift/proposer/prompt.h"

namespace lift::proposer {

struct BuiltinOptions {
  double infeasible_rate = 0;
  bool paraphrase = true;
  int num_negatives = 3;
  uint64_t seed = 1;
};

struct Affordance {
  int priority = 0;                      // higher first
  std::string target;                    // the object it refers to ("cow", "wood")
  std::vector<std::string> paraphrases;  // first = canonical wording
};

class BuiltinProposer {
 public:
  explicit BuiltinProposer(const BuiltinOptions& options = {});
  // Every affordance of the scene, best first (at least "explore").
  std::vector<Affordance> Affordances(const SceneText& scene) const;
  // The reply text for a scene; key names the start state (e.g.
  // "milk_cow/171529"), attempt counts retries (0 first).
  std::string Reply(const SceneText& scene, const std::string& key, int attempt) const;
  const BuiltinOptions& options() const { return options_; }
  // Identity for the proposal cache ("builtin:seed=1:rate=0:para=1").
  std::string Key() const;

 private:
  BuiltinOptions options_;
};

// The vocabulary the affordance table knows (display names of the world's
// entities, held items and blocks). Names outside it still get generic
// affordances ("approach the x", "use the x", "collect x").
const std::vector<std::string>& BuiltinEntities();
const std::vector<std::string>& BuiltinItems();
const std::vector<std::string>& BuiltinObjects();

}  // namespace lift::proposer
