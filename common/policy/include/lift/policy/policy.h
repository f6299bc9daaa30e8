// The language-conditioned policy: a frozen behaviour prior (IMPALA CNN frame
// encoder + causal transformer memory + factored action heads) with trainable
// instruction adapters and a value head. Shared by actors, learner and
// evaluation. See docs/policy.md.
//
// Contract:
// - EncodeFrames: uint8 [N,H,W,3] RGB -> features [N,hidden]. Frozen (unless
//   cfg.no_prior), so callers compute it once per frame without grad.
// - Forward: per-layer causal attention with a banded mask of width
//   cfg.context (step t attends to steps t-context+1..t of the same row),
//   a learned relative-position bias per head, pre-LN blocks. In every block
//   an adapter after attention and one after the MLP, each applied to the
//   sublayer output u: u' = u + g(ReLU(f([u ; instruction]))), width
//   hidden/adapter_factor, g initialised to exactly zero, so at
//   initialisation Forward(..., true) == Forward(..., false) (the prior).
//   Receptive field: layers*(context-1)+1 steps.
// - ActingPolicy keeps, per env and layer, the keys/values of the last
//   context-1 steps (a KV cache), so acting step by step gives the same
//   outputs as one Forward over the whole episode (up to float rounding).
// - Trainable: adapters + value head (everything when cfg.no_prior).
//   Frozen parameters have requires_grad false.
// Thread-safety: a PolicyNet is not synchronised; one thread uses it at a
// time (share read-only only under torch::NoGradGuard with no concurrent
// LoadTrainable).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "lift/common/status.h"
#include "lift/common/tensor_blob.h"
#include "policy_config.pb.h"

namespace lift::policy {

// Per head logits [B,T,n_k] (heads of lift::world::ActionHeadSizes(), in
// order) and value [B,T].
struct PolicyOutput {
  std::vector<torch::Tensor> logits;
  torch::Tensor value;
};

class BlockImpl;  // one transformer block (policy.cc)

// Validates a PolicyConfig (sizes, divisibility); InvalidArgument naming the
// field.
Status ValidatePolicyConfig(const lift::config::PolicyConfig& cfg);

class PolicyNetImpl : public torch::nn::Module {
 public:
  // Throws std::invalid_argument when ValidatePolicyConfig fails.
  // Initialises with torch's RNG seeded from cfg.init_seed().
  explicit PolicyNetImpl(const lift::config::PolicyConfig& cfg);

  const lift::config::PolicyConfig& config() const { return cfg_; }
  bool no_prior() const { return cfg_.no_prior(); }
  // True when the frame encoder has trainable parameters (no_prior).
  bool encoder_trainable() const { return cfg_.no_prior(); }
  int hidden() const { return static_cast<int>(cfg_.hidden()); }
  int context() const { return static_cast<int>(cfg_.context()); }
  int layers() const { return static_cast<int>(cfg_.layers()); }
  int instruction_dim() const { return static_cast<int>(cfg_.instruction_dim()); }
  // Steps of earlier context a step's output depends on: layers*(context-1).
  int receptive_field() const { return layers() * (context() - 1); }

  // uint8 [N,H,W,3] -> float [N,hidden].
  torch::Tensor EncodeFrames(const torch::Tensor& frames_u8);

  // features [B,T,hidden]; instruction [B,D] (L2-normalized); key_valid
  // [B,T] bool (optional; false = padding, never attended to; rows are padded
  // at the front). use_adapters=false gives the frozen prior's output.
  PolicyOutput Forward(const torch::Tensor& features, const torch::Tensor& instruction, bool use_adapters = true,
                       const torch::Tensor& key_valid = {});

  // Adapters + value head (all parameters when no_prior), registration order.
  std::vector<torch::Tensor> TrainableParameters();
  // Names and tensors of the trainable parameters (for Weights samples and
  // checkpoints) and of the frozen ones (the prior, for the Model sample).
  lift::NamedTensors TrainableNamed();
  lift::NamedTensors FrozenNamed();
  // Copies parameters in by name (InvalidArgument on an unknown name or a
  // shape mismatch; every parameter of the group must be present).
  Status LoadTrainable(const lift::NamedTensors& tensors);
  Status LoadFrozen(const lift::NamedTensors& tensors);
  // Sets g = 0 in every adapter (adapted policy == prior again).
  void ResetAdapters();
  // V = 0 everywhere: the value head is not trained by cloning, so a run
  // that starts from the prior would otherwise start from random values
  // whose noise swamps returns of O(1) per success.
  void ResetValueHead();
  // The prior's parameters (encoder, trunk, action heads) and a switch for
  // their requires_grad: on only while behaviour cloning trains them.
  std::vector<torch::Tensor> PriorParameters();
  void SetPriorRequiresGrad(bool on);

  // Building blocks shared by Forward and ActingPolicy (incremental path).
  // x [B,T,hidden] -> q, k, v [B,T,hidden] of block `layer`.
  void Qkv(int layer, const torch::Tensor& x, torch::Tensor* q, torch::Tensor* k, torch::Tensor* v);
  // Rest of block `layer` given the attention result (before the output
  // projection) [B,T,hidden]: projection, adapter, residual, MLP, adapter.
  torch::Tensor FinishLayer(int layer, const torch::Tensor& x, const torch::Tensor& attn,
                            const torch::Tensor& instruction, bool use_adapters);
  // Learned relative-position bias of block `layer`, [heads, context]
  // (index = t - s, the distance from query step t back to key step s).
  torch::Tensor RelativeBias(int layer) const;
  // Final norm, action heads and value head on the trunk output [B,T,hidden].
  PolicyOutput Heads(const torch::Tensor& h);
  int heads() const { return static_cast<int>(cfg_.heads()); }

 private:
  torch::Tensor Adapter(const torch::nn::Linear& f, const torch::nn::Linear& g, const torch::Tensor& u,
                        const torch::Tensor& instruction);
  bool IsTrainableName(const std::string& name) const;
  Status LoadGroup(const lift::NamedTensors& tensors, bool trainable);

  lift::config::PolicyConfig cfg_;
  torch::nn::Sequential cnn_{nullptr};
  torch::nn::Linear cnn_fc_{nullptr};
  std::vector<std::shared_ptr<BlockImpl>> blocks_;
  torch::nn::LayerNorm final_ln_{nullptr};
  std::vector<torch::nn::Linear> action_heads_;
  torch::nn::Linear value_head_{nullptr};
};
TORCH_MODULE(PolicyNet);

// Sum over heads of log pi_k(a_k) for flat actions [B,T] (int64) -> [B,T].
torch::Tensor ActionLogProb(const PolicyOutput& out, const torch::Tensor& flat_actions);
// Sum over heads of the entropy -> [B,T].
torch::Tensor Entropy(const PolicyOutput& out);
// KL(p || q) per step, summed over heads (the joint KL of the factored
// distribution) -> [B,T].
torch::Tensor KlDivergence(const PolicyOutput& p, const PolicyOutput& q);
// Flat actions [...] (int64) -> per head component [...] (int64), and back.
std::vector<torch::Tensor> SplitActions(const torch::Tensor& flat_actions);

// Where a Step's sampling randomness comes from. Sampling is a pure function
// of these seeds, so the same seeds reproduce every action.
//  Shared(seed): env k draws from (seed, k): one number per call, for callers
//   that own their batching (the actors, the prior's recordings).
//  PerEnv(seeds): env k draws from seeds[k] alone, so its actions do not
//   depend on the slot or the batch it is stepped in (the evaluators key the
//   seed by episode and step).
class SampleSeeds {
 public:
  static SampleSeeds Shared(uint64_t seed) { return SampleSeeds(seed, {}); }
  // seeds[k] for env k (entries of inactive envs are unused).
  static SampleSeeds PerEnv(std::vector<uint64_t> seeds) { return SampleSeeds(0, std::move(seeds)); }
  // Uniform in [0, 1) for one head of one env. REQUIRES (PerEnv): env <
  // the number of seeds.
  double Uniform(int64_t env, int head) const;

 private:
  SampleSeeds(uint64_t shared, std::vector<uint64_t> per_env) : shared_(shared), per_env_(std::move(per_env)) {}
  uint64_t shared_;
  std::vector<uint64_t> per_env_;  // empty: Shared
};

// Incremental acting for K environments at once (actors, evaluation).
class ActingPolicy {
 public:
  ActingPolicy(PolicyNet net, int num_envs);
  int num_envs() const { return num_envs_; }
  const PolicyNet& net() const { return net_; }
  // Clears env's memory (at episode start).
  void ResetEnv(int env);
  void ResetAll();

  struct Step {
    std::vector<uint16_t> actions;  // flat (lift::world::EncodeAction); 0 for inactive envs
    std::vector<float> log_probs;   // log pi(action)
    std::vector<float> values;
  };
  // frames: one height*width*3 uint8 pointer per env (the current
  // observation; may be null for inactive envs); instructions [K,D]
  // (L2-normalized); active[k]=false skips env k (its memory is unchanged).
  // sample=true samples from the policy (deterministic given the seeds),
  // false takes the per-head argmax. Advances each active env's memory.
  Step Act(const std::vector<const uint8_t*>& frames, const torch::Tensor& instructions,
           const std::vector<bool>& active, bool sample, uint64_t seed) {
    return Act(frames, instructions, active, sample, SampleSeeds::Shared(seed));
  }
  Step Act(const std::vector<const uint8_t*>& frames, const torch::Tensor& instructions,
           const std::vector<bool>& active, bool sample, const SampleSeeds& seeds);
  // Value of the current observation without advancing the memory (the
  // bootstrap value V(s_L) of a truncated episode). 0 for inactive envs.
  std::vector<float> Values(const std::vector<const uint8_t*>& frames, const torch::Tensor& instructions,
                            const std::vector<bool>& active);
  // Same as Act/Values but from precomputed features [K,hidden] (tests).
  Step ActFeatures(const torch::Tensor& features, const torch::Tensor& instructions, const std::vector<bool>& active,
                   bool sample, uint64_t seed, PolicyOutput* raw = nullptr) {
    return ActFeatures(features, instructions, active, sample, SampleSeeds::Shared(seed), raw);
  }
  Step ActFeatures(const torch::Tensor& features, const torch::Tensor& instructions, const std::vector<bool>& active,
                   bool sample, const SampleSeeds& seeds, PolicyOutput* raw = nullptr);

 private:
  PolicyOutput StepForward(const torch::Tensor& features, const torch::Tensor& instructions,
                           const std::vector<int64_t>& envs, bool commit);
  torch::Tensor Encode(const std::vector<const uint8_t*>& frames, const std::vector<int64_t>& envs);

  PolicyNet net_;
  int num_envs_;
  // Per layer: keys / values of the last context-1 steps, [K, context-1, hidden],
  // oldest first; count_[k] of them are valid (the newest ones).
  std::vector<torch::Tensor> k_cache_, v_cache_;
  std::vector<int> count_;
};

// Architecture as protobuf text (travels in the Model sample) and back.
std::string PolicyConfigToText(const lift::config::PolicyConfig& cfg);
Result<lift::config::PolicyConfig> PolicyConfigFromText(const std::string& text);

// A whole network as one blob file: meta "policy_config" (text), "kind"
// ("lift.policy"), extra meta; every parameter. Content hash in the blob.
lift::TensorBlob EncodePolicy(PolicyNet& net, const std::map<std::string, std::string>& meta = {});
void SavePolicy(PolicyNet& net, const std::string& path, const std::map<std::string, std::string>& meta = {});
// Rebuilds the architecture from the meta and loads every parameter.
Result<PolicyNet> DecodePolicy(const void* data, size_t size, std::map<std::string, std::string>* meta = nullptr);
Result<PolicyNet> LoadPolicy(const std::string& path, std::map<std::string, std::string>* meta = nullptr);
// Builds a network from an architecture text and its frozen tensors (the
// Model sample); trainable parameters keep their initial values (adapters at
// g = 0) until LoadTrainable.
Result<PolicyNet> BuildFromPrior(const std::string& config_text, const lift::NamedTensors& frozen);

}  // namespace lift::policy
