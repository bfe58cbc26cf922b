// Export of a work folder's tiles as one mesh file: binary STL (a triangle soup) or binary PLY (indexed, with the
// vertex normals when the tiles carry them).
#pragma once

#include <cstdint>
#include <filesystem>

#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming {

enum class ExportFormat { Stl, Ply };

struct ExportOptions {
  std::filesystem::path output;
  ExportFormat format = ExportFormat::Stl;
  /// PLY only: add nx, ny, nz float vertex properties from the tiles' "smoothed_normal" vertex stream (Vec3f), or
  /// "normal" when there is no smoothed one.
  bool normals = false;
  /// Progress in "tiles": phase "write" (STL), or "vertices" and "faces" (PLY); the last phase ends when the file
  /// is complete (progress.hpp).
  ProgressCallback on_progress;
  /// Asked once per tile: true stops with Cancelled and leaves nothing at the output path.
  std::function<bool()> is_cancelled;
};

struct ExportReport {
  std::uint64_t triangles = 0;
  std::uint64_t vertices = 0;  ///< PLY: vertices written (every owned vertex once); STL: 0
  const char* normal_stream = nullptr;  ///< the stream written as nx ny nz, or nullptr
};

/// The format for an output path by its extension (.stl or .ply, any case); InvalidArgument naming the path else.
Result<ExportFormat> export_format_for(const std::filesystem::path& output);

/// Writes every tile of `store` in tile order to options.output, through the store's cache one tile at a time
/// (PLY reads each tile twice: vertices, then faces). The file appears only when complete (io::AtomicFile).
/// STL: each triangle's corners as stored (welded positions), tile by tile. PLY: vertex_count = total owned,
/// face_count = total triangles; the global index of vertex (tile, local) is the sum of the owned counts of the
/// tiles before `tile` plus `local`, so ghosts map to their owner's index without a lookup.
/// Errors: InvalidArgument (normals asked for STL, or tiles without a normal stream), TooLarge (more triangles than
/// binary STL holds), those of the store (Io, Malformed) and of the writers (Io naming the output).
Result<ExportReport> export_mesh(TileStore& store, const ExportOptions& options);

}  // namespace grain::streaming
