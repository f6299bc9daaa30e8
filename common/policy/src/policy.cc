#include "lift/policy/policy.h"
#include "lift/common/check.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include <google/protobuf/text_format.h>

#include "attention.h"
#include "lift/world/action.h"

namespace lift::policy {

namespace internal {

torch::Tensor Attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, const torch::Tensor& bias,
                     int heads) {
  const int64_t b = q.size(0), tq = q.size(1), tk = k.size(1), h = q.size(2);
  const int64_t dh = h / heads;
  auto qh = q.view({b, tq, heads, dh}).transpose(1, 2);
  auto kh = k.view({b, tk, heads, dh}).transpose(1, 2);
  auto vh = v.view({b, tk, heads, dh}).transpose(1, 2);
  auto scores = torch::matmul(qh, kh.transpose(-2, -1)).mul(1.0 / std::sqrt(double(dh))) + bias;
  auto probs = torch::softmax(scores, -1);
  return torch::matmul(probs, vh).transpose(1, 2).reshape({b, tq, h});
}

}  // namespace internal

namespace {

namespace nn = torch::nn;

// IMPALA residual block: x + conv(relu(conv(relu(x)))).
struct ResBlockImpl : nn::Module {
  explicit ResBlockImpl(int64_t c)
      : conv0(register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c, c, 3).padding(1)))),
        conv1(register_module("conv1", nn::Conv2d(nn::Conv2dOptions(c, c, 3).padding(1)))) {}
  torch::Tensor forward(const torch::Tensor& x) { return x + conv1(torch::relu(conv0(torch::relu(x)))); }
  nn::Conv2d conv0, conv1;
};
TORCH_MODULE(ResBlock);

int64_t PoolOut(int64_t s) { return (s - 1) / 2 + 1; }  // maxpool 3, stride 2, pad 1

}  // namespace

class BlockImpl : public nn::Module {
 public:
  BlockImpl(int64_t hidden, int64_t heads, int64_t context, int64_t mlp, int64_t adapter, int64_t instruction_dim) {
    ln1 = register_module("ln1", nn::LayerNorm(nn::LayerNormOptions(std::vector<int64_t>{hidden})));
    q = register_module("q", nn::Linear(hidden, hidden));
    k = register_module("k", nn::Linear(nn::LinearOptions(hidden, hidden).bias(false)));
    v = register_module("v", nn::Linear(nn::LinearOptions(hidden, hidden).bias(false)));
    out = register_module("out", nn::Linear(hidden, hidden));
    rel_bias = register_parameter("rel_bias", torch::randn({heads, context}) * 0.02);
    ln2 = register_module("ln2", nn::LayerNorm(nn::LayerNormOptions(std::vector<int64_t>{hidden})));
    mlp1 = register_module("mlp1", nn::Linear(hidden, mlp));
    mlp2 = register_module("mlp2", nn::Linear(mlp, hidden));
    att_adapter_f = register_module("att_adapter_f", nn::Linear(hidden + instruction_dim, adapter));
    att_adapter_g = register_module("att_adapter_g", nn::Linear(adapter, hidden));
    mlp_adapter_f = register_module("mlp_adapter_f", nn::Linear(hidden + instruction_dim, adapter));
    mlp_adapter_g = register_module("mlp_adapter_g", nn::Linear(adapter, hidden));
  }
  nn::LayerNorm ln1{nullptr}, ln2{nullptr};
  nn::Linear q{nullptr}, k{nullptr}, v{nullptr}, out{nullptr}, mlp1{nullptr}, mlp2{nullptr};
  torch::Tensor rel_bias;
  nn::Linear att_adapter_f{nullptr}, att_adapter_g{nullptr};
  nn::Linear mlp_adapter_f{nullptr}, mlp_adapter_g{nullptr};
};

Status ValidatePolicyConfig(const lift::config::PolicyConfig& c) {
  auto bad = [](const std::string& field, const std::string& why) {
    return Status::InvalidArgument(field + ": " + why);
  };
  if (c.height() < 8 || c.height() > 512) return bad("height", "must be in 8..512");
  if (c.width() < 8 || c.width() > 512) return bad("width", "must be in 8..512");
  if (c.hidden() < 8 || c.hidden() > 8192) return bad("hidden", "must be in 8..8192");
  if (c.layers() < 1 || c.layers() > 32) return bad("layers", "must be in 1..32");
  if (c.heads() < 1 || c.hidden() % c.heads() != 0)
    return bad("heads", "must be >= 1 and divide hidden (" + std::to_string(c.hidden()) + ")");
  if (c.context() < 1 || c.context() > 1024) return bad("context", "must be in 1..1024");
  if (c.adapter_factor() < 1 || c.hidden() % c.adapter_factor() != 0)
    return bad("adapter_factor", "must be >= 1 and divide hidden");
  if (c.instruction_dim() < 1 || c.instruction_dim() > 4096) return bad("instruction_dim", "must be in 1..4096");
  if (c.cnn_width() < 1 || c.cnn_width() > 256) return bad("cnn_width", "must be in 1..256");
  if (c.mlp_ratio() < 1 || c.mlp_ratio() > 16) return bad("mlp_ratio", "must be in 1..16");
  return Status::Ok();
}

PolicyNetImpl::PolicyNetImpl(const lift::config::PolicyConfig& cfg) : cfg_(cfg) {
  if (Status s = ValidatePolicyConfig(cfg); !s.ok()) throw std::invalid_argument(s.message());
  // A fixed seed makes the random initialisation (prior training, no_prior
  // runs) reproducible; the global generator is restored afterwards.
  auto gen = at::detail::getDefaultCPUGenerator();
  const torch::Tensor saved_state = gen.get_state();
  torch::manual_seed(cfg.init_seed());

  const int64_t w = cfg.cnn_width();
  const int64_t chans[3] = {w, 2 * w, 2 * w};
  cnn_ = nn::Sequential();
  int64_t in = 3, sh = cfg.height(), sw = cfg.width();
  for (int i = 0; i < 3; ++i) {
    cnn_->push_back(nn::Conv2d(nn::Conv2dOptions(in, chans[i], 3).padding(1)));
    cnn_->push_back(nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1)));
    cnn_->push_back(ResBlock(chans[i]));
    cnn_->push_back(ResBlock(chans[i]));
    in = chans[i];
    sh = PoolOut(sh);
    sw = PoolOut(sw);
  }
  register_module("cnn", cnn_);
  const int64_t hidden = cfg.hidden();
  cnn_fc_ = register_module("cnn_fc", nn::Linear(in * sh * sw, hidden));
  for (uint32_t l = 0; l < cfg.layers(); ++l) {
    auto block = std::make_shared<BlockImpl>(hidden, cfg.heads(), cfg.context(), hidden * cfg.mlp_ratio(),
                                             hidden / cfg.adapter_factor(), cfg.instruction_dim());
    blocks_.push_back(register_module("block" + std::to_string(l), block));
  }
  final_ln_ = register_module("final_ln", nn::LayerNorm(nn::LayerNormOptions(std::vector<int64_t>{hidden})));
  const auto& sizes = lift::world::ActionHeadSizes();
  const auto& names = lift::world::ActionHeadNames();
  for (size_t i = 0; i < sizes.size(); ++i) {
    action_heads_.push_back(register_module("head_" + names[i], nn::Linear(hidden, sizes[i])));
  }
  value_head_ = register_module("value_head", nn::Linear(hidden, 1));
  ResetAdapters();
  for (auto& p : named_parameters(/*recurse=*/true)) {
    p.value().set_requires_grad(IsTrainableName(p.key()));
  }
  gen.set_state(saved_state);
}

bool PolicyNetImpl::IsTrainableName(const std::string& name) const {
  if (cfg_.no_prior()) return true;
  return name.find("adapter") != std::string::npos || name.rfind("value_head", 0) == 0;
}

void PolicyNetImpl::ResetAdapters() {
  torch::NoGradGuard no_grad;
  for (auto& b : blocks_) {
    for (auto* g : {&b->att_adapter_g, &b->mlp_adapter_g}) {
      (*g)->weight.zero_();
      (*g)->bias.zero_();
    }
  }
}

void PolicyNetImpl::ResetValueHead() {
  torch::NoGradGuard no_grad;
  value_head_->weight.zero_();
  value_head_->bias.zero_();
}

torch::Tensor PolicyNetImpl::EncodeFrames(const torch::Tensor& frames_u8) {
  LIFT_CHECK_MSG(
      frames_u8.dim() == 4 && frames_u8.size(1) == cfg_.height() && frames_u8.size(2) == cfg_.width() &&
          frames_u8.size(3) == 3,
      "EncodeFrames wants uint8 [N," << cfg_.height() << "," << cfg_.width() << ",3], got " << frames_u8.sizes());
  auto x = frames_u8.permute({0, 3, 1, 2}).to(torch::kFloat32).mul(1.0 / 255.0);
  auto y = torch::relu(cnn_->forward(x)).flatten(1);
  return torch::relu(cnn_fc_->forward(y));
}

void PolicyNetImpl::Qkv(int layer, const torch::Tensor& x, torch::Tensor* q, torch::Tensor* k, torch::Tensor* v) {
  auto& b = blocks_[layer];
  auto y = b->ln1->forward(x);
  *q = b->q->forward(y);
  *k = b->k->forward(y);
  *v = b->v->forward(y);
}

torch::Tensor PolicyNetImpl::Adapter(const nn::Linear& f, const nn::Linear& g, const torch::Tensor& u,
                                     const torch::Tensor& instruction) {
  auto tau = instruction.unsqueeze(1).expand({u.size(0), u.size(1), instruction.size(1)});
  return u + g.ptr()->forward(torch::relu(f.ptr()->forward(torch::cat({u, tau}, -1))));
}

torch::Tensor PolicyNetImpl::FinishLayer(int layer, const torch::Tensor& x, const torch::Tensor& attn,
                                         const torch::Tensor& instruction, bool use_adapters) {
  auto& b = blocks_[layer];
  auto a = b->out->forward(attn);
  if (use_adapters) a = Adapter(b->att_adapter_f, b->att_adapter_g, a, instruction);
  auto h = x + a;
  auto m = b->mlp2->forward(torch::relu(b->mlp1->forward(b->ln2->forward(h))));
  if (use_adapters) m = Adapter(b->mlp_adapter_f, b->mlp_adapter_g, m, instruction);
  return h + m;
}

torch::Tensor PolicyNetImpl::RelativeBias(int layer) const { return blocks_[layer]->rel_bias; }

PolicyOutput PolicyNetImpl::Heads(const torch::Tensor& h) {
  PolicyOutput out;
  auto y = final_ln_->forward(h);
  for (auto& head : action_heads_) out.logits.push_back(head->forward(y));
  out.value = value_head_->forward(y).squeeze(-1);
  return out;
}

PolicyOutput PolicyNetImpl::Forward(const torch::Tensor& features, const torch::Tensor& instruction, bool use_adapters,
                                    const torch::Tensor& key_valid) {
  LIFT_CHECK_MSG(features.dim() == 3 && features.size(2) == hidden(),
                 "Forward wants features [B,T," << hidden() << "], got " << features.sizes());
  LIFT_CHECK_MSG(
      instruction.dim() == 2 && instruction.size(0) == features.size(0) && instruction.size(1) == instruction_dim(),
      "Forward wants instruction [B," << instruction_dim() << "], got " << instruction.sizes());
  const int64_t t = features.size(1);
  const int64_t c = context();
  auto pos = torch::arange(t, torch::kInt64);
  auto offsets = pos.unsqueeze(1) - pos.unsqueeze(0);                    // [T,T]: query t - key s
  auto allowed = offsets.ge(0).logical_and(offsets.lt(c)).unsqueeze(0);  // [1,T,T]
  if (key_valid.defined()) {
    LIFT_CHECK(key_valid.dim() == 2 && key_valid.size(0) == features.size(0) && key_valid.size(1) == t);
    // Padding keys are never attended to; a padding query attends to itself
    // only, so its (ignored) output stays finite.
    allowed = allowed.logical_and(key_valid.to(torch::kBool).unsqueeze(1))
                  .logical_or(torch::eye(t, torch::kBool).unsqueeze(0));
  }
  auto mask =
      torch::where(allowed, torch::zeros({}), torch::full({}, internal::kMaskValue)).unsqueeze(1);  // [B|1,1,T,T]
  auto index = offsets.clamp(0, c - 1).flatten();
  torch::Tensor x = features;
  for (int l = 0; l < layers(); ++l) {
    torch::Tensor q, k, v;
    Qkv(l, x, &q, &k, &v);
    auto rel = RelativeBias(l).index_select(1, index).view({heads(), t, t}).unsqueeze(0);
    auto attn = internal::Attend(q, k, v, rel + mask, heads());
    x = FinishLayer(l, x, attn, instruction, use_adapters);
  }
  return Heads(x);
}

std::vector<torch::Tensor> PolicyNetImpl::TrainableParameters() {
  std::vector<torch::Tensor> out;
  for (auto& p : named_parameters(true)) {
    if (IsTrainableName(p.key())) out.push_back(p.value());
  }
  return out;
}

std::vector<torch::Tensor> PolicyNetImpl::PriorParameters() {
  std::vector<torch::Tensor> out;
  for (auto& p : named_parameters(true)) {
    if (!IsTrainableName(p.key())) out.push_back(p.value());
  }
  return out;
}

void PolicyNetImpl::SetPriorRequiresGrad(bool on) {
  for (auto& p : PriorParameters()) p.set_requires_grad(on);
}

lift::NamedTensors PolicyNetImpl::TrainableNamed() {
  lift::NamedTensors out;
  for (auto& p : named_parameters(true)) {
    if (IsTrainableName(p.key())) out.emplace_back(p.key(), p.value());
  }
  return out;
}

lift::NamedTensors PolicyNetImpl::FrozenNamed() {
  lift::NamedTensors out;
  for (auto& p : named_parameters(true)) {
    if (!IsTrainableName(p.key())) out.emplace_back(p.key(), p.value());
  }
  return out;
}

Status PolicyNetImpl::LoadGroup(const lift::NamedTensors& tensors, bool trainable) {
  auto params = named_parameters(true);
  std::set<std::string> seen;
  for (const auto& [name, value] : tensors) {
    const torch::Tensor* target = params.find(name);
    if (target == nullptr) return Status::InvalidArgument("unknown parameter '" + name + "'");
    if (IsTrainableName(name) != trainable) {
      return Status::InvalidArgument("parameter '" + name + "' is " + (trainable ? "frozen" : "trainable") +
                                     " in this network");
    }
    if (!target->sizes().equals(value.sizes())) {
      std::ostringstream os;
      os << "parameter '" << name << "' has shape " << value.sizes() << ", network wants " << target->sizes();
      return Status::InvalidArgument(os.str());
    }
    seen.insert(name);
  }
  for (auto& p : params) {
    if (IsTrainableName(p.key()) == trainable && !seen.count(p.key())) {
      return Status::InvalidArgument("parameter '" + p.key() + "' missing");
    }
  }
  torch::NoGradGuard no_grad;
  for (const auto& [name, value] : tensors) {
    params[name].copy_(value.to(torch::kFloat32));
  }
  return Status::Ok();
}

Status PolicyNetImpl::LoadTrainable(const lift::NamedTensors& tensors) { return LoadGroup(tensors, true); }

Status PolicyNetImpl::LoadFrozen(const lift::NamedTensors& tensors) { return LoadGroup(tensors, false); }

std::vector<torch::Tensor> SplitActions(const torch::Tensor& flat_actions) {
  const auto& sizes = lift::world::ActionHeadSizes();
  std::vector<torch::Tensor> parts(sizes.size());
  torch::Tensor rest = flat_actions.to(torch::kInt64);
  for (int i = static_cast<int>(sizes.size()) - 1; i >= 0; --i) {
    parts[i] = rest.remainder(sizes[i]);
    rest = rest.div(sizes[i], "floor");
  }
  return parts;
}

torch::Tensor ActionLogProb(const PolicyOutput& out, const torch::Tensor& flat_actions) {
  auto parts = SplitActions(flat_actions);
  torch::Tensor total;
  for (size_t i = 0; i < out.logits.size(); ++i) {
    auto lp = torch::log_softmax(out.logits[i], -1).gather(-1, parts[i].unsqueeze(-1)).squeeze(-1);
    total = total.defined() ? total + lp : lp;
  }
  return total;
}

torch::Tensor Entropy(const PolicyOutput& out) {
  torch::Tensor total;
  for (const auto& logits : out.logits) {
    auto lp = torch::log_softmax(logits, -1);
    auto e = -(lp.exp() * lp).sum(-1);
    total = total.defined() ? total + e : e;
  }
  return total;
}

torch::Tensor KlDivergence(const PolicyOutput& p, const PolicyOutput& q) {
  LIFT_CHECK(p.logits.size() == q.logits.size());
  torch::Tensor total;
  for (size_t i = 0; i < p.logits.size(); ++i) {
    auto lp = torch::log_softmax(p.logits[i], -1);
    auto lq = torch::log_softmax(q.logits[i], -1);
    auto kl = (lp.exp() * (lp - lq)).sum(-1);
    total = total.defined() ? total + kl : kl;
  }
  return total;
}

}  // namespace lift::policy
