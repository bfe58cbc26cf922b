// The names of ingest's temporaries (bucket and vertex-list files in DIR/tmp, never an output) and the reading of a
// bucket (the tile store's whole_file.hpp does the I/O).
#include <system_error>

#include "ingest_internal.hpp"

namespace grain::streaming::detail {

std::filesystem::path tmp_dir(const std::filesystem::path& work_dir) { return work_dir / "tmp"; }

std::filesystem::path bucket_path(const std::filesystem::path& work_dir, TileId id, const char* kind) {
  return tmp_dir(work_dir) / (streaming::tile_number(id) + "." + kind);
}

Status read_bucket_file(const std::filesystem::path& path, std::span<std::byte> out) {
  // A bucket that never received a record was never created: that is an empty bucket.
  std::error_code ec;
  if (out.empty() && !std::filesystem::exists(path, ec) && !ec) return {};
  return read_exact_file(path, out);
}

}  // namespace grain::streaming::detail
