// libFuzzer target: the strict readers of a work folder's records (manifest.json, tiles/normals.json,
// tiles/regions.json, tiles/plan.json, tiles/applied/NNNNNN.json, tiles/elements.json, tiles/mask.json) and of the
// elements and mask stages' binaries (tiles/elements/shapes.bin, tiles/elements/NNNNNN.bin, tiles/mask/NNNNNN.bin)
// over arbitrary bytes; each must refuse or accept, never crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "grain/streaming/apply.hpp"
#include "grain/streaming/elements.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/mask.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/label.hpp"

namespace {

// One scratch work folder for the whole run (the readers take a folder, not bytes).
const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "grain_record_fuzz_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    std::filesystem::create_directories(std::filesystem::path(pattern) / "tiles" / "applied");
    std::filesystem::create_directories(std::filesystem::path(pattern) / "tiles" / "elements");
    std::filesystem::create_directories(std::filesystem::path(pattern) / "tiles" / "mask");
    return std::filesystem::path(pattern);
  }();
  return dir;
}

void write(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace s = grain::streaming;
  const std::filesystem::path& dir = scratch();
  write(s::manifest_path(dir), data, size);
  write(s::normals_record_path(dir), data, size);
  write(s::regions_path(dir), data, size);
  write(s::plan_path(dir), data, size);
  write(s::applied_tile_path(dir, 0).replace_extension(".json"), data, size);
  (void)s::read_manifest(dir);
  (void)s::read_normals_record(dir);
  (void)s::read_regions(dir);
  (void)s::read_plan(dir);
  (void)s::read_applied_record(dir, 0);
  write(s::tiles_dir(dir) / "elements.json", data, size);
  write(s::tiles_dir(dir) / "elements" / "shapes.bin", data, size);
  write(s::tiles_dir(dir) / "elements" / "000000.bin", data, size);
  (void)s::read_elements_record(dir);
  (void)s::read_element_shapes(dir);
  (void)s::read_tile_elements(dir, 0);
  write(s::mask_record_path(dir), data, size);
  write(s::mask_tile_path(dir, 0), data, size);
  (void)s::read_mask_record(dir);
  (void)s::read_tile_mask(dir, 0);
  return 0;
}
