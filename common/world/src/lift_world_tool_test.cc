// The lift-world tool: exit codes and outputs (runs the built binary).
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "lift/common/image_io.h"
#include "lift/testing/process.h"

namespace {

using lift::testing::Shell;

std::string Binary() { return lift::testing::BinDir() + "/lift-world"; }

// Runs a command, returns the exit code; output (stdout+stderr) in *out.
int RunCommand(const std::string& cmd, std::string* out) {
  const lift::testing::ShellResult r = Shell(cmd);
  *out = r.out;
  return r.rc;
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(lift::testing::Exists(Binary())) << "no " << Binary() << " (built with the tests)";
    dir_ = ::testing::TempDir() + "lift_world_tool_" + std::to_string(getpid());
    ASSERT_EQ(Shell("mkdir -p " + dir_).rc, 0);
  }
  std::string dir_;
};

TEST_F(Tool, UnknownNamesExit2AndListTheValidOnes) {
  std::string out;
  EXPECT_EQ(RunCommand(Binary() + " render --setup milk_a_cow --out " + dir_ + "/x.png", &out), 2);
  EXPECT_NE(out.find("milk_cow"), std::string::npos) << out;
  EXPECT_NE(out.find("kill_zombie"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(Binary() + " demo --task kill_dragon --out " + dir_ + "/x.gif", &out), 2);
  EXPECT_NE(out.find("collect_logs"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(Binary() + " demo --task kill_cow --policy expert --out " + dir_ + "/x.gif", &out), 2);
  EXPECT_NE(out.find("near-miss"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(Binary() + " render --setup milk_cow --size 64by64 --out " + dir_ + "/x.png", &out), 2);
  EXPECT_NE(RunCommand(Binary() + " frobnicate", &out), 0) << out;  // CLI11 usage error
  EXPECT_EQ(RunCommand(Binary() + " bench --envs 0", &out), 2) << out;
  EXPECT_NE(out.find("--envs must be >= 1"), std::string::npos) << out;
}

TEST_F(Tool, SuccessTableOfTheScriptedPolicies) {
  std::string out;
  ASSERT_EQ(RunCommand(Binary() + " success --seeds 2", &out), 0) << out;
  EXPECT_NE(out.find("milk_cow"), std::string::npos) << out;
  EXPECT_NE(out.find("kill_zombie"), std::string::npos) << out;
  EXPECT_NE(out.find("mean"), std::string::npos) << out;
  ASSERT_EQ(RunCommand(Binary() + " success --policy near-miss --seeds 2", &out), 0) << out;
  EXPECT_NE(out.find("0/2"), std::string::npos) << out;
  EXPECT_NE(out.find("mean           0.000"), std::string::npos) << out;
  EXPECT_EQ(RunCommand(Binary() + " success --seeds 0", &out), 2) << out;
}

TEST_F(Tool, BenchPrintsBothRates) {
  std::string out;
  ASSERT_EQ(RunCommand(Binary() + " bench --seconds 0.05 --envs 2", &out), 0) << out;
  EXPECT_NE(out.find("2 env(s)"), std::string::npos) << out;
  EXPECT_NE(out.find("with rendering:"), std::string::npos) << out;
  EXPECT_NE(out.find("without rendering:"), std::string::npos) << out;
}

TEST_F(Tool, RenderWritesPngsAtBothSizes) {
  std::string out;
  ASSERT_EQ(RunCommand(Binary() + " render --setup kill_zombie --seed 171529 --out " + dir_ + "/a.png", &out), 0)
      << out;
  int h = 0, w = 0;
  lift::image::ReadPng(dir_ + "/a.png", &h, &w);
  EXPECT_EQ(h, 64);
  EXPECT_EQ(w, 64);
  ASSERT_EQ(RunCommand(Binary() + " render --setup milk_cow --size 160x256 --out " + dir_ + "/b.png", &out), 0) << out;
  lift::image::ReadPng(dir_ + "/b.png", &h, &w);
  EXPECT_EQ(h, 160);
  EXPECT_EQ(w, 256);
}

TEST_F(Tool, DemoSceneAndVersion) {
  std::string out;
  ASSERT_EQ(RunCommand(Binary() + " demo --task milk_cow --seed 171529 --out " + dir_ + "/d.gif", &out), 0) << out;
  EXPECT_NE(out.find("use bucket -> cow"), std::string::npos) << out;
  EXPECT_NE(out.find("success yes"), std::string::npos) << out;
  ASSERT_EQ(RunCommand(Binary() + " demo --task milk_cow --policy near-miss --out " + dir_ + "/n.gif", &out), 0);
  EXPECT_NE(out.find("success no"), std::string::npos) << out;
  ASSERT_EQ(RunCommand(Binary() + " scene --setup milk_cow --seed 171529", &out), 0);
  EXPECT_NE(out.find("You face entities of cow"), std::string::npos) << out;
  EXPECT_NE(out.find("You have a bucket in your hand."), std::string::npos) << out;
  ASSERT_EQ(RunCommand(Binary() + " --version", &out), 0);
  EXPECT_NE(out.find("lift-world"), std::string::npos);
}

}  // namespace
