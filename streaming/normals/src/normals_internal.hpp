// Private parts of the normals stage: the temporaries in DIR/tmp/normals (spill records, rings, per-pass values),
// the per-tile phases and the cache of the previous pass's values.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <type_traits>
#include <vector>

#include "grain/core/lru_cache.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming::normals_detail {

/// What the tile holding a triangle tells the owner of one of its ghost corners: the corner, the triangle's area
/// vector, and the triangle's other two corners (their global refs and positions, for the owner's 1-ring).
/// Written and read by the same build in one run (raw bytes, native layout).
struct SpillRecord {
  std::uint32_t owner_local = 0;  ///< the corner, among the receiving tile's owned vertices
  std::uint32_t has_area = 0;     ///< 0: the triangle is degenerate, area is unused
  Vec3d area{};
  GhostVertex other[2];  ///< the other corners' owners and owner-local indices (the receiver itself included)
  Vec3f other_position[2];
};
static_assert(std::is_trivially_copyable_v<SpillRecord> && sizeof(SpillRecord) == 72);

/// Value buffers: the area-weighted normals, and the two buffers the smoothing passes alternate between.
enum class Buffer : int { Area = 0, A = 1, B = 2 };
/// The buffer pass k (1-based) writes: A for odd k, B for even; pass 0 is Area.
Buffer buffer_of_pass(std::uint32_t pass);

std::filesystem::path normals_tmp_dir(const std::filesystem::path& work_dir);
std::filesystem::path spill_path(const std::filesystem::path& work_dir, TileId owner, TileId from);
std::filesystem::path ring_path(const std::filesystem::path& work_dir, TileId tile);
std::filesystem::path values_path(const std::filesystem::path& work_dir, Buffer buffer, TileId tile);
/// Creates DIR/tmp/normals and its sub-folders, removing what a killed run left there. Errors: Io.
Status make_fresh_tmp_dirs(const std::filesystem::path& work_dir);

/// A tile's 1-rings: the value table is the tile's owned vertices, then `foreign` (vertices other tiles own, sorted
/// by (tile, local), each once, only those some ring uses).
struct TileRing {
  NormalRing ring;
  std::vector<GhostVertex> foreign;
};
Status write_ring(const std::filesystem::path& path, const TileRing& ring);
/// Reads a ring file and checks it: owned count as expected, offsets monotone, indices inside the value table.
/// Errors: Io, Malformed naming the file.
Result<TileRing> read_ring(const std::filesystem::path& path, std::uint32_t owned_count);

Status write_values(const std::filesystem::path& path, std::span<const Vec3f> values);
/// Errors: Io, Malformed when the file does not hold exactly `count` values.
Result<std::vector<Vec3f>> read_values(const std::filesystem::path& path, std::uint32_t count);

/// Writes DIR/tiles/normals.json through io::AtomicFile. Errors: Io naming the path.
Status write_normals_record(const std::filesystem::path& work_dir, const NormalsRecord& record);

/// Counts of one tile's phases.
struct TileCounts {
  std::uint64_t degenerate_triangles = 0;
  std::uint64_t isolated_vertices = 0;
  std::uint64_t cancelled_vertices = 0;
};

/// Phase "spill" of one tile: writes DIR/tmp/normals/spill/OWNER.from.TILE for every tile owning a ghost corner
/// of the tile's triangles. Returns those owners (sorted, each once).
Result<std::vector<TileId>> spill_tile(TileStore& store, TileId tile);

/// Phase "area" of one tile: its own triangles plus the spill records from `senders` give every owned vertex its
/// area vectors and 1-ring; writes the area-weighted normals (Buffer::Area) and the ring file. Counts the tile's
/// degenerate triangles and its isolated and cancelled vertices.
Status area_tile(TileStore& store, TileId tile, std::span<const TileId> senders, TileCounts& counts);

/// Scratch bytes of phase "area" per triangle of the tile (the largest phase), for the in-flight bound.
inline constexpr std::uint64_t kAreaScratchBytesPerTriangle = 200;

/// The values of one buffer per tile, under a byte budget (values x 12 B), least recently used evicted first, never
/// the last one read. Thread-safe; concurrent misses on one tile read its file once.
class ValueCache {
 public:
  ValueCache(const TileStore& store, Buffer buffer, std::uint64_t budget_bytes);
  Result<std::shared_ptr<const std::vector<Vec3f>>> get(TileId tile) { return cache_.get(tile); }

 private:
  LruCache<TileId, std::vector<Vec3f>> cache_;
};

/// One smoothing pass of one tile: reads its ring and the previous pass's values of the tile and of the tiles its
/// ring reaches (through `previous`, a cache of the previous buffer), and writes the new values to buffer `next`.
Status smooth_tile(const TileStore& store, TileId tile, ValueCache& previous, Buffer next);

}  // namespace grain::streaming::normals_detail
