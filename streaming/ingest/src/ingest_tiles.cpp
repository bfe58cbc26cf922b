// Passes 3 and 4 of ingest, tile by tile on TBB: each tile's owned vertex list (its welded vertices in Morton
// order), then its tile file with ghosts resolved against the owners' lists through a small byte-budgeted cache.
#include <boost/sort/spreadsort/integer_sort.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "grain/core/lru_cache.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "ingest_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming::detail {

namespace {

std::uint64_t hash_position(Vec3f p) {
  std::uint64_t h = (std::uint64_t{std::bit_cast<std::uint32_t>(p.x)} << 32) | std::bit_cast<std::uint32_t>(p.y);
  h ^= std::uint64_t{std::bit_cast<std::uint32_t>(p.z)} * 0x9E3779B97F4A7C15ull;
  h ^= h >> 29;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 32;
  return h;
}

// Distinct positions with an open-addressing table (load <= 1/2) from position to index in `positions`.
struct OwnedIndex {
  static constexpr std::uint32_t kEmpty = 0xFFFFFFFFu;
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> slots;

  OwnedIndex() { slots.assign(1024, kEmpty); }
  // `owned` must be distinct (a tile's owned list).
  explicit OwnedIndex(std::vector<Vec3f> owned) : positions(std::move(owned)) {
    std::size_t size = 16;
    while (size < 2 * positions.size()) size *= 2;
    slots.assign(size, kEmpty);
    for (std::uint32_t i = 0; i < positions.size(); ++i) slots[free_slot(positions[i])] = i;
  }

  std::optional<std::uint32_t> find(Vec3f p) const {
    std::size_t s = hash_position(p) & (slots.size() - 1);
    while (slots[s] != kEmpty) {
      if (same_position(positions[slots[s]], p)) return slots[s];
      s = (s + 1) & (slots.size() - 1);
    }
    return std::nullopt;
  }

  // Adds p unless present (dedupes a tile's corners before they are sorted).
  void insert(Vec3f p) {
    std::size_t s = hash_position(p) & (slots.size() - 1);
    while (slots[s] != kEmpty) {
      if (same_position(positions[slots[s]], p)) return;
      s = (s + 1) & (slots.size() - 1);
    }
    slots[s] = static_cast<std::uint32_t>(positions.size());
    positions.push_back(p);
    if (2 * positions.size() > slots.size()) {
      slots.assign(slots.size() * 2, kEmpty);
      for (std::uint32_t i = 0; i < positions.size(); ++i) slots[free_slot(positions[i])] = i;
    }
  }

  std::uint64_t bytes() const { return positions.capacity() * sizeof(Vec3f) + slots.capacity() * 4 + sizeof(*this); }

 private:
  std::size_t free_slot(Vec3f p) const {
    std::size_t s = hash_position(p) & (slots.size() - 1);
    while (slots[s] != kEmpty) s = (s + 1) & (slots.size() - 1);
    return s;
  }
};

// Least-recently-used owned lists under a byte budget, shared by the threads of pass 4 (concurrent misses on one
// tile read its list once).
class OwnedCache {
 public:
  OwnedCache(const std::filesystem::path& work_dir, const std::vector<std::uint32_t>& counts, std::uint64_t budget)
      : cache_(
            budget, [&work_dir, &counts](const TileId& id) { return load(work_dir, counts[id], id); },
            [](const OwnedIndex& index) { return index.bytes(); }) {}

  Result<std::shared_ptr<const OwnedIndex>> get(TileId id) { return cache_.get(id); }

 private:
  static Result<std::shared_ptr<const OwnedIndex>> load(const std::filesystem::path& work_dir, std::uint32_t count,
                                                        TileId id) {
    std::vector<Vec3f> positions(count);
    GRAIN_TRY(read_bucket_file(bucket_path(work_dir, id, "owned"), std::as_writable_bytes(std::span(positions))));
    return std::make_shared<const OwnedIndex>(std::move(positions));
  }

  LruCache<TileId, OwnedIndex> cache_;
};

Result<std::vector<Triangle>> read_bucket_triangles(const std::filesystem::path& work_dir, TileId id,
                                                   std::uint64_t count) {
  if (count > kMaxTileElements) {
    return Error{ErrorCode::TooLarge, "tile " + std::to_string(id) + ": " + std::to_string(count) +
                                          " triangles, more than a tile may hold (" +
                                          std::to_string(kMaxTileElements) + ")"};
  }
  std::vector<Triangle> triangles(static_cast<std::size_t>(count));
  GRAIN_TRY(read_bucket_file(bucket_path(work_dir, id, "tri"), std::as_writable_bytes(std::span(triangles))));
  return triangles;
}

// Pass 3 for one tile: the unique positions located in it among its triangles' corners and its foreign corners.
Result<std::uint32_t> build_owned_list(const IngestOptions& options, const KdPartition& partition,
                                       const BucketCounts& buckets, TileId id) {
  auto triangles = read_bucket_triangles(options.work_dir, id, buckets.triangles[id]);
  GRAIN_TRY(triangles);
  const std::uint64_t foreign_count = buckets.foreign_corners[id];
  if (foreign_count > 3 * std::uint64_t{kMaxTileElements}) {
    return Error{ErrorCode::TooLarge, "tile " + std::to_string(id) + ": too many vertices"};
  }
  std::vector<Vec3f> foreign(static_cast<std::size_t>(foreign_count));
  GRAIN_TRY(read_bucket_file(bucket_path(options.work_dir, id, "corner"), std::as_writable_bytes(std::span(foreign))));
  // Distinct first (a vertex is a corner of about six triangles), then sorted: the sort sees each vertex once.
  OwnedIndex distinct;
  for (const Triangle& t : triangles.value()) {
    for (const Vec3f& p : t.v) {
      if (partition.locate(p, id) == id) distinct.insert(p);
    }
  }
  triangles.value() = {};
  for (const Vec3f& p : foreign) distinct.insert(p);
  foreign = {};
  const Box3f& root = partition.root_box();
  std::vector<PositionKey> keys;
  keys.reserve(distinct.positions.size());
  for (const Vec3f& p : distinct.positions) keys.push_back(position_key(p, root));
  distinct = {};
  std::sort(keys.begin(), keys.end());
  if (keys.size() > kMaxTileElements) {
    return Error{ErrorCode::TooLarge, "tile " + std::to_string(id) + ": " + std::to_string(keys.size()) +
                                          " vertices, more than a tile may hold"};
  }
  std::vector<Vec3f> owned(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    owned[i] = {std::bit_cast<float>(keys[i].x), std::bit_cast<float>(keys[i].y), std::bit_cast<float>(keys[i].z)};
  }
  GRAIN_TRY(write_whole_file(bucket_path(options.work_dir, id, "owned"), std::as_bytes(std::span(owned))));
  return static_cast<std::uint32_t>(owned.size());
}

constexpr std::uint64_t kGhostFlag = std::uint64_t{1} << 63;

Error missing_vertex(TileId id, TileId owner) {
  return Error{ErrorCode::Internal, "tile " + std::to_string(id) + ": a corner is missing from the vertex list of tile " +
                                        std::to_string(owner)};
}

// Pass 4 for one tile: local refs for every corner, ghosts sorted by (owner, local), triangles in Morton order.
Result<TileRecord> build_tile(const IngestOptions& options, const KdPartition& partition, const BucketCounts& buckets,
                              OwnedCache& cache, TileId id) {
  auto own = cache.get(id);
  GRAIN_TRY(own);
  auto triangles = read_bucket_triangles(options.work_dir, id, buckets.triangles[id]);
  GRAIN_TRY(triangles);
  const std::vector<Triangle>& tris = triangles.value();
  // A corner's code: its owned local index, or kGhostFlag | owner << 32 | owner_local.
  std::vector<std::uint64_t> codes(tris.size() * 3);
  std::vector<std::uint64_t> ghost_codes;
  for (std::size_t i = 0; i < tris.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = tris[i].v[c];
      const TileId owner = partition.locate(p, id);
      std::optional<std::uint32_t> local;
      if (owner == id) {
        local = own.value()->find(p);
      } else {
        auto other = cache.get(owner);
        GRAIN_TRY(other);
        local = other.value()->find(p);
      }
      if (!local) return missing_vertex(id, owner);
      codes[3 * i + c] = owner == id ? *local : kGhostFlag | (std::uint64_t{owner} << 32) | *local;
      if (owner != id) ghost_codes.push_back(codes[3 * i + c]);
    }
  }
  std::sort(ghost_codes.begin(), ghost_codes.end());
  ghost_codes.erase(std::unique(ghost_codes.begin(), ghost_codes.end()), ghost_codes.end());

  Tile tile;
  tile.id = id;
  tile.bounds_min = partition.leaf_box(id).min;
  tile.bounds_max = partition.leaf_box(id).max;
  tile.owned_positions = own.value()->positions;
  const auto owned_count = static_cast<std::uint32_t>(tile.owned_positions.size());
  tile.ghosts.reserve(ghost_codes.size());
  tile.ghost_positions.reserve(ghost_codes.size());
  for (const std::uint64_t code : ghost_codes) {
    const auto owner = static_cast<TileId>((code & ~kGhostFlag) >> 32);
    const auto local = static_cast<std::uint32_t>(code);
    auto list = cache.get(owner);
    GRAIN_TRY(list);
    tile.ghosts.push_back({owner, local});
    tile.ghost_positions.push_back(list.value()->positions[local]);
  }
  const auto ref_of = [&](std::uint64_t code) -> std::uint32_t {
    if ((code & kGhostFlag) == 0) return static_cast<std::uint32_t>(code);
    const auto it = std::lower_bound(ghost_codes.begin(), ghost_codes.end(), code);
    return owned_count + static_cast<std::uint32_t>(it - ghost_codes.begin());
  };
  std::vector<std::array<std::uint32_t, 3>> refs(tris.size());
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    refs[i] = {ref_of(codes[3 * i]), ref_of(codes[3 * i + 1]), ref_of(codes[3 * i + 2])};
    order[i] = {morton_code(centroid_of(tris[i]), partition.root_box()), static_cast<std::uint32_t>(i)};
  }
  codes = {};
  // Ties of the Morton code broken by the refs: a total order on the triangles' content, not on bucket order. A
  // radix sort on the code (spreadsort: the comparison only orders equal codes), a few times faster than std::sort.
  boost::sort::spreadsort::integer_sort(
      order.begin(), order.end(), [](const auto& x, unsigned shift) { return x.first >> shift; },
      [&](const auto& a, const auto& b) {
        if (a.first != b.first) return a.first < b.first;
        return refs[a.second] < refs[b.second];
      });
  tile.triangles.reserve(tris.size());
  for (const auto& entry : order) tile.triangles.push_back(refs[entry.second]);

  const std::filesystem::path path = tile_file_path(options.work_dir, id);
  GRAIN_TRY(write_tile_file(path, tile));
  std::error_code ec;
  const std::uint64_t bytes = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path, "cannot stat tile file", ec.value());
  return TileRecord{id, partition.leaf_box(id), tile.triangle_count(), tile.owned_count(), tile.ghost_count(), bytes};
}

// Runs body(id) for every tile on `concurrency` threads; the error of the lowest failing tile id (deterministic).
// Progress: phase `phase` in tiles.
Status for_each_tile(const IngestOptions& options, std::string_view phase, std::uint32_t tiles, int concurrency,
                     const std::function<Status(TileId)>& body) {
  tbb::task_arena arena(concurrency);
  return detail::for_each_tile(
      arena, tiles,
      [&](TileId id) -> Status {
        GRAIN_TRY(unless_cancelled(options));
        return body(id);
      },
      options.on_progress, phase);
}

using detail::seconds_since;

}  // namespace

std::uint64_t tile_work_bytes(std::uint64_t tile_triangles) {
  // Pass 3: 36 B of triangles + a table of the distinct corners and their keys (~40 B per vertex); pass 4: 36 + 24 (codes) + 12 (refs) + 16
  // (order) + 12 (tile triangles) + the tile's vertices and the encoder's scratch and output (~40 B): about 150 B per
  // triangle, with room for a tile 1.5 times the target.
  return 220 * tile_triangles;
}

Result<std::vector<TileRecord>> weld_and_encode_tiles(const IngestOptions& options, const KdPartition& partition,
                                                     const BucketCounts& buckets,
                                                     const std::function<void(std::string_view, double)>& on_pass) {
  const std::uint32_t tiles = partition.leaf_count();
  const std::uint64_t largest = *std::max_element(buckets.triangles.begin(), buckets.triangles.end());
  const std::uint64_t per_tile = std::max<std::uint64_t>(tile_work_bytes(std::min<std::uint64_t>(options.tile_triangles, largest)), 1);
  const auto affordable = static_cast<int>(std::min<std::uint64_t>(options.memory_budget_bytes / 2 / per_tile, 1024));
  const int concurrency = std::clamp(affordable, 1, tbb::this_task_arena::max_concurrency());

  auto start = std::chrono::steady_clock::now();
  std::vector<std::uint32_t> owned_counts(tiles, 0);
  Status status = for_each_tile(options, "weld", tiles, concurrency, [&](TileId id) -> Status {
    auto count = build_owned_list(options, partition, buckets, id);
    GRAIN_TRY(count);
    owned_counts[id] = count.value();
    return {};
  });
  if (!status.ok()) return status.error();
  on_pass("weld", seconds_since(start));

  start = std::chrono::steady_clock::now();
  OwnedCache cache(options.work_dir, owned_counts, options.memory_budget_bytes / 8);
  std::vector<TileRecord> records(tiles);
  status = for_each_tile(options, "encode", tiles, concurrency, [&](TileId id) -> Status {
    auto record = build_tile(options, partition, buckets, cache, id);
    GRAIN_TRY(record);
    records[id] = record.value();
    return {};
  });
  if (!status.ok()) return status.error();
  on_pass("encode", seconds_since(start));
  return records;
}

}  // namespace grain::streaming::detail
