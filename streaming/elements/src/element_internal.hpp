// What the elements stage's files share: their paths and writers (element_files.cpp).
#pragma once

#include <filesystem>
#include <span>

#include "grain/streaming/elements.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming::elements_detail {

/// In elements_dir() (work_folder.hpp).
std::filesystem::path shapes_path(const std::filesystem::path& work_dir);
std::filesystem::path tile_elements_path(const std::filesystem::path& work_dir, TileId id);

/// Each written atomically. Errors: Io naming the path.
Status write_elements_record(const std::filesystem::path& work_dir, const ElementsRecord& record);
Status write_element_shapes(const std::filesystem::path& work_dir, std::span<const ElementHeightImage> shapes);
Status write_tile_elements(const std::filesystem::path& work_dir, TileId id, std::span<const ElementInstance> list);

}  // namespace grain::streaming::elements_detail
