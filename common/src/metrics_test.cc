#include "lift/common/metrics.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lift/common/files.h"
#include "tensorboard.pb.h"

namespace lift {
namespace {

std::string TempDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("lift_metrics_test_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir.string();
}

std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// RFC 3720 (iSCSI) and the usual check value.
TEST(Crc32c, KnownVectors) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xE3069283u);
  EXPECT_EQ(Crc32c("", 0), 0u);
  unsigned char zeros[32] = {0};
  EXPECT_EQ(Crc32c(zeros, 32), 0x8A9136AAu);
  unsigned char ones[32];
  std::memset(ones, 0xFF, sizeof(ones));
  EXPECT_EQ(Crc32c(ones, 32), 0x62A8AB43u);
  unsigned char inc[32];
  for (int i = 0; i < 32; ++i) inc[i] = static_cast<unsigned char>(i);
  EXPECT_EQ(Crc32c(inc, 32), 0x46DD794Eu);
}

TEST(Crc32c, MaskedIsRotatePlusConstant) {
  const uint32_t crc = Crc32c("123456789", 9);
  EXPECT_EQ(MaskedCrc32c("123456789", 9), ((crc >> 15) | (crc << 17)) + 0xA282EAD8u);
}

TEST(MetricsWriter, EventFileReadsBackWithValidFraming) {
  const std::string dir = TempDir("events");
  std::string event_path;
  {
    MetricsWriter writer(dir, "learner");
    event_path = writer.event_file();
    writer.Write(1, {{"loss", 0.5}, {"reward/mean", -1.25}});
    writer.Write(2, {{"loss", 0.25}, {"reward/mean", 2.0}});
    writer.Write(5, {{"loss", 0.125}});
  }
  EXPECT_NE(event_path.find("/events.out.tfevents."), std::string::npos);
  EXPECT_NE(event_path.find(".learner"), std::string::npos);
  const auto scalars = ReadEventFile(event_path);
  ASSERT_EQ(scalars.size(), 2u);
  const auto& loss = scalars.at("loss");
  ASSERT_EQ(loss.size(), 3u);
  EXPECT_EQ(loss[0], (std::pair<int64_t, double>{1, 0.5}));
  EXPECT_EQ(loss[2], (std::pair<int64_t, double>{5, 0.125}));
  EXPECT_EQ(scalars.at("reward/mean")[0].second, -1.25);

  // The first record is the file_version event TensorBoard requires.
  const std::string bytes = *ReadFile(event_path);
  ASSERT_GT(bytes.size(), 16u);
  uint64_t length = 0;
  std::memcpy(&length, bytes.data(), 8);
  tensorboard::Event first;
  ASSERT_TRUE(first.ParseFromArray(bytes.data() + 12, static_cast<int>(length)));
  EXPECT_EQ(first.file_version(), "brain.Event:2");
  EXPECT_GT(first.wall_time(), 1.6e9);
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, CorruptedEventFileThrows) {
  const std::string dir = TempDir("corrupt");
  std::string event_path;
  {
    MetricsWriter writer(dir, "actor");
    event_path = writer.event_file();
    writer.Write(1, {{"x", 1.0}});
  }
  std::string bytes = *ReadFile(event_path);
  // Flip one payload byte of the last record: its data CRC must fail.
  std::string flipped = bytes;
  flipped[flipped.size() - 6] ^= 0x01;
  WriteFileAtomic(event_path, flipped);
  EXPECT_THROW(ReadEventFile(event_path), std::runtime_error);
  // Corrupt a length: the length CRC must fail.
  std::string bad_length = bytes;
  bad_length[0] ^= 0x01;
  WriteFileAtomic(event_path, bad_length);
  EXPECT_THROW(ReadEventFile(event_path), std::runtime_error);
  // Truncation is an error, not a silent short read.
  WriteFileAtomic(event_path, bytes.substr(0, bytes.size() - 3));
  EXPECT_THROW(ReadEventFile(event_path), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, CsvColumnsFixedByFirstRow) {
  const std::string dir = TempDir("csv");
  std::string csv_path;
  {
    MetricsWriter writer(dir, "reward");
    csv_path = writer.csv_file();
    writer.Write(10, {{"b", 2.0}, {"a", 1.5}});
    writer.Write(11, {{"a", 3.0}, {"new", 9.0}});  // "new" is TensorBoard only; "b" empty
  }
  EXPECT_EQ(csv_path, dir + "/reward.csv");
  const auto lines = Lines(csv_path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "step,wall_time,a,b");
  EXPECT_EQ(lines[1].rfind("10,", 0), 0u);
  EXPECT_NE(lines[1].find(",1.5,2"), std::string::npos) << lines[1];
  EXPECT_EQ(lines[2].rfind("11,", 0), 0u);
  EXPECT_EQ(lines[2].substr(lines[2].size() - 3), ",3,") << lines[2];
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, ReopenedWriterAppendsWithSameColumnsAndNewEventFile) {
  const std::string dir = TempDir("reopen");
  std::string first_events;
  {
    MetricsWriter writer(dir, "learner");
    first_events = writer.event_file();
    writer.Write(1, {{"loss", 1.0}, {"kl", 0.1}});
  }
  std::string second_events;
  {
    MetricsWriter writer(dir, "learner");
    second_events = writer.event_file();
    writer.Write(2, {{"kl", 0.2}, {"loss", 0.9}});
  }
  EXPECT_NE(first_events, second_events);
  const auto lines = Lines(dir + "/learner.csv");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "step,wall_time,kl,loss");
  EXPECT_EQ(lines[2].rfind("2,", 0), 0u);
  EXPECT_NE(lines[2].find(",0.2,0.9"), std::string::npos) << lines[2];
  EXPECT_EQ(ReadEventFile(first_events).at("loss").size(), 1u);
  EXPECT_EQ(ReadEventFile(second_events).at("loss")[0].first, 2);
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, ResumeDropsTheRowsOfReDoneSteps) {
  const std::string dir = TempDir("resume");
  {
    MetricsWriter writer(dir, "learner");
    for (int step = 1; step <= 5; ++step) writer.Write(step, {{"loss", step * 1.0}});
  }
  {
    // Resumed from the checkpoint of step 3: steps 4 and 5 are done again.
    MetricsWriter writer(dir, "learner");
    EXPECT_EQ(writer.DropRowsAfter(3), 2);
    writer.Write(4, {{"loss", 40.0}});
    EXPECT_EQ(writer.DropRowsAfter(4), 0);
  }
  const auto lines = Lines(dir + "/learner.csv");
  ASSERT_EQ(lines.size(), 5u);  // header + steps 1, 2, 3, 4
  EXPECT_EQ(lines[0], "step,wall_time,loss");
  for (int step = 1; step <= 4; ++step) EXPECT_EQ(lines[step].rfind(std::to_string(step) + ",", 0), 0u);
  EXPECT_NE(lines[4].find(",40"), std::string::npos) << lines[4];
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, ResumeDropsTheReDoneStepsFromEarlierEventFilesToo) {
  const std::string dir = TempDir("resume_events");
  std::string first, other_role;
  {
    MetricsWriter writer(dir, "learner");
    for (int step = 1; step <= 5; ++step) writer.Write(step, {{"loss", step * 1.0}});
    first = writer.event_file();
  }
  {
    MetricsWriter other(dir, "learner_bench");  // another role's file is not this run's to trim
    other.Write(9, {{"loss", 9.0}});
    other_role = other.event_file();
  }
  {
    // The first process was killed mid-record: a partial record at the end.
    std::ofstream cut(first, std::ios::binary | std::ios::app);
    cut << std::string("\x20\x00\x00", 3);
  }
  std::string second;
  {
    MetricsWriter writer(dir, "learner");
    EXPECT_EQ(writer.DropRowsAfter(3), 2);
    writer.Write(4, {{"loss", 40.0}});
    second = writer.event_file();
  }
  const auto old_loss = ReadEventFile(first).at("loss");  // throws if the cut record were still there
  ASSERT_EQ(old_loss.size(), 3u);
  EXPECT_EQ(old_loss.back().first, 3);
  EXPECT_EQ(ReadEventFile(second).at("loss").at(0).second, 40.0);
  EXPECT_EQ(ReadEventFile(other_role).at("loss").at(0).first, 9);
  std::filesystem::remove_all(dir);
}

TEST(MetricsWriter, UnwritableDirectoryThrows) {
  EXPECT_THROW(MetricsWriter("/proc/lift_cannot_create_here", "x"), std::runtime_error);
}

}  // namespace
}  // namespace lift
