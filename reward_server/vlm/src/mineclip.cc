#include "lift/reward/mineclip.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "lift/common/hash.h"
#include "lift/reward/torch_checkpoint.h"

namespace lift::reward {
namespace {

constexpr const char* kFormat = "lift-vlm/mineclip-attn-v1";
constexpr const char* kVision = "image_encoder.";
constexpr const char* kText = "clip_model.text_model.";
constexpr const char* kTemporal = "temporal_encoder.attn.model.";
// MineCLIP's frame statistics (base.py MC_IMAGE_MEAN / MC_IMAGE_STD).
constexpr float kMean[3] = {0.3331f, 0.3245f, 0.3051f};
constexpr float kStd[3] = {0.2439f, 0.2493f, 0.2873f};

using Shapes = std::vector<std::pair<std::string, std::vector<int64_t>>>;

void AddBlocks(Shapes* s, const std::string& prefix, int layers, int64_t w) {
  for (int i = 0; i < layers; ++i) {
    const std::string b = prefix + "blocks." + std::to_string(i) + ".";
    s->push_back({b + "attn.in_proj_weight", {3 * w, w}});
    s->push_back({b + "attn.in_proj_bias", {3 * w}});
    s->push_back({b + "attn.out_proj.weight", {w, w}});
    s->push_back({b + "attn.out_proj.bias", {w}});
    s->push_back({b + "ln_1.weight", {w}});
    s->push_back({b + "ln_1.bias", {w}});
    s->push_back({b + "mlp.c_fc.weight", {4 * w, w}});
    s->push_back({b + "mlp.c_fc.bias", {4 * w}});
    s->push_back({b + "mlp.c_proj.weight", {w, 4 * w}});
    s->push_back({b + "mlp.c_proj.bias", {w}});
    s->push_back({b + "ln_2.weight", {w}});
    s->push_back({b + "ln_2.bias", {w}});
  }
}

std::string ShapeText(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t k = 0; k < shape.size(); ++k) s += (k ? ", " : "") + std::to_string(shape[k]);
  return s + "]";
}

torch::Tensor Ln(const torch::Tensor& x, const torch::Tensor& w, const torch::Tensor& b) {
  return torch::layer_norm(x, {x.size(-1)}, w, b, 1e-5);
}

// Multi-head softmax attention over [n, L, heads * dh] queries/keys/values.
torch::Tensor Attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, int heads,
                     const torch::Tensor& mask) {
  const int64_t n = q.size(0), l = q.size(1), inner = q.size(2), dh = inner / heads;
  auto split = [&](const torch::Tensor& t) { return t.reshape({n, l, heads, dh}).transpose(1, 2); };
  torch::Tensor att = torch::matmul(split(q), split(k).transpose(-2, -1)) * (1.0 / std::sqrt(static_cast<double>(dh)));
  if (mask.defined()) att = att + mask;
  att = torch::softmax(att, -1);
  return torch::matmul(att, split(v)).transpose(1, 2).reshape({n, l, inner});
}

}  // namespace

Shapes MineClipParameterShapes(const MineClipArchitecture& a) {
  Shapes s;
  const int64_t vw = a.vision_width, tw = a.text_width, e = a.embed_dim;
  const int64_t grid = (a.frame_height / a.patch) * (a.frame_width / a.patch);
  s.push_back({std::string(kVision) + "conv1.weight", {vw, 3, a.patch, a.patch}});
  s.push_back({std::string(kVision) + "cls_token", {vw}});
  s.push_back({std::string(kVision) + "pos_embed", {grid + 1, vw}});
  s.push_back({std::string(kVision) + "ln_pre.weight", {vw}});
  s.push_back({std::string(kVision) + "ln_pre.bias", {vw}});
  AddBlocks(&s, kVision, a.vision_layers, vw);
  s.push_back({std::string(kVision) + "ln_post.weight", {vw}});
  s.push_back({std::string(kVision) + "ln_post.bias", {vw}});
  s.push_back({std::string(kVision) + "projection", {vw, e}});

  s.push_back({std::string(kText) + "token_embedding.weight", {a.vocab_size, tw}});
  s.push_back({std::string(kText) + "pos_embed", {a.context_length, tw}});
  AddBlocks(&s, kText, a.text_layers, tw);
  s.push_back({std::string(kText) + "ln_final.weight", {tw}});
  s.push_back({std::string(kText) + "ln_final.bias", {tw}});
  s.push_back({std::string(kText) + "projection", {tw, e}});
  s.push_back({"clip_model.logit_scale", {}});

  const std::string t = kTemporal;
  const int64_t inner = static_cast<int64_t>(a.temporal_heads) * a.temporal_dim_head;
  const int64_t ff = static_cast<int64_t>(a.temporal_ff_mult) * e;
  s.push_back({t + "pos_emb.emb.weight", {a.temporal_max_len, e}});
  for (int i = 0; i < 2 * a.temporal_depth; ++i) {
    const std::string l = t + "attn_layers.layers." + std::to_string(i) + ".";
    s.push_back({l + "0.0.weight", {e}});
    s.push_back({l + "0.0.bias", {e}});
    if (i % 2 == 0) {
      s.push_back({l + "1.to_q.weight", {inner, e}});
      s.push_back({l + "1.to_k.weight", {inner, e}});
      s.push_back({l + "1.to_v.weight", {inner, e}});
      s.push_back({l + "1.to_out.weight", {e, inner}});
      s.push_back({l + "1.to_out.bias", {e}});
    } else {
      s.push_back({l + "1.net.0.proj.weight", {2 * ff, e}});
      s.push_back({l + "1.net.0.proj.bias", {2 * ff}});
      s.push_back({l + "1.net.3.weight", {e, ff}});
      s.push_back({l + "1.net.3.bias", {e}});
    }
  }
  s.push_back({t + "norm.weight", {e}});
  s.push_back({t + "norm.bias", {e}});

  s.push_back({"reward_head.video_adapter.0.weight", {e, e}});
  s.push_back({"reward_head.video_adapter.0.bias", {e}});
  s.push_back({"reward_head.video_adapter.3.weight", {e, e}});
  s.push_back({"reward_head.video_adapter.3.bias", {e}});
  s.push_back({"reward_head.video_residual_weight", {}});
  return s;
}

torch::Device ParseTorchDevice(const std::string& name) {
  if (name == "cpu") return torch::Device(torch::kCPU);
  int index = -1;
  if (name == "cuda") {
    index = 0;
  } else if (name.rfind("cuda:", 0) == 0 && name.size() > 5 &&
             name.find_first_not_of("0123456789", 5) == std::string::npos && name.size() < 9) {
    index = std::stoi(name.substr(5));
  } else {
    throw std::invalid_argument("device '" + name + "': expected cpu, cuda or cuda:N");
  }
  if (!torch::cuda::is_available()) {
    throw std::invalid_argument("device '" + name +
                                "': this libtorch has no CUDA or sees no GPU (build with a CUDA libtorch: "
                                "docs/real_parts.md)");
  }
  const int64_t count = static_cast<int64_t>(torch::cuda::device_count());
  if (index >= count) {
    throw std::invalid_argument("device '" + name + "': only " + std::to_string(count) + " GPU(s) visible");
  }
  return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(index));
}

struct ClipBlock {
  torch::Tensor in_w, in_b, out_w, out_b, ln1_w, ln1_b, fc_w, fc_b, proj_w, proj_b, ln2_w, ln2_b;
};

struct MineClip::Weights {
  std::map<std::string, torch::Tensor> all;  // canonical name -> tensor on the device
  std::vector<ClipBlock> vision, text;
  const torch::Tensor& at(const std::string& name) const { return all.at(name); }
};

namespace {

std::vector<ClipBlock> Blocks(const std::map<std::string, torch::Tensor>& p, const std::string& prefix, int layers) {
  std::vector<ClipBlock> out;
  for (int i = 0; i < layers; ++i) {
    const std::string b = prefix + "blocks." + std::to_string(i) + ".";
    out.push_back({p.at(b + "attn.in_proj_weight"), p.at(b + "attn.in_proj_bias"), p.at(b + "attn.out_proj.weight"),
                   p.at(b + "attn.out_proj.bias"), p.at(b + "ln_1.weight"), p.at(b + "ln_1.bias"),
                   p.at(b + "mlp.c_fc.weight"), p.at(b + "mlp.c_fc.bias"), p.at(b + "mlp.c_proj.weight"),
                   p.at(b + "mlp.c_proj.bias"), p.at(b + "ln_2.weight"), p.at(b + "ln_2.bias")});
  }
  return out;
}

// CLIP's residual block (pre-LN, packed qkv, QuickGELU).
torch::Tensor RunBlock(torch::Tensor x, const ClipBlock& b, int heads, const torch::Tensor& mask) {
  torch::Tensor y = Ln(x, b.ln1_w, b.ln1_b);
  const auto qkv = torch::linear(y, b.in_w, b.in_b).chunk(3, -1);
  x = x + torch::linear(Attend(qkv[0], qkv[1], qkv[2], heads, mask), b.out_w, b.out_b);
  y = Ln(x, b.ln2_w, b.ln2_b);
  torch::Tensor h = torch::linear(y, b.fc_w, b.fc_b);
  h = h * torch::sigmoid(1.702 * h);
  return x + torch::linear(h, b.proj_w, b.proj_b);
}

// The other places the released file stores the same tensors.
std::string CanonicalName(const std::string& key) {
  const std::pair<const char*, const char*> kCopies[] = {
      {"clip_model.vision_model.", kVision},
      {"reward_head.clip_model.vision_model.", kVision},
      {"reward_head.clip_model.text_model.", kText},
      {"reward_head.clip_model.logit_scale", "clip_model.logit_scale"},
  };
  for (const auto& [copy, canonical] : kCopies) {
    if (key.rfind(copy, 0) == 0) return canonical + key.substr(std::char_traits<char>::length(copy));
  }
  return key;
}

}  // namespace

MineClip::MineClip(const MineClipOptions& options) : options_(options), device_(ParseTorchDevice(options.device)) {
  const std::string where = "MineCLIP checkpoint '" + options.checkpoint + "'";
  if (options_.window < 1 || options_.window > options_.arch.temporal_max_len) {
    throw std::invalid_argument("MineCLIP: window " + std::to_string(options_.window) + " outside 1.." +
                                std::to_string(options_.arch.temporal_max_len) + " (its positional table)");
  }
  if (options_.frame_batch < 1) throw std::invalid_argument("MineCLIP: frame_batch must be >= 1");
  tokenizer_ = std::make_unique<ClipTokenizer>(options_.vocabulary);
  if (tokenizer_->vocab_size() != options_.arch.vocab_size) {
    throw std::runtime_error(
        "CLIP vocabulary '" + options_.vocabulary + "' has " + std::to_string(tokenizer_->vocab_size()) + " ids (" +
        std::to_string(tokenizer_->merges()) + " merges), MineCLIP's token embedding has " +
        std::to_string(options_.arch.vocab_size) + " rows: use CLIP's bpe_simple_vocab_16e6.txt.gz");
  }

  std::map<std::string, torch::Tensor> raw = ReadTorchStateDict(options_.checkpoint);
  const auto shapes = MineClipParameterShapes(options_.arch);
  std::map<std::string, std::vector<int64_t>> expected(shapes.begin(), shapes.end());
  std::map<std::string, torch::Tensor> canonical;
  std::vector<std::pair<std::string, std::string>> copies;  // (file key, canonical)
  for (auto& [stored_key, tensor] : raw) {
    std::string key = stored_key.rfind("model.", 0) == 0 ? stored_key.substr(6) : stored_key;
    const std::string name = CanonicalName(key);
    if (expected.count(name) == 0) {
      throw std::runtime_error(where + ": unexpected parameter '" + stored_key + "' (not the MineCLIP attn variant?)");
    }
    if (name != key) {
      copies.emplace_back(stored_key, name);
    } else {
      canonical[name] = tensor;
    }
  }
  for (const auto& [name, shape] : shapes) {
    auto it = canonical.find(name);
    if (it == canonical.end()) {
      throw std::runtime_error(where + ": missing parameter '" + name + "' " + ShapeText(shape) +
                               " (stored as 'model." + name + "' in the released attn.pth)");
    }
    if (it->second.sizes().vec() != shape) {
      throw std::runtime_error(where + ": parameter '" + name + "' has shape " + ShapeText(it->second.sizes().vec()) +
                               ", expected " + ShapeText(shape));
    }
    if (!it->second.is_floating_point()) {
      throw std::runtime_error(where + ": parameter '" + name + "' is not floating point");
    }
  }
  for (const auto& [stored_key, name] : copies) {
    const torch::Tensor& copy = raw.at(stored_key);
    const torch::Tensor& ref = canonical.at(name);
    const bool same_storage =
        copy.data_ptr() == ref.data_ptr() && copy.sizes() == ref.sizes() && copy.strides() == ref.strides();
    if (!same_storage && (copy.sizes() != ref.sizes() || !torch::equal(copy.to(ref.dtype()), ref))) {
      throw std::runtime_error(where + ": '" + stored_key + "' differs from its copy '" + name +
                               "' (the towers are stored twice and must be equal)");
    }
  }

  Hasher h;
  h.Update(kFormat);
  h.Update("window=" + std::to_string(options_.window));
  h.Update("vocabulary=" + HashHex(tokenizer_->content_hash()));
  w_ = std::make_unique<Weights>();
  for (const auto& [name, shape] : shapes) {
    torch::Tensor t = canonical.at(name).to(torch::kFloat32).contiguous();
    h.Update(name);
    h.Update(t.data_ptr(), static_cast<size_t>(t.numel()) * sizeof(float));
    w_->all[name] = t.to(device_);
  }
  content_hash_ = h.Digest();
  w_->vision = Blocks(w_->all, kVision, options_.arch.vision_layers);
  w_->text = Blocks(w_->all, kText, options_.arch.text_layers);
  logit_scale_ = std::exp(canonical.at("clip_model.logit_scale").item<double>());
  const int64_t ctx = options_.arch.context_length;
  causal_mask_ = torch::full({ctx, ctx}, -std::numeric_limits<float>::infinity()).triu(1).to(device_);
  mean_ = torch::tensor({kMean[0], kMean[1], kMean[2]}).view({1, 3, 1, 1}).to(device_);
  std_ = torch::tensor({kStd[0], kStd[1], kStd[2]}).view({1, 3, 1, 1}).to(device_);
}

MineClip::~MineClip() = default;

torch::Tensor MineClip::Image(const torch::Tensor& x) {
  const auto& a = options_.arch;
  const std::string v = kVision;
  torch::Tensor t = torch::conv2d(x, w_->at(v + "conv1.weight"), {}, a.patch);  // [n, W, gh, gw]
  const int64_t n = t.size(0);
  t = t.flatten(2).transpose(1, 2);  // [n, gh*gw, W]
  const torch::Tensor cls = w_->at(v + "cls_token").view({1, 1, -1}).expand({n, 1, t.size(2)});
  t = torch::cat({cls, t}, 1) + w_->at(v + "pos_embed");
  t = Ln(t, w_->at(v + "ln_pre.weight"), w_->at(v + "ln_pre.bias"));
  for (const auto& b : w_->vision) t = RunBlock(t, b, a.vision_heads, {});
  t = Ln(t.select(1, 0), w_->at(v + "ln_post.weight"), w_->at(v + "ln_post.bias"));
  return torch::matmul(t, w_->at(v + "projection"));
}

torch::Tensor MineClip::EncodeFrames(const torch::Tensor& frames_u8) {
  const auto& a = options_.arch;
  if (frames_u8.scalar_type() != torch::kUInt8 || frames_u8.dim() != 4 || frames_u8.size(1) != a.frame_height ||
      frames_u8.size(2) != a.frame_width || frames_u8.size(3) != 3) {
    throw std::invalid_argument("MineClip::EncodeFrames: expected uint8 [N, " + std::to_string(a.frame_height) + ", " +
                                std::to_string(a.frame_width) + ", 3]");
  }
  std::vector<torch::Tensor> out;
  for (int64_t i = 0; i < frames_u8.size(0); i += options_.frame_batch) {
    const int64_t n = std::min<int64_t>(options_.frame_batch, frames_u8.size(0) - i);
    torch::Tensor x = frames_u8.narrow(0, i, n).to(device_).permute({0, 3, 1, 2}).to(torch::kFloat32).div(255.0);
    x = (x - mean_) / std_;
    out.push_back(Image(x).to(torch::kCPU));
  }
  if (out.empty()) return torch::zeros({0, a.embed_dim});
  return torch::cat(out, 0);
}

torch::Tensor MineClip::Temporal(const torch::Tensor& features) {
  const auto& a = options_.arch;
  const std::string t = kTemporal;
  const int64_t len = features.size(1);
  torch::Tensor x = features + w_->at(t + "pos_emb.emb.weight").narrow(0, 0, len).unsqueeze(0) *
                                   (1.0 / std::sqrt(static_cast<double>(a.embed_dim)));
  for (int i = 0; i < 2 * a.temporal_depth; ++i) {
    const std::string l = t + "attn_layers.layers." + std::to_string(i) + ".";
    const torch::Tensor y = Ln(x, w_->at(l + "0.0.weight"), w_->at(l + "0.0.bias"));
    if (i % 2 == 0) {
      const torch::Tensor o =
          Attend(torch::linear(y, w_->at(l + "1.to_q.weight")), torch::linear(y, w_->at(l + "1.to_k.weight")),
                 torch::linear(y, w_->at(l + "1.to_v.weight")), a.temporal_heads, {});
      x = x + torch::linear(o, w_->at(l + "1.to_out.weight"), w_->at(l + "1.to_out.bias"));
    } else {
      const auto parts =
          torch::linear(y, w_->at(l + "1.net.0.proj.weight"), w_->at(l + "1.net.0.proj.bias")).chunk(2, -1);
      x = x + torch::linear(parts[0] * torch::silu(parts[1]), w_->at(l + "1.net.3.weight"), w_->at(l + "1.net.3.bias"));
    }
  }
  x = Ln(x, w_->at(t + "norm.weight"), w_->at(t + "norm.bias"));
  return x.mean(1);
}

torch::Tensor MineClip::EncodeVideoUnadapted(const torch::Tensor& features) {
  if (features.dim() != 3 || features.size(1) != options_.window || features.size(2) != options_.arch.embed_dim) {
    throw std::invalid_argument("MineClip::EncodeVideo: expected [B, " + std::to_string(options_.window) + ", " +
                                std::to_string(options_.arch.embed_dim) + "]");
  }
  const torch::Tensor v = Temporal(features.to(device_, torch::kFloat32));
  return torch::nn::functional::normalize(v, torch::nn::functional::NormalizeFuncOptions().dim(1)).to(torch::kCPU);
}

torch::Tensor MineClip::EncodeVideo(const torch::Tensor& features) {
  if (features.dim() != 3 || features.size(1) != options_.window || features.size(2) != options_.arch.embed_dim) {
    throw std::invalid_argument("MineClip::EncodeVideo: expected [B, " + std::to_string(options_.window) + ", " +
                                std::to_string(options_.arch.embed_dim) + "]");
  }
  const torch::Tensor v = Temporal(features.to(device_, torch::kFloat32));
  const std::string r = "reward_head.video_adapter.";
  torch::Tensor mlp = torch::relu(torch::linear(v, w_->at(r + "0.weight"), w_->at(r + "0.bias")));
  mlp = torch::linear(mlp, w_->at(r + "3.weight"), w_->at(r + "3.bias"));
  const torch::Tensor s = torch::sigmoid(w_->at("reward_head.video_residual_weight"));
  const torch::Tensor adapted = s * v + (1.0 - s) * mlp;
  return torch::nn::functional::normalize(adapted, torch::nn::functional::NormalizeFuncOptions().dim(1))
      .to(torch::kCPU);
}

torch::Tensor MineClip::EncodeText(const std::vector<std::string>& texts) {
  const auto& a = options_.arch;
  if (texts.empty()) return torch::zeros({0, a.embed_dim});
  std::vector<int64_t> ids;
  for (const auto& t : texts) {
    const auto row = tokenizer_->Encode(t);
    ids.insert(ids.end(), row.begin(), row.end());
  }
  const int64_t b = static_cast<int64_t>(texts.size());
  const torch::Tensor tokens = torch::tensor(ids, torch::kInt64).view({b, a.context_length}).to(device_);
  const std::string p = kText;
  torch::Tensor x = torch::embedding(w_->at(p + "token_embedding.weight"), tokens) + w_->at(p + "pos_embed");
  for (const auto& blk : w_->text) x = RunBlock(x, blk, a.text_heads, causal_mask_);
  x = Ln(x, w_->at(p + "ln_final.weight"), w_->at(p + "ln_final.bias"));
  // The end-of-text token has the largest id of each row.
  const torch::Tensor eot = tokens.argmax(-1);
  x = x.index({torch::arange(b, torch::TensorOptions().dtype(torch::kInt64).device(device_)), eot});
  x = torch::matmul(x, w_->at(p + "projection"));
  return torch::nn::functional::normalize(x, torch::nn::functional::NormalizeFuncOptions().dim(1)).to(torch::kCPU);
}

}  // namespace lift::reward
