#include "lift/proposer/backend.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "lift/common/hash.h"
#include "lift/proposer/store.h"

namespace lift::proposer {
namespace {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Result<BackendReply> BuiltinBackend::Ask(const ProposalRequest& request) {
  BackendReply reply;
  reply.text = proposer_.Reply(request.scene, request.start_state, request.attempt);
  return reply;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(Trim(field));
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  if (quoted) throw std::invalid_argument("unterminated quote");
  out.push_back(Trim(field));
  return out;
}

FileBackend::FileBackend(const std::string& path) : path_(path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("proposer file backend: cannot open '" + path + "'");
  std::stringstream all;
  all << in.rdbuf();
  key_ = "file:" + path + ":" + std::to_string(Hash64(all.str()));
  if (EndsWith(path, ".jsonl")) {
    int bad = 0;
    for (const Proposal& p : ReadProposalFile(path, &bad)) {
      by_state_[p.start_state] = ParsedReply{p.instruction, p.negatives, {p.instruction}};
    }
    if (by_state_.empty()) {
      throw std::runtime_error("proposer file backend: no proposal in '" + path + "'");
    }
    return;
  }
  std::istringstream lines(all.str());
  std::string line;
  int number = 0;
  std::string key_column;  // "task" or "start_state" from the header
  while (std::getline(lines, line)) {
    ++number;
    const std::string where = path + ":" + std::to_string(number);
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    std::vector<std::string> f;
    try {
      f = SplitCsvLine(line);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(where + ": " + e.what());
    }
    if (key_column.empty()) {
      if (f.size() >= 2 && (f[0] == "task" || f[0] == "start_state") && f[1] == "instruction") {
        key_column = f[0];
        continue;
      }
      throw std::runtime_error(where +
                               ": expected a header line 'task,instruction' or "
                               "'start_state,instruction' (optional third column 'negatives')");
    }
    if (f.size() < 2 || f.size() > 3 || f[0].empty() || f[1].empty()) {
      throw std::runtime_error(where + ": expected " + key_column + ",instruction[,negatives] with non-empty fields");
    }
    ParsedReply reply;
    reply.target = f[1];
    reply.candidates = {f[1]};
    if (f.size() == 3) {
      std::istringstream negs(f[2]);
      std::string n;
      while (std::getline(negs, n, ';')) {
        if (!Trim(n).empty()) reply.negatives.push_back(Trim(n));
      }
    }
    const bool state_key = key_column == "start_state" || f[0].find('/') != std::string::npos;
    auto& map = state_key ? by_state_ : by_setup_;
    if (!map.emplace(f[0], reply).second) {
      throw std::runtime_error(where + ": '" + f[0] + "' appears twice");
    }
  }
  if (by_state_.empty() && by_setup_.empty()) {
    throw std::runtime_error("proposer file backend: no proposal in '" + path + "'");
  }
}

Result<BackendReply> FileBackend::Ask(const ProposalRequest& request) {
  const ParsedReply* found = nullptr;
  if (auto s = by_state_.find(request.start_state); s != by_state_.end()) {
    found = &s->second;
  } else if (auto t = by_setup_.find(request.setup); t != by_setup_.end()) {
    found = &t->second;
  }
  if (found == nullptr) {
    return Status::NotFound("no proposal for '" + request.start_state + "' (setup '" + request.setup + "') in " +
                            path_);
  }
  BackendReply reply;
  reply.text = "Target Task: " + found->target + ".";
  reply.fixed = *found;
  return reply;
}

}  // namespace lift::proposer
