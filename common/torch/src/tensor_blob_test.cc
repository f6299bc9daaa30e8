#include "lift/common/tensor_blob.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "lift/common/files.h"
#include "lift/common/tensor_set.h"

namespace lift {
namespace {

struct Net : torch::nn::Module {
  Net() {
    fc1 = register_module("fc1", torch::nn::Linear(4, 8));
    fc2 = register_module("fc2", torch::nn::Linear(8, 2));
    norm = register_module("norm", torch::nn::BatchNorm1d(8));
  }
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  torch::nn::BatchNorm1d norm{nullptr};
};

TEST(TensorBlob, RoundTripsDtypesShapesAndMeta) {
  torch::manual_seed(3);
  NamedTensors tensors = {
      {"f32", torch::randn({3, 4})},
      {"f64", torch::randn({2}, torch::kFloat64)},
      {"f16", torch::randn({5, 1, 2}).to(torch::kFloat16)},
      {"i64", torch::arange(10, torch::kInt64)},
      {"u8", torch::randint(0, 255, {2, 3, 3}).to(torch::kUInt8)},
      {"bool", torch::tensor({true, false, true})},
      {"scalar", torch::tensor(2.5)},
      {"empty", torch::zeros({0, 7})},
      {"strided", torch::randn({4, 6}).t()},  // non-contiguous input
  };
  const TensorBlob blob = EncodeTensors(tensors, {{"arch", "mlp 4-8-2"}, {"version", "7"}});
  EXPECT_NE(blob.content_hash, 0u);
  std::map<std::string, std::string> meta;
  Result<NamedTensors> back = DecodeTensors(blob.bytes.data(), blob.bytes.size(), &meta);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->size(), tensors.size());
  for (size_t i = 0; i < tensors.size(); ++i) {
    EXPECT_EQ((*back)[i].first, tensors[i].first);
    EXPECT_EQ((*back)[i].second.scalar_type(), tensors[i].second.scalar_type()) << tensors[i].first;
    EXPECT_EQ((*back)[i].second.sizes(), tensors[i].second.sizes()) << tensors[i].first;
    EXPECT_TRUE(torch::equal((*back)[i].second, tensors[i].second)) << tensors[i].first;
  }
  EXPECT_EQ(meta.at("arch"), "mlp 4-8-2");
  EXPECT_EQ(meta.at("version"), "7");
  // Same content, same hash; different content, different hash.
  EXPECT_EQ(EncodeTensors(tensors).content_hash, blob.content_hash);
  tensors[0].second[0][0] += 1;
  EXPECT_NE(EncodeTensors(tensors).content_hash, blob.content_hash);
}

// The same tensors and meta give the same bytes in every process: the meta
// entries are written sorted by key (protobuf's own map order varies).
TEST(TensorBlob, EncodingIsDeterministic) {
  NamedTensors tensors{{"w", torch::arange(6, torch::kFloat32).reshape({2, 3})}};
  std::map<std::string, std::string> meta;
  for (char c = 'a'; c <= 'p'; ++c) meta[std::string("key_") + c] = std::string(3, c);
  const TensorBlob first = EncodeTensors(tensors, meta);
  size_t last = 0;
  for (const auto& [key, value] : meta) {
    const size_t at = first.bytes.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    EXPECT_GT(at, last) << key << " is not after the key before it";
    last = at;
  }
  for (int i = 0; i < 5; ++i) EXPECT_EQ(EncodeTensors(tensors, meta).bytes, first.bytes);
}

TEST(TensorBlob, CorruptionIsAClearError) {
  const TensorBlob blob = EncodeTensors({{"w", torch::ones({64, 64})}});
  // Flip a byte in the middle of the tensor data.
  std::string corrupt = blob.bytes;
  corrupt[corrupt.size() / 2] ^= 0x40;
  Result<NamedTensors> r = DecodeTensors(corrupt.data(), corrupt.size());
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsInvalidArgument());
  EXPECT_NE(r.status().message().find("hash mismatch"), std::string::npos) << r.status().ToString();
  // Truncated and garbage inputs.
  Result<NamedTensors> t = DecodeTensors(blob.bytes.data(), blob.bytes.size() - 100);
  EXPECT_FALSE(t.ok());
  const std::string garbage(1000, '\xff');
  EXPECT_FALSE(DecodeTensors(garbage.data(), garbage.size()).ok());
}

TEST(TensorBlob, ForgedShapesAreRefusedNotAllocated) {
  // The product of these dims wraps around to 0 in 64 bits: unchecked, the
  // empty data "matched" and torch::empty tried to allocate 2^64 floats.
  for (const std::vector<int64_t>& shape :
       std::vector<std::vector<int64_t>>{{int64_t{1} << 33, int64_t{1} << 31}, {int64_t{1} << 62, 8}, {-1, 4}}) {
    const std::string blob = ForgedTensorSet("w", "float32", shape, "");
    Result<NamedTensors> back = DecodeTensors(blob.data(), blob.size());
    ASSERT_FALSE(back.ok());
    EXPECT_TRUE(back.status().IsInvalidArgument()) << back.status().ToString();
  }
  // A forged record that is consistent decodes like any other.
  const float two[2] = {1.f, 2.f};
  const std::string ok = ForgedTensorSet("w", "float32", {2}, std::string(reinterpret_cast<const char*>(two), 8));
  Result<NamedTensors> back = DecodeTensors(ok.data(), ok.size());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_FLOAT_EQ((*back)[0].second[1].item<float>(), 2.f);
}

TEST(TensorBlob, ModuleParametersAndLoadIntoModule) {
  torch::manual_seed(1);
  Net source;
  Net target;
  source.fc1->weight.set_requires_grad(false);  // frozen: not in the trainable set
  const NamedTensors trainable = ModuleParameters(source, /*trainable_only=*/true);
  for (const auto& [name, t] : trainable) EXPECT_NE(name, "fc1.weight");
  const NamedTensors all = ModuleParameters(source, /*trainable_only=*/false);
  EXPECT_EQ(all.front().first, "fc1.weight");  // registration order
  bool has_buffer = false;
  for (const auto& [name, t] : all) has_buffer |= name == "norm.running_mean";
  EXPECT_TRUE(has_buffer);

  const TensorBlob blob = EncodeTensors(all);
  Result<NamedTensors> decoded = DecodeTensors(blob.bytes.data(), blob.bytes.size());
  ASSERT_TRUE(decoded.ok());
  ASSERT_TRUE(LoadIntoModule(*decoded, &target, /*require_all=*/true).ok());
  EXPECT_TRUE(torch::equal(target.fc2->weight, source.fc2->weight));
  EXPECT_TRUE(torch::equal(target.fc1->weight, source.fc1->weight));
  // Missing parameters fail only with require_all.
  Net partial;
  EXPECT_TRUE(LoadIntoModule(trainable, &partial, false).ok());
  EXPECT_TRUE(LoadIntoModule(trainable, &partial, true).IsInvalidArgument());
}

TEST(TensorBlob, LoadRejectsUnknownNameAndWrongShapeWithoutTouchingTheModule) {
  Net net;
  const torch::Tensor before = net.fc2->weight.clone();
  NamedTensors bad_shape = {{"fc2.weight", torch::zeros({2, 8})}, {"fc1.weight", torch::zeros({3, 3})}};
  Status s = LoadIntoModule(bad_shape, &net, false);
  EXPECT_TRUE(s.IsInvalidArgument());
  EXPECT_NE(s.message().find("fc1.weight"), std::string::npos) << s.ToString();
  EXPECT_TRUE(torch::equal(net.fc2->weight, before));
  EXPECT_TRUE(LoadIntoModule({{"nope", torch::zeros({1})}}, &net, false).IsInvalidArgument());
  EXPECT_TRUE(LoadIntoModule({{"fc2.weight", torch::zeros({2, 8}, torch::kFloat64)}}, &net, false).IsInvalidArgument());
}

TEST(TensorBlob, BlobFilesRoundTripAndReportThePath) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("lift_blob_test_" + std::to_string(getpid()))).string();
  const std::string path = dir + "/w.blob";
  const TensorBlob blob = EncodeTensors({{"x", torch::arange(100, torch::kFloat32)}}, {{"k", "v"}});
  WriteBlobFile(path, blob);
  std::map<std::string, std::string> meta;
  Result<NamedTensors> back = ReadBlobFile(path, &meta);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_TRUE(torch::equal((*back)[0].second, torch::arange(100, torch::kFloat32)));
  EXPECT_EQ(meta.at("k"), "v");
  std::string bytes = *ReadFile(path);
  bytes[bytes.size() - 20] ^= 1;
  WriteFileAtomic(path, bytes);
  Result<NamedTensors> bad = ReadBlobFile(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find(path), std::string::npos);
  EXPECT_TRUE(ReadBlobFile(dir + "/missing").status().IsNotFound());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lift
