#include "lift/reward/captions.h"

#include <cctype>
#include <set>
#include <stdexcept>

namespace lift::reward {
namespace {

const std::vector<std::string>& Names() {
  static const std::vector<std::string> names = {"milk_cow",   "shear_sheep", "hunt_chicken", "collect_logs",
                                                 "kill_cow",   "kill_sheep",  "kill_spider",  "kill_zombie",
                                                 "fill_water", "kill_pig",    "kill_horse"};
  return names;
}

int KillClass(const std::string& species) {
  if (species == "cow") return kCaptionKillCow;
  if (species == "sheep") return kCaptionKillSheep;
  if (species == "chicken") return kCaptionHuntChicken;
  if (species == "spider") return kCaptionKillSpider;
  if (species == "zombie") return kCaptionKillZombie;
  if (species == "pig") return kCaptionKillPig;
  if (species == "horse") return kCaptionKillHorse;
  return kNoCaption;
}

}  // namespace

const std::string& CaptionClassName(int cls) {
  if (cls < 0 || cls >= kNumCaptionClasses) throw std::out_of_range("caption class");
  return Names()[cls];
}

int EventCaption(const lift::world::Event& e) {
  if (e.kind == "use" && e.subject == "bucket" && e.object == "cow") return kCaptionMilkCow;
  if (e.kind == "use" && e.subject == "shears" && e.object == "sheep") return kCaptionShearSheep;
  if (e.kind == "use" && e.subject == "bucket" && e.object == "water") return kCaptionFillWater;
  if (e.kind == "kill") return KillClass(e.object);
  if (e.kind == "collect" && e.object == "log") return kCaptionCollectLogs;
  return kNoCaption;
}

const std::vector<std::string>& TrainParaphrases(int cls) {
  static const std::vector<std::vector<std::string>> p = {
      {"milk a cow",
       "get milk from a cow",
       "milk the cow",
       "milk entities",
       "Milk the cow.",
       "use the bucket on the cow",
       "fill the bucket with milk",
       "collect milk",
       "obtain milk",
       "milk cow",
       "get some milk",
       "harvest milk from a cow",
       "milk a cow with a bucket",
       "go milk that cow",
       "gather milk",
       "use bucket on cow to get milk",
       "Milk cows",
       "get a milk bucket",
       "milking the cow",
       "Task: milk a cow",
       "put milk in the bucket",
       "obtain a bucket of milk"},
      {"shear a sheep",
       "shear a sheep and get some wool",
       "Shear the sheep",
       "shear sheep",
       "get wool from a sheep",
       "collect wool",
       "use shears on the sheep",
       "cut the wool off a sheep",
       "obtain wool",
       "harvest wool",
       "shear entities",
       "gather some wool",
       "shear the sheep for wool",
       "get some wool",
       "shearing a sheep",
       "Task: shear the sheep",
       "clip the sheep's wool",
       "take wool from the sheep",
       "use the shears",
       "shear a woolly sheep"},
      {"hunt a chicken",
       "hunt a chicken and get its meat",
       "kill a chicken",
       "get raw chicken",
       "slay the chicken",
       "attack a chicken",
       "hunt chicken",
       "obtain chicken meat",
       "kill the chicken with the sword",
       "combat a chicken",
       "hunt an animal",
       "get chicken",
       "collect raw chicken",
       "kill chickens",
       "slay chicken",
       "Task: hunt a chicken",
       "defeat the chicken",
       "hunting a chicken",
       "take down the chicken",
       "chicken meat"},
      {"collect logs",        "chop a tree",     "collect wood",
       "get a log",           "cut down a tree", "chop wood",
       "obtain logs",         "gather wood",     "harvest a log",
       "break the log",       "punch a tree",    "collect a log from a tree",
       "chop the tree trunk", "mine wood",       "get some wood",
       "Task: collect logs",  "cut wood",        "chopping a tree",
       "obtain wood",         "collect log"},
      {"kill a cow",          "slay a cow",
       "attack cow",          "combat a cow",
       "hunt a cow",          "kill the cow",
       "kill cow with sword", "get beef",
       "slay the cow",        "defeat a cow",
       "hunt cows",           "kill cows",
       "Task: kill a cow",    "attack the cow with the sword",
       "take down a cow",     "obtain beef",
       "slaughter a cow",     "killing a cow",
       "combat cow",          "kill entities of cow"},
      {"kill a sheep",   "slay a sheep",          "attack sheep",       "combat a sheep",
       "hunt a sheep",   "kill the sheep",        "get mutton",         "slay the sheep",
       "defeat a sheep", "kill sheep with sword", "Task: kill a sheep", "take down a sheep",
       "obtain mutton",  "slaughter a sheep",     "killing a sheep",    "attack the sheep with the sword",
       "hunt sheep",     "combat sheep",          "kill sheeps",        "kill the woolly animal"},
      {"kill a spider",
       "slay a spider",
       "attack spider",
       "combat a spider",
       "fight a spider",
       "kill the spider",
       "defeat the spider",
       "slay spider",
       "hunt a spider",
       "Task: kill a spider",
       "kill spiders",
       "attack the spider with the sword",
       "take down a spider",
       "killing a spider",
       "combat spider",
       "fight the spider at night",
       "destroy the spider",
       "kill a hostile spider",
       "get string from a spider",
       "kill the monster spider"},
      {"kill a zombie",      "slay zombie",           "combat a zombie",   "attack zombie",
       "fight a zombie",     "kill the zombie",       "defeat the zombie", "slay a zombie",
       "hunt a zombie",      "Task: kill a zombie",   "kill zombies",      "attack the zombie with the sword",
       "take down a zombie", "killing a zombie",      "combat zombie",     "fight the zombie at night",
       "destroy the zombie", "kill a hostile zombie", "get rotten flesh",  "kill the undead"},
      {"fill a bucket with water",
       "get water",
       "collect water",
       "fill the bucket with water",
       "scoop water",
       "use the bucket on water",
       "obtain a water bucket",
       "get a bucket of water",
       "take water from the lake",
       "gather water",
       "fill bucket",
       "Task: get water",
       "put water in the bucket",
       "collect some water",
       "fetch water",
       "water bucket",
       "fill up the bucket",
       "draw water",
       "get water from the pond",
       "obtain water"},
      {"kill a pig",     "slay a pig",      "attack pig",           "hunt a pig",      "kill the pig",
       "get porkchop",   "combat a pig",    "defeat a pig",         "take down a pig", "obtain porkchop",
       "killing a pig",  "hunt pigs",       "slay the pig",         "kill pigs",       "Task: kill a pig",
       "attack the pig", "slaughter a pig", "kill the pink animal", "combat pig",      "hunt pig"},
      {"kill a horse",
       "slay a horse",
       "attack horse",
       "hunt a horse",
       "kill the horse",
       "combat a horse",
       "defeat a horse",
       "take down a horse",
       "killing a horse",
       "slay the horse",
       "kill horses",
       "Task: kill a horse",
       "attack the horse",
       "slaughter a horse",
       "combat horse",
       "hunt horse",
       "kill the brown horse",
       "fight a horse",
       "get leather from a horse",
       "hunt horses"},
  };
  if (cls < 0 || cls >= kNumCaptionClasses) throw std::out_of_range("caption class");
  return p[cls];
}

const std::vector<std::string>& HeldOutParaphrases(int cls) {
  static const std::vector<std::vector<std::string>> p = {
      {"fetch milk from the cow", "please milk that cow", "acquire milk using a bucket", "draw milk from a cow"},
      {"remove wool from the sheep", "trim the sheep", "collect wool using shears", "give the sheep a haircut"},
      {"catch and kill a chicken", "butcher a chicken", "go hunting for chicken", "acquire raw chicken meat"},
      {"fell a tree", "acquire some logs", "harvest wood from a tree", "chop down a tree trunk"},
      {"murder a cow", "butcher a cow", "destroy the cow", "hunt down a cow"},
      {"murder a sheep", "butcher a sheep", "destroy the sheep", "hunt down a sheep"},
      {"eliminate the spider", "exterminate a spider", "battle a spider", "vanquish the spider"},
      {"eliminate the zombie", "exterminate a zombie", "battle a zombie", "vanquish the zombie"},
  };
  if (cls < 0 || cls >= lift::world::kNumSetups) throw std::out_of_range("held-out paraphrases: task class");
  return p[cls];
}

namespace {

// What a composed sentence can name and do to a class's target.
struct ClassParts {
  std::vector<std::string> targets;     // nouns ("spider"; "tree" for logs)
  std::vector<std::string> it_phrases;  // verb phrases about "it"
};

const ClassParts& Parts(int cls) {
  static const std::vector<std::string> kill_it = {"kill it",      "slay it",  "attack it",  "defeat it",
                                                   "take it down", "fight it", "destroy it", "hit it",
                                                   "strike it",    "punch it", "beat it",    "hit it till it is dead"};
  static const std::vector<ClassParts> parts = {
      {{"cow"},
       {"milk it", "get milk from it", "fill your bucket with its milk", "use the bucket on it", "collect its milk"}},
      {{"sheep"}, {"shear it", "get its wool", "use the shears on it", "collect its wool", "cut off its wool"}},
      {{"chicken"}, {"kill it", "hunt it", "get its meat", "slay it", "attack it", "take its meat"}},
      {{"tree"}, {"chop it", "cut it down", "get a log from it", "chop it down", "collect its wood"}},
      {{"cow"}, kill_it},
      {{"sheep"}, kill_it},
      {{"spider"}, kill_it},
      {{"zombie"}, kill_it},
      {{"pond", "lake"}, {"fill your bucket from it", "scoop water from it", "get water from it"}},
      {{"pig"}, kill_it},
      {{"horse"}, kill_it},
  };
  if (cls < 0 || cls >= kNumCaptionClasses) throw std::out_of_range("caption class");
  return parts[cls];
}

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

const std::vector<std::string>& ComposedParaphrases(int cls) {
  static const std::vector<std::vector<std::string>> all = [] {
    // {} is a training paraphrase.
    static const std::vector<std::string> frames = {"try to {}",
                                                    "you should {}",
                                                    "can you {}?",
                                                    "now {}",
                                                    "{} now",
                                                    "{}, quickly",
                                                    "let's {}",
                                                    "we need you to {}",
                                                    "it is time to {}",
                                                    "your job: {}",
                                                    "first, {}",
                                                    "{} in this world",
                                                    "objective: {}",
                                                    "{}!",
                                                    "could you {}",
                                                    "{} for me",
                                                    "the task is to {}",
                                                    "make sure to {}",
                                                    "mission: {}",
                                                    "next, {}"};
    // {t} a target, {v} a verb phrase about it.
    static const std::vector<std::string> sentences = {
        "spot a {t} and {v}",       "locate the {t}, then {v}",      "when you see a {t}, {v}",
        "search for a {t} and {v}", "look around for a {t} and {v}", "approach the {t} and {v}",
        "{t} ahead: {v}",           "head over to a {t} and {v}",    "track down a {t} and {v}",
        "see that {t}? {v}"};
    auto fill = [](std::string text, const std::string& key, const std::string& value) {
      for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size())) {
        text.replace(at, key.size(), value);
      }
      return text;
    };
    std::vector<std::vector<std::string>> out(kNumCaptionClasses);
    for (int cls = 0; cls < kNumCaptionClasses; ++cls) {
      std::set<std::string> held_out;
      if (cls < lift::world::kNumSetups) {
        for (const auto& h : HeldOutParaphrases(cls)) held_out.insert(Lower(h));
      }
      std::set<std::string> seen;
      auto add = [&](const std::string& text) {
        const std::string t = Lower(text);
        if (held_out.count(t) || !seen.insert(t).second) return;
        out[cls].push_back(t);
      };
      for (const auto& p : TrainParaphrases(cls)) {
        std::string core = Lower(p);
        if (core.rfind("task: ", 0) == 0) core = core.substr(6);
        while (!core.empty() && core.back() == '.') core.pop_back();
        for (const auto& f : frames) add(fill(f, "{}", core));
      }
      const ClassParts& parts = Parts(cls);
      for (const auto& sentence : sentences) {
        for (const auto& t : parts.targets) {
          for (const auto& v : parts.it_phrases) add(fill(fill(sentence, "{t}", t), "{v}", v));
        }
      }
    }
    return out;
  }();
  if (cls < 0 || cls >= kNumCaptionClasses) throw std::out_of_range("caption class");
  return all[cls];
}

}  // namespace lift::reward
