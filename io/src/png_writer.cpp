// 8-bit RGB PNG files: argument checks here, encoding in png_image.cpp, the file through AtomicFile.
#include "grain/io/png_writer.hpp"

#include <new>
#include <string>
#include <vector>

#include "height_map_codecs.hpp"

namespace grain::io {
namespace {

constexpr std::int32_t kMaxSidePx = 1000000;  // libpng's default user limit on each side

}  // namespace

Status write_rgb_png(const std::filesystem::path& path, std::int32_t width, std::int32_t height,
                     std::span<const std::uint8_t> rgb) {
  if (width < 1 || height < 1 || width > kMaxSidePx || height > kMaxSidePx) {
    std::string reason = "RGB image size ";
    reason.append(std::to_string(width)).append(" x ").append(std::to_string(height));
    reason.append(" is outside 1 .. ").append(std::to_string(kMaxSidePx)).append(" pixels a side");
    return error_in(ErrorCode::InvalidArgument, path.string(), reason);
  }
  const std::uint64_t expected = 3 * static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  if (rgb.size() != expected) {
    std::string reason = "RGB image of ";
    reason.append(std::to_string(width)).append(" x ").append(std::to_string(height)).append(" pixels needs ");
    reason.append(std::to_string(expected)).append(" bytes, got ").append(std::to_string(rgb.size()));
    return error_in(ErrorCode::InvalidArgument, path.string(), reason);
  }
  Result<std::vector<std::byte>> encoded = [&]() -> Result<std::vector<std::byte>> {
    try {
      return detail::encode_png_rgb8(width, height, rgb);
    } catch (const std::bad_alloc&) {
      return Error{ErrorCode::TooLarge, "out of memory while encoding the PNG"};
    }
  }();
  if (!encoded.ok()) return error_in(encoded.error().code, path.string(), encoded.error().message);
  return detail::write_bytes_atomically(path, encoded.value());
}

Status write_rgb_png(const std::filesystem::path& path, const RgbImage& image) {
  return write_rgb_png(path, image.width, image.height, image.rgb);
}

}  // namespace grain::io
