#include "lift/eval/tasks.h"

#include <sstream>
#include <stdexcept>

#include "lift/common/files.h"
#include "lift/common/strings.h"

namespace lift::eval {

std::vector<TaskSpec> DefaultTasks(const std::vector<std::string>& names) {
  std::vector<lift::world::Setup> setups;
  if (names.empty()) {
    setups = lift::world::AllSetups();
  } else {
    for (const auto& n : names) setups.push_back(lift::world::ParseSetup(n));
  }
  std::vector<TaskSpec> out;
  for (auto s : setups) out.push_back({s, lift::world::SetupName(s), lift::world::HumanInstruction(s)});
  return out;
}

std::map<std::string, std::string> ParseInstructionsCsv(const std::string& text, const std::string& name) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = TrimSpace(line);
    if (t.empty() || t[0] == '#') continue;
    const auto where = name + ":" + std::to_string(line_no) + ": ";
    const auto comma = t.find(',');
    if (comma == std::string::npos) throw std::invalid_argument(where + "expected task,instruction");
    const std::string task = TrimSpace(t.substr(0, comma));
    std::string instruction = TrimSpace(t.substr(comma + 1));
    if (task == "task" && instruction == "instruction") continue;  // header
    if (instruction.size() >= 2 && instruction.front() == '"' && instruction.back() == '"') {
      instruction = instruction.substr(1, instruction.size() - 2);
      std::string unq;  // "" inside quotes is one "
      for (size_t i = 0; i < instruction.size(); ++i) {
        unq += instruction[i];
        if (instruction[i] == '"' && i + 1 < instruction.size() && instruction[i + 1] == '"') ++i;
      }
      instruction = TrimSpace(unq);
    }
    try {
      lift::world::ParseSetup(task);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + e.what());
    }
    if (instruction.empty()) throw std::invalid_argument(where + "empty instruction for " + task);
    if (!out.emplace(task, instruction).second) {
      throw std::invalid_argument(where + "task " + task + " given twice");
    }
  }
  return out;
}

void ApplyInstructionsFile(const std::string& path, std::vector<TaskSpec>* tasks) {
  auto text = lift::ReadFile(path);
  if (!text.ok()) throw std::runtime_error("cannot read instructions " + path + ": " + text.status().ToString());
  const auto map = ParseInstructionsCsv(*text, path);
  for (auto& t : *tasks) {
    auto it = map.find(t.name);
    if (it != map.end()) t.instruction = it->second;
  }
}

}  // namespace lift::eval
