// The paths of a work folder (work_folder.hpp).
#include "grain/streaming/work_folder.hpp"

#include <cstdio>

namespace grain::streaming {

std::filesystem::path manifest_path(const std::filesystem::path& work_dir) { return work_dir / "manifest.json"; }
std::filesystem::path tiles_dir(const std::filesystem::path& work_dir) { return work_dir / "tiles"; }

std::string tile_number(TileId id) {
  char name[16];
  std::snprintf(name, sizeof name, "%06u", static_cast<unsigned>(id));
  return name;
}

std::filesystem::path tile_file_path(const std::filesystem::path& work_dir, TileId id) {
  return tiles_dir(work_dir) / (tile_number(id) + ".tile");
}
std::filesystem::path normals_record_path(const std::filesystem::path& work_dir) {
  return tiles_dir(work_dir) / "normals.json";
}
std::filesystem::path regions_path(const std::filesystem::path& work_dir) { return tiles_dir(work_dir) / "regions.json"; }
std::filesystem::path plan_path(const std::filesystem::path& work_dir) { return tiles_dir(work_dir) / "plan.json"; }
std::filesystem::path elements_dir(const std::filesystem::path& work_dir) { return tiles_dir(work_dir) / "elements"; }
std::filesystem::path elements_record_path(const std::filesystem::path& work_dir) {
  return tiles_dir(work_dir) / "elements.json";
}
std::filesystem::path applied_dir(const std::filesystem::path& work_dir) { return tiles_dir(work_dir) / "applied"; }
std::filesystem::path crease_field_path(const std::filesystem::path& work_dir) {
  return tiles_dir(work_dir) / "creases.bin";
}
std::filesystem::path applied_tile_path(const std::filesystem::path& work_dir, TileId id) {
  return applied_dir(work_dir) / (tile_number(id) + ".tile");
}

}  // namespace grain::streaming
