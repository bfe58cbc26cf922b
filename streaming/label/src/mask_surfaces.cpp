// Reading the surfaces of mesh and group masks (mask_surfaces.hpp).
#include "grain/streaming/mask_surfaces.hpp"

#include <algorithm>
#include <optional>

#include "grain/io/mesh_reader.hpp"

namespace grain::streaming {

namespace {

// The triangles of `path`, each in the list of its face group when `groups` are asked for (one list per asked
// name, in order), else all in one list.
Result<std::vector<std::vector<Triangle>>> mesh_triangles(const std::string& path, const io::MeshReadOptions& read,
                                                          const std::vector<std::string>& groups) {
  auto reader = io::open_mesh_reader(path, read);
  GRAIN_TRY(reader);
  std::vector<std::vector<Triangle>> out(std::max<std::size_t>(groups.size(), 1));
  std::vector<int> list_of_group;  // per group id of the reader: the asked list, or -1
  std::vector<Triangle> chunk(1 << 16);
  for (;;) {
    auto n = reader.value()->read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    if (groups.empty()) {
      out[0].insert(out[0].end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n.value()));
      continue;
    }
    const std::vector<std::string>& names = reader.value()->group_names();
    for (std::size_t g = list_of_group.size(); g < names.size(); ++g) {
      const auto it = std::find(groups.begin(), groups.end(), names[g]);
      list_of_group.push_back(it == groups.end() ? -1 : static_cast<int>(it - groups.begin()));
    }
    const std::span<const std::uint32_t> of = reader.value()->last_groups();
    for (std::size_t k = 0; k < of.size(); ++k) {
      if (list_of_group[of[k]] >= 0) out[static_cast<std::size_t>(list_of_group[of[k]])].push_back(chunk[k]);
    }
  }
  const std::vector<std::string>& names = reader.value()->group_names();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (!out[g].empty()) continue;
    std::string listed;
    for (std::size_t k = 0; k < names.size() && k < 20; ++k) listed.append(k ? ", '" : "'").append(names[k]).append("'");
    return error_in(ErrorCode::InvalidArgument, "group:" + groups[g],
                    names.empty() ? path + " names no face groups (OBJ g and usemtl, ASCII STL solids, PLY face group "
                                           "or colour do)"
                                  : "no face of " + path + " is in it (its groups: " + listed + ")");
  }
  if (groups.empty() && out[0].empty()) return error_in(ErrorCode::InvalidArgument, path, "a mask mesh without triangles");
  return out;
}

// The faces of each group mask's group, read from the input in one pass after checking it is the one ingested.
Result<std::vector<std::vector<Triangle>>> group_triangles(std::span<const MaskSpec> masks, const WorkManifest& manifest) {
  std::vector<std::string> groups;
  for (const MaskSpec& m : masks) {
    if (m.kind == MaskKind::Group && std::find(groups.begin(), groups.end(), m.group) == groups.end()) {
      groups.push_back(m.group);
    }
  }
  if (groups.empty()) return std::vector<std::vector<Triangle>>{};
  auto hash = hash_input_contents(manifest.input.path);
  GRAIN_TRY(hash);
  if (hash.value() != manifest.input.content_hash) {
    return error_in(ErrorCode::InvalidArgument, manifest.input.path, "has changed since it was ingested: ingest it again");
  }
  io::MeshReadOptions read;
  read.unit = io::parse_length_unit(manifest.parameters.units).value_or(io::LengthUnit::Millimetre);
  read.drop_nonfinite = manifest.parameters.drop_nonfinite;
  auto lists = mesh_triangles(manifest.input.path, read, groups);
  GRAIN_TRY(lists);
  // Back in the masks' order: one list per group mask, repeats of a name sharing its faces.
  std::vector<std::vector<Triangle>> out;
  for (const MaskSpec& m : masks) {
    if (m.kind != MaskKind::Group) continue;
    out.push_back(lists.value()[static_cast<std::size_t>(std::find(groups.begin(), groups.end(), m.group) - groups.begin())]);
  }
  return out;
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

Result<std::vector<SurfaceProximity>> load_mask_surfaces(std::span<const MaskSpec> masks, const WorkManifest& manifest,
                                                         double tolerance_mm) {
  auto groups = group_triangles(masks, manifest);
  GRAIN_TRY(groups);
  std::vector<SurfaceProximity> out;
  std::size_t next_group = 0;
  for (const MaskSpec& m : masks) {
    if (m.kind == MaskKind::Group) {
      out.emplace_back(std::move(groups.value()[next_group++]), tolerance_mm);
    } else if (m.kind == MaskKind::Mesh) {
      auto triangles = mesh_triangles(m.mesh_path, {}, {});
      GRAIN_TRY(triangles);
      out.emplace_back(std::move(triangles.value().front()), tolerance_mm);
    }
  }
  return out;
}

}  // namespace grain::streaming
