// TIFF height maps through libtiff, read from memory with per-handle error handlers (nothing reaches stderr; the
// first libtiff error becomes the message). Strips and tiles; 8/16-bit unsigned and 32-bit float samples.
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "height_map_codecs.hpp"

namespace grain::io::detail {
namespace {

struct TiffSource {
  const unsigned char* data = nullptr;
  std::uint64_t size = 0;
  std::uint64_t pos = 0;
  char error[256] = {};    // the first error
  char warning[256] = {};  // the last warning, used when an operation fails without an error
};

tmsize_t tiff_read(thandle_t handle, void* buffer, tmsize_t count) {
  auto* src = static_cast<TiffSource*>(handle);
  if (count <= 0 || src->pos >= src->size) return 0;
  const std::uint64_t n = std::min<std::uint64_t>(static_cast<std::uint64_t>(count), src->size - src->pos);
  std::memcpy(buffer, src->data + src->pos, static_cast<std::size_t>(n));
  src->pos += n;
  return static_cast<tmsize_t>(n);
}

tmsize_t tiff_write(thandle_t, void*, tmsize_t) { return 0; }

toff_t tiff_seek(thandle_t handle, toff_t offset, int whence) {
  auto* src = static_cast<TiffSource*>(handle);
  std::uint64_t base = 0;
  if (whence == SEEK_CUR) base = src->pos;
  if (whence == SEEK_END) base = src->size;
  if (offset > UINT64_MAX - base) return static_cast<toff_t>(-1);
  src->pos = base + offset;  // beyond the end is allowed; reads there return 0 bytes
  return src->pos;
}

int tiff_close(thandle_t) { return 0; }
toff_t tiff_size(thandle_t handle) { return static_cast<TiffSource*>(handle)->size; }
int tiff_map(thandle_t, void**, toff_t*) { return 0; }  // no mapping: libtiff reads through tiff_read
void tiff_unmap(thandle_t, void*, toff_t) {}

int tiff_on_error(TIFF*, void* user, const char* module, const char* format, va_list args) {
  auto* src = static_cast<TiffSource*>(user);
  if (src->error[0] == '\0') {
    char text[200];
    std::vsnprintf(text, sizeof text, format, args);
    std::snprintf(src->error, sizeof src->error, "%s%s%s", module != nullptr ? module : "",
                  module != nullptr ? ": " : "", text);
  }
  return 1;  // handled: libtiff's global handler (stderr) is not called
}

int tiff_on_warning(TIFF*, void* user, const char* module, const char* format, va_list args) {
  auto* src = static_cast<TiffSource*>(user);
  char text[200];
  std::vsnprintf(text, sizeof text, format, args);
  std::snprintf(src->warning, sizeof src->warning, "%s%s%s", module != nullptr ? module : "",
                module != nullptr ? ": " : "", text);
  return 1;
}

struct TiffHandles {
  TIFFOpenOptions* options = nullptr;
  TIFF* tiff = nullptr;
  TiffHandles() = default;
  TiffHandles(const TiffHandles&) = delete;
  TiffHandles& operator=(const TiffHandles&) = delete;
  ~TiffHandles() {
    if (tiff != nullptr) TIFFClose(tiff);
    if (options != nullptr) TIFFOpenOptionsFree(options);
  }
};

// The sample layout grain accepts, from the first directory's tags.
struct TiffLayout {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint16_t bits = 1;
  std::uint16_t samples = 1;
  std::uint16_t format = SAMPLEFORMAT_UINT;
  std::uint16_t photometric = PHOTOMETRIC_MINISBLACK;
  std::uint16_t planar = PLANARCONFIG_CONTIG;
  bool colour = false;
  bool inverted = false;  // MINISWHITE
};

Error tiff_failure(const DecodeInput& in, const TiffSource& src, const char* what) {
  std::string detail = src.error[0] != '\0' ? src.error : (src.warning[0] != '\0' ? src.warning : "no detail");
  // libtiff repeats the file name inside its messages; the error already starts with it.
  const std::string repeated = in.name + ": ";
  for (std::size_t at = detail.find(repeated); at != std::string::npos; at = detail.find(repeated)) {
    detail.erase(at, repeated.size());
  }
  return error_in(ErrorCode::Malformed, in.name, std::string("TIFF: ") + what + ": " + detail);
}

Result<TiffLayout> read_layout(const DecodeInput& in, TIFF* tif) {
  TiffLayout l;
  if (TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &l.width) != 1 || TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &l.height) != 1) {
    return error_in(ErrorCode::Malformed, in.name, "TIFF without image width or length");
  }
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &l.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &l.samples);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &l.format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_PLANARCONFIG, &l.planar);
  if (TIFFGetField(tif, TIFFTAG_PHOTOMETRIC, &l.photometric) != 1) {
    l.photometric = l.samples >= 3 ? PHOTOMETRIC_RGB : PHOTOMETRIC_MINISBLACK;
  }
  const bool gray = l.photometric == PHOTOMETRIC_MINISBLACK || l.photometric == PHOTOMETRIC_MINISWHITE;
  l.colour = l.photometric == PHOTOMETRIC_RGB;
  l.inverted = l.photometric == PHOTOMETRIC_MINISWHITE;
  const bool integer = l.format == SAMPLEFORMAT_UINT && (l.bits == 8 || l.bits == 16);
  const bool real = l.format == SAMPLEFORMAT_IEEEFP && l.bits == 32 && !l.inverted;
  const bool samples_ok = (gray && l.samples >= 1 && l.samples <= 2) || (l.colour && l.samples >= 3 && l.samples <= 4);
  if (!(gray || l.colour) || !(integer || real) || !samples_ok || (l.planar != PLANARCONFIG_CONTIG && l.samples > 1)) {
    return error_in(ErrorCode::Unsupported, in.name,
                    "TIFF layout not supported (photometric " + std::to_string(l.photometric) + ", " +
                        std::to_string(l.samples) + " samples of " + std::to_string(l.bits) + " bits, format " +
                        std::to_string(l.format) + ", planar " + std::to_string(l.planar) +
                        "); grain reads 8/16-bit unsigned or 32-bit float gray or RGB");
  }
  return l;
}

// One row segment of `count` pixels in the file's interleaved layout -> heights.
void convert_pixels(const unsigned char* in, const TiffLayout& l, std::size_t count, float* out) {
  const std::size_t stride = l.samples;
  const auto value = [&](std::size_t k) -> float {
    if (l.bits == 8) return static_cast<float>(in[k]) / 255.0f;
    if (l.bits == 16) {
      std::uint16_t v = 0;
      std::memcpy(&v, in + 2 * k, 2);  // libtiff delivers host byte order
      return static_cast<float>(v) / 65535.0f;
    }
    float f = 0.0f;
    std::memcpy(&f, in + 4 * k, 4);
    return f;
  };
  for (std::size_t x = 0; x < count; ++x) {
    const std::size_t base = x * stride;
    float h = l.colour ? luminance709(value(base), value(base + 1), value(base + 2)) : value(base);
    out[x] = l.inverted ? 1.0f - h : h;
  }
}

Status read_strips(const DecodeInput& in, TIFF* tif, TiffSource& src, const TiffLayout& l, HeightMap& map) {
  std::uint32_t rows_per_strip = 0;
  TIFFGetFieldDefaulted(tif, TIFFTAG_ROWSPERSTRIP, &rows_per_strip);
  rows_per_strip = std::clamp<std::uint32_t>(rows_per_strip, 1, l.height);
  const std::uint64_t line = static_cast<std::uint64_t>(l.width) * l.samples * (l.bits / 8);
  std::vector<unsigned char> strip(static_cast<std::size_t>(line) * rows_per_strip);
  const std::uint32_t strips = (l.height + rows_per_strip - 1) / rows_per_strip;
  if (strips > TIFFNumberOfStrips(tif)) return tiff_failure(in, src, "fewer strips than the image has rows");
  for (std::uint32_t s = 0; s < strips; ++s) {
    const std::uint32_t y0 = s * rows_per_strip;
    const std::uint32_t rows = std::min(rows_per_strip, l.height - y0);
    const tmsize_t want = static_cast<tmsize_t>(line * rows);
    if (TIFFReadEncodedStrip(tif, s, strip.data(), want) != want) {
      return tiff_failure(in, src, ("cannot read strip " + std::to_string(s)).c_str());
    }
    for (std::uint32_t r = 0; r < rows; ++r) {
      convert_pixels(strip.data() + r * line, l, l.width, map.row(static_cast<std::int32_t>(y0 + r)).data());
    }
  }
  return {};
}

Status read_tiles(const DecodeInput& in, TIFF* tif, TiffSource& src, const TiffLayout& l, HeightMap& map) {
  std::uint32_t tw = 0;
  std::uint32_t th = 0;
  if (TIFFGetField(tif, TIFFTAG_TILEWIDTH, &tw) != 1 || TIFFGetField(tif, TIFFTAG_TILELENGTH, &th) != 1) {
    return error_in(ErrorCode::Malformed, in.name, "tiled TIFF without tile width or length");
  }
  GRAIN_TRY(check_image_size(in.name, tw, th, in.options));
  // A tile far larger than the image would only make a hostile 1-pixel file allocate gigabytes.
  const std::uint64_t image_pixels = static_cast<std::uint64_t>(l.width) * l.height;
  if (static_cast<std::uint64_t>(tw) * th > 4 * image_pixels + (1u << 20)) {
    return error_in(ErrorCode::Malformed, in.name,
                    "TIFF tiles of " + std::to_string(tw) + " x " + std::to_string(th) + " for an image of " +
                        std::to_string(l.width) + " x " + std::to_string(l.height));
  }
  const std::uint64_t pixel_bytes = static_cast<std::uint64_t>(l.samples) * (l.bits / 8);
  const std::uint64_t tile_bytes = static_cast<std::uint64_t>(tw) * th * pixel_bytes;
  std::vector<unsigned char> tile(static_cast<std::size_t>(tile_bytes));
  for (std::uint32_t ty = 0; ty < l.height; ty += th) {
    for (std::uint32_t tx = 0; tx < l.width; tx += tw) {
      const std::uint32_t index = TIFFComputeTile(tif, tx, ty, 0, 0);
      if (TIFFReadEncodedTile(tif, index, tile.data(), static_cast<tmsize_t>(tile_bytes)) !=
          static_cast<tmsize_t>(tile_bytes)) {
        return tiff_failure(in, src, ("cannot read tile " + std::to_string(index)).c_str());
      }
      const std::uint32_t rows = std::min(th, l.height - ty);
      const std::uint32_t cols = std::min(tw, l.width - tx);
      for (std::uint32_t r = 0; r < rows; ++r) {
        convert_pixels(tile.data() + static_cast<std::size_t>(r) * tw * pixel_bytes, l, cols,
                       map.row(static_cast<std::int32_t>(ty + r)).data() + tx);
      }
    }
  }
  return {};
}

}  // namespace

Result<LoadedHeightMap> decode_tiff(const DecodeInput& in) {
  TiffSource src;
  src.data = reinterpret_cast<const unsigned char*>(in.bytes.data());
  src.size = in.bytes.size();
  TiffHandles h;
  h.options = TIFFOpenOptionsAlloc();
  if (h.options == nullptr) return error_in(ErrorCode::TooLarge, in.name, "libtiff: out of memory");
  TIFFOpenOptionsSetErrorHandlerExtR(h.options, tiff_on_error, &src);
  TIFFOpenOptionsSetWarningHandlerExtR(h.options, tiff_on_warning, &src);
  // libtiff's own allocations (directory arrays, strip buffers) stay below what the image itself may need.
  const std::uint64_t single = std::min<std::uint64_t>(in.options.max_pixels * 16 + (64u << 20), 1ULL << 40);
  TIFFOpenOptionsSetMaxSingleMemAlloc(h.options, static_cast<tmsize_t>(single));
  // "rm": read only, no memory mapping.
  h.tiff = TIFFClientOpenExt(in.name.c_str(), "rm", &src, tiff_read, tiff_write, tiff_seek, tiff_close, tiff_size,
                             tiff_map, tiff_unmap, h.options);
  if (h.tiff == nullptr) return tiff_failure(in, src, "cannot read the header or first directory");

  Result<TiffLayout> layout = read_layout(in, h.tiff);
  if (!layout.ok()) return layout.error();
  const TiffLayout& l = layout.value();
  GRAIN_TRY(check_image_size(in.name, l.width, l.height, in.options));
  Result<HeightMap> allocated = allocate_map(in.name, l.width, l.height);
  if (!allocated.ok()) return allocated.error();
  LoadedHeightMap loaded{std::move(allocated).value(), {}};
  if (TIFFIsTiled(h.tiff) != 0) {
    GRAIN_TRY(read_tiles(in, h.tiff, src, l, loaded.map));
  } else {
    GRAIN_TRY(read_strips(in, h.tiff, src, l, loaded.map));
  }
  loaded.info.format = ImageFormat::Tiff;
  loaded.info.channel = l.colour ? "luminance" : "gray";
  loaded.info.bits_per_sample = l.bits;
  loaded.info.sample_type = l.format == SAMPLEFORMAT_IEEEFP ? SampleType::Float : SampleType::UnsignedInt;
  return loaded;
}

}  // namespace grain::io::detail
