// The mesh writer behind export and merge: any sequence of tiles (the store's, or the displaced ones) streamed in
// tile order into one binary STL or PLY.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grain/streaming/export.hpp"
#include "grain/streaming/progress.hpp"

namespace grain::streaming::detail {

/// Tiles to write: their count, each one's owned vertex count (for the PLY's global indices), the triangle total,
/// and how to load tile `id` (called in tile order, more than once for PLY).
struct TileSource {
  std::uint32_t tile_count = 0;
  std::vector<std::uint64_t> owned_vertices;
  std::uint64_t triangles = 0;
  /// Tile `id`; write_mesh calls it on a thread of its own (one call at a time), reading ahead of the writes.
  std::function<Result<std::shared_ptr<const Tile>>(TileId)> load;
  std::function<std::string(TileId)> describe;  ///< the tile's file, for messages
  std::string comment;                          ///< a PLY comment line
};

struct MeshWriteOptions {
  std::filesystem::path output;
  ExportFormat format = ExportFormat::Stl;
  const char* normal_stream = nullptr;  ///< PLY: Vec3f vertex stream written as nx ny nz
  const char* height_stream = nullptr;  ///< PLY: Float32 vertex stream written as "height"
  const char* region_stream = nullptr;  ///< PLY: Int32 triangle stream written as face "region"
  std::function<void(const Tile&)> on_tile;  ///< every tile once, in order, as its triangles are written
  /// Progress in "tiles": phase "write" (STL), or "vertices" and "faces" (PLY); the last phase ends when the file
  /// is complete.
  ProgressCallback on_progress;
  std::function<bool()> is_cancelled;
};

/// Errors: TooLarge (STL beyond 2^32 - 1 triangles), InvalidArgument (a tile without a stream asked for, naming
/// it), those of `load` and of the writers, Cancelled.
Result<ExportReport> write_mesh(const TileSource& source, const MeshWriteOptions& options);

}  // namespace grain::streaming::detail
