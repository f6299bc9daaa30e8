// MineCLIP against the independent Python implementation
// (tests/mineclip/mineclip_reference.py): the same checkpoint and frames
// must give the same features and embeddings within 1e-4 (relative to
// max(1, |reference|)), and broken checkpoints are refused by name.
#include "lift/reward/mineclip.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "lift/common/config.h"
#include "lift/reward/scoring.h"
#include "mineclip_fixture.h"

namespace lift::reward {
namespace {

using testing::ArchFromJson;
using testing::LoadReference;
using testing::MaxRelDiff;
using testing::MineClipFixture;

constexpr double kTol = 1e-4;

std::vector<std::string> Texts(const std::string& dir) {
  const auto j = nlohmann::json::parse(testing::ReadAll(dir + "/texts.json"));
  std::vector<std::string> out;
  for (const auto& c : j) out.push_back(c.at("text"));
  return out;
}

MineClipOptions Options(const std::string& dir, const std::string& size, const std::string& file = "attn.pth") {
  MineClipOptions o;
  o.checkpoint = dir + "/" + size + "/" + file;
  o.vocabulary = dir + "/vocab.txt.gz";
  o.arch = ArchFromJson(dir + "/" + size + "/arch.json");
  return o;
}

void ExpectMatchesReference(MineClip& model, const std::string& dir, const std::string& size) {
  torch::NoGradGuard no_grad;
  auto ref = LoadReference(dir + "/" + size + "/outputs.pt");
  const torch::Tensor feats = model.EncodeFrames(ref.at("frames"));
  EXPECT_LE(MaxRelDiff(feats, ref.at("features")), kTol) << "frame features";
  const torch::Tensor video = model.EncodeVideo(ref.at("window_features"));
  EXPECT_LE(MaxRelDiff(video, ref.at("video")), kTol) << "video embeddings";
  EXPECT_LE(MaxRelDiff(model.EncodeVideoUnadapted(ref.at("window_features")), ref.at("video_unadapted")), kTol)
      << "video embeddings before the adapter";
  // From our own features too (the windows index the frames).
  const torch::Tensor own = feats.index({ref.at("window_index")});
  EXPECT_LE(MaxRelDiff(model.EncodeVideo(own), ref.at("video")), kTol) << "video from C++ features";
  const auto texts = Texts(dir);
  const torch::Tensor text = model.EncodeText(texts);
  EXPECT_LE(MaxRelDiff(text, ref.at("text")), kTol) << "text embeddings";
  EXPECT_NEAR(model.LogitScale(), ref.at("logit_scale").item<double>(), 1e-4 * model.LogitScale());
  std::printf("%s: max relative differences to Python: features %.2e, video %.2e, text %.2e\n", size.c_str(),
              MaxRelDiff(feats, ref.at("features")), MaxRelDiff(video, ref.at("video")),
              MaxRelDiff(text, ref.at("text")));
  // The adapter must matter, or the video test would not see a wrong one.
  EXPECT_GT(MaxRelDiff(ref.at("video"), ref.at("video_unadapted")), 1e-3);
}

std::string LoadError(const MineClipOptions& o) {
  try {
    MineClip m(o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(MineClipTest, SmallMatchesPythonReference) {
  const std::string dir = MineClipFixture("small");
  MineClip model(Options(dir, "small"));
  EXPECT_EQ(model.name(), "mineclip");
  EXPECT_EQ(model.window(), 16);
  ExpectMatchesReference(model, dir, "small");
}

// The official sizes and names: the Python file lays the parameters out as
// the release does; loading it with Official() checks every name and shape.
TEST(MineClipTest, FullSizeMatchesPythonReference) {
  const std::string dir = MineClipFixture("full");
  MineClipOptions o = Options(dir, "full");
  ASSERT_EQ(o.arch.vision_width, MineClipArchitecture::Official().vision_width);
  o.arch = MineClipArchitecture::Official();
  MineClip model(o);
  EXPECT_EQ(model.embed_dim(), 512);
  EXPECT_EQ(model.frame_features(), 512);
  EXPECT_EQ(model.frame_height(), 160);
  EXPECT_EQ(model.frame_width(), 256);
  ExpectMatchesReference(model, dir, "full");
}

// Frame-once windowing (EncodeSegmentWindows, chunked frame batches) equals
// Python encoding every window from its own 16 frames.
TEST(MineClipTest, SegmentWindowsMatchPythonPerWindow) {
  const std::string dir = MineClipFixture("small");
  MineClipOptions o = Options(dir, "small");
  o.frame_batch = 3;
  MineClip model(o);
  torch::NoGradGuard no_grad;
  auto ref = LoadReference(dir + "/small/outputs.pt");
  const torch::Tensor frames = ref.at("frames").contiguous();
  const int steps = static_cast<int>(frames.size(0)) - model.window() + 1;
  SegmentView view{frames.data_ptr<uint8_t>(), steps, model.frame_height(), model.frame_width()};
  const torch::Tensor video = EncodeSegmentWindows(model, {view}, 7);
  ASSERT_EQ(video.size(0), steps);
  EXPECT_LE(MaxRelDiff(video, ref.at("segment_video")), kTol);
}

TEST(MineClipTest, RefusesMissingParameter) {
  const std::string dir = MineClipFixture("small");
  const std::string err = LoadError(Options(dir, "small", "missing.pt"));
  EXPECT_NE(err.find("missing parameter 'temporal_encoder.attn.model.attn_layers.layers.1.1.net.3.bias'"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("missing.pt"), std::string::npos) << err;
}

TEST(MineClipTest, RefusesMisshapedParameter) {
  const std::string dir = MineClipFixture("small");
  const std::string err = LoadError(Options(dir, "small", "misshaped.pt"));
  EXPECT_NE(err.find("parameter 'reward_head.video_adapter.0.weight' has shape [48, 47], expected [48, 48]"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("misshaped.pt"), std::string::npos) << err;
}

TEST(MineClipTest, RefusesUnexpectedParameter) {
  const std::string dir = MineClipFixture("small");
  const std::string err = LoadError(Options(dir, "small", "unexpected.pt"));
  EXPECT_NE(err.find("unexpected parameter 'model.temporal_encoder.attn.model.attn_layers.layers.4.0.0.weight'"),
            std::string::npos)
      << err;
}

TEST(MineClipTest, RefusesTowerCopiesThatDiffer) {
  const std::string dir = MineClipFixture("small");
  const std::string err = LoadError(Options(dir, "small", "copy_differs.pt"));
  EXPECT_NE(err.find("'model.clip_model.vision_model.ln_post.bias' differs"), std::string::npos) << err;
}

// The small checkpoint read with the official sizes: every tower differs.
TEST(MineClipTest, RefusesCheckpointOfOtherSizes) {
  const std::string dir = MineClipFixture("small");
  MineClipOptions o = Options(dir, "small");
  o.arch = MineClipArchitecture::Official();
  const std::string err = LoadError(o);
  EXPECT_NE(err.find("has shape"), std::string::npos) << err;
}

TEST(MineClipTest, RefusesVocabularyOfAnotherSize) {
  const std::string dir = MineClipFixture("small");
  const std::string path = ::testing::TempDir() + "/short_vocab.txt";
  std::ofstream(path) << "#version: 0.2\nc o\nco w</w>\n";
  MineClipOptions o = Options(dir, "small");
  o.vocabulary = path;
  const std::string err = LoadError(o);
  EXPECT_NE(err.find("has 516 ids (2 merges)"), std::string::npos) << err;
  EXPECT_NE(err.find("49408 rows"), std::string::npos) << err;
}

TEST(MineClipTest, ChecksInputShapesAndWindow) {
  const std::string dir = MineClipFixture("small");
  MineClip model(Options(dir, "small"));
  torch::NoGradGuard no_grad;
  EXPECT_THROW(model.EncodeFrames(torch::zeros({1, 64, 64, 3}, torch::kUInt8)), std::invalid_argument);
  EXPECT_THROW(model.EncodeFrames(torch::zeros({1, 160, 256, 3}, torch::kFloat32)), std::invalid_argument);
  EXPECT_THROW(model.EncodeVideo(torch::zeros({1, 8, 48})), std::invalid_argument);
  EXPECT_EQ(model.EncodeText({}).size(0), 0);
  MineClipOptions o = Options(dir, "small");
  o.window = 33;
  EXPECT_NE(LoadError(o).find("window 33 outside 1..32"), std::string::npos);
}

TEST(MineClipTest, ContentHashIdentifiesWeightsVocabularyAndWindow) {
  const std::string dir = MineClipFixture("small");
  MineClipOptions o = Options(dir, "small");
  const uint64_t a = MineClip(o).content_hash();
  EXPECT_EQ(MineClip(o).content_hash(), a);
  o.frame_batch = 5;  // placement only
  EXPECT_EQ(MineClip(o).content_hash(), a);
  o.window = 8;
  EXPECT_NE(MineClip(o).content_hash(), a);
  o = Options(dir, "small");
  o.vocabulary = dir + "/vocab.txt";  // same merges, uncompressed
  EXPECT_EQ(MineClip(o).content_hash(), a);
}

TEST(MineClipTest, DeviceNames) {
  EXPECT_EQ(ParseTorchDevice("cpu").type(), torch::kCPU);
  EXPECT_THROW(ParseTorchDevice("gpu"), std::invalid_argument);
  EXPECT_THROW(ParseTorchDevice("cuda:x"), std::invalid_argument);
  EXPECT_THROW(ParseTorchDevice("cuda:"), std::invalid_argument);
  if (!torch::cuda::is_available()) {
    try {
      ParseTorchDevice("cuda:0");
      ADD_FAILURE() << "cuda accepted without CUDA";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("no CUDA"), std::string::npos) << e.what();
    }
  } else {
    EXPECT_EQ(ParseTorchDevice("cuda").type(), torch::kCUDA);
  }
}

// Config checks of a MINECLIP run (exit 2 with file:line in the processes).
TEST(MineClipTest, ConfigValidation) {
  const std::string dir = MineClipFixture("small");
  auto error = [&](const std::string& text) -> std::string {
    config::RunConfig cfg;
    const ConfigSource source = ParseTextConfig("mineclip.textproto", text, {}, &cfg);
    try {
      ValidateRewardModelConfig(cfg, source);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string ok_files =
      "  model_path: \"" + dir + "/small/attn.pth\"\n  mineclip { vocabulary: \"" + dir + "/vocab.txt.gz\" }\n";
  const std::string good =
      "world { height: 160 width: 256 }\nlearner { policy { instruction_dim: 512 } }\n"
      "reward {\n  model: MINECLIP\n" +
      ok_files + "}\n";
  EXPECT_EQ(error(good), "");
  EXPECT_EQ(error("reward { window: 99 }\n"), "") << "TINY_CLIP configs are not checked here";
  EXPECT_NE(error("world { height: 160 width: 256 }\nreward {\n  model: MINECLIP\n}\n").find("reward.model_path"),
            std::string::npos);
  EXPECT_NE(
      error(
          "world { height: 160 width: 256 }\nreward {\n  model: MINECLIP\n  model_path: \"/nonexistent/attn.pth\"\n}\n")
          .find("mineclip.textproto:4: no file at '/nonexistent/attn.pth'"),
      std::string::npos);
  EXPECT_NE(error("reward {\n  model: MINECLIP\n" + ok_files + "}\n").find("world.height"), std::string::npos);
  EXPECT_NE(error("world { height: 160 width: 256 }\nreward {\n  model: MINECLIP\n" + ok_files + "}\n")
                .find("learner.policy.instruction_dim"),
            std::string::npos);
  const std::string bad_device =
      "world { height: 160 width: 256 }\nlearner { policy { instruction_dim: 512 } }\n"
      "reward {\n  model: MINECLIP\n  model_path: \"" +
      dir + "/small/attn.pth\"\n  mineclip {\n    vocabulary: \"" + dir +
      "/vocab.txt.gz\"\n    device: \"tpu\"\n  }\n}\n";
  EXPECT_NE(error(bad_device).find("mineclip.textproto:8: device 'tpu'"), std::string::npos) << error(bad_device);
}

}  // namespace
}  // namespace lift::reward
