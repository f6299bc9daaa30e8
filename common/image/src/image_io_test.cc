#include "lift/common/image_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace lift::image {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "lift_image_" + std::to_string(::getpid()) + "_" + name;
}

std::vector<uint8_t> Gradient(int h, int w) {
  std::vector<uint8_t> rgb(static_cast<size_t>(h) * w * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      uint8_t* p = &rgb[(static_cast<size_t>(y) * w + x) * 3];
      p[0] = static_cast<uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<uint8_t>((x + y) & 255);
    }
  }
  return rgb;
}

TEST(ImageIo, PngRoundTrip) {
  const std::string path = TempPath("a.png");
  const auto rgb = Gradient(20, 33);
  WritePng(path, rgb, 20, 33);
  int h = 0, w = 0;
  const auto back = ReadPng(path, &h, &w);
  EXPECT_EQ(h, 20);
  EXPECT_EQ(w, 33);
  EXPECT_EQ(back, rgb);
  std::remove(path.c_str());
}

TEST(ImageIo, PngErrorsNameThePath) {
  const std::string path = "/nonexistent_dir_lift/x.png";
  const auto rgb = Gradient(4, 4);
  try {
    WritePng(path, rgb, 4, 4);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(WritePng(TempPath("b.png"), rgb, 5, 4), std::runtime_error);  // size mismatch
  EXPECT_THROW(WritePng(TempPath("c.png"), rgb.data(), 0, 4), std::runtime_error);
  EXPECT_THROW(ReadPng("/nonexistent_dir_lift/y.png", nullptr, nullptr), std::runtime_error);
}

TEST(ImageIo, GifWritesFrames) {
  const std::string path = TempPath("a.gif");
  {
    GifWriter gif(path, 16, 24);
    const auto rgb = Gradient(16, 24);
    gif.AddFrame(rgb, 5);
    gif.AddFrame(rgb.data(), 5);
    EXPECT_EQ(gif.frames(), 2);
    gif.Close();
    EXPECT_THROW(gif.AddFrame(rgb, 5), std::runtime_error);
    gif.Close();  // idempotent
  }
  std::ifstream in(path, std::ios::binary);
  std::string header(6, '\0');
  in.read(&header[0], 6);
  EXPECT_EQ(header, "GIF89a");
  std::remove(path.c_str());
}

TEST(ImageIo, GifErrorsNameThePath) {
  const std::string path = "/nonexistent_dir_lift/x.gif";
  try {
    GifWriter gif(path, 8, 8);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  GifWriter gif(TempPath("b.gif"), 8, 8);
  EXPECT_THROW(gif.AddFrame(std::vector<uint8_t>(10), 5), std::runtime_error);
}

}  // namespace
}  // namespace lift::image
