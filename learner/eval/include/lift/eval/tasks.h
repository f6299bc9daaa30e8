// The evaluation tasks: the paper's 8 target tasks, each evaluated in its own
// setup, with the instruction given to the policy (the paper's human
// descriptions, lift::world::HumanInstruction, unless a CSV replaces them).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "lift/world/setup.h"

namespace lift::eval {

struct TaskSpec {
  lift::world::Setup setup = lift::world::Setup::kMilkCow;
  std::string name;         // setup name, e.g. "shear_sheep"
  std::string instruction;  // e.g. "shear a sheep and get some wool"
};

// The tasks named in `names` (setup names; empty: all 8 in enum order) with
// the paper's instructions. Throws std::invalid_argument on an unknown name.
std::vector<TaskSpec> DefaultTasks(const std::vector<std::string>& names = {});

// Parses CSV text "task,instruction" (one per line; '#' comments and blank
// lines skipped; an optional header "task,instruction"; the instruction may
// be quoted with "..." and contain commas). Throws std::invalid_argument
// with "name:line: reason" on an unknown task, a duplicate or an empty
// instruction.
std::map<std::string, std::string> ParseInstructionsCsv(const std::string& text, const std::string& name);
// Reads the file and replaces the instructions of the tasks it names.
// Throws std::runtime_error when the file cannot be read.
void ApplyInstructionsFile(const std::string& path, std::vector<TaskSpec>* tasks);

}  // namespace lift::eval
