// Tile files: encode then publish through io::AtomicFile; read a whole file then decode.
#include "grain/io/atomic_file.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/whole_file.hpp"

namespace grain::streaming {

Status write_tile_file(const std::filesystem::path& path, const Tile& tile, const TileCodecOptions& options,
                       bool reuse_existing, const Tile* previous_decoded) {
  std::vector<std::byte> existing;
  if (reuse_existing) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) {
      Result<std::vector<std::byte>> read = detail::read_whole_file(path);
      if (read.ok()) existing = std::move(read).value();  // unreadable: compress everything
    }
  }
  Result<std::vector<std::byte>> bytes =
      encode_tile(tile, options, existing, existing.empty() ? nullptr : previous_decoded);
  if (!bytes.ok()) return Error{bytes.error().code, path.string() + ": " + bytes.error().message};
  Result<io::AtomicFile> file = io::AtomicFile::create(path);
  if (!file.ok()) return file.error();
  GRAIN_TRY(file.value().write(bytes.value()));
  return file.value().commit();
}

Result<Tile> read_tile_file(const std::filesystem::path& path) {
  Result<std::vector<std::byte>> bytes = detail::read_whole_file(path);
  if (!bytes.ok()) return bytes.error();
  return decode_tile(bytes.value(), path.string());
}

}  // namespace grain::streaming
