#include "lift/common/files.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace lift {
namespace {

std::string TempDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("lift_files_test_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir.string();
}

TEST(Files, WriteAtomicCreatesParentsAndRoundTrips) {
  const std::string dir = TempDir("roundtrip");
  const std::string path = dir + "/a/b/blob.bin";
  std::string bytes(100000, '\0');
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<char>(i * 31);
  WriteFileAtomic(path, bytes);
  Result<std::string> back = ReadFile(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(*back, bytes);
  // Overwrite replaces the content and leaves no temporary behind.
  WriteFileAtomic(path, "short");
  EXPECT_EQ(*ReadFile(path), "short");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/a/b")) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  std::filesystem::remove_all(dir);
}

TEST(Files, AFailedWriteKeepsTheOldContentAndLeavesNoTemporary) {
  const std::string dir = TempDir("enospc");
  const std::string path = dir + "/state.bin";
  WriteFileAtomic(path, "old");
  FailNthWriteForTesting(2);
  WriteFileAtomic(path, "first");  // the 1st write from now succeeds
  try {
    WriteFileAtomic(path, "second");
    FAIL() << "the injected ENOSPC did not fire";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(*ReadFile(path), "first");
  WriteFileAtomic(path, "third");  // one-shot: later writes work again
  EXPECT_EQ(*ReadFile(path), "third");
  int entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  std::filesystem::remove_all(dir);
}

TEST(Files, ReadMissingFileIsNotFoundWithPath) {
  Result<std::string> r = ReadFile("/nonexistent/lift/file.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsNotFound());
  EXPECT_NE(r.status().message().find("/nonexistent/lift/file.txt"), std::string::npos);
}

TEST(Files, ReadEmptyFile) {
  const std::string dir = TempDir("empty");
  WriteFileAtomic(dir + "/empty", "");
  Result<std::string> r = ReadFile(dir + "/empty");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->empty());
  std::filesystem::remove_all(dir);
}

TEST(Files, MakeDirsIsIdempotentAndFailsOnAFile) {
  const std::string dir = TempDir("dirs");
  MakeDirs(dir + "/x/y");
  MakeDirs(dir + "/x/y");
  EXPECT_TRUE(std::filesystem::is_directory(dir + "/x/y"));
  WriteFileAtomic(dir + "/file", "x");
  EXPECT_THROW(MakeDirs(dir + "/file/sub"), std::runtime_error);
  EXPECT_THROW(WriteFileAtomic(dir + "/file/sub/z", "x"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lift
