// The lift-world tool: exit codes and outputs (runs the built binary).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "lift/common/image_io.h"

namespace {

// $LIFT_BIN_DIR/lift-world, else beside this test executable (build/bin).
std::string Binary() {
  const char* dir = std::getenv("LIFT_BIN_DIR");
  if (dir != nullptr && *dir != '\0') return std::string(dir) + "/lift-world";
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (n <= 0) return "./lift-world";
  std::string path(self, static_cast<size_t>(n));
  return path.substr(0, path.rfind('/')) + "/lift-world";
}

// Runs a command, returns the exit code; output (stdout+stderr) in *out.
int RunCommand(const std::string& cmd, std::string* out) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return -1;
  std::array<char, 512> buf{};
  out->clear();
  while (fgets(buf.data(), buf.size(), p) != nullptr) *out += buf.data();
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    if (access(Binary().c_str(), X_OK) != 0) GTEST_SKIP() << "no " << Binary();
    dir_ = ::testing::TempDir() + "lift_world_tool_" + std::to_string(getpid());
    ASSERT_EQ(std::system(("mkdir -p " + dir_).c_str()), 0);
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
}

TEST_F(Tool, RenderWritesPngsAtBothSizes) {
  std::string out;
  ASSERT_EQ(RunCommand(Binary() + " render --setup kill_zombie --seed 171529 --out " + dir_ + "/a.png", &out), 0)
      << out;
  int h = 0, w = 0;
  lift::image::ReadPng(dir_ + "/a.png", &h, &w);
  EXPECT_EQ(h, 64);
  EXPECT_EQ(w, 64);
  ASSERT_EQ(RunCommand(Binary() + " render --setup milk_cow --size 160x256 --out " + dir_ + "/b.png", &out), 0)
      << out;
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
