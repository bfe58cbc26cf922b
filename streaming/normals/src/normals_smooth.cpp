// The smoothing passes of the normals stage: a cache of the previous pass's values per tile, and one tile's pass
// (gather its ring's previous values, smooth, write the next buffer).
#include <memory>
#include <string>
#include <utility>

#include "normals_internal.hpp"

namespace grain::streaming::normals_detail {

namespace {

Result<std::shared_ptr<const std::vector<Vec3f>>> load_values(const TileStore& store, Buffer buffer, TileId tile) {
  auto values = read_values(values_path(store.work_dir(), buffer, tile), store.manifest().tiles[tile].owned_vertices);
  GRAIN_TRY(values);
  return std::make_shared<const std::vector<Vec3f>>(std::move(values).value());
}

}  // namespace

ValueCache::ValueCache(const TileStore& store, Buffer buffer, std::uint64_t budget_bytes)
    : cache_(
          budget_bytes, [&store, buffer](const TileId& tile) { return load_values(store, buffer, tile); },
          [](const std::vector<Vec3f>& values) { return std::uint64_t{values.size() * sizeof(Vec3f)}; }) {}

Status smooth_tile(const TileStore& store, TileId id, ValueCache& previous, Buffer next) {
  const std::uint32_t owned = store.manifest().tiles[id].owned_vertices;
  auto ring = read_ring(ring_path(store.work_dir(), id), owned);
  GRAIN_TRY(ring);
  const TileRing& r = ring.value();
  std::vector<Vec3f> table(owned + r.foreign.size());

  auto own = previous.get(id);
  GRAIN_TRY(own);
  std::copy(own.value()->begin(), own.value()->end(), table.begin());
  // r.foreign is sorted by tile: one cache lookup per neighbouring tile.
  std::shared_ptr<const std::vector<Vec3f>> values;
  for (std::size_t i = 0; i < r.foreign.size(); ++i) {
    const GhostVertex g = r.foreign[i];
    if (g.owner >= store.tile_count()) {
      return error_in(ErrorCode::Malformed, ring_path(store.work_dir(), id).string(),
                      "names tile " + std::to_string(g.owner) + " (changed by another process?)");
    }
    if (i == 0 || g.owner != r.foreign[i - 1].owner) {
      auto loaded = previous.get(g.owner);
      GRAIN_TRY(loaded);
      values = std::move(loaded).value();
    }
    if (g.owner_local >= values->size()) {
      return error_in(ErrorCode::Malformed, ring_path(store.work_dir(), id).string(),
                      "names vertex " + std::to_string(g.owner_local) + " of tile " + std::to_string(g.owner) +
                          ", which owns " + std::to_string(values->size()) + " (changed by another process?)");
    }
    table[owned + i] = (*values)[g.owner_local];
  }
  std::vector<Vec3f> out(owned);
  smooth_ring(r.ring, table, out);
  return write_values(values_path(store.work_dir(), next, id), out);
}

}  // namespace grain::streaming::normals_detail
