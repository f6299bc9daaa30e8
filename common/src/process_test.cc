#include "lift/common/process.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

namespace lift {
namespace {

TEST(SetNiceness, OutsideTheRangeIsRefusedAndZeroLeavesIt) {
  EXPECT_TRUE(SetNiceness(20).IsInvalidArgument());
  EXPECT_TRUE(SetNiceness(-1).IsInvalidArgument());
  const int before = getpriority(PRIO_PROCESS, 0);
  EXPECT_TRUE(SetNiceness(0).ok());
  EXPECT_EQ(getpriority(PRIO_PROCESS, 0), before);
}

TEST(SetNiceness, AChildRunsAtTheNicenessItSet) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // In the child only, so this test process keeps its priority.
    const bool ok = SetNiceness(7).ok() && getpriority(PRIO_PROCESS, 0) == 7;
    _exit(ok ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace lift
