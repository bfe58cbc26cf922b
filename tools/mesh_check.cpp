// analyze_mesh_file: reader -> welder -> analysis, one chunk of triangles at a time.
#include "mesh_check.hpp"

#include <vector>

#include "grain/core/mesh_welder.hpp"

namespace grain::tools {

Result<MeshFileReport> analyze_mesh_file(const std::filesystem::path& path, const MeshFileCheckOptions& options) {
  const auto unit = io::parse_length_unit(options.units);
  if (!unit) return error_in(ErrorCode::InvalidArgument, "--units", "must be mm, in or m");
  auto reader = io::open_mesh_reader(path, {.unit = *unit, .drop_nonfinite = options.drop_nonfinite});
  GRAIN_TRY(reader);
  auto welder = MeshWelder::create({.tolerance_mm = options.weld_tolerance_mm});
  GRAIN_TRY(welder);
  if (auto declared = reader.value()->declared_triangles()) GRAIN_TRY(welder.value().reserve(*declared));
  std::vector<Triangle> chunk(1 << 14);
  while (true) {
    auto n = reader.value()->read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    GRAIN_TRY(welder.value().add(std::span(chunk).first(n.value())));
  }
  MeshFileReport report{.format = reader.value()->format(), .read = reader.value()->stats(),
                        .merged_corners = welder.value().merged_corner_count(), .stats = {}};
  reader.value().reset();
  const WeldedMesh mesh = welder.value().release();
  auto stats = analyze_mesh(mesh.positions, mesh.triangles);
  GRAIN_TRY(stats);
  report.stats = stats.value();
  return report;
}

}  // namespace grain::tools
