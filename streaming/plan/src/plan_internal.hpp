// Private to the plan stage: the vertex tables, tile views for the band walk, the band, and the phases.
#pragma once

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "grain/core/band_loops.hpp"
#include "grain/core/height_map.hpp"
#include "grain/core/lru_cache.hpp"
#include "grain/core/placement.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming::plan_detail {

/// A vertex's home rank when no triangle uses it.
inline constexpr std::uint32_t kNoRank = std::numeric_limits<std::uint32_t>::max();

/// Per tile, per owned vertex: the rank (position in the texturing order) of the earliest region among the
/// vertex's triangles, whose texture the vertex takes; the height override (NaN: none); and which other tiles use
/// the vertex as a ghost. 8 B a vertex plus 8 B a ghost. Regions planned at once read and write the overrides of
/// disjoint vertices, so the vectors are sized once (phase index) and never resized.
struct VertexTables {
  std::vector<std::vector<std::uint32_t>> home_rank;
  std::vector<std::vector<float>> override_height;
  /// Several grains only: per owned vertex, the grain of the region that set its override.
  std::vector<std::vector<std::uint8_t>> override_grain;
  /// holders[t]: (owned local index, tile holding it as a ghost), sorted.
  std::vector<std::vector<std::pair<std::uint32_t, TileId>>> holders;
  /// held[t]: a bit per owned vertex, set when holders[t] lists it (most vertices are held by no other tile: the
  /// walk then skips the search of the list).
  std::vector<std::vector<std::uint64_t>> held;

  std::uint32_t rank_of(GlobalVertexId g) const { return home_rank[g.tile()][g.local()]; }
  std::optional<float> override_of(GlobalVertexId g) const {
    const float h = override_height[g.tile()][g.local()];
    if (std::isnan(h)) return std::nullopt;
    return h;
  }
  void set_override(GlobalVertexId g, float h, std::uint32_t grain) {
    override_height[g.tile()][g.local()] = h;
    if (!override_grain.empty()) override_grain[g.tile()][g.local()] = static_cast<std::uint8_t>(grain);
  }
  bool is_held(GlobalVertexId g) const { return (held[g.tile()][g.local() / 64] >> (g.local() % 64)) & 1u; }
  /// What the tables take: 8 B and a bit per vertex and 8 B per ghost.
  std::uint64_t bytes() const {
    std::uint64_t bytes = 0;
    for (std::size_t t = 0; t < home_rank.size(); ++t) {
      bytes += home_rank[t].size() * (sizeof(std::uint32_t) + sizeof(float) + (override_grain.empty() ? 0 : 1)) +
               holders[t].size() * sizeof(std::pair<std::uint32_t, TileId>) + held[t].size() * sizeof(std::uint64_t);
    }
    return bytes;
  }
};

/// A decoded tile with what the band walk needs: each local vertex's incident triangles.
struct TileView {
  std::shared_ptr<const Tile> tile;
  std::span<const std::int32_t> region;  ///< per triangle
  std::span<const Vec3f> normal;         ///< geometric (area-weighted) normal per owned vertex
  std::vector<std::uint32_t> incident_offsets;  ///< vertex_count() + 1
  std::vector<std::uint32_t> incident;
  /// Per region the tile holds, ascending: the range [first, last] of its triangles (Morton order keeps it short).
  struct RegionSpan {
    std::int32_t region;
    std::uint32_t first, last;
  };
  std::vector<RegionSpan> region_spans;
  std::uint64_t bytes = 0;

  /// The range of triangle indices [first, end) that holds every triangle of `region` (empty when it has none).
  std::pair<std::uint32_t, std::uint32_t> triangle_range(std::int32_t region) const;
  std::span<const std::uint32_t> triangles_at(std::uint32_t ref) const {
    return {incident.data() + incident_offsets[ref], incident.data() + incident_offsets[ref + 1]};
  }
  /// The local ref of `g` in this tile, if the tile uses it.
  std::optional<std::uint32_t> local_ref(GlobalVertexId g) const;
};

/// Tile views under a byte budget (TileView::bytes), least recently used evicted, never the last one used.
class ViewCache {
 public:
  ViewCache(TileStore& store, std::uint64_t budget_bytes);
  Result<std::shared_ptr<const TileView>> get(TileId id) { return cache_.get(id); }
  /// The views made so far (evicted ones made again count again).
  std::uint64_t loads() const {
    const LruCacheStats stats = cache_.stats();
    return stats.misses - stats.load_errors;
  }

 private:
  LruCache<TileId, TileView> cache_;
};

/// What a region's band walk collected, nodes ordered by position key (so the plan does not depend on tiling).
struct Band {
  std::vector<GlobalVertexId> id;
  std::vector<Vec3f> position;
  std::vector<Vec3f> normal;         ///< geometric, from the owner tile
  std::vector<std::int32_t> ring;    ///< 0: the region's own vertex next to the band; 1..n: band; -1: only a corner
  std::vector<std::array<std::uint32_t, 3>> triangles;  ///< every triangle touching a ring >= 0 vertex
  std::vector<std::uint8_t> triangle_side;  ///< 0 the region, 1 textured, 2 neither
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;  ///< between ring >= 0 vertices, a < b, sorted
  std::uint32_t tiles_touched = 0;
};

/// One grain's texture as the bands phase samples it.
struct GrainView {
  const HeightMap* texture = nullptr;            ///< the tiled texture (sampled with wrap-around)
  const PlacementTexture* placement = nullptr;  ///< its pyramid, built once
  double pixel_size_mm = 0;                      ///< on the part (grain_scale applied)
  double depth_mm = 1;                           ///< 1 with one grain: heights stay in texture units
};

struct Context {
  TileStore& store;
  const PlanOptions& options;
  std::vector<GrainView> grains;  ///< by grain id
  std::vector<PlannedRegion>& regions;  ///< by id
  RegionOrder order;
  std::vector<std::uint32_t> rank_of_region;
  tbb::task_arena& arena;
  VertexTables vertices;
  std::vector<std::vector<TileId>> seed_tiles;  ///< per rank: tiles where the region touches earlier regions
  const GrainView& grain_of(const PlannedRegion& r) const { return grains[r.grain]; }
  /// Height h of grain `from` as the height of grain `to` that makes the same relief, depth × (h − height_base);
  /// exactly h within one grain.
  double convert_height(double h, std::uint32_t from, std::uint32_t to) const {
    if (from == to) return h;
    const double base = options.height_base;
    return (h - base) * grains[from].depth_mm / grains[to].depth_mm + base;
  }
};

/// Phase "index": every vertex's home rank and ghost holders. Phase "seeds": the seed tiles of every region.
Status build_vertex_tables(Context& ctx);
Status find_seed_tiles(Context& ctx);

/// The band of the region at `rank`: the textured vertices within `loops` graph rings of it.
Result<Band> gather_band(Context& ctx, ViewCache& views, std::uint32_t rank);

/// Band::edges from the triangles and the rings.
void derive_band_edges(Band& band);

/// The paper's loops of a band and the patch they were built on (the seam is traced on the same patch).
struct PaperBand {
  BandPatch patch;
  BandLoops loops;
};

/// band Paper: the rings of `band` replaced by the paper's loops (§4.3.1-4.3.2; loop k becomes ring k + 1, the
/// region's own vertices keep ring 0, vertices no loop reaches leave the band) built over the walked triangles,
/// triangles with a left-out corner counting as Other. Returns them for seam Paper, or nullopt with `band`
/// unchanged when the construction broke down (the caller keeps the rings and counts a fallback).
std::optional<PaperBand> apply_paper_loops(Band& band, std::span<const std::uint8_t> excluded, std::int32_t loops);

/// seam Paper: the new side of the seam traced through the paper's loops (§4.3.4), or nullopt when the tracing
/// found no circuit.
std::optional<std::vector<std::uint8_t>> paper_seam_sides(const Band& band, const PaperBand& paper,
                                                          std::span<const double> node_error, std::int32_t m);

struct SeamSums {
  double before_sq = 0, after_sq = 0;
  std::uint64_t before_count = 0, after_count = 0;
  /// Several grains: the squared relief jumps (mm²) across seam edges whose old side is of the region's grain
  /// (within) or of another (across).
  double within_sq_mm = 0, across_sq_mm = 0;
  std::uint64_t within_count = 0, across_count = 0;
};
/// What planning one region changes besides its own record: the overrides of its band's vertices (applied by the
/// caller once the region is done) and its seam sums.
struct RegionOutcome {
  std::vector<std::pair<GlobalVertexId, float>> overrides;
  std::uint32_t grain = 0;  ///< the region's, which set the overrides
  SeamSums sums;
};
/// Places, cuts and blends the region at `rank` over its band (gather_band(); initial regions: placement only, the
/// band unused). Reads the vertex tables, writes only the region's figures into ctx.regions and `out`, so regions
/// whose bands and homes do not meet can be planned at the same time (plan.cpp's BandScheduler).
Status plan_region(const Context& ctx, std::uint32_t rank, Band& band, RegionOutcome& out);

/// The tiled texture's size: the sample's own with texture_tiles, else the largest square of side
/// min(kMaxTiledSidePx, 2 × the sample's longer side), in steps of kTiledGranulePx down to the sample's longer side
/// (rounded up to the step), whose resident bytes and quilting peak fit half the budget.
/// Errors: TooLarge naming `memory_budget_bytes` (even the sample's size does not fit) or `texture_tiles` (a sample
/// larger than 2D quilting takes).
struct TiledSize {
  std::int32_t width = 0, height = 0;
};
Result<TiledSize> choose_tiled_size(const HeightMap& sample, const PlanOptions& options);
/// The tiled texture: the sample made tileable by quilt_image (cut mode, block min(64, shorter side / 2), overlap
/// block / 6, the plan's seed), or the sample itself with texture_tiles. Deterministic at any thread count.
Result<HeightMap> make_tiled_texture(HeightMap sample, const PlanOptions& options, TiledSize size);
/// Grain `grain`'s DIR/tiles/plan_texture*.f32 (plan_texture_path()), atomically.
Status write_plan_texture(const std::filesystem::path& work_dir, const HeightMap& texture, double pixel_size_mm,
                          std::uint64_t hash, std::uint32_t grain);
/// Whether the work folder holds every grain's plan texture of the size `parameters` give (a finished plan can be
/// kept).
bool has_plan_texture(const std::filesystem::path& work_dir, const PlanParameters& parameters);

/// Phase "write": the plan_region and height_override streams into every tile.
Status write_plan_tiles(Context& ctx);

/// DIR/tiles/plan.json, atomically.
Status write_plan_record(const std::filesystem::path& work_dir, const PlanRecord& record);

}  // namespace grain::streaming::plan_detail
