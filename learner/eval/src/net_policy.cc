#include "lift/eval/net_policy.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "checkpoint.pb.h"
#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/learner/checkpoint_manifest.h"
#include "lift/reward/video_text_model.h"
#include "lift/reward/vlm_tools.h"
#include "run_config.pb.h"

namespace lift::eval {
namespace fs = std::filesystem;

namespace {

class NetPolicy : public EvalPolicy {
 public:
  NetPolicy(lift::policy::PolicyNet net, const InstructionEmbeddings& emb, bool sample, uint64_t seed)
      : net_(std::move(net)), embeddings_(emb), sample_(sample), seed_(seed) {}
  std::string Name() const override { return "policy"; }
  lift::policy::BatchedRollout MakeEnvs(const lift::policy::RolloutOptions& options) override {
    lift::policy::RolloutOptions o = options;
    o.sample = sample_;
    episode_seeds_.assign(static_cast<size_t>(o.num_envs), 0);
    episode_steps_.assign(static_cast<size_t>(o.num_envs), 0);
    step_seeds_.assign(static_cast<size_t>(o.num_envs), 0);
    return lift::policy::BatchedRollout(net_, o);
  }
  std::vector<float> Begin(int env, const TaskSpec& task, uint64_t episode_seed) override {
    auto it = embeddings_.find(task.name);
    if (it == embeddings_.end()) throw std::runtime_error("eval: no instruction embedding for " + task.name);
    if (static_cast<int>(it->second.size()) != net_->instruction_dim()) {
      throw std::runtime_error("eval: instruction embedding of " + task.name + " has " +
                               std::to_string(it->second.size()) + " values, the policy expects " +
                               std::to_string(net_->instruction_dim()));
    }
    episode_seeds_.at(static_cast<size_t>(env)) = episode_seed;
    episode_steps_.at(static_cast<size_t>(env)) = 0;
    return it->second;
  }
  // Each episode's sampling is keyed by (seed, episode seed, step), not by
  // its slot or by how many envs share the Step: an episode ends the same
  // way whatever the batching, the thread count or the episode count, and
  // two checkpoints or wordings meet the same random numbers in the same
  // episode (a paired comparison).
  const std::vector<lift::policy::EnvStep>& Step(lift::policy::BatchedRollout& envs) override {
    for (size_t k = 0; k < step_seeds_.size(); ++k) {
      if (!envs.active(static_cast<int>(k))) continue;
      const uint64_t key[3] = {seed_, episode_seeds_[k], episode_steps_[k]++};
      step_seeds_[k] = lift::Hash64(key, sizeof(key));
    }
    return envs.Step(lift::policy::SampleSeeds::PerEnv(step_seeds_));
  }

 private:
  lift::policy::PolicyNet net_;
  InstructionEmbeddings embeddings_;
  bool sample_;
  uint64_t seed_;
  std::vector<uint64_t> episode_seeds_;  // per slot: its episode's seed
  std::vector<uint64_t> episode_steps_;  // per slot: steps taken in its episode
  std::vector<uint64_t> step_seeds_;     // per slot: this Step's sampling seed
};

}  // namespace

LoadedPolicy LoadPolicyCheckpoint(const std::string& path_in) {
  fs::path path(path_in);
  if (!fs::exists(path)) throw std::runtime_error("eval: no checkpoint at " + path_in);
  LoadedPolicy out;
  if (fs::is_directory(path) && fs::exists(path / "latest") && !fs::exists(path / "policy.blob")) {
    auto latest = lift::ReadFile((path / "latest").string());
    if (!latest.ok()) throw std::runtime_error("eval: cannot read " + (path / "latest").string());
    std::string name = *latest;
    while (!name.empty() && (name.back() == '\n' || name.back() == ' ')) name.pop_back();
    fs::path target(name);
    path = target.is_absolute() ? target : path / target;
  }
  fs::path blob = path;
  if (fs::is_directory(path)) {
    blob = path / "policy.blob";
    const fs::path manifest_path = path / "manifest.textproto";
    if (!fs::exists(manifest_path)) {
      throw std::runtime_error("eval: " + path.string() + " has no manifest.textproto (incomplete checkpoint)");
    }
    auto text = lift::ReadFile(manifest_path.string());
    if (!text.ok()) throw std::runtime_error("eval: cannot read " + manifest_path.string());
    auto parsed = lift::learner::ParseCheckpointManifest(*text, {"policy.blob"});
    if (!parsed.ok()) {
      throw std::runtime_error("eval: " + manifest_path.string() + ": " + parsed.status().ToString());
    }
    const lift::checkpoint::CheckpointManifest& manifest = *parsed;
    out.iteration = manifest.iteration();
    for (const auto& f : manifest.files()) {
      if (f.path() != "policy.blob") continue;
      auto bytes = lift::ReadFile(blob.string());
      if (!bytes.ok()) throw std::runtime_error("eval: cannot read " + blob.string());
      if (f.has_content_hash() && lift::Hash64(*bytes) != f.content_hash()) {
        throw std::runtime_error("eval: " + blob.string() + " does not match the hash in its manifest");
      }
    }
  }
  auto net = lift::policy::LoadPolicy(blob.string(), &out.meta);
  if (!net.ok()) throw std::runtime_error("eval: cannot load policy " + blob.string() + ": " + net.status().ToString());
  out.net = *net;
  out.path = blob.string();
  return out;
}

std::string RewardModelPath(const lift::config::RunConfig& cfg) {
  if (!cfg.reward().model_path().empty()) return cfg.reward().model_path();
  // Where `./deploy/lift run` keeps the model this config defines (trained,
  // or copied from deploy/models/), so a run's config evaluates as it ran.
  // (Only TinyClip is cached by fingerprint; MineCLIP needs model_path.)
  const fs::path models = (fs::path(cfg.run_dir()) / ".." / "models").lexically_normal();
  if (cfg.reward().model() == lift::config::TINY_CLIP) {
    const fs::path cached = models / ("vlm-" + lift::reward::VlmFingerprint(cfg) + ".pt");
    if (fs::exists(cached)) return cached.string();
  }
  return (models / "vlm.pt").string();
}

InstructionEmbeddings EmbedWithRewardModel(const lift::config::RunConfig& cfg, const std::vector<TaskSpec>& tasks) {
  const std::string path = RewardModelPath(cfg);
  if (!fs::exists(path)) {
    throw std::runtime_error("eval: no reward model at " + path +
                             " (the instruction embeddings come from it; train it with lift-vlm)");
  }
  auto model = lift::reward::LoadRewardModel(path, cfg.reward());
  torch::NoGradGuard no_grad;
  std::vector<std::string> texts;
  for (const auto& t : tasks) texts.push_back(t.instruction);
  auto emb = model->EncodeText(texts).to(torch::kFloat32).contiguous();
  // L2-normalized by contract; renormalize against rounding.
  emb = emb / emb.norm(2, 1, true).clamp_min(1e-12);
  InstructionEmbeddings out;
  for (size_t i = 0; i < tasks.size(); ++i) {
    auto row = emb[i];
    out[tasks[i].name] = std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel());
  }
  lift::Log("eval")->info("embedded {} instructions with {} ({})", tasks.size(), model->name(), path);
  return out;
}

std::vector<WordingMatch> MatchWordings(const InstructionEmbeddings& reworded, const InstructionEmbeddings& reference) {
  auto cosine = [](const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) throw std::invalid_argument("eval: instruction embeddings of different sizes");
    double dot = 0, na = 0, nb = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      dot += double(a[i]) * b[i];
      na += double(a[i]) * a[i];
      nb += double(b[i]) * b[i];
    }
    return na > 0 && nb > 0 ? dot / std::sqrt(na * nb) : 0.0;
  };
  std::vector<WordingMatch> out;
  for (const auto& [task, emb] : reworded) {
    auto own = reference.find(task);
    if (own == reference.end()) continue;
    WordingMatch m;
    m.task = task;
    m.own_cosine = cosine(emb, own->second);
    m.nearest_cosine = -2;
    for (const auto& [other, ref] : reference) {
      const double c = cosine(emb, ref);
      if (c > m.nearest_cosine) {
        m.nearest_cosine = c;
        m.nearest_task = other;
      }
    }
    out.push_back(m);
  }
  return out;
}

InstructionEmbeddings ZeroEmbeddings(const std::vector<TaskSpec>& tasks, int dim) {
  InstructionEmbeddings out;
  for (const auto& t : tasks) out[t.name] = std::vector<float>(dim, 0.0f);
  return out;
}

PolicyFactory NetPolicyFactory(const std::string& path, InstructionEmbeddings embeddings, bool sample, uint64_t seed,
                               bool reset_adapters) {
  return [=](int /*num_envs*/, int /*thread*/) -> std::unique_ptr<EvalPolicy> {
    LoadedPolicy loaded = LoadPolicyCheckpoint(path);
    loaded.net->eval();
    if (reset_adapters) loaded.net->ResetAdapters();
    return std::make_unique<NetPolicy>(loaded.net, embeddings, sample, seed);
  };
}

}  // namespace lift::eval
