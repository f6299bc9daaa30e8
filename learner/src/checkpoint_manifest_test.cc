#include "lift/learner/checkpoint_manifest.h"

#include <gtest/gtest.h>

namespace lift::learner {
namespace {

std::string Manifest(const std::string& extra_file = "") {
  std::string text = "run_id: \"r\"\niteration: 3\n";
  for (const char* f : kCheckpointFiles) text += std::string("files { role: \"x\" path: \"") + f + "\" bytes: 1 }\n";
  return text + extra_file;
}

TEST(CheckpointManifest, AWellFormedManifestParses) {
  auto m = ParseCheckpointManifest(Manifest());
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->iteration(), 3u);
  EXPECT_EQ(m->files_size(), 3);
}

TEST(CheckpointManifest, PathsOutsideTheDirectoryAreRefused) {
  for (const char* path : {"../policy.blob", "/etc/passwd", "..", ".", "", "sub/ppo_state.blob"}) {
    auto m = ParseCheckpointManifest(Manifest(std::string("files { path: \"") + path + "\" }\n"));
    EXPECT_FALSE(m.ok()) << path;
    EXPECT_NE(m.status().message().find("outside its directory"), std::string::npos) << m.status().ToString();
  }
}

TEST(CheckpointManifest, RepeatedOrMissingFilesAndBadTextAreRefused) {
  EXPECT_FALSE(ParseCheckpointManifest(Manifest("files { path: \"policy.blob\" }\n")).ok());
  EXPECT_FALSE(ParseCheckpointManifest("run_id: \"r\"\n").ok());  // lists nothing: would verify trivially
  auto bad = ParseCheckpointManifest("iteration: banana\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("line 1"), std::string::npos) << bad.status().ToString();
}

TEST(CheckpointManifest, TheEvaluatorRequiresOnlyThePolicy) {
  const std::string policy_only = "iteration: 7\nfiles { path: \"policy.blob\" bytes: 1 }\n";
  EXPECT_FALSE(ParseCheckpointManifest(policy_only).ok());
  auto m = ParseCheckpointManifest(policy_only, {"policy.blob"});
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->iteration(), 7u);
  // The path checks hold whatever is required.
  EXPECT_FALSE(ParseCheckpointManifest(policy_only + "files { path: \"../x\" }\n", {"policy.blob"}).ok());
  EXPECT_FALSE(ParseCheckpointManifest("iteration: 7\n", {"policy.blob"}).ok());
}

}  // namespace
}  // namespace lift::learner
