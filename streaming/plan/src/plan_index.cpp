// Phases "index" and "seeds" of the plan stage: each vertex's home (the earliest region in the texturing order
// among its triangles, in whatever tile they are), which tiles hold each vertex as a ghost, and per region the tiles
// where it touches regions textured before it (where its band starts).
#include <algorithm>
#include <limits>
#include <string>

#include "plan_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming::plan_detail {

namespace {

Result<std::span<const std::int32_t>> region_stream(const Tile& tile, const TileStore& store) {
  auto region = tile.triangle_attribute<std::int32_t>(kRegionStream);
  if (!region) {
    return stage_missing_in(ErrorCode::Malformed, store.tile_path(tile.id).string(),
                            "has no region stream (made by the label stage)", kLabelStage);
  }
  return *region;
}

Result<std::uint32_t> rank_of_triangle(const Context& ctx, const Tile& tile, std::span<const std::int32_t> region,
                                       std::uint32_t t) {
  const std::int32_t r = region[t];
  if (r < 0 || static_cast<std::size_t>(r) >= ctx.rank_of_region.size()) {
    return error_in(ErrorCode::Malformed, ctx.store.tile_path(tile.id).string(),
                    "triangle " + std::to_string(t) + " names region " + std::to_string(r) +
                        ", which the region table does not have");
  }
  return ctx.rank_of_region[static_cast<std::size_t>(r)];
}

// One tile's view of its vertices' homes: minima over its own triangles, for owned vertices and for ghosts (kept
// with the ghosts' ids, so the owners can be told without reading the tile again).
struct LocalHomes {
  std::vector<std::uint32_t> owned, ghost;
  std::vector<GhostVertex> ghosts;
};

Status local_homes(const Context& ctx, TileId id, LocalHomes& out) {
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  auto region = region_stream(tile, ctx.store);
  GRAIN_TRY(region);
  out.owned.assign(tile.owned_count(), kNoRank);
  out.ghost.assign(tile.ghost_count(), kNoRank);
  out.ghosts = tile.ghosts;
  for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
    auto rank = rank_of_triangle(ctx, tile, region.value(), t);
    GRAIN_TRY(rank);
    for (const std::uint32_t ref : tile.triangles[t]) {
      std::uint32_t& slot = tile.is_ghost(ref) ? out.ghost[ref - tile.owned_count()] : out.owned[ref];
      slot = std::min(slot, rank.value());
    }
  }
  return {};
}

}  // namespace

Status build_vertex_tables(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<LocalHomes> local(tiles);
  GRAIN_TRY(detail::for_each_tile(
      ctx.arena, tiles, [&](TileId id) { return local_homes(ctx, id, local[id]); }, ctx.options.on_progress, "index"));
  VertexTables& v = ctx.vertices;
  v.home_rank.resize(tiles);
  v.override_height.assign(tiles, {});
  if (ctx.grains.size() > 1) v.override_grain.assign(tiles, {});
  v.holders.assign(tiles, {});
  for (TileId t = 0; t < tiles; ++t) {
    v.home_rank[t] = std::move(local[t].owned);
    // Allocated now, not on a tile's first override: regions that finish at once set overrides concurrently.
    v.override_height[t].assign(v.home_rank[t].size(), std::numeric_limits<float>::quiet_NaN());
    if (ctx.grains.size() > 1) v.override_grain[t].assign(v.home_rank[t].size(), 0);
  }
  // Ghost minima go to their owners, in tile order (min is order-free; the holder lists are sorted after).
  for (TileId t = 0; t < tiles; ++t) {
    for (std::uint32_t g = 0; g < local[t].ghosts.size(); ++g) {
      const GhostVertex& ghost = local[t].ghosts[g];
      if (ghost.owner >= tiles || ghost.owner_local >= v.home_rank[ghost.owner].size()) {
        return error_in(ErrorCode::Malformed, ctx.store.tile_path(t).string(),
                        "ghost " + std::to_string(g) + " names a vertex its owner tile does not have");
      }
      std::uint32_t& home = v.home_rank[ghost.owner][ghost.owner_local];
      home = std::min(home, local[t].ghost[g]);
      v.holders[ghost.owner].emplace_back(ghost.owner_local, t);
    }
    local[t] = {};
  }
  v.held.assign(tiles, {});
  for (TileId t = 0; t < tiles; ++t) {
    std::sort(v.holders[t].begin(), v.holders[t].end());
    v.held[t].assign((v.home_rank[t].size() + 63) / 64, 0);
    for (const auto& [owned_local, holder] : v.holders[t]) v.held[t][owned_local / 64] |= std::uint64_t{1} << (owned_local % 64);
  }
  return {};
}

Status find_seed_tiles(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<std::vector<std::uint32_t>> ranks_in_tile(tiles);
  const auto scan = [&](TileId id) -> Status {
    auto loaded = ctx.store.tile(id);
    GRAIN_TRY(loaded);
    const Tile& tile = *loaded.value();
    auto region = region_stream(tile, ctx.store);
    GRAIN_TRY(region);
    std::vector<std::uint32_t>& out = ranks_in_tile[id];
    for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
      auto rank = rank_of_triangle(ctx, tile, region.value(), t);
      GRAIN_TRY(rank);
      for (const std::uint32_t ref : tile.triangles[t]) {
        if (ctx.vertices.rank_of(tile.global_id(ref)) < rank.value()) {
          out.push_back(rank.value());
          break;
        }
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return {};
  };
  GRAIN_TRY(detail::for_each_tile(ctx.arena, tiles, scan, ctx.options.on_progress, "seeds"));
  ctx.seed_tiles.assign(ctx.order.sequence.size(), {});
  for (TileId t = 0; t < tiles; ++t) {
    for (const std::uint32_t rank : ranks_in_tile[t]) ctx.seed_tiles[rank].push_back(t);
  }
  return {};
}

}  // namespace grain::streaming::plan_detail
