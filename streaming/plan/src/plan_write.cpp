// Phase "write" of the plan stage: each tile gets its vertices' plan regions and height overrides.
#include <cmath>
#include <string>
#include <utility>

#include "plan_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming::plan_detail {

Status write_plan_tiles(Context& ctx) {
  const auto write_tile = [&](TileId id) -> Status {
    if (ctx.options.is_cancelled && ctx.options.is_cancelled()) {
      return Error{ErrorCode::Cancelled, "plan stage cancelled"};
    }
    auto loaded = ctx.store.tile(id);
    GRAIN_TRY(loaded);
    Tile tile = *loaded.value();
    loaded.value().reset();
    const std::vector<std::uint32_t>& ranks = ctx.vertices.home_rank[id];
    std::vector<std::int32_t> region(ranks.size(), -1);
    for (std::size_t i = 0; i < ranks.size(); ++i) {
      if (ranks[i] != kNoRank) region[i] = static_cast<std::int32_t>(ctx.order.sequence[ranks[i]]);
    }
    std::vector<IndexedFloat> overrides, grains;
    const std::vector<float>& heights = ctx.vertices.override_height[id];
    for (std::uint32_t i = 0; i < heights.size(); ++i) {
      if (std::isnan(heights[i])) continue;
      overrides.push_back({i, heights[i]});
      if (!ctx.vertices.override_grain.empty()) grains.push_back({i, float(ctx.vertices.override_grain[id][i])});
    }
    tile.set_vertex_attribute(std::string(kPlanRegionStream), std::move(region));
    tile.set_sparse_vertex_attribute(std::string(kHeightOverrideStream), std::move(overrides));
    if (ctx.grains.size() > 1) tile.set_sparse_vertex_attribute(std::string(kOverrideGrainStream), std::move(grains));
    return ctx.store.write_tile(std::move(tile));
  };
  return detail::for_each_tile(ctx.arena, ctx.store.tile_count(), write_tile, ctx.options.on_progress, "write");
}

}  // namespace grain::streaming::plan_detail
