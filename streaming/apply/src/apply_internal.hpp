// What apply and merge share: the paths of the displaced tiles and their records.
#pragma once

#include <filesystem>

#include "grain/streaming/apply.hpp"

namespace grain::streaming::apply_detail {

/// DIR/tiles/applied/NNNNNN.json.
std::filesystem::path applied_record_path(const std::filesystem::path& work_dir, TileId id);
/// Errors: Io naming the path.
Status write_applied_record(const std::filesystem::path& work_dir, const AppliedTileRecord& record);

}  // namespace grain::streaming::apply_detail
