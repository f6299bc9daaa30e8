#include "lift/proposer/builtin.h"

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "lift/common/hash.h"

namespace lift::proposer {
namespace {

using Phrases = std::vector<std::string>;

uint64_t Mix(uint64_t x) {  // splitmix64 finalizer
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() { return state_ = Mix(state_); }
  size_t Below(size_t n) { return n == 0 ? 0 : static_cast<size_t>(Next() % n); }
  double Uniform() { return static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0); }

 private:
  uint64_t state_;
};

bool IsWeapon(const std::string& item) {
  return item.find("sword") != std::string::npos || item.find("axe") != std::string::npos;
}

// Entity-specific affordances: {tool, priority, phrases}. Tool "" = any
// held item or the empty hand; "weapon" = a sword or an axe. Empty-handed
// passive-mob tasks rank below chopping a tree (45): with nothing useful in
// hand, breaking wood is the interaction that changes something.
struct EntityRule {
  const char* tool;
  int priority;
  Phrases phrases;
};
const std::map<std::string, std::vector<EntityRule>>& EntityRules() {
  static const std::map<std::string, std::vector<EntityRule>> rules = {
      {"cow",
       {{"bucket", 100, {"milk a cow", "get milk from a cow", "milk the cow"}},
        {"weapon", 90, {"kill a cow", "hunt a cow", "attack a cow", "slay a cow"}},
        {"wheat", 80, {"feed the cow", "feed wheat to a cow"}},
        {"", 42, {"chase a cow", "approach a cow", "follow the cow"}}}},
      {"sheep",
       {{"shears", 100, {"shear a sheep", "shear the sheep", "get wool from a sheep"}},
        {"weapon", 90, {"kill a sheep", "hunt a sheep", "attack a sheep"}},
        {"wheat", 80, {"feed the sheep", "feed wheat to a sheep"}},
        {"", 42, {"shepherd sheep", "chase a sheep", "approach a sheep"}}}},
      {"chicken",
       {{"weapon", 90, {"hunt a chicken", "kill a chicken", "attack a chicken"}},
        {"wheat seeds", 80, {"feed a chicken", "feed seeds to a chicken"}},
        {"", 42, {"chase a chicken", "catch a chicken", "approach a chicken"}}}},
      {"pig",
       {{"weapon", 90, {"kill a pig", "hunt a pig", "attack a pig"}},
        {"", 42, {"chase a pig", "approach a pig", "follow the pig"}}}},
      {"horse",
       {{"weapon", 90, {"combat a horse", "attack a horse", "kill a horse"}},
        {"wheat", 80, {"feed the horse", "feed wheat to a horse"}},
        {"", 42, {"ride a horse", "tame a horse", "approach a horse"}}}},
      {"spider",
       {{"weapon", 95, {"kill a spider", "fight a spider", "slay a spider", "combat a spider"}},
        {"", 65, {"fight the spider", "escape from the spider", "avoid the spider"}}}},
      {"zombie",
       {{"weapon", 95, {"kill a zombie", "combat a zombie", "slay a zombie", "fight a zombie"}},
        {"", 65, {"fight the zombie", "escape from the zombie", "avoid the zombie"}}}},
  };
  return rules;
}

// Block affordances: {tool, priority, phrases}; tool as for entities.
const std::map<std::string, std::vector<EntityRule>>& ObjectRules() {
  static const std::map<std::string, std::vector<EntityRule>> rules = {
      {"water",
       {{"bucket", 75, {"fill the bucket with water", "collect water", "scoop up water"}},
        {"", 30, {"drink water", "swim in the water", "walk to the water"}}}},
      {"wood", {{"", 45, {"chop a tree", "collect logs", "collect wood", "cut down a tree"}}}},
      {"log", {{"", 45, {"collect logs", "chop a tree"}}}},
      {"leaves",
       {{"shears", 70, {"shear the leaves", "collect leaves"}}, {"", 30, {"break the leaves", "clear the leaves"}}}},
      {"flower",
       {{"water bucket", 70, {"water the flower"}},
        {"bucket", 50, {"water the flower"}},
        {"", 40, {"pick a flower", "collect a flower", "gather flowers"}}}},
      {"sunflower", {{"", 40, {"pick a sunflower", "collect a sunflower"}}}},
      {"grass",
       {{"shears", 70, {"cut grass", "trim the grass"}},
        {"", 35, {"cut the grass", "harvest grass", "collect seeds from grass"}}}},
      {"plant", {{"", 35, {"harvest a plant", "observe plants", "pick a plant"}}}},
      {"wheat", {{"", 40, {"harvest wheat", "collect wheat", "gather wheat"}}}},
      {"grass block", {{"", 30, {"dig the ground", "dig a grass block", "collect dirt"}}}},
      {"dirt", {{"", 30, {"dig dirt", "collect dirt", "dig the dirt"}}}},
      {"sand", {{"", 30, {"dig sand", "collect sand", "dig the sand"}}}},
      {"stone", {{"", 25, {"mine stone", "break a stone", "collect stone"}}}},
  };
  return rules;
}

// The held item on its own.
const std::map<std::string, Phrases>& ItemRules() {
  static const std::map<std::string, Phrases> rules = {
      {"bucket", {"use the bucket", "find water for the bucket"}},
      {"milk bucket", {"drink the milk", "drink milk"}},
      {"water bucket", {"pour the water", "place water", "empty the water bucket"}},
      {"shears", {"use the shears", "find a sheep to shear"}},
      {"diamond sword", {"swing the sword", "find a mob to fight"}},
      {"wool", {"place the wool", "collect more wool"}},
      {"raw chicken", {"eat the raw chicken", "eat chicken"}},
      {"feather", {"collect more feathers", "drop the feather"}},
      {"beef", {"eat the beef", "eat beef"}},
      {"leather", {"collect more leather", "drop the leather"}},
      {"mutton", {"eat the mutton", "eat mutton"}},
      {"porkchop", {"eat the porkchop", "eat a porkchop"}},
      {"log", {"place the log", "build with logs"}},
      {"string", {"collect more string", "drop the string"}},
      {"spider eye", {"eat the spider eye", "drop the spider eye"}},
      {"rotten flesh", {"eat the rotten flesh", "drop the rotten flesh"}},
      {"dirt", {"place a dirt block", "build with dirt"}},
      {"sand", {"place the sand", "build with sand"}},
      {"wheat", {"eat the wheat", "plant the wheat"}},
      {"flower", {"plant the flower", "place the flower"}},
      {"wheat seeds", {"plant the seeds", "plant wheat seeds"}},
  };
  return rules;
}

bool ToolMatches(const std::string& rule_tool, const std::string& item) {
  if (rule_tool[0] == '\0') return true;
  if (std::string(rule_tool) == "weapon") return IsWeapon(item);
  return item == rule_tool;
}

// Tasks used for off-target proposals (tool or target absent from a scene).
const std::vector<std::pair<std::string, std::string>>& Catalogue() {
  static const std::vector<std::pair<std::string, std::string>> all = [] {
    std::vector<std::pair<std::string, std::string>> v;
    for (const auto& [target, rules] : EntityRules())
      for (const auto& r : rules) v.emplace_back(target, r.phrases[0]);
    for (const auto& [target, rules] : ObjectRules())
      for (const auto& r : rules) v.emplace_back(target, r.phrases[0]);
    v.emplace_back("bucket", "milk a zombie");
    v.emplace_back("shears", "shear a cow");
    return v;
  }();
  return all;
}

}  // namespace

BuiltinProposer::BuiltinProposer(const BuiltinOptions& options) : options_(options) {}

std::vector<Affordance> BuiltinProposer::Affordances(const SceneText& scene) const {
  std::vector<Affordance> out;
  std::set<std::string> targets;  // one affordance per (target, tool) rule
  const std::string& item = scene.item;
  for (size_t i = 0; i < scene.entities.size(); ++i) {
    const std::string& e = scene.entities[i];
    const int nearness = -static_cast<int>(i);  // nearest first
    auto it = EntityRules().find(e);
    if (it == EntityRules().end()) {
      if (IsWeapon(item)) out.push_back({85 + nearness, e, {"kill the " + e, "attack the " + e}});
      out.push_back({42 + nearness, e, {"approach the " + e, "look at the " + e}});
      continue;
    }
    for (const EntityRule& r : it->second) {
      if (ToolMatches(r.tool, item)) out.push_back({r.priority + nearness, e, r.phrases});
    }
  }
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const std::string& o = scene.objects[i];
    const int visibility = -static_cast<int>(std::min<size_t>(i, 9));  // most seen first
    auto it = ObjectRules().find(o);
    if (it == ObjectRules().end()) {
      out.push_back({20 + visibility, o, {"collect " + o, "look at the " + o}});
      continue;
    }
    for (const EntityRule& r : it->second) {
      if (ToolMatches(r.tool, item)) out.push_back({r.priority + visibility, o, r.phrases});
    }
  }
  if (!item.empty()) {
    auto it = ItemRules().find(item);
    out.push_back({15, item, it != ItemRules().end() ? it->second : Phrases{"use the " + item}});
  }
  out.push_back({0, "", {"explore", "look around", "walk around"}});
  std::stable_sort(out.begin(), out.end(),
                   [](const Affordance& a, const Affordance& b) { return a.priority > b.priority; });
  // Keep the first affordance per canonical wording.
  std::vector<Affordance> unique;
  for (auto& a : out) {
    if (targets.insert(a.paraphrases[0]).second) unique.push_back(std::move(a));
  }
  return unique;
}

std::string BuiltinProposer::Reply(const SceneText& scene, const std::string& key, int attempt) const {
  Rng rng(Mix(options_.seed) ^ Mix(Hash64(key + "|" + SceneSpec(scene))) ^
          Mix(0x51ed + static_cast<uint64_t>(attempt)));
  const std::vector<Affordance> all = Affordances(scene);
  auto wording = [&](const Affordance& a) {
    return options_.paraphrase ? a.paraphrases[rng.Below(a.paraphrases.size())] : a.paraphrases[0];
  };
  std::string target;
  if (options_.infeasible_rate > 0 && rng.Uniform() < options_.infeasible_rate) {
    // An off-target proposal: its target is absent from the scene.
    std::set<std::string> present(scene.objects.begin(), scene.objects.end());
    present.insert(scene.entities.begin(), scene.entities.end());
    std::vector<std::string> absent;
    for (const auto& [t, phrase] : Catalogue()) {
      if (!present.count(t) && t != scene.item) absent.push_back(phrase);
    }
    if (!absent.empty()) target = absent[rng.Below(absent.size())];
  }
  size_t next = 0;
  if (target.empty()) {
    target = wording(all[0]);
    next = 1;
  }
  std::vector<std::string> negatives;
  for (size_t i = next; i < all.size() && static_cast<int>(negatives.size()) < options_.num_negatives; ++i) {
    const std::string n = wording(all[i]);
    if (n != target) negatives.push_back(n);
  }
  std::ostringstream os;
  os << "Target Task: " << target << ".\n";
  if (!negatives.empty()) {
    os << "Negative Tasks: ";
    for (size_t i = 0; i < negatives.size(); ++i) os << (i ? ", " : "") << negatives[i];
    os << ".\n";
  }
  return os.str();
}

std::string BuiltinProposer::Key() const {
  std::ostringstream os;
  os << "builtin:seed=" << options_.seed << ":rate=" << options_.infeasible_rate
     << ":para=" << (options_.paraphrase ? 1 : 0) << ":neg=" << options_.num_negatives;
  return os.str();
}

const std::vector<std::string>& BuiltinEntities() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> out;
    for (const auto& [name, rules] : EntityRules()) out.push_back(name);
    return out;
  }();
  return v;
}
const std::vector<std::string>& BuiltinItems() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> out;
    for (const auto& [name, phrases] : ItemRules()) out.push_back(name);
    return out;
  }();
  return v;
}
const std::vector<std::string>& BuiltinObjects() {
  static const std::vector<std::string> v = [] {
    std::vector<std::string> out;
    for (const auto& [name, rules] : ObjectRules()) out.push_back(name);
    return out;
  }();
  return v;
}

}  // namespace lift::proposer
