// PNG through libpng: strict height-map decoding from memory (every CRC checked, limits before allocation), 16-bit
// gray height-map encoding and 8-bit RGB (preview) encoding. libpng reports errors by longjmp, so every function that
// calls setjmp holds only trivially destructible locals; C++ objects (vectors, the map, strings) live in the callers,
// outside the jump's reach.
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "height_map_codecs.hpp"

namespace grain::io::detail {
namespace {

// State shared with libpng's callbacks. Plain data: it is touched on both sides of a longjmp.
struct PngContext {
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t pos = 0;
  std::vector<std::byte>* sink = nullptr;  // encoder output (owned by the caller)
  bool sink_failed = false;
  char message[256] = {};
};

void on_png_error(png_structp png, png_const_charp message) {
  auto* ctx = static_cast<PngContext*>(png_get_error_ptr(png));
  std::snprintf(ctx->message, sizeof ctx->message, "%s", message != nullptr ? message : "unknown libpng error");
  png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {
  // Warnings are about ignorable ancillary data (CRC failures are errors here, see png_set_crc_action).
}

void on_png_read(png_structp png, png_bytep out, std::size_t count) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  if (count > ctx->size - ctx->pos) png_error(png, "unexpected end of file");
  std::memcpy(out, ctx->data + ctx->pos, count);
  ctx->pos += count;
}

void on_png_write(png_structp png, png_bytep in, std::size_t count) {
  auto* ctx = static_cast<PngContext*>(png_get_io_ptr(png));
  try {
    const auto* first = reinterpret_cast<const std::byte*>(in);
    ctx->sink->insert(ctx->sink->end(), first, first + count);
  } catch (...) {
    ctx->sink_failed = true;
  }
  if (ctx->sink_failed) png_error(png, "out of memory");  // outside the catch: no exception object is skipped
}

void on_png_flush(png_structp) {}

// Owns the libpng structs on the C++ side of the jumps; frees them on every path.
struct PngReadHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngReadHandles() = default;
  PngReadHandles(const PngReadHandles&) = delete;
  PngReadHandles& operator=(const PngReadHandles&) = delete;
  ~PngReadHandles() {
    if (png != nullptr) png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  }
};

struct PngWriteHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngWriteHandles() = default;
  PngWriteHandles(const PngWriteHandles&) = delete;
  PngWriteHandles& operator=(const PngWriteHandles&) = delete;
  ~PngWriteHandles() {
    if (png != nullptr) png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
  }
};

// IHDR as stored, and the row layout after grain's transforms.
struct PngLayout {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  int interlace = 0;
  std::size_t row_bytes = 0;  // after transforms
  int channels = 0;           // after transforms: 1 (G), 2 (GA), 3 (RGB) or 4 (RGBA)
  int out_depth = 0;          // after transforms: 8 or 16
  int passes = 1;             // 7 for Adam7-interlaced files
};

// Phase 1: signature and chunks up to the first IDAT. Returns false after a libpng error (message in the context).
bool png_read_header(png_structp png, png_infop info, PngLayout* layout) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_read_info(png, info);
  png_get_IHDR(png, info, &layout->width, &layout->height, &layout->bit_depth, &layout->color_type,
               &layout->interlace, nullptr, nullptr);
  return true;
}

// Phase 2 setup: expand palettes and low-bit gray to 8 bits, keep 16 bits, start decoding.
bool png_start_rows(png_structp png, png_infop info, PngLayout* layout) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (layout->color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (layout->color_type == PNG_COLOR_TYPE_GRAY && layout->bit_depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (layout->interlace != PNG_INTERLACE_NONE) layout->passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  layout->row_bytes = png_get_rowbytes(png, info);
  layout->channels = png_get_channels(png, info);
  layout->out_depth = png_get_bit_depth(png, info);
  return true;
}

// One decoded row (after transforms) to heights in [0, 1]: gray kept, colour to Rec.709 luminance, alpha ignored.
void convert_row(const unsigned char* in, const PngLayout& layout, float* out) {
  const bool wide = layout.out_depth == 16;
  const int c = layout.channels;
  const auto value = [&](std::size_t k) {
    return wide ? static_cast<float>((in[2 * k] << 8) | in[2 * k + 1]) / 65535.0f
                : static_cast<float>(in[k]) / 255.0f;
  };
  for (std::size_t x = 0; x < layout.width; ++x) {
    const std::size_t base = x * static_cast<std::size_t>(c);
    out[x] = c >= 3 ? luminance709(value(base), value(base + 1), value(base + 2)) : value(base);
  }
}

// Phase 2: the rows, then the chunks after IDAT (their CRCs and the zlib checksum are verified).
// `rows` is a full-image buffer (interlaced files) or one row (the others); `heights` is the map's samples.
bool png_read_pixels(png_structp png, png_infop info, const PngLayout* layout, unsigned char* rows, float* heights) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (layout->interlace != PNG_INTERLACE_NONE) {
    // Each of the passes refines rows already in the full-image buffer.
    for (int pass = 0; pass < layout->passes; ++pass) {
      for (png_uint_32 y = 0; y < layout->height; ++y) {
        png_read_row(png, rows + static_cast<std::size_t>(y) * layout->row_bytes, nullptr);
      }
    }
    for (png_uint_32 y = 0; y < layout->height; ++y) {
      convert_row(rows + static_cast<std::size_t>(y) * layout->row_bytes, *layout,
                  heights + static_cast<std::size_t>(y) * layout->width);
    }
  } else {
    for (png_uint_32 y = 0; y < layout->height; ++y) {
      png_read_row(png, rows, nullptr);
      convert_row(rows, *layout, heights + static_cast<std::size_t>(y) * layout->width);
    }
  }
  png_read_end(png, info);
  return true;
}

int bits_per_pixel(const PngLayout& layout) {
  switch (layout.color_type) {
    case PNG_COLOR_TYPE_GRAY_ALPHA: return 2 * layout.bit_depth;
    case PNG_COLOR_TYPE_RGB: return 3 * layout.bit_depth;
    case PNG_COLOR_TYPE_RGB_ALPHA: return 4 * layout.bit_depth;
    default: return layout.bit_depth;  // gray, palette index
  }
}

// Deflate cannot expand data by more than about 1032:1, so an image whose filtered rows exceed that much of the
// file cannot be complete: refused before its buffers are allocated.
Status check_compressed_size(const DecodeInput& in, const PngLayout& layout) {
  const std::uint64_t row = (static_cast<std::uint64_t>(layout.width) * bits_per_pixel(layout) + 7) / 8 + 1;
  const std::uint64_t raw = row * layout.height;
  if (raw / 1100 > in.bytes.size() + 64) {
    return error_in(ErrorCode::Malformed, in.name,
                    "PNG claims " + std::to_string(layout.width) + " x " + std::to_string(layout.height) +
                        " pixels, more than " + std::to_string(in.bytes.size()) + " bytes can hold (truncated?)");
  }
  return {};
}

// Walks the chunk lengths before libpng sees them: libpng allocates a chunk's length before reading it, and only
// warns about ancillary chunks above its limit, so a corrupt length could make it allocate up to 2 GiB.
Status check_chunk_lengths(const DecodeInput& in) {
  const auto b = in.bytes;
  std::size_t at = 8;  // after the signature
  while (b.size() >= 12 && at <= b.size() - 12) {
    std::uint32_t length = 0;
    for (std::size_t k = 0; k < 4; ++k) length = (length << 8) | std::to_integer<std::uint32_t>(b[at + k]);
    char type[5] = {};
    for (std::size_t k = 0; k < 4; ++k) type[k] = static_cast<char>(std::to_integer<unsigned char>(b[at + 4 + k]));
    if (length > 0x7fffffffU || length > b.size() - at - 12) {
      return malformed_at_byte(in.name, at,
                               "PNG chunk of " + std::to_string(length) + " bytes runs past the end of the file");
    }
    at += 12 + static_cast<std::size_t>(length);
    if (std::strcmp(type, "IEND") == 0) break;
  }
  return {};  // a missing IEND is left to libpng, which reports where the data ends
}

Error png_failure(const DecodeInput& in, const PngContext& ctx) {
  const std::string message = ctx.message;
  if (message.find("exceeds user limit") != std::string::npos) {
    return error_in(ErrorCode::TooLarge, in.name,
                    "PNG " + message + " (limit " + std::to_string(in.options.max_pixels) + " pixels)");
  }
  return malformed_at_byte(in.name, ctx.pos, "PNG: " + message);
}

double stored_pitch(png_structp png, png_infop info) {
  png_textp text = nullptr;
  int count = 0;
  png_get_text(png, info, &text, &count);
  for (int i = 0; i < count; ++i) {
    if (text[i].key != nullptr && std::strcmp(text[i].key, kPitchKey) == 0 && text[i].text != nullptr) {
      char* end = nullptr;
      const double pitch = std::strtod(text[i].text, &end);
      if (end != text[i].text && std::isfinite(pitch) && pitch > 0.0) return pitch;
    }
  }
  return 0.0;
}

}  // namespace

Result<LoadedHeightMap> decode_png(const DecodeInput& in) {
  GRAIN_TRY(check_chunk_lengths(in));
  PngContext ctx;
  ctx.data = reinterpret_cast<const unsigned char*>(in.bytes.data());
  ctx.size = in.bytes.size();
  PngReadHandles h;
  h.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
  if (h.png != nullptr) h.info = png_create_info_struct(h.png);
  if (h.png == nullptr || h.info == nullptr) return error_in(ErrorCode::TooLarge, in.name, "libpng: out of memory");
  png_set_read_fn(h.png, &ctx, on_png_read);
  // Every CRC failure is an error, ancillary chunks included: a flipped byte anywhere is reported.
  png_set_crc_action(h.png, PNG_CRC_ERROR_QUIT, PNG_CRC_ERROR_QUIT);
  const std::uint64_t side = std::min<std::uint64_t>(in.options.max_pixels, 0x7fffffffU);
  png_set_user_limits(h.png, static_cast<png_uint_32>(side), static_cast<png_uint_32>(side));
  png_set_chunk_cache_max(h.png, 1000);
  png_set_chunk_malloc_max(h.png, 8u << 20);

  PngLayout layout;
  if (!png_read_header(h.png, h.info, &layout)) return png_failure(in, ctx);
  GRAIN_TRY(check_image_size(in.name, layout.width, layout.height, in.options));
  GRAIN_TRY(check_compressed_size(in, layout));
  if (!png_start_rows(h.png, h.info, &layout)) return png_failure(in, ctx);
  if (layout.channels < 1 || layout.channels > 4 || (layout.out_depth != 8 && layout.out_depth != 16)) {
    return error_in(ErrorCode::Unsupported, in.name, "PNG pixel layout after expansion is not 8/16-bit samples");
  }

  Result<HeightMap> allocated = allocate_map(in.name, layout.width, layout.height);
  if (!allocated.ok()) return allocated.error();
  LoadedHeightMap loaded{std::move(allocated).value(), {}};
  const bool interlaced = layout.interlace != PNG_INTERLACE_NONE;
  std::vector<unsigned char> rows(layout.row_bytes * (interlaced ? layout.height : 1));
  if (!png_read_pixels(h.png, h.info, &layout, rows.data(), loaded.map.samples().data())) {
    return png_failure(in, ctx);
  }

  loaded.info.format = ImageFormat::Png;
  const bool colour = (layout.color_type & PNG_COLOR_MASK_COLOR) != 0;
  loaded.info.channel = colour ? "luminance" : "gray";
  loaded.info.bits_per_sample = layout.color_type == PNG_COLOR_TYPE_PALETTE ? 8 : layout.bit_depth;
  loaded.info.sample_type = SampleType::UnsignedInt;
  if (const double pitch = stored_pitch(h.png, h.info); pitch > 0.0) {
    loaded.map.set_pixel_pitch_mm(pitch);
    loaded.info.pitch_from_file = true;
  }
  return loaded;
}

namespace {

// Text chunks as libpng wants them (mutable char arrays), built before the jump-protected encoder runs.
struct PngTexts {
  char keys[3][32] = {};
  char values[3][40] = {};
  png_text entries[3] = {};
  int count = 0;

  void add(const char* key, double value) {
    std::snprintf(keys[count], sizeof keys[count], "%s", key);
    std::snprintf(values[count], sizeof values[count], "%.17g", value);
    entries[count].compression = PNG_TEXT_COMPRESSION_NONE;
    entries[count].key = keys[count];
    entries[count].text = values[count];
    entries[count].text_length = std::strlen(values[count]);
    ++count;
  }
};

struct PngEncodeJob {
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 8;
  int color_type = PNG_COLOR_TYPE_GRAY;
  std::size_t row_bytes = 0;
  const unsigned char* rows = nullptr;  // rows of row_bytes, samples as PNG stores them (16-bit big-endian)
  PngTexts* texts = nullptr;            // may be null: no text chunks
  png_uint_32 pixels_per_metre = 0;     // 0 = no pHYs chunk
};

bool png_encode(png_structp png, png_infop info, const PngEncodeJob* job) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_IHDR(png, info, job->width, job->height, job->bit_depth, job->color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (job->texts != nullptr) png_set_text(png, info, job->texts->entries, job->texts->count);
  if (job->pixels_per_metre > 0) {
    png_set_pHYs(png, info, job->pixels_per_metre, job->pixels_per_metre, PNG_RESOLUTION_METER);
  }
  png_write_info(png, info);
  for (png_uint_32 y = 0; y < job->height; ++y) {
    png_write_row(png, job->rows + static_cast<std::size_t>(y) * job->row_bytes);
  }
  png_write_end(png, info);
  return true;
}

// Runs the encoder into memory; the jump-protected part is png_encode.
Result<std::vector<std::byte>> encode_png_job(const PngEncodeJob& job) {
  std::vector<std::byte> out;
  PngContext ctx;
  ctx.sink = &out;
  PngWriteHandles h;
  h.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_png_error, on_png_warning);
  if (h.png != nullptr) h.info = png_create_info_struct(h.png);
  if (h.png == nullptr || h.info == nullptr) return Error{ErrorCode::TooLarge, "libpng: out of memory"};
  png_set_write_fn(h.png, &ctx, on_png_write, on_png_flush);
  if (!png_encode(h.png, h.info, &job)) return Error{ErrorCode::Internal, std::string("libpng: ") + ctx.message};
  return out;
}

}  // namespace

Result<std::vector<std::byte>> encode_png16(const HeightMap& map, float lo, float hi) {
  const std::size_t w = static_cast<std::size_t>(map.width());
  std::vector<unsigned char> rows(2 * w * static_cast<std::size_t>(map.height()));
  const double scale = 65535.0 / (static_cast<double>(hi) - static_cast<double>(lo));
  std::size_t k = 0;
  for (const float s : map.samples()) {
    const double q = std::round((static_cast<double>(s) - static_cast<double>(lo)) * scale);
    const auto v = static_cast<std::uint16_t>(q > 0.0 ? (q < 65535.0 ? q : 65535.0) : 0.0);  // NaN -> 0
    rows[k++] = static_cast<unsigned char>(v >> 8);
    rows[k++] = static_cast<unsigned char>(v & 0xffU);
  }
  PngTexts texts;
  if (map.pixel_pitch_mm() > 0.0) texts.add(kPitchKey, map.pixel_pitch_mm());
  texts.add("grainHeightLo", static_cast<double>(lo));
  texts.add("grainHeightHi", static_cast<double>(hi));
  PngEncodeJob job;
  job.width = static_cast<png_uint_32>(map.width());
  job.height = static_cast<png_uint_32>(map.height());
  job.bit_depth = 16;
  job.color_type = PNG_COLOR_TYPE_GRAY;
  job.row_bytes = 2 * w;
  job.rows = rows.data();
  job.texts = &texts;
  if (map.pixel_pitch_mm() > 0.0) {
    const double ppm = std::round(1000.0 / map.pixel_pitch_mm());
    job.pixels_per_metre = ppm >= 1.0 && ppm < 2147483647.0 ? static_cast<png_uint_32>(ppm) : 0;
  }

  return encode_png_job(job);
}

Result<std::vector<std::byte>> encode_png_rgb8(std::int32_t width, std::int32_t height,
                                               std::span<const std::uint8_t> rgb) {
  PngEncodeJob job;
  job.width = static_cast<png_uint_32>(width);
  job.height = static_cast<png_uint_32>(height);
  job.bit_depth = 8;
  job.color_type = PNG_COLOR_TYPE_RGB;
  job.row_bytes = 3 * static_cast<std::size_t>(width);
  job.rows = rgb.data();
  return encode_png_job(job);
}

}  // namespace grain::io::detail
