#include "lift/learner/checkpoint.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <vector>

#include <google/protobuf/text_format.h>

#include "checkpoint.pb.h"
#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/learner/checkpoint_manifest.h"

namespace lift::learner {

namespace fs = std::filesystem;

namespace {

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

std::string IterName(uint64_t iteration) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "iter_%06llu", static_cast<unsigned long long>(iteration));
  return buf;
}

void AddFile(const std::string& dir, const std::string& role, const std::string& name,
             lift::checkpoint::CheckpointManifest* manifest) {
  auto bytes = ReadFile(dir + "/" + name);
  if (!bytes.ok()) throw std::runtime_error("checkpoint file missing: " + bytes.status().ToString());
  auto* f = manifest->add_files();
  f->set_role(role);
  f->set_path(name);
  f->set_content_hash(Hash64(*bytes));
  f->set_bytes(bytes->size());
}

}  // namespace

std::string WriteCheckpoint(const std::string& dir, const CheckpointState& state, policy::PolicyNet& net,
                            const ppo::PpoTrainer& trainer, int keep) {
  const std::string sub = IterName(state.iteration);
  const std::string path = dir + "/" + sub;
  MakeDirs(path);
  policy::SavePolicy(net, path + "/policy.blob",
                     {{"policy_version", std::to_string(state.policy_version)}, {"run_id", state.run_id}});
  trainer.Save(path);
  lift::checkpoint::CheckpointManifest m;
  m.set_run_id(state.run_id);
  m.set_iteration(state.iteration);
  m.set_policy_version(state.policy_version);
  m.set_env_steps(state.env_steps);
  m.set_kl_coefficient(state.kl_coefficient);
  m.set_config_textproto(state.config_textproto);
  m.set_created_utc(UtcNow());
  AddFile(path, "model", "policy.blob", &m);
  for (const auto& entry : fs::directory_iterator(path)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ppo_", 0) == 0 && name.find(".tmp") == std::string::npos) {
      AddFile(path, "optimizer", name, &m);
    }
  }
  std::string text;
  google::protobuf::TextFormat::PrintToString(m, &text);
  WriteFileAtomic(path + "/manifest.textproto", text);
  WriteFileAtomic(dir + "/latest", sub + "\n");

  // Retention: the newest `keep` complete iter_* directories. Incomplete
  // ones (no manifest: an earlier write failed) go, and never count, so
  // failed attempts cannot push good checkpoints out.
  std::vector<std::string> complete;
  std::vector<std::string> doomed;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("iter_", 0) != 0 || name == sub) continue;
    (fs::exists(entry.path() / "manifest.textproto") ? complete : doomed).push_back(name);
  }
  std::sort(complete.begin(), complete.end());
  const size_t k = static_cast<size_t>(std::max(1, keep)) - 1;  // besides `sub`
  for (size_t i = 0; i + k < complete.size(); ++i) doomed.push_back(complete[i]);
  for (const auto& name : doomed) {
    std::error_code ec;
    fs::remove_all(dir + "/" + name, ec);
    if (ec) Log()->warn("could not delete old checkpoint {}: {}", name, ec.message());
  }
  return path;
}

Result<std::string> LatestCheckpoint(const std::string& dir) {
  auto latest = ReadFile(dir + "/latest");
  if (!latest.ok()) return Status::NotFound("no checkpoint in " + dir + " (no 'latest' file)");
  std::string name = *latest;
  while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
  if (name.empty() || name.find('/') != std::string::npos) {
    return Status::InvalidArgument(dir + "/latest names '" + name + "'");
  }
  return dir + "/" + name;
}

namespace {

// Reads and verifies one checkpoint directory.
Result<LoadedCheckpoint> LoadCheckpointAt(const std::string& path) {
  auto text = ReadFile(path + "/manifest.textproto");
  if (!text.ok()) return Status::NotFound("checkpoint " + path + " has no manifest (incomplete)");
  auto parsed = ParseCheckpointManifest(*text);
  if (!parsed.ok()) return Status::InvalidArgument(path + "/manifest.textproto: " + parsed.status().message());
  const lift::checkpoint::CheckpointManifest& m = *parsed;
  for (const auto& f : m.files()) {
    auto bytes = ReadFile(path + "/" + f.path());
    if (!bytes.ok()) return bytes.status();
    if (Hash64(*bytes) != f.content_hash() || bytes->size() != f.bytes()) {
      return Status::InvalidArgument("checkpoint file " + path + "/" + f.path() + " does not match its manifest hash");
    }
  }
  auto net = policy::LoadPolicy(path + "/policy.blob");
  if (!net.ok()) return net.status();
  LoadedCheckpoint out;
  out.state.run_id = m.run_id();
  out.state.iteration = m.iteration();
  out.state.policy_version = m.policy_version();
  out.state.env_steps = m.env_steps();
  out.state.kl_coefficient = m.kl_coefficient();
  out.state.config_textproto = m.config_textproto();
  out.net = net.value();
  out.path = path;
  return out;
}

}  // namespace

Result<LoadedCheckpoint> LoadLatestCheckpoint(const std::string& dir) {
  auto latest = LatestCheckpoint(dir);
  Status first_failure = latest.ok() ? Status::Ok() : latest.status();
  if (latest.ok()) {
    auto loaded = LoadCheckpointAt(*latest);
    if (loaded.ok()) return loaded;
    first_failure = loaded.status();
  }
  // The latest is missing or does not verify (a crash inside checkpointing,
  // a damaged disk): the newest older checkpoint that verifies.
  std::vector<std::string> candidates;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.rfind("iter_", 0) == 0) candidates.push_back(dir + "/" + name);
  }
  std::sort(candidates.rbegin(), candidates.rend());
  for (const auto& c : candidates) {
    if (latest.ok() && c == *latest) continue;
    auto loaded = LoadCheckpointAt(c);
    if (loaded.ok()) {
      Log()->warn("latest checkpoint unusable ({}); resuming from the newest good one, {}", first_failure.ToString(),
                  c);
      return loaded;
    }
    Log()->warn("checkpoint {} unusable too: {}", c, loaded.status().ToString());
  }
  return first_failure;
}

}  // namespace lift::learner
