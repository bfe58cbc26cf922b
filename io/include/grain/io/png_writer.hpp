// 8-bit RGB PNG files (the preview picture). Height maps as 16-bit gray PNG are written by height_map_io.hpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

#include "grain/core/preview.hpp"
#include "grain/core/status.hpp"

namespace grain::io {

/// Writes an 8-bit RGB PNG (non-interlaced, default zlib compression, no ancillary chunks) of `rgb`: row-major, top
/// row first, 3 bytes (R, G, B) a pixel. Through AtomicFile: on any error nothing new stands at `path`.
/// Errors (messages name the path): InvalidArgument for width or height outside [1, 1000000] (libpng's limit) or
/// rgb.size() != 3 * width * height; Io when the file cannot be created, written or renamed (a missing folder
/// included); TooLarge when memory for the encoded bytes runs out. Thread-safe for different paths.
Status write_rgb_png(const std::filesystem::path& path, std::int32_t width, std::int32_t height,
                     std::span<const std::uint8_t> rgb);

/// write_rgb_png of a whole RgbImage (as made by PreviewRenderer::finish).
Status write_rgb_png(const std::filesystem::path& path, const RgbImage& image);

}  // namespace grain::io
