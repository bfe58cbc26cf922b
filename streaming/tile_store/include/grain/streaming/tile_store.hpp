// TileStore: an ingested work folder opened for the later stages: its manifest, its tiles through a TileCache,
// point location, writing tiles back and recording stages as done.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/tile_cache.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

/// A work folder whose ingest has finished.
///
/// Threads: tile(), locate(), tile_path() and the accessors are thread-safe; write_tile() is thread-safe for
/// different tiles (and with tile()); mark_stage_done() may run with the others but writes the manifest as it stands.
/// Memory: the manifest (about 150 B per tile) and the cache, whose budget bounds the decoded tiles it keeps (see
/// TileCache: plus tiles callers still hold).
class TileStore {
 public:
  /// Reads DIR/manifest.json strictly. Errors: those of read_manifest(); InvalidArgument when the manifest does not
  /// record a finished ingest ("DIR: the ingest stage has not finished", missing_stage "ingest").
  static Result<TileStore> open(const std::filesystem::path& work_dir, std::uint64_t cache_budget_bytes);

  TileStore(TileStore&&) noexcept;
  TileStore& operator=(TileStore&&) noexcept;
  ~TileStore();

  const std::filesystem::path& work_dir() const;
  /// The manifest as read (tile byte counts and stages as updated by write_tile() and mark_stage_done()).
  /// Do not hold the reference across concurrent write_tile() calls.
  const WorkManifest& manifest() const;
  const KdPartition& partition() const { return manifest().partition; }
  std::uint32_t tile_count() const { return partition().leaf_count(); }
  std::filesystem::path tile_path(TileId id) const { return tile_file_path(work_dir(), id); }

  /// The decoded tile `id` (< tile_count()), from the cache or its file. Errors: InvalidArgument (id out of range),
  /// those of read_tile_file() (Io, Malformed naming the file), Malformed when the file's counts or bounds differ
  /// from the manifest's.
  Result<std::shared_ptr<const Tile>> tile(TileId id);
  /// The same, read from its file past the cache, the caller's to change (for a caller that keeps tiles, or parts
  /// of them, in a cache of its own). Thread-safe.
  Result<Tile> read_tile(TileId id) const;

  /// The tile owning a vertex at `p` (the partition's leaf).
  TileId locate(Vec3f p) const { return partition().locate(p); }

  /// Replaces tile `tile.id`'s file atomically (a stage added or changed attribute streams) and the cached copy.
  /// The geometry must be the one ingest wrote: same bounds and owned, ghost and triangle counts (InvalidArgument
  /// otherwise). The manifest's byte count of the tile is updated in memory; mark_stage_done() persists it.
  /// Errors: InvalidArgument, those of write_tile_file() (Io naming the path).
  Status write_tile(const Tile& tile);
  /// The same, the tile moved into the cache rather than copied.
  Status write_tile(Tile&& tile);

  /// Records stage `name` ("normals", ...) as done with its figures and rewrites the manifest atomically.
  /// Errors: InvalidArgument ("ingest" or an empty name), Io naming DIR/manifest.json.
  Status mark_stage_done(const std::string& name, const StageRecord& record);

  TileCacheStats cache_stats() const;

  /// Empties the cache: a stage gives its quarter to a serial phase that holds no tile (tiles callers still hold
  /// stay alive). Thread-safe.
  void drop_cached_tiles();

 private:
  struct State;
  explicit TileStore(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace grain::streaming
