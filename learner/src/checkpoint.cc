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

std::string WriteCheckpoint(const std::string& dir, const CheckpointState& state,
                            policy::PolicyNet& net, const ppo::PpoTrainer& trainer, int keep) {
  const std::string sub = IterName(state.iteration);
  const std::string path = dir + "/" + sub;
  MakeDirs(path);
  policy::SavePolicy(net, path + "/policy.blob",
                     {{"policy_version", std::to_string(state.policy_version)},
                      {"run_id", state.run_id}});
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

  // Retention: newest `keep` iter_* directories.
  std::vector<std::string> all;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.rfind("iter_", 0) == 0) all.push_back(name);
  }
  std::sort(all.begin(), all.end());
  const size_t k = static_cast<size_t>(std::max(1, keep));
  for (size_t i = 0; i + k < all.size(); ++i) {
    if (all[i] == sub) continue;
    std::error_code ec;
    fs::remove_all(dir + "/" + all[i], ec);
    if (ec) Log()->warn("could not delete old checkpoint {}: {}", all[i], ec.message());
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

Result<LoadedCheckpoint> LoadLatestCheckpoint(const std::string& dir) {
  auto path = LatestCheckpoint(dir);
  if (!path.ok()) return path.status();
  auto text = ReadFile(*path + "/manifest.textproto");
  if (!text.ok()) return Status::NotFound("checkpoint " + *path + " has no manifest (incomplete)");
  lift::checkpoint::CheckpointManifest m;
  if (!google::protobuf::TextFormat::ParseFromString(*text, &m)) {
    return Status::InvalidArgument(*path + "/manifest.textproto does not parse");
  }
  for (const auto& f : m.files()) {
    auto bytes = ReadFile(*path + "/" + f.path());
    if (!bytes.ok()) return bytes.status();
    if (Hash64(*bytes) != f.content_hash() || bytes->size() != f.bytes()) {
      return Status::InvalidArgument("checkpoint file " + *path + "/" + f.path() +
                                     " does not match its manifest hash");
    }
  }
  auto net = policy::LoadPolicy(*path + "/policy.blob");
  if (!net.ok()) return net.status();
  LoadedCheckpoint out;
  out.state.run_id = m.run_id();
  out.state.iteration = m.iteration();
  out.state.policy_version = m.policy_version();
  out.state.env_steps = m.env_steps();
  out.state.kl_coefficient = m.kl_coefficient();
  out.state.config_textproto = m.config_textproto();
  out.net = net.value();
  out.path = *path;
  return out;
}

}  // namespace lift::learner
