#include "lift/learner/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "lift/common/files.h"
#include "lift/policy/testing.h"

namespace lift::learner {
namespace {

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("lift_checkpoint_test_" + std::to_string(getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override {
    FailNthWriteForTesting(0);
    std::filesystem::remove_all(dir_);
  }
  std::string Write(uint64_t iteration) {
    CheckpointState st;
    st.run_id = "r";
    st.iteration = iteration;
    st.policy_version = iteration;
    return WriteCheckpoint(dir_, st, net_, trainer_, /*keep=*/3);
  }
  uint64_t LatestIteration() {
    auto loaded = LoadLatestCheckpoint(dir_);
    EXPECT_TRUE(loaded.ok()) << loaded.status().ToString();
    return loaded.ok() ? loaded->state.iteration : 0;
  }

  std::string dir_;
  policy::PolicyNet net_{policy::testing::TinyConfig()};
  ppo::PpoTrainer trainer_{net_, lift::config::PpoConfig{}};
};

TEST_F(CheckpointTest, ACorruptLatestFallsBackToTheNewestGoodOne) {
  Write(1);
  const std::string second = Write(2);
  EXPECT_EQ(LatestIteration(), 2u);
  {
    std::fstream f(second + "/policy.blob", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  EXPECT_EQ(LatestIteration(), 1u);
  std::filesystem::remove(dir_ + "/latest");  // a crash before `latest` was written
  EXPECT_EQ(LatestIteration(), 1u);
  std::filesystem::remove_all(dir_ + "/iter_000001");
  EXPECT_FALSE(LoadLatestCheckpoint(dir_).ok());  // nothing verifies: the reason, no throw
}

// A write error (full disk) at each write of a checkpoint in turn: the
// checkpoint throws, and the previous one still loads. A crash between two
// writes leaves the same files as a failure of the next one.
TEST_F(CheckpointTest, AWriteErrorAtAnyPointKeepsThePreviousCheckpoint) {
  Write(1);
  int points = 0;
  for (int n = 1; n <= 12; ++n) {
    FailNthWriteForTesting(n);
    bool failed = false;
    try {
      Write(static_cast<uint64_t>(1 + n));
    } catch (const std::runtime_error&) {
      failed = true;
    }
    FailNthWriteForTesting(0);
    if (!failed) break;  // n is past the checkpoint's last write
    ++points;
    EXPECT_EQ(LatestIteration(), 1u) << "failure at write " << n;
  }
  EXPECT_EQ(points, 5);  // policy, optimizer, PPO state, manifest, latest
  EXPECT_EQ(LatestIteration(), 7u);  // the loop's last checkpoint succeeded
  // Retention (keep 3) removed the four incomplete attempts and kept iter 1,
  // iter 6 (complete: only its `latest` write failed) and iter 7.
  std::vector<std::string> dirs;
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    if (e.is_directory()) dirs.push_back(e.path().filename().string());
  }
  std::sort(dirs.begin(), dirs.end());
  EXPECT_EQ(dirs, (std::vector<std::string>{"iter_000001", "iter_000006", "iter_000007"}));
}

}  // namespace
}  // namespace lift::learner
