// Private interface between the image files (height_map_io.cpp: dispatch, limits, files; png_writer.cpp) and the
// per-format image codecs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"
#include "grain/io/height_map_io.hpp"

namespace grain::io::detail {

/// A decoder's input: the whole file in memory, the name used in messages, and the caller's options.
struct DecodeInput {
  std::span<const std::byte> bytes;
  const std::string& name;
  const HeightMapReadOptions& options;
};

/// Each decoder returns the raw heights (not yet normalised; pitch set only when the file stores one, then
/// info.pitch_from_file is true). The caller checks finiteness, applies the pitch option and normalisation.
Result<LoadedHeightMap> decode_exr(const DecodeInput& input);
Result<LoadedHeightMap> decode_png(const DecodeInput& input);
Result<LoadedHeightMap> decode_jpeg(const DecodeInput& input);
Result<LoadedHeightMap> decode_tiff(const DecodeInput& input);
/// X3P returns its heights normalised to [0, 1], with info.depth_mm and its pitch from the file.
Result<LoadedHeightMap> decode_x3p(const DecodeInput& input);

/// Encoders to memory (the caller writes the bytes through AtomicFile).
Result<std::vector<std::byte>> encode_exr(const HeightMap& map, ExrCompression compression);
Result<std::vector<std::byte>> encode_png16(const HeightMap& map, float lo, float hi);
Result<std::vector<std::byte>> encode_x3p(const HeightMap& map, double height_scale_mm);
/// 8-bit RGB PNG of `rgb` (3 * width * height bytes, top row first); the caller checks the sizes.
Result<std::vector<std::byte>> encode_png_rgb8(std::int32_t width, std::int32_t height,
                                               std::span<const std::uint8_t> rgb);

/// Writes encoded bytes to `path` through AtomicFile: on error nothing new stands at `path`; errors name the path.
Status write_bytes_atomically(const std::filesystem::path& path, std::span<const std::byte> bytes);

/// TooLarge unless 0 < width, 0 < height and width * height <= max_pixels (64-bit arithmetic, no overflow);
/// Malformed for a zero or negative size. Call before allocating anything proportional to the image.
Status check_image_size(const std::string& name, std::int64_t width, std::int64_t height,
                        const HeightMapReadOptions& options);

/// A zero-filled map of the checked size (TooLarge if the allocation fails), pitch 0.
Result<HeightMap> allocate_map(const std::string& name, std::int64_t width, std::int64_t height);

/// Rec.709 luminance of stored (gamma-encoded) values, each already scaled to [0, 1].
inline float luminance709(float r, float g, float b) { return 0.2126f * r + 0.7152f * g + 0.0722f * b; }

/// The name of the text chunk / EXR attribute holding grain's pixel pitch.
inline constexpr const char* kPitchKey = "grainPixelPitchMm";

}  // namespace grain::io::detail
