// Writing RGB images: PNG (libpng) and animated GIF (giflib).
//
// Pixels are 8-bit RGB, row-major, top row first: height*width*3 bytes.
// Every failure (cannot open the file, bad size, library error) throws
// std::runtime_error whose message names the path.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace lift::image {

// Writes one RGB image as PNG. REQUIRES: height, width > 0.
void WritePng(const std::string& path, const uint8_t* rgb, int height, int width);
void WritePng(const std::string& path, const std::vector<uint8_t>& rgb, int height, int width);

// Reads a PNG written by WritePng (or any 8-bit RGB/RGBA/gray PNG) back as
// RGB; throws std::runtime_error naming the path. For tests and tools.
std::vector<uint8_t> ReadPng(const std::string& path, int* height, int* width);

// Animated GIF, looping forever. Each frame is quantized to a fixed 256-colour
// palette (6x7x6 RGB cube + greys), so output is deterministic and fast.
//
//   GifWriter gif("episode.gif", 64, 64);
//   for (auto& f : frames) gif.AddFrame(f.data(), /*delay_cs=*/10);
//   gif.Close();  // also done by the destructor (which never throws)
class GifWriter {
 public:
  // Opens the file. Throws std::runtime_error naming the path.
  GifWriter(const std::string& path, int height, int width);
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  // Appends a height*width*3 RGB frame shown for delay_cs hundredths of a
  // second. Throws std::runtime_error (naming the path) on a write error or
  // after Close().
  void AddFrame(const uint8_t* rgb, int delay_cs = 10);
  void AddFrame(const std::vector<uint8_t>& rgb, int delay_cs = 10);
  // Finishes the file. Idempotent. Throws std::runtime_error on error.
  void Close();
  int frames() const { return frames_; }
  int height() const { return height_; }
  int width() const { return width_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int height_;
  int width_;
  int frames_ = 0;
  void* gif_ = nullptr;  // GifFileType*
  std::vector<uint8_t> indices_;
};

}  // namespace lift::image
