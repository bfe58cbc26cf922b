// Merge: the displaced tiles of an applied work folder assembled into one binary STL or PLY (DESIGN.md §2.5).
#pragma once

#include <filesystem>
#include <functional>

#include "grain/core/mesh_analysis.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/export.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

struct MergeOptions {
  std::filesystem::path work_dir;
  std::filesystem::path output;  ///< .stl or .ply
  ExportFormat format = ExportFormat::Stl;
  /// PLY only: a per-vertex float "height" (the offset applied, mm) and a per-face int "region".
  bool height_attribute = false, region_attribute = false;
  /// Called with every displaced tile in tile order as it is written (the preview draws from it).
  std::function<void(const Tile&)> on_tile;
  /// Phase "write" (STL), or "vertices" and "faces" (PLY), in "tiles" (progress.hpp).
  ProgressCallback on_progress;
  std::function<bool()> is_cancelled;
};

struct MergeReport {
  ExportReport written;
  ApplyParameters parameters;
  ApplyFigures figures;  ///< over all tiles
  double seconds = 0;
};

/// Writes the displaced tiles of a fully applied folder, in tile order, as one file (atomically: complete or
/// absent). STL: each triangle's displaced corners; PLY: every displaced vertex once, faces by global index.
/// Errors: InvalidArgument (a tile not applied, or applied with other parameters than tile 0, naming it; PLY
/// attributes asked for an STL), TooLarge (more triangles than binary STL holds), those of the tile reader and the
/// writers, Cancelled.
Result<MergeReport> merge_applied(const MergeOptions& options);

struct CheckOptions {
  std::filesystem::path work_dir;  ///< the applied folder the output was merged from
  std::filesystem::path output;    ///< the merged .stl or .ply
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  /// Phases "positions" and "edges", in "tiles" (progress.hpp).
  ProgressCallback on_progress;
  std::function<bool()> is_cancelled;
};
/// The most vertices check_merged_output numbers (32-bit ids).
inline constexpr std::uint64_t kMaxCheckedVertices = 0xFFFFFFFFu;

/// Reads the merged output back beside the displaced tiles, in tile order, and measures it as welding its corners by
/// exact position would (what analyze_mesh gives of the welded file; only its topology figures): triangles, vertices,
/// edges, boundary, non-manifold and orientation-inconsistent edges, boundary loops, components, collapsed
/// triangles. Every triangle of the file must have the bits of its tile's triangle, so the tiles' vertex numbers are
/// the file's weld; distinct vertices at one position (a displacement can make them meet) are welded as the file's
/// weld would, found by sorting the positions in hash buckets spilled to WORK/tmp/check.
/// Every ghost must have its owner's bits (checked by a 32-bit hash of them), so the file has one position per number.
/// Memory: 8 B and a bit per vertex (the union-find of the components, the position hashes, the bits of vertices
/// used by more than one tile), a bucket of positions in a quarter of the budget, one tile, and the uses of the edges between vertices
/// that several tiles use (tile borders). Errors: TooLarge (more vertices than 32-bit ids, or tables over half the
/// budget), Malformed (the file ends early, holds more or other triangles than the tiles, naming the triangle), those of
/// the tile store, the tile files and the reader; Malformed naming the tile file for a ghost away from its owner;
/// Io (the spill files), Cancelled.
Result<MeshStatistics> check_merged_output(const CheckOptions& options);

}  // namespace grain::streaming
