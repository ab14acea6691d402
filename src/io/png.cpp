// libpng reports errors through longjmp, and C++ exceptions must not unwind through its C frames. So each
// libpng call sequence lives in a function whose locals are all trivially destructible, records the error
// text, and the C++ caller throws after the jump has landed.
#include "demoseg/io/png.hpp"

#include <png.h>

#include <cctype>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "demoseg/core/error.hpp"

namespace demoseg::io {
namespace {

struct ErrorText {
  char msg[256] = {0};
};

void onError(png_structp png, png_const_charp msg) {
  auto* e = static_cast<ErrorText*>(png_get_error_ptr(png));
  std::snprintf(e->msg, sizeof(e->msg), "%s", msg);
  png_longjmp(png, 1);
}
void onWarning(png_structp, png_const_charp) {}  // benign chunks (sRGB profiles...) are not our users' concern

enum class Want { Gray16, Gray8, Rgb8 };

struct Decoded {
  png_uint_32 width = 0, height = 0;
  int bit_depth = 0, color_type = 0;
  int channels = 0, bytes_per_sample = 0;
  std::vector<unsigned char> bytes;
  std::vector<png_bytep> rows;
};

const char* colourName(int color_type) {
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY: return "grayscale";
    case PNG_COLOR_TYPE_GRAY_ALPHA: return "grayscale+alpha";
    case PNG_COLOR_TYPE_PALETTE: return "palette";
    case PNG_COLOR_TYPE_RGB: return "RGB";
    case PNG_COLOR_TYPE_RGB_ALPHA: return "RGBA";
    default: return "unknown colour type";
  }
}

// Returns an empty string on success, otherwise the reason. `out` lives in the caller's frame.
// Largest image the readers decode (a 16-bit depth image of this many pixels is 128 MB): a 70-byte PNG can
// declare 1000000 x 1000000 pixels, and the row buffers are sized from its header.
constexpr std::uint64_t kMaxPixels = std::uint64_t{1} << 26;

std::string decode(std::FILE* fp, Want want, PngExpect expect, Decoded* out) {
  ErrorText err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, onError, onWarning);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    return "out of memory";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return std::string("corrupt or truncated PNG (libpng: ") + err.msg + ")";
  }
  png_init_io(png, fp);
  png_set_chunk_cache_max(png, 1000);  // a file of a million tiny sPLT/tEXt chunks is not an image
#ifdef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  // The fuzz build only (tests/fuzz): mutated chunks keep their old CRCs, which would stop every input at the
  // first chunk; libpng's own fuzzer does the same.
  png_set_crc_action(png, PNG_CRC_QUIET_USE, PNG_CRC_QUIET_USE);
#endif
  png_read_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
  out->color_type = png_get_color_type(png, info);
  // The size is checked before anything is allocated for the pixels.
  if ((expect.width > 0 && out->width != static_cast<png_uint_32>(expect.width)) ||
      (expect.height > 0 && out->height != static_cast<png_uint_32>(expect.height))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "image is " + std::to_string(out->width) + "x" + std::to_string(out->height) + ", expected " +
           std::to_string(expect.width) + "x" + std::to_string(expect.height);
  }
  if (static_cast<std::uint64_t>(out->width) * out->height > kMaxPixels) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "image is " + std::to_string(out->width) + "x" + std::to_string(out->height) + ", more than the " +
           std::to_string(kMaxPixels) + " pixels demoseg reads (corrupt header?)";
  }

  const bool gray = out->color_type == PNG_COLOR_TYPE_GRAY;
  if (want == Want::Gray16 && !(gray && out->bit_depth == 16)) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "expected a 16-bit grayscale PNG, got " + std::to_string(out->bit_depth) + "-bit " +
           colourName(out->color_type);
  }
  if (want == Want::Gray8 && !(gray && out->bit_depth <= 8)) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "expected an 8-bit grayscale PNG, got " + std::to_string(out->bit_depth) + "-bit " +
           colourName(out->color_type);
  }
  if (want == Want::Gray16) {
    png_set_swap(png);  // PNG stores 16-bit samples big-endian
    out->channels = 1;
    out->bytes_per_sample = 2;
  } else if (want == Want::Gray8) {
    if (out->bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    out->channels = 1;
    out->bytes_per_sample = 1;
  } else {
    if (out->color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (out->color_type == PNG_COLOR_TYPE_GRAY || out->color_type == PNG_COLOR_TYPE_GRAY_ALPHA) {
      if (out->bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
      png_set_gray_to_rgb(png);
    }
    if (out->bit_depth == 16) png_set_strip_16(png);
    png_set_strip_alpha(png);
    out->channels = 3;
    out->bytes_per_sample = 1;
  }
  png_read_update_info(png, info);
  const std::size_t row_bytes = png_get_rowbytes(png, info);
  if (row_bytes != static_cast<std::size_t>(out->width) * out->channels * out->bytes_per_sample) {
    png_destroy_read_struct(&png, &info, nullptr);
    return "unsupported PNG layout";
  }
  out->bytes.resize(row_bytes * out->height);
  out->rows.resize(out->height);
  for (png_uint_32 y = 0; y < out->height; ++y) out->rows[y] = out->bytes.data() + y * row_bytes;
  png_read_image(png, out->rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return {};
}

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// libpng allocates an ancillary chunk's declared length before it reads the chunk (and neither
// png_set_chunk_malloc_max nor the CRC stops it): a 69-byte file declaring a 1.9 GB sCAL chunk made it
// allocate 1.9 GB (fuzz_png). So every chunk up to IEND must fit in the file before libpng sees it.
void checkChunkLengths(std::FILE* fp, const std::string& path) {
  if (std::fseek(fp, 0, SEEK_END) != 0) throw IoError(path + ": cannot seek");
  const long size = std::ftell(fp);
  long pos = 8;
  while (pos + 8 <= size) {
    unsigned char h[8];
    if (std::fseek(fp, pos, SEEK_SET) != 0 || std::fread(h, 1, 8, fp) != 8) throw IoError(path + ": read error");
    const std::uint64_t len = (std::uint64_t{h[0]} << 24) | (std::uint64_t{h[1]} << 16) | (std::uint64_t{h[2]} << 8) | h[3];
    std::string type(reinterpret_cast<const char*>(h + 4), 4);
    for (char& c : type) {
      if (!std::isalpha(static_cast<unsigned char>(c))) c = '?';
    }
    if (static_cast<std::uint64_t>(pos) + 12 + len > static_cast<std::uint64_t>(size)) {
      throw IoError(path + ": corrupt or truncated PNG: chunk '" + type + "' at byte " + std::to_string(pos) +
                    " declares " + std::to_string(len) + " bytes, the file has " + std::to_string(size - pos - 12) +
                    " left");
    }
    if (type == "IEND") return;
    pos += static_cast<long>(12 + len);
  }
}

Decoded readChecked(const std::string& path, Want want, PngExpect expect) {
  FilePtr fp(std::fopen(path.c_str(), "rb"));
  if (!fp) throw IoError(path + ": cannot open (" + std::strerror(errno) + ")");
  unsigned char sig[8] = {0};
  if (std::fread(sig, 1, 8, fp.get()) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
    throw IoError(path + ": not a PNG file (bad signature)");
  }
  checkChunkLengths(fp.get(), path);
  std::rewind(fp.get());
  Decoded d;
  const std::string why = decode(fp.get(), want, expect, &d);
  if (!why.empty()) throw IoError(path + ": " + why);
  return d;
}

template <typename T>
Image<T> toImage(Decoded&& d) {
  Image<T> img;
  img.width = static_cast<int>(d.width);
  img.height = static_cast<int>(d.height);
  img.channels = d.channels;
  img.data.resize(static_cast<std::size_t>(img.width) * img.height * img.channels);
  std::memcpy(img.data.data(), d.bytes.data(), d.bytes.size());
  return img;
}

std::string encode(std::FILE* fp, int width, int height, int bit_depth, int color_type,
                   std::vector<png_bytep>* rows) {
  ErrorText err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, onError, onWarning);
  if (!png) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    return "out of memory";
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return std::string("libpng: ") + err.msg;
  }
  png_init_io(png, fp);
  // Fixed settings, no tIME chunk: equal images give byte-identical files (the dataset checksum test).
  png_set_compression_level(png, 6);
  png_set_filter(png, 0, PNG_FILTER_PAETH);
  png_set_IHDR(png, info, width, height, bit_depth, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);
  png_write_image(png, rows->data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return {};
}

template <typename T>
void writeChecked(const std::string& path, const Image<T>& img, int channels, int bit_depth, int color_type) {
  if (img.width <= 0 || img.height <= 0 || img.channels != channels ||
      img.data.size() != static_cast<std::size_t>(img.width) * img.height * channels) {
    throw ParameterError(path + ": cannot write a " + std::to_string(img.width) + "x" +
                         std::to_string(img.height) + "x" + std::to_string(img.channels) +
                         " image as a " + std::to_string(channels) + "-channel PNG");
  }
  FilePtr fp(std::fopen(path.c_str(), "wb"));
  if (!fp) throw OutputError(path + ": cannot create (" + std::strerror(errno) + ")");
  std::vector<png_bytep> rows(img.height);
  const std::size_t stride = static_cast<std::size_t>(img.width) * channels;
  for (int y = 0; y < img.height; ++y) {
    rows[y] = reinterpret_cast<png_bytep>(const_cast<T*>(img.data.data() + y * stride));
  }
  const std::string why = encode(fp.get(), img.width, img.height, bit_depth, color_type, &rows);
  if (!why.empty()) throw IoError(path + ": " + why);
  if (std::fflush(fp.get()) != 0) throw OutputError(path + ": write failed (" + std::strerror(errno) + ")");
}

}  // namespace

DepthImage readPng16(const std::string& path, PngExpect expect) {
  return toImage<std::uint16_t>(readChecked(path, Want::Gray16, expect));
}
Image<std::uint8_t> readPngGray8(const std::string& path, PngExpect expect) {
  return toImage<std::uint8_t>(readChecked(path, Want::Gray8, expect));
}
RgbImage readPngRgb(const std::string& path, PngExpect expect) {
  return toImage<std::uint8_t>(readChecked(path, Want::Rgb8, expect));
}

void writePng16(const std::string& path, const DepthImage& img) {
  writeChecked(path, img, 1, 16, PNG_COLOR_TYPE_GRAY);
}
void writePngGray8(const std::string& path, const Image<std::uint8_t>& img) {
  writeChecked(path, img, 1, 8, PNG_COLOR_TYPE_GRAY);
}
void writePngRgb(const std::string& path, const RgbImage& img) {
  writeChecked(path, img, 3, 8, PNG_COLOR_TYPE_RGB);
}

}  // namespace demoseg::io
