#include "lift/proposer/store.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "lift/common/files.h"
#include "lift/common/logging.h"

namespace lift::proposer {

std::string ProposalToJson(const Proposal& p) {
  nlohmann::json j;
  j["start_state"] = p.start_state;
  j["setup"] = p.setup;
  j["world_seed"] = p.world_seed;
  j["scene"] = {{"objects", p.scene.objects}, {"entities", p.scene.entities}, {"item", p.scene.item}};
  j["instruction"] = p.instruction;
  j["negatives"] = p.negatives;
  j["backend"] = p.backend;
  j["backend_key"] = p.backend_key;
  j["prompt_hash"] = p.prompt_hash;
  j["revision"] = p.revision;
  j["fallback"] = p.fallback;
  j["attempts"] = p.attempts;
  j["raw_reply"] = p.raw_reply;
  j["unix_time"] = p.unix_time;
  // Invalid UTF-8 from a server must not make the cache unwritable.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Result<Proposal> ProposalFromJson(const std::string& line) {
  const auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return Status::InvalidArgument("not a JSON object");
  try {
    Proposal p;
    p.start_state = j.at("start_state").get<std::string>();
    p.setup = j.value("setup", "");
    p.world_seed = j.value("world_seed", 0u);
    if (j.contains("scene")) {
      const auto& s = j["scene"];
      p.scene.objects = s.value("objects", std::vector<std::string>{});
      p.scene.entities = s.value("entities", std::vector<std::string>{});
      p.scene.item = s.value("item", "");
    }
    p.instruction = j.at("instruction").get<std::string>();
    p.negatives = j.value("negatives", std::vector<std::string>{});
    p.backend = j.value("backend", "");
    p.backend_key = j.value("backend_key", "");
    p.prompt_hash = j.value("prompt_hash", uint64_t{0});
    p.revision = j.value("revision", 0u);
    p.fallback = j.value("fallback", false);
    p.attempts = j.value("attempts", 0);
    p.raw_reply = j.value("raw_reply", "");
    p.unix_time = j.value("unix_time", 0.0);
    if (p.start_state.empty() || p.instruction.empty()) {
      return Status::InvalidArgument("empty start_state or instruction");
    }
    return p;
  } catch (const nlohmann::json::exception& e) {
    return Status::InvalidArgument(std::string("bad field: ") + e.what());
  }
}

std::vector<Proposal> ReadProposalFile(const std::string& path, int* bad_lines) {
  std::vector<Proposal> out;
  std::ifstream in(path);
  if (!in) return out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    Result<Proposal> p = ProposalFromJson(line);
    if (!p.ok()) {
      Log("store")->warn("{}:{}: skipping a bad cache line ({})", path, number, p.status().message());
      if (bad_lines != nullptr) ++*bad_lines;
      continue;
    }
    out.push_back(std::move(p).value());
  }
  return out;
}

ProposalStore::ProposalStore(const std::string& path, const std::string& backend_key)
    : path_(path), backend_key_(backend_key) {
  const size_t slash = path_.rfind('/');
  if (slash != std::string::npos && slash > 0) MakeDirs(path_.substr(0, slash));
  for (const Proposal& p : ReadProposalFile(path_, &bad_lines_)) {
    int64_t& max = max_revision_.emplace(p.start_state, -1).first->second;
    max = std::max<int64_t>(max, p.revision);
    if (p.backend_key != backend_key_) {
      ++other_backend_lines_;
      continue;
    }
    Index(p);
  }
}

std::string ProposalStore::SceneKey(const std::string& start_state, const SceneText& scene, uint64_t prompt_hash) {
  return start_state + "|" + SceneSpec(scene) + "|" + std::to_string(prompt_hash);
}

void ProposalStore::Index(const Proposal& p) {
  current_[p.start_state] = p;
  if (by_scene_.insert_or_assign(SceneKey(p.start_state, p.scene, p.prompt_hash), p).second) {
    ++scene_count_[p.start_state];
  }
}

int ProposalStore::SceneCount(const std::string& start_state) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = scene_count_.find(start_state);
  return it == scene_count_.end() ? 0 : it->second;
}

std::vector<Proposal> ProposalStore::Current() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Proposal> out;
  for (const auto& [k, p] : current_) out.push_back(p);
  return out;
}

std::optional<Proposal> ProposalStore::CurrentFor(const std::string& start_state) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = current_.find(start_state);
  if (it == current_.end()) return std::nullopt;
  return it->second;
}

std::optional<Proposal> ProposalStore::Find(const std::string& start_state, const SceneText& scene,
                                            uint64_t prompt_hash) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = by_scene_.find(SceneKey(start_state, scene, prompt_hash));
  if (it == by_scene_.end()) return std::nullopt;
  return it->second;
}

int64_t ProposalStore::MaxRevision(const std::string& start_state) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = max_revision_.find(start_state);
  return it == max_revision_.end() ? -1 : it->second;
}

Status ProposalStore::Append(const Proposal& proposal) {
  const std::string line = ProposalToJson(proposal) + "\n";
  std::lock_guard<std::mutex> lock(mutex_);
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Status::Internal("open " + path_ + ": " + std::strerror(errno));
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const std::string err = std::strerror(errno);
      ::close(fd);
      return Status::Internal("write " + path_ + ": " + err);
    }
    done += static_cast<size_t>(n);
  }
  ::fsync(fd);
  ::close(fd);
  int64_t& max = max_revision_.emplace(proposal.start_state, -1).first->second;
  max = std::max<int64_t>(max, proposal.revision);
  if (proposal.backend_key == backend_key_) Index(proposal);
  return Status::Ok();
}

}  // namespace lift::proposer
