// Reading torch.save files without Python: the Python-written MineCLIP-like
// checkpoint (OrderedDict, Lightning-style objects, shared storages) and
// libtorch's own pickle_save output.
#include "lift/reward/torch_checkpoint.h"

#include <gtest/gtest.h>

#include <fstream>

#include "mineclip_fixture.h"

namespace lift::reward {
namespace {

std::string WriteBytes(const std::string& name, const std::vector<char>& bytes) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

TEST(TorchCheckpointTest, ReadsLightningStyleCheckpointWithSharedStorage) {
  const std::string dir = testing::MineClipFixture("small");
  const auto sd = ReadTorchStateDict(dir + "/small/attn.pth");
  // Only the state dict: epoch, hyper_parameters (a Namespace), ... are not in it.
  EXPECT_EQ(sd.count("epoch"), 0u);
  const auto& a = sd.at("model.image_encoder.conv1.weight");
  const auto& b = sd.at("model.clip_model.vision_model.conv1.weight");
  const auto& c = sd.at("model.reward_head.clip_model.vision_model.conv1.weight");
  EXPECT_EQ(a.data_ptr(), b.data_ptr());
  EXPECT_EQ(a.data_ptr(), c.data_ptr());
  EXPECT_EQ(a.sizes().vec(), (std::vector<int64_t>{64, 3, 16, 16}));
  EXPECT_EQ(sd.at("model.clip_model.logit_scale").dim(), 0);
  // Views into one storage keep their offsets: two different blocks differ.
  EXPECT_FALSE(torch::equal(sd.at("model.image_encoder.blocks.0.ln_1.weight"),
                            sd.at("model.image_encoder.blocks.1.ln_1.weight")));
  for (const auto& [k, t] : sd) EXPECT_EQ(k.rfind("model.", 0), 0u) << k;
}

TEST(TorchCheckpointTest, ReadsLibtorchPickleSave) {
  c10::Dict<std::string, torch::Tensor> d;
  const torch::Tensor x = torch::arange(12, torch::kFloat32).view({3, 4});
  d.insert("x", x);
  d.insert("y_t", x.t());
  d.insert("ids", torch::tensor({1, 2, 3}, torch::kInt64));
  const std::string path = WriteBytes("plain.pt", torch::pickle_save(d));
  const auto sd = ReadTorchStateDict(path);
  ASSERT_EQ(sd.size(), 3u);
  EXPECT_TRUE(torch::equal(sd.at("x"), x));
  EXPECT_TRUE(torch::equal(sd.at("y_t"), x.t()));
  EXPECT_TRUE(torch::equal(sd.at("ids"), torch::tensor({1, 2, 3}, torch::kInt64)));
}

TEST(TorchCheckpointTest, NamesNonTensorEntries) {
  c10::impl::GenericDict d(c10::StringType::get(), c10::AnyType::get());
  d.insert("w", torch::ones({2}));
  d.insert("note", std::string("not a tensor"));
  const std::string path = WriteBytes("mixed.pt", torch::pickle_save(d));
  try {
    ReadTorchStateDict(path);
    ADD_FAILURE() << "non-tensor entry accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("entry 'note' is a str"), std::string::npos) << e.what();
  }
}

TEST(TorchCheckpointTest, RefusesOtherFiles) {
  const std::string path = WriteBytes("text.pt", {'h', 'e', 'l', 'l', 'o'});
  try {
    ReadTorchStateDict(path);
    ADD_FAILURE() << "text file accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a zip archive"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadTorchStateDict("/nonexistent/attn.pth"), std::runtime_error);
  const std::string zipish = WriteBytes("zipish.pt", {'P', 'K', 3, 4, 0, 0});
  EXPECT_THROW(ReadTorchStateDict(zipish), std::runtime_error);
}

}  // namespace
}  // namespace lift::reward
