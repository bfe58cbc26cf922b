// Merge: the displaced tiles of an applied work folder assembled into one binary STL or PLY (DESIGN.md §2.5).
#pragma once

#include <filesystem>
#include <functional>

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

}  // namespace grain::streaming
