// A mesh file read back, welded and measured: what `grain inspect FILE` shows and `grain run --check` verifies.
#pragma once

#include <filesystem>
#include <string>

#include "grain/core/mesh_analysis.hpp"
#include "grain/io/mesh_reader.hpp"

namespace grain::tools {

struct MeshFileReport {
  io::MeshFormat format{};
  io::MeshReadStats read;
  std::uint64_t merged_corners = 0;
  MeshStatistics stats;
};

struct MeshFileCheckOptions {
  std::string units = "mm";
  bool drop_nonfinite = false;
  double weld_tolerance_mm = 0.0;  ///< 0: corners weld when their coordinates are bitwise equal
};

/// Reads `path` through io::open_mesh_reader, welds its corners (MeshWelder) and measures the result
/// (analyze_mesh). Memory: the welded mesh, about 30 B per triangle, plus the analysis buffers.
/// Errors: InvalidArgument (--units), those of the reader (naming the file), the welder and the analysis.
Result<MeshFileReport> analyze_mesh_file(const std::filesystem::path& path, const MeshFileCheckOptions& options);

}  // namespace grain::tools
