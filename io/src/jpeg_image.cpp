// JPEG height maps through libjpeg-turbo, decoded from memory. Errors and corrupt-data warnings leave the library by
// longjmp to the phase that called setjmp; those phases hold only trivially destructible locals.
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

// jpeglib.h needs size_t and FILE declared first.
#include <jerror.h>
#include <jpeglib.h>

#include "height_map_codecs.hpp"

namespace grain::io::detail {
namespace {

// libjpeg's error manager extended with the jump target and the message. Plain data.
struct JpegErrorContext {
  jpeg_error_mgr manager;
  jpeg_progress_mgr progress;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

// Progressive files can hold any number of scans, each a pass over the whole image: a tiny hostile file could
// take minutes. Real encoders use about 10; more than this is refused.
constexpr int kMaxScans = 500;

[[noreturn]] void on_jpeg_error(j_common_ptr cinfo) {
  auto* ctx = reinterpret_cast<JpegErrorContext*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, ctx->message);
  std::longjmp(ctx->jump, 1);
}

// Metadata oddities a decoder may ignore; every other warning is corrupt or truncated data and fails the read.
bool is_harmless_warning(int code) {
  return code == JWRN_ADOBE_XFORM || code == JWRN_JFIF_MAJOR || code == JWRN_BOGUS_ICC;
}

void on_jpeg_message(j_common_ptr cinfo, int level) {
  if (level >= 0) return;  // trace messages
  if (is_harmless_warning(cinfo->err->msg_code)) return;
  on_jpeg_error(cinfo);
}

void on_jpeg_progress(j_common_ptr cinfo) {
  if (cinfo->is_decompressor == 0) return;
  auto* dinfo = reinterpret_cast<j_decompress_ptr>(cinfo);
  if (dinfo->input_scan_number > kMaxScans) {
    auto* ctx = reinterpret_cast<JpegErrorContext*>(cinfo->err);
    std::snprintf(ctx->message, sizeof ctx->message, "more than %d progressive scans", kMaxScans);
    std::longjmp(ctx->jump, 1);
  }
}

// Owns the decompressor on the C++ side; destroyed on every path (safe on a zeroed, never-created struct).
struct JpegDecoder {
  jpeg_decompress_struct cinfo;
  JpegErrorContext error;
  JpegDecoder() {
    std::memset(&cinfo, 0, sizeof cinfo);
    std::memset(&error, 0, sizeof error);
    cinfo.err = jpeg_std_error(&error.manager);
    error.manager.error_exit = on_jpeg_error;
    error.manager.emit_message = on_jpeg_message;
    error.progress.progress_monitor = on_jpeg_progress;
  }
  JpegDecoder(const JpegDecoder&) = delete;
  JpegDecoder& operator=(const JpegDecoder&) = delete;
  ~JpegDecoder() { jpeg_destroy_decompress(&cinfo); }
};

// Phase 1: create the decompressor and read the markers up to the first scan.
bool jpeg_read_markers(JpegDecoder* d, const unsigned char* data, unsigned long size) {
  if (setjmp(d->error.jump)) return false;
  jpeg_create_decompress(&d->cinfo);
  d->cinfo.progress = &d->error.progress;
  jpeg_mem_src(&d->cinfo, data, size);
  jpeg_read_header(&d->cinfo, TRUE);
  return true;
}

// Phase 2: decode every scanline (colour as RGB) into heights, then read through to EOI.
bool jpeg_read_pixels(JpegDecoder* d, bool colour, unsigned char* row, float* heights) {
  if (setjmp(d->error.jump)) return false;
  d->cinfo.out_color_space = colour ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_start_decompress(&d->cinfo);
  if (d->cinfo.output_width != d->cinfo.image_width || d->cinfo.output_height != d->cinfo.image_height) {
    std::snprintf(d->error.message, sizeof d->error.message, "decoder output size differs from the header");
    return false;  // the buffers were sized from the header
  }
  const std::size_t width = d->cinfo.output_width;
  while (d->cinfo.output_scanline < d->cinfo.output_height) {
    float* out = heights + static_cast<std::size_t>(d->cinfo.output_scanline) * width;
    JSAMPROW rows[1] = {row};
    if (jpeg_read_scanlines(&d->cinfo, rows, 1) != 1) {
      std::snprintf(d->error.message, sizeof d->error.message, "no scanline decoded");
      return false;
    }
    for (std::size_t x = 0; x < width; ++x) {
      out[x] = colour ? luminance709(static_cast<float>(row[3 * x]) / 255.0f, static_cast<float>(row[3 * x + 1]) / 255.0f,
                                     static_cast<float>(row[3 * x + 2]) / 255.0f)
                      : static_cast<float>(row[x]) / 255.0f;
    }
  }
  jpeg_finish_decompress(&d->cinfo);
  return true;
}

}  // namespace

Result<LoadedHeightMap> decode_jpeg(const DecodeInput& in) {
  JpegDecoder d;
  const auto* data = reinterpret_cast<const unsigned char*>(in.bytes.data());
  const auto size = static_cast<unsigned long>(in.bytes.size());
  // No byte offset: libjpeg-turbo reads ahead into its own buffers, so its source position is not where it stopped.
  // Where is said instead as the part of the file: its markers, or the scanline the pixels stopped at.
  const auto failure = [&] {
    const std::string where =
        d.cinfo.output_height == 0
            ? std::string("in its header markers")
            : "at scanline " + std::to_string(d.cinfo.output_scanline) + " of " + std::to_string(d.cinfo.output_height);
    return error_in(ErrorCode::Malformed, in.name, std::string("JPEG ") + where + ": " + d.error.message);
  };
  if (!jpeg_read_markers(&d, data, size)) return failure();
  GRAIN_TRY(check_image_size(in.name, d.cinfo.image_width, d.cinfo.image_height, in.options));
  bool colour = false;
  switch (d.cinfo.jpeg_color_space) {
    case JCS_GRAYSCALE: colour = false; break;
    case JCS_YCbCr:
    case JCS_RGB: colour = true; break;
    default:
      return error_in(ErrorCode::Unsupported, in.name, "JPEG colour space (CMYK/YCCK) is not supported");
  }
  if (d.cinfo.data_precision != 8) {
    return error_in(ErrorCode::Unsupported, in.name,
                    "JPEG with " + std::to_string(d.cinfo.data_precision) + "-bit samples is not supported");
  }
  Result<HeightMap> allocated = allocate_map(in.name, d.cinfo.image_width, d.cinfo.image_height);
  if (!allocated.ok()) return allocated.error();
  LoadedHeightMap loaded{std::move(allocated).value(), {}};
  std::vector<unsigned char> row(static_cast<std::size_t>(d.cinfo.image_width) * (colour ? 3 : 1));
  if (!jpeg_read_pixels(&d, colour, row.data(), loaded.map.samples().data())) return failure();
  loaded.info.format = ImageFormat::Jpeg;
  loaded.info.channel = colour ? "luminance" : "gray";
  loaded.info.bits_per_sample = 8;
  loaded.info.sample_type = SampleType::UnsignedInt;
  return loaded;
}

}  // namespace grain::io::detail
