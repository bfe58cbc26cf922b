// What apply, merge and the check share: the paths of the displaced tiles and their records, reading them back.
#pragma once

#include <filesystem>

#include "grain/streaming/apply.hpp"
#include "grain/streaming/manifest.hpp"

namespace grain::streaming::apply_detail {

/// DIR/tiles/applied/NNNNNN.json.
std::filesystem::path applied_record_path(const std::filesystem::path& work_dir, TileId id);
/// Errors: Io naming the path.
Status write_applied_record(const std::filesystem::path& work_dir, const AppliedTileRecord& record);
/// Displaced tile `id` of the folder, which must have the id and counts of `expected`, the manifest's record of the
/// tile. Errors: those of read_tile_file(), Malformed naming the file when it is not that tile's displaced copy.
Result<Tile> read_displaced_tile(const std::filesystem::path& work_dir, TileId id, const TileRecord& expected);

}  // namespace grain::streaming::apply_detail
