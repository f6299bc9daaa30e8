#include "lift/reward/video_text_model.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <google/protobuf/text_format.h>

#include "lift/common/files.h"
#include "lift/common/hash.h"
#include "lift/common/logging.h"
#include "lift/common/tensor_blob.h"
#include "lift/reward/mineclip.h"

namespace lift::reward {
namespace {

constexpr const char* kFormat = "lift-vlm/tiny-clip-v1";
constexpr int kMaxWords = 16;
constexpr int kMaxFeaturesPerWord = 24;
const double kMaxLogLogitScale = std::log(100.0);

std::string ArchText(const config::VlmArchitecture& arch) {
  std::string text;
  google::protobuf::TextFormat::Printer printer;
  printer.SetSingleLineMode(true);
  printer.PrintToString(arch, &text);
  return text;
}

// Every architecture field with its value, defaults included, so two
// architectures compare field by field.
std::map<std::string, std::string> ArchFields(const config::VlmArchitecture& arch) {
  std::map<std::string, std::string> out;
  const auto* d = arch.GetDescriptor();
  const auto* r = arch.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* f = d->field(i);
    out[f->name()] = std::to_string(r->GetUInt32(arch, f));
  }
  return out;
}

void Require(bool ok, const std::string& field, const std::string& reason) {
  if (!ok) throw std::invalid_argument("vlm architecture: " + field + " " + reason);
}

}  // namespace

std::vector<std::string> TextWords(const std::string& text) {
  std::vector<std::string> words;
  std::string cur;
  for (char ch : text) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (std::isalnum(c)) {
      cur.push_back(static_cast<char>(std::tolower(c)));
    } else if (!cur.empty()) {
      words.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) words.push_back(cur);
  if (words.size() > static_cast<size_t>(kMaxWords)) words.resize(kMaxWords);
  return words;
}

std::vector<int64_t> WordFeatureIds(const std::string& word, int buckets) {
  // Bucket 0 is padding; features map to 1..buckets-1.
  auto bucket = [buckets](const std::string& s) {
    return static_cast<int64_t>(1 + Hash64(s) % static_cast<uint64_t>(buckets - 1));
  };
  std::vector<int64_t> ids;
  ids.push_back(bucket("w:" + word));
  const std::string padded = "<" + word + ">";
  for (size_t i = 0; i + 3 <= padded.size() && ids.size() < kMaxFeaturesPerWord; ++i) {
    ids.push_back(bucket("t:" + padded.substr(i, 3)));
  }
  return ids;
}

struct TinyClipImpl : torch::nn::Module {
  TinyClipImpl(const config::VlmArchitecture& a, int window) {
    const int c = static_cast<int>(a.base_channels());
    const int f = static_cast<int>(a.frame_features());
    const int d = static_cast<int>(a.embed_dim());
    const int td = static_cast<int>(a.text_dim());
    auto conv = [](int in, int out) {
      return torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 4).stride(2).padding(1));
    };
    conv1 = register_module("conv1", conv(3, c));
    conv2 = register_module("conv2", conv(c, 2 * c));
    conv3 = register_module("conv3", conv(2 * c, 4 * c));
    conv4 = register_module("conv4", conv(4 * c, 4 * c));
    const int flat = 4 * c * static_cast<int>(a.frame_height() / 16) * static_cast<int>(a.frame_width() / 16);
    frame_proj = register_module("frame_proj", torch::nn::Linear(flat, f));
    frame_norm = register_module("frame_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({f})));
    positions = register_parameter("positions", torch::randn({static_cast<int64_t>(a.temporal_frames()), f}) * 0.02);
    temporal = register_module(
        "temporal", torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(f, a.attention_heads())
                                                           .dim_feedforward(a.ff_dim())
                                                           .dropout(0.0)));
    video_proj = register_module("video_proj", torch::nn::Linear(2 * f, d));
    text_embed = register_module(
        "text_embed", torch::nn::Embedding(torch::nn::EmbeddingOptions(a.text_buckets(), td).padding_idx(0)));
    text_gru = register_module("text_gru", torch::nn::GRU(torch::nn::GRUOptions(td, td).batch_first(true)));
    text_proj = register_module("text_proj", torch::nn::Linear(2 * td, d));
    logit_scale = register_parameter("logit_scale", torch::full({1}, std::log(1.0 / 0.07)));
    (void)window;
  }

  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr}, conv4{nullptr};
  torch::nn::Linear frame_proj{nullptr};
  torch::nn::LayerNorm frame_norm{nullptr};
  torch::Tensor positions;
  torch::nn::TransformerEncoderLayer temporal{nullptr};
  torch::nn::Linear video_proj{nullptr};
  torch::nn::Embedding text_embed{nullptr};
  torch::nn::GRU text_gru{nullptr};
  torch::nn::Linear text_proj{nullptr};
  torch::Tensor logit_scale;
  torch::nn::Linear class_head{nullptr};
};

TinyClip::TinyClip(const config::VlmArchitecture& arch, int window, uint64_t seed) : arch_(arch), window_(window) {
  Require(window >= 1 && window <= 64, "window", "must be in 1..64 (is " + std::to_string(window) + ")");
  Require(arch.temporal_frames() >= 1 && arch.temporal_frames() <= static_cast<uint32_t>(window), "temporal_frames",
          "must be in 1..window");
  Require(window % arch.temporal_frames() == 0, "temporal_frames", "must divide the window " + std::to_string(window));
  Require(arch.frame_height() >= 16 && arch.frame_height() % 16 == 0, "frame_height", "must be a multiple of 16");
  Require(arch.frame_width() >= 16 && arch.frame_width() % 16 == 0, "frame_width", "must be a multiple of 16");
  Require(arch.base_channels() >= 1 && arch.base_channels() <= 256, "base_channels", "must be in 1..256");
  Require(arch.frame_features() >= 8, "frame_features", "must be >= 8");
  Require(arch.embed_dim() >= 2, "embed_dim", "must be >= 2");
  Require(arch.text_buckets() >= 16, "text_buckets", "must be >= 16");
  Require(arch.text_dim() >= 4, "text_dim", "must be >= 4");
  Require(arch.attention_heads() >= 1 && arch.frame_features() % arch.attention_heads() == 0, "attention_heads",
          "must divide frame_features");
  Require(arch.ff_dim() >= 1, "ff_dim", "must be >= 1");
  const int stride = window / static_cast<int>(arch.temporal_frames());
  for (int k = 0; k < static_cast<int>(arch.temporal_frames()); ++k) {
    temporal_indices_.push_back(window - 1 - stride * (static_cast<int>(arch.temporal_frames()) - 1 - k));
  }
  torch::manual_seed(seed);
  impl_ = std::make_unique<TinyClipImpl>(arch, window);
  impl_->eval();
  RehashWeights();
}

TinyClip::~TinyClip() = default;

torch::nn::Module& TinyClip::module() { return *impl_; }
void TinyClip::Train(bool on) { impl_->train(on); }
int TinyClip::embed_dim() const { return static_cast<int>(arch_.embed_dim()); }
int TinyClip::frame_features() const { return static_cast<int>(arch_.frame_features()); }
int TinyClip::frame_height() const { return static_cast<int>(arch_.frame_height()); }
int TinyClip::frame_width() const { return static_cast<int>(arch_.frame_width()); }
torch::Tensor TinyClip::logit_scale_param() { return impl_->logit_scale; }

double TinyClip::LogitScale() const { return std::exp(std::min(impl_->logit_scale.item<double>(), kMaxLogLogitScale)); }

torch::Tensor TinyClip::EncodeFrames(const torch::Tensor& frames_u8) {
  if (frames_u8.scalar_type() != torch::kUInt8 || frames_u8.dim() != 4 || frames_u8.size(1) != frame_height() ||
      frames_u8.size(2) != frame_width() || frames_u8.size(3) != 3) {
    throw std::invalid_argument("EncodeFrames: expected uint8 [N, " + std::to_string(frame_height()) + ", " +
                                std::to_string(frame_width()) + ", 3]");
  }
  auto& m = *impl_;
  torch::Tensor x = frames_u8.permute({0, 3, 1, 2}).to(torch::kFloat32);
  x = x.mul(1.0 / 63.75).sub(2.0);  // (x/255 - 0.5) / 0.25
  x = torch::relu(m.conv1->forward(x));
  x = torch::relu(m.conv2->forward(x));
  x = torch::relu(m.conv3->forward(x));
  x = torch::relu(m.conv4->forward(x));
  x = m.frame_proj->forward(x.flatten(1));
  return m.frame_norm->forward(x);
}

torch::Tensor TinyClip::EncodeVideo(const torch::Tensor& features) {
  if (features.dim() != 3 || features.size(1) != window_ || features.size(2) != frame_features()) {
    throw std::invalid_argument("EncodeVideo: expected [B, " + std::to_string(window_) + ", " +
                                std::to_string(frame_features()) + "]");
  }
  auto& m = *impl_;
  const auto idx = torch::tensor(temporal_indices_, torch::kInt64);
  torch::Tensor x = features.index_select(1, idx);  // [B, T', F]
  const torch::Tensor delta = x.select(1, x.size(1) - 1) - x.select(1, 0);
  x = x + m.positions.unsqueeze(0);
  x = m.temporal->forward(x.transpose(0, 1)).transpose(0, 1);  // [B, T', F]
  torch::Tensor v = torch::cat({x.mean(1), delta}, 1);
  v = m.video_proj->forward(v);
  return torch::nn::functional::normalize(v, torch::nn::functional::NormalizeFuncOptions().dim(1));
}

torch::Tensor TinyClip::EncodeText(const std::vector<std::string>& texts) {
  auto& m = *impl_;
  const int64_t b = static_cast<int64_t>(texts.size());
  const int buckets = static_cast<int>(arch_.text_buckets());
  std::vector<std::vector<std::vector<int64_t>>> feats(texts.size());
  int64_t max_words = 1;
  for (size_t i = 0; i < texts.size(); ++i) {
    std::vector<std::string> words = TextWords(texts[i]);
    if (words.empty()) words.push_back("");  // a fixed "<>" trigram-free token
    for (const auto& w : words) feats[i].push_back(WordFeatureIds(w, buckets));
    max_words = std::max<int64_t>(max_words, static_cast<int64_t>(words.size()));
  }
  torch::Tensor ids = torch::zeros({b, max_words, kMaxFeaturesPerWord}, torch::kInt64);
  torch::Tensor word_mask = torch::zeros({b, max_words}, torch::kFloat32);
  std::vector<int64_t> last(texts.size());
  auto ids_a = ids.accessor<int64_t, 3>();
  auto mask_a = word_mask.accessor<float, 2>();
  for (size_t i = 0; i < texts.size(); ++i) {
    for (size_t w = 0; w < feats[i].size(); ++w) {
      for (size_t k = 0; k < feats[i][w].size(); ++k) ids_a[i][w][k] = feats[i][w][k];
      mask_a[i][w] = 1.0f;
    }
    last[i] = static_cast<int64_t>(feats[i].size()) - 1;
  }
  torch::Tensor e = m.text_embed->forward(ids);  // [B, W, K, td]
  const torch::Tensor feat_mask = ids.ne(0).to(torch::kFloat32).unsqueeze(-1);
  torch::Tensor words = (e * feat_mask).sum(2) / feat_mask.sum(2).clamp_min(1.0);  // [B, W, td]
  auto out = std::get<0>(m.text_gru->forward(words));                              // [B, W, td]
  const auto last_idx = torch::tensor(last, torch::kInt64).view({b, 1, 1}).expand({b, 1, out.size(2)});
  const torch::Tensor final_state = out.gather(1, last_idx).squeeze(1);
  const torch::Tensor wm = word_mask.unsqueeze(-1);
  const torch::Tensor mean = (words * wm).sum(1) / wm.sum(1).clamp_min(1.0);
  torch::Tensor t = m.text_proj->forward(torch::cat({final_state, mean}, 1));
  return torch::nn::functional::normalize(t, torch::nn::functional::NormalizeFuncOptions().dim(1));
}

void TinyClip::SetNumClasses(int n) {
  impl_->class_head =
      impl_->register_module("class_head", torch::nn::Linear(static_cast<int64_t>(arch_.embed_dim()), n));
}

torch::Tensor TinyClip::ClassLogits(const torch::Tensor& video_embeddings) {
  if (!impl_->class_head) throw std::logic_error("TinyClip: SetNumClasses first");
  return impl_->class_head->forward(video_embeddings);
}

namespace {
// Every parameter but the training-only class head.
NamedTensors ScoringParameters(torch::nn::Module& m) {
  NamedTensors out;
  for (auto& [name, t] : ModuleParameters(m, false)) {
    if (name.rfind("class_head.", 0) == 0) continue;
    out.emplace_back(name, t);
  }
  return out;
}
}  // namespace

void TinyClip::RehashWeights() {
  const TensorBlob blob = EncodeTensors(ScoringParameters(*impl_));
  Hasher h;
  h.Update(kFormat);
  h.Update(ArchText(arch_));
  h.Update("window=" + std::to_string(window_));
  h.Update(HashHex(blob.content_hash));
  content_hash_ = h.Digest();
}

void SaveTinyClip(TinyClip& model, const std::string& path, const std::string& note, Storage storage) {
  std::map<std::string, std::string> meta;
  meta["format"] = kFormat;
  meta["architecture"] = ArchText(model.architecture());
  meta["window"] = std::to_string(model.window());
  meta["note"] = note;
  meta["storage"] = storage == Storage::kHalf ? "float16" : "float32";
  // The class head is a training aid: checkpoints hold the scoring model only.
  NamedTensors params = ScoringParameters(model.module());
  if (storage == Storage::kHalf) {
    for (auto& [name, t] : params) {
      if (t.scalar_type() == torch::kFloat32) t = t.to(torch::kFloat16);
    }
  }
  WriteBlobFile(path, EncodeTensors(params, meta));
}

std::unique_ptr<TinyClip> LoadTinyClip(const std::string& path, const ExpectedModel* expected) {
  std::map<std::string, std::string> meta;
  Result<NamedTensors> tensors = ReadBlobFile(path, &meta);
  if (!tensors.ok()) {
    throw std::runtime_error("video-text model '" + path + "': " + tensors.status().ToString());
  }
  if (meta["format"] != kFormat) {
    throw std::runtime_error("video-text model '" + path + "': format '" + meta["format"] + "', expected '" + kFormat +
                             "'");
  }
  config::VlmArchitecture arch;
  if (!google::protobuf::TextFormat::ParseFromString(meta["architecture"], &arch)) {
    throw std::runtime_error("video-text model '" + path + "': unreadable architecture '" + meta["architecture"] + "'");
  }
  int window = 0;
  try {
    window = std::stoi(meta["window"]);
  } catch (const std::exception&) {
    throw std::runtime_error("video-text model '" + path + "': bad window '" + meta["window"] + "'");
  }
  if (expected != nullptr) {
    std::string diff;
    if (expected->window != window) {
      diff += " window: checkpoint " + std::to_string(window) + ", config " + std::to_string(expected->window) + ";";
    }
    const auto have = ArchFields(arch);
    const auto want = ArchFields(expected->arch);
    for (const auto& [name, value] : want) {
      if (have.at(name) != value) {
        diff += " architecture." + name + ": checkpoint " + have.at(name) + ", config " + value + ";";
      }
    }
    if (!diff.empty()) {
      throw std::runtime_error("video-text model '" + path + "' does not match the configured model:" + diff +
                               " (retrain with `lift-vlm train` or fix reward.architecture)");
    }
  }
  // Half-precision files (Storage::kHalf) widen to the model's float32.
  for (auto& [name, t] : *tensors) {
    if (t.scalar_type() == torch::kFloat16) t = t.to(torch::kFloat32);
  }
  auto model = std::make_unique<TinyClip>(arch, window, 0);
  Status s = LoadIntoModule(*tensors, &model->module(), /*require_all=*/true);
  if (!s.ok()) throw std::runtime_error("video-text model '" + path + "': " + s.ToString());
  model->RehashWeights();
  return model;
}

std::unique_ptr<VideoTextModel> LoadRewardModel(const std::string& path, const config::RewardConfig& cfg,
                                                const std::string& device) {
  if (cfg.model() == config::MINECLIP) {
    MineClipOptions o;
    o.checkpoint = path;
    o.vocabulary = cfg.mineclip().vocabulary();
    o.device = device;
    o.frame_batch = static_cast<int>(cfg.mineclip().frame_batch());
    o.window = static_cast<int>(cfg.window());
    return std::make_unique<MineClip>(o);
  }
  ExpectedModel expected;
  expected.arch = cfg.architecture();
  expected.window = static_cast<int>(cfg.window());
  return LoadTinyClip(path, &expected);
}

void ValidateRewardModelConfig(const config::RunConfig& cfg, const ConfigSource& source) {
  const auto& r = cfg.reward();
  if (r.model() != config::MINECLIP) return;
  const MineClipArchitecture arch = MineClipArchitecture::Official();
  auto require_file = [&](const std::string& field, const std::string& value, const std::string& what) {
    if (value.empty()) throw ConfigError(source.Where(field), "model MINECLIP needs " + what + " here");
    if (!std::filesystem::is_regular_file(value)) {
      throw ConfigError(source.Where(field), "no file at '" + value + "' (" + what + ")");
    }
  };
  require_file("reward.model_path", r.model_path(), "the released MineCLIP checkpoint (attn.pth)");
  require_file("reward.mineclip.vocabulary", r.mineclip().vocabulary(),
               "CLIP's BPE vocabulary (bpe_simple_vocab_16e6.txt.gz)");
  try {
    ParseTorchDevice(r.mineclip().device());
  } catch (const std::invalid_argument& e) {
    throw ConfigError(source.Where("reward.mineclip.device"), e.what());
  }
  if (r.mineclip().frame_batch() < 1 || r.mineclip().frame_batch() > 4096) {
    throw ConfigError(source.Where("reward.mineclip.frame_batch"), "must be in 1..4096");
  }
  if (r.window() < 1 || r.window() > static_cast<uint32_t>(arch.temporal_max_len)) {
    throw ConfigError(
        source.Where("reward.window"),
        "MineCLIP takes windows of 1.." + std::to_string(arch.temporal_max_len) + " frames (trained with 16)");
  }
  if (cfg.world().height() != static_cast<uint32_t>(arch.frame_height) ||
      cfg.world().width() != static_cast<uint32_t>(arch.frame_width)) {
    throw ConfigError(source.Where("world.height"), "MineCLIP takes 160x256 frames; world is " +
                                                        std::to_string(cfg.world().height()) + "x" +
                                                        std::to_string(cfg.world().width()));
  }
  if (cfg.learner().policy().instruction_dim() != static_cast<uint32_t>(arch.embed_dim)) {
    throw ConfigError(source.Where("learner.policy.instruction_dim"),
                      "MineCLIP embeds instructions in 512 dimensions; the policy takes " +
                          std::to_string(cfg.learner().policy().instruction_dim()));
  }
  const auto& st = r.stabilization();
  if (st.enabled() && (st.a() != 0.005 || st.b() != 21 || st.window() != 50)) {
    Log()->warn(
        "reward.stabilization is a {} b {} window {}; the paper's values for MineCLIP's score scale "
        "(exp(logit_scale) * cos) are a 0.005, b 21, window 50 (deploy/configs/mineclip.textproto)",
        st.a(), st.b(), st.window());
  }
}

}  // namespace lift::reward
