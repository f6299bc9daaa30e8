// Manifests of shipped model files: parse, format, verify.
#include "lift/common/model_manifest.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "lift/common/files.h"

namespace lift {
namespace {

std::string TempDir() {
  auto d = std::filesystem::temp_directory_path() / ("lift_manifest_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

ModelManifest Written(const std::string& path, const std::string& bytes) {
  WriteFileAtomic(path, bytes);
  ModelManifest m;
  m.kind = "prior";
  m.file = std::filesystem::path(path).filename().string();
  m.fingerprint = "0123456789abcdef";
  m.bytes = bytes.size();
  m.content_hash = *FileContentHash(path);
  m.command = "lift-prior --config deploy/configs/default.textproto train --out x";
  m.commit = "abc1234";
  m.training_seconds = 1234.5;
  m.quality = "zero-shot 0.16 +- 0.03";
  return m;
}

TEST(ModelManifest, FormatParsesBackAndVerifiesItsFile) {
  const std::string dir = TempDir();
  const ModelManifest m = Written(dir + "/model.blob", "weights weights weights");
  auto parsed = ParseModelManifest(FormatModelManifest(m));
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->content_hash, m.content_hash);
  EXPECT_EQ(parsed->bytes, m.bytes);
  EXPECT_DOUBLE_EQ(parsed->training_seconds, 1234.5);
  EXPECT_EQ(parsed->quality, m.quality);
  EXPECT_TRUE(VerifyModelFile(*parsed, dir + "/model.blob", m.fingerprint).ok());
  std::filesystem::remove_all(dir);
}

TEST(ModelManifest, AChangedFileOrAnotherConfigIsRefused) {
  const std::string dir = TempDir();
  const ModelManifest m = Written(dir + "/model.blob", "weights weights weights");
  Status other = VerifyModelFile(m, dir + "/model.blob", "fedcba9876543210");
  EXPECT_FALSE(other.ok());
  EXPECT_NE(other.message().find("fingerprint"), std::string::npos) << other.ToString();
  WriteFileAtomic(dir + "/model.blob", "weights weights weightS");  // same size, other bytes
  Status changed = VerifyModelFile(m, dir + "/model.blob", m.fingerprint);
  EXPECT_FALSE(changed.ok());
  EXPECT_NE(changed.message().find("content hash"), std::string::npos) << changed.ToString();
  WriteFileAtomic(dir + "/model.blob", "short");
  EXPECT_NE(VerifyModelFile(m, dir + "/model.blob", m.fingerprint).message().find("bytes"), std::string::npos);
  std::filesystem::remove(dir + "/model.blob");
  EXPECT_TRUE(VerifyModelFile(m, dir + "/model.blob", m.fingerprint).IsNotFound());
  std::filesystem::remove_all(dir);
}

TEST(ModelManifest, MalformedManifestsNameTheLineOrKey) {
  const std::string ok = FormatModelManifest(Written(TempDir() + "/m.blob", "x"));
  EXPECT_NE(ParseModelManifest(ok + "no colon here\n").status().message().find("line"), std::string::npos);
  EXPECT_NE(ParseModelManifest(ok + "kind: vlm\n").status().message().find("repeated key 'kind'"), std::string::npos);
  EXPECT_NE(ParseModelManifest(ok + "colour: blue\n").status().message().find("unknown key"), std::string::npos);
  EXPECT_NE(ParseModelManifest("kind: prior\n").status().message().find("missing required key"), std::string::npos);
  std::string bad_bytes = ok;
  bad_bytes.replace(bad_bytes.find("bytes: 1"), 8, "bytes: -1");
  EXPECT_NE(ParseModelManifest(bad_bytes).status().message().find("bytes must be a whole number"), std::string::npos);
  // Found by lift_fuzz_model_manifest: a size past 2^64 was cast from a
  // double (undefined behaviour); fractions and NaN are no sizes either.
  for (const char* bytes : {"bytes: 1897777777777777777777777777727832", "bytes: 1.5", "bytes: nan", "bytes: 1e3"}) {
    std::string text = ok;
    text.replace(text.find("bytes: 1"), 8, bytes);
    EXPECT_FALSE(ParseModelManifest(text).ok()) << bytes;
  }
  std::string nan_seconds = ok;
  const size_t at = nan_seconds.find("training_seconds: ");
  nan_seconds.replace(at, nan_seconds.find('\n', at) - at, "training_seconds: nan");
  EXPECT_NE(ParseModelManifest(nan_seconds).status().message().find("training_seconds must be"), std::string::npos);
}

TEST(ModelManifest, TrainingSecondsSurviveFormatting) {
  ModelManifest m = Written(TempDir() + "/t.blob", "x");
  m.training_seconds = 1234.56789012345;
  auto again = ParseModelManifest(FormatModelManifest(m));
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->training_seconds, m.training_seconds);
}

}  // namespace
}  // namespace lift
