#include "lift/learner/checkpoint.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "lift/common/files.h"
#include "lift/policy/testing.h"

namespace lift::learner {
namespace {

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() / ("lift_checkpoint_test_" + std::to_string(getpid()) + "_" +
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
  EXPECT_EQ(points, 5);              // policy, optimizer, PPO state, manifest, latest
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

// The child side of the kill loop below: writes checkpoints 1, 2, ... into
// $LIFT_CHECKPOINT_KILL_DIR until it is killed (bounded at 100000).
TEST_F(CheckpointTest, KillLoopChild) {
  const char* dir = std::getenv("LIFT_CHECKPOINT_KILL_DIR");
  if (dir == nullptr) GTEST_SKIP() << "runs only as the child of KilledInsideCheckpointingTheLatestGoodOneLoads";
  dir_ = dir;
  auto loaded = LoadLatestCheckpoint(dir_);
  uint64_t next = loaded.ok() ? loaded->state.iteration + 1 : 1;
  for (int i = 0; i < 100000; ++i) Write(next++);
  dir_.clear();  // TearDown must not remove the parent's directory
}

// SIGKILL at random moments while a process writes checkpoints back to
// back (so nearly every kill lands inside one): after each kill the newest
// good checkpoint loads, and it is never older than the one before the kill.
// Each round waits for the child's next completed checkpoint (`latest`
// changes) before its random delay, so a slow start on a loaded machine
// cannot make every kill land before the first checkpoint.
TEST_F(CheckpointTest, KilledInsideCheckpointingTheLatestGoodOneLoads) {
  std::mt19937 rng(20261220);
  uint64_t last = 0;
  int kills = 0;
  for (int round = 0; round < 20; ++round) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      setenv("LIFT_CHECKPOINT_KILL_DIR", dir_.c_str(), 1);
      execl("/proc/self/exe", "checkpoint_kill_child", "--gtest_filter=CheckpointTest.KillLoopChild", nullptr);
      _exit(127);
    }
    const auto latest = [&] {
      auto text = ReadFile(dir_ + "/latest");
      return text.ok() ? *text : std::string();
    };
    const std::string before = latest();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (latest() == before && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    // A checkpoint takes ~20 ms here: the kill lands anywhere in the next one or two.
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 40)(rng)));
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child ended by itself (status " << status << ")";
    ++kills;
    auto loaded = LoadLatestCheckpoint(dir_);
    if (!loaded.ok()) {
      EXPECT_EQ(last, 0u) << "no checkpoint loads after kill " << kills << ": " << loaded.status().ToString();
      continue;
    }
    EXPECT_GE(loaded->state.iteration, last) << "kill " << kills;
    last = loaded->state.iteration;
  }
  EXPECT_EQ(kills, 20);
  std::fprintf(stderr, "%d kills while checkpointing; the newest good checkpoint at the end: iteration %llu\n", kills,
               static_cast<unsigned long long>(last));
  EXPECT_GT(last, 0u) << "no checkpoint was ever written: the kills came too early to test anything";
}

}  // namespace
}  // namespace lift::learner
