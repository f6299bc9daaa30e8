#include <cstring>

#include "attention.h"
#include "lift/common/check.h"
#include "lift/policy/policy.h"

namespace lift::policy {
namespace {

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [0,1) from (seed, stream, head).
double Uniform(uint64_t seed, int64_t stream, int head) {
  const uint64_t h = SplitMix64(SplitMix64(seed) ^ SplitMix64(uint64_t(stream) * 64 + head + 1));
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace

double SampleSeeds::Uniform(int64_t env, int head) const {
  if (per_env_.empty()) return policy::Uniform(shared_, env, head);
  LIFT_CHECK_MSG(env >= 0 && env < int64_t(per_env_.size()), "env " << env << " of " << per_env_.size() << " seeds");
  return policy::Uniform(per_env_[size_t(env)], 0, head);
}

ActingPolicy::ActingPolicy(PolicyNet net, int num_envs) : net_(std::move(net)), num_envs_(num_envs) {
  LIFT_CHECK_MSG(num_envs >= 1, "num_envs=" << num_envs);
  const int64_t m = net_->context() - 1;
  for (int l = 0; l < net_->layers(); ++l) {
    k_cache_.push_back(torch::zeros({num_envs, m, net_->hidden()}));
    v_cache_.push_back(torch::zeros({num_envs, m, net_->hidden()}));
  }
  count_.assign(num_envs, 0);
}

void ActingPolicy::ResetEnv(int env) {
  LIFT_CHECK(env >= 0 && env < num_envs_);
  count_[env] = 0;
}

void ActingPolicy::ResetAll() { count_.assign(num_envs_, 0); }

torch::Tensor ActingPolicy::Encode(const std::vector<const uint8_t*>& frames, const std::vector<int64_t>& envs) {
  const auto& c = net_->config();
  const int64_t frame_bytes = int64_t(c.height()) * c.width() * 3;
  auto batch = torch::empty({int64_t(envs.size()), int64_t(c.height()), int64_t(c.width()), 3}, torch::kUInt8);
  uint8_t* dst = batch.data_ptr<uint8_t>();
  for (size_t i = 0; i < envs.size(); ++i) {
    const uint8_t* src = frames[envs[i]];
    LIFT_CHECK_MSG(src != nullptr, "no frame for active env " << envs[i]);
    std::memcpy(dst + i * frame_bytes, src, frame_bytes);
  }
  return net_->EncodeFrames(batch);
}

PolicyOutput ActingPolicy::StepForward(const torch::Tensor& features, const torch::Tensor& instructions,
                                       const std::vector<int64_t>& envs, bool commit) {
  const int64_t b = int64_t(envs.size());
  const int64_t m = net_->context() - 1;
  auto idx = torch::tensor(envs, torch::kInt64);
  // Keys: cache slots 0..m-1 (slot j is m-j steps back, the oldest first),
  // then the current step (offset 0). An env with n cached steps has only
  // the last n slots valid: the memory never reaches before its episode start.
  auto valid = torch::zeros({b, m + 1}, torch::kBool);
  auto valid_a = valid.accessor<bool, 2>();
  for (int64_t i = 0; i < b; ++i) {
    const int64_t n = std::min<int64_t>(count_[envs[i]], m);
    for (int64_t j = m - n; j <= m; ++j) valid_a[i][j] = true;
  }
  auto mask = torch::where(valid, torch::zeros({}), torch::full({}, internal::kMaskValue)).view({b, 1, 1, m + 1});
  auto offsets = torch::arange(m, -1, -1, torch::kInt64);  // m, m-1, ..., 0
  auto instr = instructions.index_select(0, idx);
  torch::Tensor x = features.unsqueeze(1);  // [B,1,hidden]
  for (int l = 0; l < net_->layers(); ++l) {
    torch::Tensor q, k, v;
    net_->Qkv(l, x, &q, &k, &v);
    auto kc = k_cache_[l].index_select(0, idx);
    auto vc = v_cache_[l].index_select(0, idx);
    auto keys = torch::cat({kc, k}, 1);
    auto vals = torch::cat({vc, v}, 1);
    auto rel = net_->RelativeBias(l).index_select(1, offsets).view({1, net_->heads(), 1, m + 1});
    auto attn = internal::Attend(q, keys, vals, rel + mask, net_->heads());
    if (commit && m > 0) {
      k_cache_[l].index_copy_(0, idx, keys.slice(1, 1));
      v_cache_[l].index_copy_(0, idx, vals.slice(1, 1));
    }
    x = net_->FinishLayer(l, x, attn, instr, /*use_adapters=*/true);
  }
  if (commit) {
    for (int64_t e : envs) count_[e] = std::min<int>(count_[e] + 1, int(m));
  }
  return net_->Heads(x);
}

ActingPolicy::Step ActingPolicy::ActFeatures(const torch::Tensor& features, const torch::Tensor& instructions,
                                             const std::vector<bool>& active, bool sample, const SampleSeeds& seeds,
                                             PolicyOutput* raw) {
  torch::NoGradGuard no_grad;
  LIFT_CHECK(int(active.size()) == num_envs_);
  LIFT_CHECK_MSG(
      instructions.dim() == 2 && instructions.size(0) == num_envs_ && instructions.size(1) == net_->instruction_dim(),
      "instructions must be [" << num_envs_ << "," << net_->instruction_dim() << "], got " << instructions.sizes());
  std::vector<int64_t> envs;
  for (int k = 0; k < num_envs_; ++k) {
    if (active[k]) envs.push_back(k);
  }
  Step step;
  step.actions.assign(num_envs_, 0);
  step.log_probs.assign(num_envs_, 0.f);
  step.values.assign(num_envs_, 0.f);
  if (envs.empty()) return step;
  LIFT_CHECK(features.size(0) == int64_t(envs.size()));
  PolicyOutput out = StepForward(features, instructions, envs, /*commit=*/true);
  const int heads = int(out.logits.size());
  std::vector<torch::Tensor> logp(heads);
  for (int h = 0; h < heads; ++h) {
    logp[h] = torch::log_softmax(out.logits[h].squeeze(1), -1).contiguous();
  }
  auto values = out.value.squeeze(1).contiguous();
  for (size_t i = 0; i < envs.size(); ++i) {
    const int64_t env = envs[i];
    int64_t flat = 0;
    float total = 0;
    for (int h = 0; h < heads; ++h) {
      const int64_t n = logp[h].size(1);
      const float* row = logp[h].data_ptr<float>() + i * n;
      int64_t choice = 0;
      if (sample) {
        const double u = seeds.Uniform(env, h);
        double cum = 0;
        choice = n - 1;  // rounding: u beyond the summed mass picks the last
        for (int64_t a = 0; a < n; ++a) {
          cum += std::exp(double(row[a]));
          if (u < cum) {
            choice = a;
            break;
          }
        }
      } else {
        for (int64_t a = 1; a < n; ++a) {
          if (row[a] > row[choice]) choice = a;
        }
      }
      flat = flat * n + choice;
      total += row[choice];
    }
    step.actions[env] = static_cast<uint16_t>(flat);
    step.log_probs[env] = total;
    step.values[env] = values.data_ptr<float>()[i];
  }
  if (raw != nullptr) *raw = out;
  return step;
}

ActingPolicy::Step ActingPolicy::Act(const std::vector<const uint8_t*>& frames, const torch::Tensor& instructions,
                                     const std::vector<bool>& active, bool sample, const SampleSeeds& seeds) {
  torch::NoGradGuard no_grad;
  LIFT_CHECK(int(frames.size()) == num_envs_ && int(active.size()) == num_envs_);
  std::vector<int64_t> envs;
  for (int k = 0; k < num_envs_; ++k) {
    if (active[k]) envs.push_back(k);
  }
  torch::Tensor features = envs.empty() ? torch::Tensor() : Encode(frames, envs);
  return ActFeatures(features, instructions, active, sample, seeds);
}

std::vector<float> ActingPolicy::Values(const std::vector<const uint8_t*>& frames, const torch::Tensor& instructions,
                                        const std::vector<bool>& active) {
  torch::NoGradGuard no_grad;
  LIFT_CHECK(int(frames.size()) == num_envs_ && int(active.size()) == num_envs_);
  std::vector<int64_t> envs;
  for (int k = 0; k < num_envs_; ++k) {
    if (active[k]) envs.push_back(k);
  }
  std::vector<float> values(num_envs_, 0.f);
  if (envs.empty()) return values;
  PolicyOutput out = StepForward(Encode(frames, envs), instructions, envs, /*commit=*/false);
  auto v = out.value.squeeze(1).contiguous();
  for (size_t i = 0; i < envs.size(); ++i) values[envs[i]] = v.data_ptr<float>()[i];
  return values;
}

}  // namespace lift::policy
