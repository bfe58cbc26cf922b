// External-memory ingest of a mesh file into a work folder of tiles (DESIGN.md §2.1): scan, partition, distribute
// into bucket files, weld tile by tile, encode. Peak memory depends on the budget and the tile size only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/progress.hpp"

namespace grain::streaming {

inline constexpr std::uint32_t kMinTileTriangles = 1024;
inline constexpr std::uint32_t kMaxTileTriangles = std::uint32_t{1} << 22;
inline constexpr std::uint32_t kDefaultTileTriangles = std::uint32_t{1} << 17;
/// The smallest memory_budget_bytes ingest accepts.
inline constexpr std::uint64_t kMinIngestMemoryBytes = std::uint64_t{64} << 20;

struct IngestOptions {
  std::filesystem::path input;     ///< STL, PLY or OBJ (io::open_mesh_reader decides by its bytes)
  std::filesystem::path work_dir;  ///< created if missing; must hold nothing but a work folder's files
  /// Refine every welded triangle to edges of at most this many mm (core/refine.hpp: crack-free, since an edge's
  /// split points depend on that edge only) before partitioning: the tiles hold the refined mesh. nullopt: none.
  std::optional<double> edge_length_mm;
  std::string units = "mm";           ///< length unit of the input: "mm", "in" or "m"
  double weld_tolerance_mm = 0.0;     ///< 0, or snap corners to this lattice step (MeshWelderOptions' rule)
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  std::uint32_t tile_triangles = kDefaultTileTriangles;  ///< target triangles per tile, kMin..kMaxTileTriangles
  bool drop_nonfinite = false;        ///< drop and count triangles with NaN/Inf instead of failing
  /// Called after each pass with its name ("scan", "partition", "distribute", "weld", "encode") and seconds.
  std::function<void(std::string_view pass, double seconds)> on_pass_done;
  /// Progress of the passes: "scan" and "distribute" in "bytes" of the input file read (and handed on), "weld"
  /// and "encode" in "tiles"; "partition" (in memory, short) reports none (progress.hpp).
  ProgressCallback on_progress;
  /// Asked once per batch of triangles read and once per tile: true stops the stage with Cancelled (a killed
  /// ingest starts over, so nothing of it is kept).
  std::function<bool()> is_cancelled;
};

struct IngestReport {
  /// True when the folder already held a finished ingest of the same input and parameters: nothing was done.
  bool already_done = false;
  WorkManifest manifest;
  std::vector<std::pair<std::string, double>> pass_seconds;
};

/// Ingests `options.input` into `options.work_dir`:
///   DIR/manifest.json (written last), DIR/tiles/NNNNNN.tile (tile format v1), DIR/tmp/ (bucket files, removed).
///
/// Welding: each coordinate is snapped to the lattice (weld_tolerance_mm > 0), -0 becomes +0, and corners with
/// bitwise-equal positions are one vertex. Triangles with two corners at one welded position are dropped and
/// counted. A vertex is owned by the tile locate() gives for its position; every other tile that uses it holds a
/// ghost that refers to the owner's local index and carries a bitwise copy of the position.
/// Order inside a tile: owned vertices and triangles (by centroid) along a Morton curve of the root box, ghosts by
/// (owner, owner_local). Deterministic: the tile files do not depend on the thread count or the memory budget.
///
/// Resuming: a folder whose manifest records a finished ingest of an input of the same size and content hash
/// with the same parameters is left as it is (already_done). Another input or other parameters: InvalidArgument
/// saying which differs. A folder without a manifest (a killed run) is cleaned of its tiles and temporaries and
/// ingested anew. A folder holding other files than a work folder's is refused (nothing is deleted).
///
/// Memory: a centroid sample of at most 2^20 points (12 MB); bucket buffers of about budget / 4; per tile in
/// flight about 220 B x tile triangles, with as many tiles in flight as the current TBB arena allows and the
/// budget holds; a cache of neighbours' vertex lists of budget / 8. Refining a single huge triangle holds its
/// refined triangles at once.
/// Threads: the passes over tiles run on the calling thread's TBB arena.
/// Errors: InvalidArgument (options out of range, resume refused), those of the mesh reader (Malformed, Io, ...),
/// Io naming the file (bucket, tile, manifest), TooLarge (a tile above kMaxTileElements, the buffers of too many
/// tiles for the budget, an input triangle refining into more than budget / 4 / 136 B triangles), the refiner's
/// Unsupported (coordinates too large for the edge length in float), each naming the input triangle.
Result<IngestReport> ingest_mesh(const IngestOptions& options);

}  // namespace grain::streaming
