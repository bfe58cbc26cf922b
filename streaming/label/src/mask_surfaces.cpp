// Reading the surfaces of mesh and group masks (mask_surfaces.hpp).
#include "grain/streaming/mask_surfaces.hpp"

#include <algorithm>
#include <optional>

#include "grain/io/mesh_reader.hpp"

namespace grain::streaming {

namespace {

// The triangles of `path` (all, or those of face group `group`), read with `read`.
Result<std::vector<Triangle>> mesh_triangles(const std::string& path, const io::MeshReadOptions& read,
                                             const std::string* group) {
  auto reader = io::open_mesh_reader(path, read);
  GRAIN_TRY(reader);
  std::vector<Triangle> triangles;
  std::vector<Triangle> chunk(1 << 16);
  std::optional<std::uint32_t> wanted;
  for (;;) {
    auto n = reader.value()->read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    const std::span<const std::uint32_t> groups = reader.value()->last_groups();
    const std::vector<std::string>& names = reader.value()->group_names();
    if (group != nullptr && !wanted) {
      const auto it = std::find(names.begin(), names.end(), *group);
      if (it != names.end()) wanted = static_cast<std::uint32_t>(it - names.begin());
    }
    for (std::size_t k = 0; k < n.value(); ++k) {
      if (group == nullptr || (wanted && !groups.empty() && groups[k] == *wanted)) triangles.push_back(chunk[k]);
    }
  }
  if (group != nullptr && triangles.empty()) {
    const std::vector<std::string>& names = reader.value()->group_names();
    std::string listed;
    for (std::size_t k = 0; k < names.size() && k < 20; ++k) listed.append(k ? ", '" : "'").append(names[k]).append("'");
    return error_in(ErrorCode::InvalidArgument, "group:" + *group,
                    names.empty() ? path + " names no face groups (OBJ g and usemtl, ASCII STL solids, PLY face group or colour do)"
                                  : "no face of " + path + " is in it (its groups: " + listed + ")");
  }
  if (triangles.empty()) return error_in(ErrorCode::InvalidArgument, path, "a mask mesh without triangles");
  return triangles;
}

}  // namespace

Result<std::vector<MaskSpec>> parse_masks(std::span<const std::string> texts, const char* option) {
  std::vector<MaskSpec> out;
  for (const std::string& text : texts) {
    auto spec = parse_mask(text, option);
    GRAIN_TRY(spec);
    out.push_back(std::move(spec).value());
  }
  return out;
}

Result<std::vector<std::uint64_t>> mask_surface_hashes(std::span<const MaskSpec> masks, const WorkManifest& manifest) {
  std::vector<std::uint64_t> out;
  for (const MaskSpec& m : masks) {
    if (!m.by_surface()) continue;
    if (m.kind == MaskKind::Group) {
      out.push_back(manifest.input.content_hash);
      continue;
    }
    auto hash = hash_file_contents(m.mesh_path);
    GRAIN_TRY(hash);
    out.push_back(hash.value());
  }
  return out;
}

Result<MaskSurfaces> load_mask_surfaces(std::span<const MaskSpec> masks, const WorkManifest& manifest,
                                        double tolerance_mm) {
  MaskSurfaces out;
  for (const MaskSpec& m : masks) {
    if (!m.by_surface()) continue;
    const bool group = m.kind == MaskKind::Group;
    const std::string path = group ? manifest.input.path : m.mesh_path;
    auto hash = group ? hash_input_contents(path) : hash_file_contents(path);
    GRAIN_TRY(hash);
    if (group && hash.value() != manifest.input.content_hash) {
      return error_in(ErrorCode::InvalidArgument, path, "has changed since it was ingested: ingest it again");
    }
    io::MeshReadOptions read;
    if (group) {
      read.unit = io::parse_length_unit(manifest.parameters.units).value_or(io::LengthUnit::Millimetre);
      read.drop_nonfinite = manifest.parameters.drop_nonfinite;
    }
    auto triangles = mesh_triangles(path, read, group ? &m.group : nullptr);
    GRAIN_TRY(triangles);
    out.surfaces.emplace_back(std::move(triangles).value(), tolerance_mm);
    out.hashes.push_back(hash.value());
  }
  return out;
}

}  // namespace grain::streaming
