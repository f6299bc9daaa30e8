#include "lift/common/image_io.h"

#include <gif_lib.h>
#include <png.h>

#include <array>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace lift::image {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

void CheckSize(const std::string& path, int height, int width) {
  if (height <= 0 || width <= 0 || height > 65535 || width > 65535) {
    Fail(path, "bad image size " + std::to_string(height) + "x" + std::to_string(width));
  }
}

struct FileCloser {
  void operator()(FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

// libpng reports errors through longjmp; translate into a flag + message.
struct PngErrorState {
  std::string message;
};

void PngError(png_structp png, png_const_charp msg) {
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  if (state != nullptr) state->message = msg;
  png_longjmp(png, 1);
}

void PngWarning(png_structp, png_const_charp) {}

// The fixed GIF palette: a 6x7x6 colour cube (252 colours) plus 4 greys.
struct Palette {
  std::array<GifColorType, 256> colors{};
  std::array<uint8_t, 32 * 32 * 32> lut{};  // 5-bit RGB -> palette index
  Palette() {
    int n = 0;
    for (int r = 0; r < 6; ++r) {
      for (int g = 0; g < 7; ++g) {
        for (int b = 0; b < 6; ++b) {
          colors[n].Red = static_cast<GifByteType>(r * 255 / 5);
          colors[n].Green = static_cast<GifByteType>(g * 255 / 6);
          colors[n].Blue = static_cast<GifByteType>(b * 255 / 5);
          ++n;
        }
      }
    }
    const int greys[4] = {32, 96, 160, 224};
    for (int v : greys) {
      colors[n].Red = colors[n].Green = colors[n].Blue = static_cast<GifByteType>(v);
      ++n;
    }
    for (int r = 0; r < 32; ++r) {
      for (int g = 0; g < 32; ++g) {
        for (int b = 0; b < 32; ++b) {
          const int rr = r * 255 / 31, gg = g * 255 / 31, bb = b * 255 / 31;
          int best = 0;
          int best_d = 1 << 30;
          for (int i = 0; i < 256; ++i) {
            const int dr = rr - colors[i].Red, dg = gg - colors[i].Green, db = bb - colors[i].Blue;
            const int d = 3 * dr * dr + 4 * dg * dg + 2 * db * db;
            if (d < best_d) {
              best_d = d;
              best = i;
            }
          }
          lut[(r << 10) | (g << 5) | b] = static_cast<uint8_t>(best);
        }
      }
    }
  }
};

const Palette& GetPalette() {
  static const Palette palette;
  return palette;
}

std::string GifErr(int code) {
  const char* s = GifErrorString(code);
  return s != nullptr ? s : ("giflib error " + std::to_string(code));
}

}  // namespace

void WritePng(const std::string& path, const uint8_t* rgb, int height, int width) {
  CheckSize(path, height, width);
  if (rgb == nullptr) Fail(path, "null pixel buffer");
  std::unique_ptr<FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) Fail(path, std::string("cannot open for writing: ") + std::strerror(errno));
  PngErrorState err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, PngError, PngWarning);
  if (png == nullptr) Fail(path, "png_create_write_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    Fail(path, "png_create_info_struct failed");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    Fail(path, "libpng: " + err.message);
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < height; ++y) {
    png_write_row(png, const_cast<png_bytep>(rgb + static_cast<size_t>(y) * width * 3));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(file.get()) != 0 || std::ferror(file.get())) Fail(path, "write error");
  FILE* raw = file.release();
  if (std::fclose(raw) != 0) Fail(path, "close failed");
}

void WritePng(const std::string& path, const std::vector<uint8_t>& rgb, int height, int width) {
  CheckSize(path, height, width);
  if (rgb.size() != static_cast<size_t>(height) * width * 3) {
    Fail(path, "buffer has " + std::to_string(rgb.size()) + " bytes, want " +
                   std::to_string(static_cast<size_t>(height) * width * 3));
  }
  WritePng(path, rgb.data(), height, width);
}

std::vector<uint8_t> ReadPng(const std::string& path, int* height, int* width) {
  std::unique_ptr<FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
  if (!file) Fail(path, std::string("cannot open for reading: ") + std::strerror(errno));
  PngErrorState err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, PngError, PngWarning);
  if (png == nullptr) Fail(path, "png_create_read_struct failed");
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    Fail(path, "png_create_info_struct failed");
  }
  std::vector<uint8_t> out;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    Fail(path, "libpng: " + err.message);
  }
  png_init_io(png, file.get());
  png_read_info(png, info);
  const int w = static_cast<int>(png_get_image_width(png, info));
  const int h = static_cast<int>(png_get_image_height(png, info));
  png_set_strip_16(png);
  png_set_palette_to_rgb(png);
  png_set_gray_to_rgb(png);
  png_set_strip_alpha(png);
  png_set_expand_gray_1_2_4_to_8(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != static_cast<size_t>(w) * 3) {
    png_destroy_read_struct(&png, &info, nullptr);
    Fail(path, "unsupported PNG pixel format");
  }
  out.resize(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) png_read_row(png, out.data() + static_cast<size_t>(y) * w * 3, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  if (height != nullptr) *height = h;
  if (width != nullptr) *width = w;
  return out;
}

GifWriter::GifWriter(const std::string& path, int height, int width) : path_(path), height_(height), width_(width) {
  CheckSize(path, height, width);
  int error = 0;
  GifFileType* gif = EGifOpenFileName(path.c_str(), false, &error);
  if (gif == nullptr) Fail(path, "cannot open for writing: " + GifErr(error));
  gif_ = gif;
  const Palette& pal = GetPalette();
  ColorMapObject* cmap = GifMakeMapObject(256, pal.colors.data());
  if (cmap == nullptr) {
    EGifCloseFile(gif, &error);
    gif_ = nullptr;
    Fail(path, "GifMakeMapObject failed");
  }
  EGifSetGifVersion(gif, true);
  int rc = EGifPutScreenDesc(gif, width, height, 8, 0, cmap);
  GifFreeMapObject(cmap);
  if (rc == GIF_ERROR) {
    const int code = gif->Error;
    EGifCloseFile(gif, &error);
    gif_ = nullptr;
    Fail(path, "EGifPutScreenDesc: " + GifErr(code));
  }
  // NETSCAPE2.0 application extension: loop forever.
  static const GifByteType kNetscape[] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
  static const GifByteType kLoop[] = {1, 0, 0};
  if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
      EGifPutExtensionBlock(gif, sizeof(kNetscape), kNetscape) == GIF_ERROR ||
      EGifPutExtensionBlock(gif, sizeof(kLoop), kLoop) == GIF_ERROR || EGifPutExtensionTrailer(gif) == GIF_ERROR) {
    const int code = gif->Error;
    EGifCloseFile(gif, &error);
    gif_ = nullptr;
    Fail(path, "loop extension: " + GifErr(code));
  }
  indices_.resize(static_cast<size_t>(height) * width);
}

GifWriter::~GifWriter() {
  try {
    Close();
  } catch (...) {
    // Destructors never throw; Close() explicitly to see errors.
  }
}

void GifWriter::AddFrame(const uint8_t* rgb, int delay_cs) {
  if (gif_ == nullptr) Fail(path_, "AddFrame after Close");
  if (rgb == nullptr) Fail(path_, "null frame");
  auto* gif = static_cast<GifFileType*>(gif_);
  const Palette& pal = GetPalette();
  const size_t n = indices_.size();
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* p = rgb + i * 3;
    indices_[i] = pal.lut[((p[0] >> 3) << 10) | ((p[1] >> 3) << 5) | (p[2] >> 3)];
  }
  GraphicsControlBlock gcb;
  gcb.DisposalMode = DISPOSAL_UNSPECIFIED;
  gcb.UserInputFlag = false;
  gcb.DelayTime = delay_cs < 0 ? 0 : delay_cs;
  gcb.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType ext[4];
  EGifGCBToExtension(&gcb, ext);
  if (EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext) == GIF_ERROR ||
      EGifPutImageDesc(gif, 0, 0, width_, height_, false, nullptr) == GIF_ERROR) {
    Fail(path_, "frame header: " + GifErr(gif->Error));
  }
  for (int y = 0; y < height_; ++y) {
    if (EGifPutLine(gif, indices_.data() + static_cast<size_t>(y) * width_, width_) == GIF_ERROR) {
      Fail(path_, "EGifPutLine: " + GifErr(gif->Error));
    }
  }
  ++frames_;
}

void GifWriter::AddFrame(const std::vector<uint8_t>& rgb, int delay_cs) {
  if (rgb.size() != static_cast<size_t>(height_) * width_ * 3) {
    Fail(path_, "frame has " + std::to_string(rgb.size()) + " bytes, want " +
                    std::to_string(static_cast<size_t>(height_) * width_ * 3));
  }
  AddFrame(rgb.data(), delay_cs);
}

void GifWriter::Close() {
  if (gif_ == nullptr) return;
  auto* gif = static_cast<GifFileType*>(gif_);
  gif_ = nullptr;
  int error = 0;
  if (EGifCloseFile(gif, &error) == GIF_ERROR) Fail(path_, "close: " + GifErr(error));
}

}  // namespace lift::image
