#include "lift/proposer/prompt.h"

#include <algorithm>
#include <cctype>
#include <set>
#include <stdexcept>

#include "lift/common/hash.h"

namespace lift::proposer {
namespace {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = s.find(sep, start);
    out.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return out;
}

std::string Readable(std::string s) {
  std::replace(s.begin(), s.end(), '_', ' ');
  return Trim(s);
}

std::string JoinOrNothing(const std::vector<std::string>& v) {
  if (v.empty()) return "nothing";
  std::string out;
  for (const auto& s : v) {
    if (!out.empty()) out += ", ";
    out += s;
  }
  return out;
}

// The paper's prompt up to the scene (appendix "Full Prompt").
constexpr const char* kPreamble =
    "Below is an instruction that describes a task, paired with an input that provides further "
    "context. Write a response that appropriately completes the request.\n"
    "\n"
    "Instruction:\n"
    "You are proposing basic skills that a Minecraft agent can learn.\n"
    "You just began Minecraft game.\n"
    "Propose one of the most interesting tasks that you can learn from a given situation in the "
    "input as 'Target Task'.\n"
    "Propose several not interesting tasks as 'Negative Tasks'.\n"
    "\n"
    "Guidelines:\n"
    "Prioritize using your item in your hand and target entities you face.\n"
    "And list other possible tasks that are possible but less interesting tasks.\n"
    "Each task should refer to one specific object in the input.\n"
    "Make sure that the response is as concise as possible, like a pair of an action and a "
    "target object.\n"
    "Answer with each task of less than 5 words.\n"
    "\n"
    "----------------------------------------------------------\n"
    "Input:\n"
    "You see blocks of grass, grass block, wheat, wood, flower.\n"
    "You face entities of horse.\n"
    "You have a diamond sword in your hand.\n"
    "Response:\n"
    "Target Task: combat a horse.\n"
    "Negative Tasks: dig the ground, water the flower, grow a plant.\n"
    "\n"
    "----------------------------------------------------------\n"
    "Input:\n";

}  // namespace

SceneText ParseSceneSpec(const std::string& spec) {
  SceneText scene;
  std::set<std::string> seen;
  for (const std::string& raw : Split(spec, ';')) {
    const std::string part = Trim(raw);
    if (part.empty()) continue;
    const size_t eq = part.find('=');
    if (eq == std::string::npos) {
      throw std::invalid_argument("scene part '" + part +
                                  "' is not key=value (keys: objects, "
                                  "entities, item)");
    }
    std::string key = Trim(part.substr(0, eq));
    const std::string value = part.substr(eq + 1);
    if (key == "blocks") key = "objects";
    if (!seen.insert(key).second) throw std::invalid_argument("scene key '" + key + "' repeated");
    if (key == "objects" || key == "entities") {
      std::vector<std::string>& list = key == "objects" ? scene.objects : scene.entities;
      for (const std::string& name : Split(value, ',')) {
        const std::string n = Readable(name);
        if (!n.empty()) list.push_back(n);
      }
    } else if (key == "item") {
      scene.item = Readable(value);
      if (scene.item == "nothing" || scene.item == "none") scene.item.clear();
    } else {
      throw std::invalid_argument("unknown scene key '" + key + "' (keys: objects, entities, item)");
    }
  }
  return scene;
}

std::string SceneSpec(const SceneText& scene) {
  auto join = [](const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ",") + s;
    return out;
  };
  return "objects=" + join(scene.objects) + ";entities=" + join(scene.entities) + ";item=" + scene.item;
}

std::string ItemPhrase(const std::string& item) {
  const std::string s = Trim(item);
  if (s.empty()) return "nothing";
  for (const char* article : {"a ", "an ", "the ", "some "}) {
    if (s.rfind(article, 0) == 0) return s;
  }
  // Plural and mass nouns of the world (and common Minecraft ones).
  static const std::set<std::string> kNoArticle = {
      "shears", "wool",  "beef",        "leather", "mutton", "raw chicken", "string",      "rotten flesh", "dirt",
      "sand",   "wheat", "wheat seeds", "seeds",   "water",  "milk",        "cooked beef", "nothing"};
  if (kNoArticle.count(s)) return s;
  const char c = static_cast<char>(std::tolower(static_cast<unsigned char>(s[0])));
  const bool vowel = c == 'a' || c == 'e' || c == 'i' || c == 'o' || c == 'u';
  return std::string(vowel ? "an " : "a ") + s;
}

std::string BuildPrompt(const SceneText& scene) {
  std::string prompt = kPreamble;
  prompt += "You see objects of " + JoinOrNothing(scene.objects) + ".\n";
  prompt += "You face entities of " + JoinOrNothing(scene.entities) + ".\n";
  prompt += "You have " + ItemPhrase(scene.item) + " in your hand.\n";
  prompt += "\nResponse:\nTarget Task:";
  return prompt;
}

uint64_t PromptHash(const std::string& prompt) { return Hash64(prompt); }

}  // namespace lift::proposer
