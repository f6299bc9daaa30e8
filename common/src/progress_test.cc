#include "lift/common/progress.h"

#include <gtest/gtest.h>

#include <thread>

namespace lift {
namespace {

TEST(Progress, FormatDuration) {
  EXPECT_EQ(FormatDuration(0), "0:00:00");
  EXPECT_EQ(FormatDuration(25), "0:00:25");
  EXPECT_EQ(FormatDuration(3723), "1:02:03");
  EXPECT_EQ(FormatDuration(-1), "?");
}

TEST(Progress, LineHasCountPercentRateAndEta) {
  Progress progress("train vlm", 1000, "it", std::chrono::hours(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  progress.Update(120, "loss=1.23");
  const std::string line = progress.Line("loss=1.23");
  EXPECT_EQ(line.rfind("train vlm: step 120/1000 (12.0%) ", 0), 0u) << line;
  EXPECT_NE(line.find(" it/s ETA "), std::string::npos) << line;
  EXPECT_NE(line.find("loss=1.23"), std::string::npos) << line;
  // 120 units in >= 0.1 s: at most 1200/s, so the 880 left take >= 0.73 s.
  EXPECT_GT(progress.Rate(), 0);
  EXPECT_LE(progress.Rate(), 1200.0 * 1.01);
  EXPECT_GT(progress.EtaSeconds(), 0.7);
  const double expected_eta = 880.0 / progress.Rate();
  EXPECT_NEAR(progress.EtaSeconds(), expected_eta, expected_eta * 0.2);
}

TEST(Progress, EtaUnknownBeforeProgressAndZeroWhenDone) {
  Progress progress("x", 10);
  EXPECT_LT(progress.EtaSeconds(), 0);
  progress.Update(10);
  EXPECT_EQ(progress.EtaSeconds(), 0);
  EXPECT_NE(progress.Line().find("step 10/10 (100.0%)"), std::string::npos);
}

TEST(Progress, UnknownTotalHasNoPercentOrEta) {
  Progress progress("scan", 0, "files");
  progress.Update(5);
  const std::string line = progress.Line();
  EXPECT_EQ(line.find('%'), std::string::npos) << line;
  EXPECT_EQ(line.find("ETA"), std::string::npos) << line;
  EXPECT_NE(line.find("files/s"), std::string::npos) << line;
}

}  // namespace
}  // namespace lift
