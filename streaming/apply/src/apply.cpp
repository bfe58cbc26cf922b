// apply_displacement: options, the plan and its texture, resuming per tile, and the per-tile displacement whose
// ghosts are computed from their owners' data.
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <system_error>

#include "apply_internal.hpp"
#include "seam_edges.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/streaming/elements.hpp"
#include "grain/streaming/mask.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

using Clock = std::chrono::steady_clock;

namespace {

// The whole of `digits` as a decimal uint32 (tile ids and part numbers), or nullopt.
std::optional<std::uint32_t> number(std::string_view digits) {
  std::uint32_t value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) return std::nullopt;
  return value;
}

}  // namespace

Result<TileRange> parse_tile_range(std::string_view text) {
  const std::size_t dash = text.find('-');
  const auto first = number(text.substr(0, dash));
  const auto last = dash == std::string_view::npos ? first : number(text.substr(dash + 1));
  if (!first || !last || *first > *last) {
    std::string message(1, '\'');
    message.append(text).append("' is not a tile range A-B (decimal ids, A <= B) or one tile id");
    return error_in(ErrorCode::InvalidArgument, "`tiles`", message);
  }
  return TileRange{*first, *last};
}

Result<TilePart> parse_tile_part(std::string_view text) {
  const std::size_t slash = text.find('/');
  const auto index = slash == std::string_view::npos ? std::nullopt : number(text.substr(0, slash));
  const auto count = slash == std::string_view::npos ? std::nullopt : number(text.substr(slash + 1));
  if (!index || !count || *index >= *count) {
    std::string message(1, '\'');
    message.append(text).append("' is not a part K/N of the tiles (decimal, K from 0 to N - 1)");
    return error_in(ErrorCode::InvalidArgument, "`tiles`", message);
  }
  return TilePart{*index, *count};
}

std::optional<TileRange> tiles_of_part(TilePart part, std::uint32_t tile_count) {
  const auto bound = [&](std::uint64_t k) {
    return static_cast<TileId>(k * tile_count / part.count);  // 64-bit: K T may pass 2^32
  };
  const TileId first = bound(part.index), end = bound(std::uint64_t{part.index} + 1);
  if (first == end) return std::nullopt;
  return TileRange{first, end - 1};
}

void SeamEdgeCounts::add(const SeamEdgeCounts& other) {
  border_edges += other.border_edges;
  border_exceeding += other.border_exceeding;
  grain_border_edges += other.grain_border_edges;
  grain_border_exceeding += other.grain_border_exceeding;
  all_edges += other.all_edges;
  all_exceeding += other.all_exceeding;
  excluded_crease_edges += other.excluded_crease_edges;
}

SeamExcess seam_excess(const SeamEdgeCounts& counts, JumpQuantileTable quantiles) {
  const auto score = [](std::uint64_t exceeding, std::uint64_t edges) -> std::optional<double> {
    if (edges == 0) return std::nullopt;
    return static_cast<double>(exceeding) / static_cast<double>(edges) / kSeamExcessShare;
  };
  return SeamExcess{.counts = counts,
                    .border = score(counts.border_exceeding, counts.border_edges),
                    .all = score(counts.all_exceeding, counts.all_edges),
                    .interior = score(counts.all_exceeding - counts.border_exceeding,
                                      counts.all_edges - counts.border_edges),
                    .across_grains = score(counts.grain_border_exceeding, counts.grain_border_edges),
                    .within_grain = counts.grain_border_edges == 0
                                        ? std::nullopt
                                        : score(counts.border_exceeding - counts.grain_border_exceeding,
                                                counts.border_edges - counts.grain_border_edges),
                    .quantiles = std::move(quantiles)};
}

void ApplyFigures::add(const ApplyFigures& other) {
  if (other.vertices > 0) {
    offset_min_mm = vertices > 0 ? std::min(offset_min_mm, other.offset_min_mm) : other.offset_min_mm;
    offset_max_mm = vertices > 0 ? std::max(offset_max_mm, other.offset_max_mm) : other.offset_max_mm;
  }
  tiles += other.tiles;
  vertices += other.vertices;
  triangles += other.triangles;
  offset_sum_mm += other.offset_sum_mm;
  reduced_vertices += other.reduced_vertices;
  element_vertices += other.element_vertices;
  element_reduced_vertices += other.element_reduced_vertices;
  area_mm2 += other.area_mm2;
  reduced_area_mm2 += other.reduced_area_mm2;
  seam.add(other.seam);
}

namespace {

/// Per triangle in flight: the decoded tile and its displaced copy (positions, triangles, streams).
constexpr std::uint64_t kBytesPerTriangleInFlight = 160;

struct Context {
  const ApplyOptions& options;
  TileStore& store;
  const PlanRecord& plan;
  std::vector<HeightMap> textures;       // per grain, the plan's tiled texture
  std::vector<DisplacementRule> rules;  // per grain: the options' rule at the grain's depth
  ApplyParameters parameters;
  std::vector<JumpQuantileTable> quantiles;  // per grain, its texture's jump table (the seam measure)
  const apply_detail::CreaseField* creases = nullptr;  // set while tiles are displaced
  const std::vector<ElementHeightImage>* element_shapes = nullptr;  // set when elements are baked
};

Status check_options(const ApplyOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (o.tiles && o.part) return error_in(ErrorCode::InvalidArgument, "`tiles`", "and `part` exclude each other");
  if (o.part && o.part->index >= o.part->count) {
    return error_in(ErrorCode::InvalidArgument, "`part`", "needs an index below its count");
  }
  if (o.memory_budget_bytes < kMinApplyMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`", "must be at least 64M");
  }
  DisplacementRule rule = o.rule;
  rule.eject = {0, 0, 1};  // checked against the plan's later
  return validate(rule);
}

// Grain 0's tiled texture: the one the plan stored in the work folder (checked against its hash), or
// options.texture, which must be that same texture (say, the user's own with texture_tiles).
Result<HeightMap> load_main_texture(const ApplyOptions& o, const PlanRecord& plan) {
  if (o.texture.empty()) return read_plan_texture(o.work_dir, plan);
  auto loaded = io::read_height_map(o.texture);
  GRAIN_TRY(loaded);
  HeightMap& texture = loaded.value().map;
  if (plan_texture_hash(texture) != plan.tiled.hash) {
    return error_in(ErrorCode::Malformed, o.texture.string(),
                    "is not the texture the plan was made on (its size or samples differ); leave `texture` out to "
                    "use the plan's own, or plan again");
  }
  return std::move(texture);
}

// Every grain's tiled texture (grains 1.. always the plan's own), together within half the budget.
Result<std::vector<HeightMap>> load_plan_textures(const ApplyOptions& o, const PlanRecord& plan) {
  std::uint64_t bytes = 0;
  for (std::uint32_t k = 0; k < grain_count(plan.parameters); ++k) {
    const PlanGrain g = plan_grain(plan.parameters, k);
    bytes += std::uint64_t(g.tiled_width) * std::uint64_t(g.tiled_height) * sizeof(float);
  }
  if (bytes > o.memory_budget_bytes / 2) {
    return error_in(ErrorCode::TooLarge, (o.texture.empty() ? plan_texture_path(o.work_dir) : o.texture).string(),
                    "needs more than half of `memory_budget_bytes`; raise `memory_budget_bytes`");
  }
  std::vector<HeightMap> out;
  auto main = load_main_texture(o, plan);
  GRAIN_TRY(main);
  out.push_back(std::move(main).value());
  for (std::uint32_t k = 1; k < grain_count(plan.parameters); ++k) {
    auto texture = read_plan_texture(o.work_dir, plan, k);
    GRAIN_TRY(texture);
    out.push_back(std::move(texture).value());
  }
  return out;
}

// Per grain, the rule at its depth. A plan of several grains blended their relief at the depths and base it was
// given, so apply must use the same.
Result<std::vector<DisplacementRule>> grain_rules(const ApplyOptions& o, const PlanRecord& plan, Vec3d eject) {
  DisplacementRule rule = o.rule;
  rule.eject = eject;
  const PlanParameters& p = plan.parameters;
  if (p.grains.empty()) return std::vector<DisplacementRule>{rule};
  char made[64];
  if (rule.depth_mm != p.depth_mm) {
    std::snprintf(made, sizeof made, "%.9g", p.depth_mm);
    return error_in(ErrorCode::InvalidArgument, "`depth_mm`",
                    std::string("must be the ") + made + " mm the plan of several grains was made with");
  }
  if (surface_height(rule.base, rule.invert) != p.height_base) {
    std::snprintf(made, sizeof made, "%.9g", p.height_base);
    return error_in(ErrorCode::InvalidArgument, "`base`",
                    std::string("and `invert` must keep the height ") + made +
                        " on the surface, as the plan of several grains was made with");
  }
  std::vector<DisplacementRule> rules{rule};
  for (const PlanGrain& g : p.grains) {
    rules.push_back(rule);
    rules.back().depth_mm = g.depth_mm;
  }
  return rules;
}

// The streams displacement reads from a tile, checked (a tile of the plan always has them).
struct VertexInputs {
  std::span<const Vec3f> normals;
  std::span<const std::int32_t> regions;
  std::span<const IndexedFloat> overrides;
  std::span<const IndexedFloat> override_grains;  // several grains only
  std::vector<IndexedFloat> weights;  // the mask's, below 1 (masked only)
};

Result<VertexInputs> vertex_inputs(const TileStore& store, const Tile& tile, bool masked, bool grains) {
  const auto normals = tile.vertex_attribute<Vec3f>(kSmoothedNormalStream);
  const auto regions = tile.vertex_attribute<std::int32_t>(kPlanRegionStream);
  const auto overrides = tile.sparse_vertex_attribute(kHeightOverrideStream);
  if (!normals || !regions || !overrides) {
    return error_in(ErrorCode::Malformed, store.tile_path(tile.id).string(),
                    "lacks the smoothed_normal, plan_region or height_override stream of a planned tile");
  }
  VertexInputs in{*normals, *regions, *overrides, {}, {}};
  if (grains) {
    const auto override_grains = tile.sparse_vertex_attribute(kOverrideGrainStream);
    if (!override_grains || override_grains->size() != overrides->size()) {
      return error_in(ErrorCode::Malformed, store.tile_path(tile.id).string(),
                      "lacks the override_grain stream of a plan of several grains, or it differs from its overrides");
    }
    in.override_grains = *override_grains;
  }
  if (masked) {
    auto weights = read_tile_mask(store.work_dir(), tile.id);
    GRAIN_TRY(weights);
    if (!weights.value().empty() && weights.value().back().index >= tile.owned_count()) {
      return error_in(ErrorCode::Malformed, mask_tile_path(store.work_dir(), tile.id).string(),
                      "weighs a vertex past the tile's owned vertices");
    }
    in.weights = std::move(weights).value();
  }
  return in;
}

std::optional<float> override_at(std::span<const IndexedFloat> overrides, std::uint32_t index) {
  const auto it = std::lower_bound(overrides.begin(), overrides.end(), index,
                                   [](const IndexedFloat& e, std::uint32_t i) { return e.index < i; });
  if (it == overrides.end() || it->index != index) return std::nullopt;
  return it->value;
}

// A local vertex as the seam measure sees it: its plan height (texture units) and where it comes from.
struct VertexHeight {
  double height = 0;
  std::int32_t region = -1;  // -1: a vertex of no triangle (no height)
  bool has_override = false;
  bool on_element = false;
  std::uint32_t grain = 0;        // its region's
  std::uint32_t blend_grain = 0;  // the grain of the seam that set its override (its own grain without one)
};

// Owned vertex `local` of `tile`, displaced: the one formula every copy of the vertex goes through.
// `elements`: those of the tile being displaced (complete for every point in its box, so a ghost finds the same ones
// as in its owner's tile), or nullptr.
Result<DisplacedVertex> displace_owned(const Context& ctx, const Tile& tile, const VertexInputs& in,
                                       std::uint32_t local, const ElementLookup* elements, VertexHeight& height) {
  const Vec3f p = tile.owned_positions[local];
  const std::int32_t region = in.regions[local];
  const std::optional<float> override_value = override_at(in.overrides, local);
  height = VertexHeight{0.0, region, override_value.has_value()};
  if (region < 0) return DisplacedVertex{p, 0.0f, false};  // a vertex of no triangle
  if (static_cast<std::size_t>(region) >= ctx.plan.regions.size()) {
    return error_in(ErrorCode::Malformed, ctx.store.tile_path(tile.id).string(),
                    "vertex " + std::to_string(local) + " has plan region " + std::to_string(region) +
                        ", beyond the plan's " + std::to_string(ctx.plan.regions.size()));
  }
  const double h = plan_height(ctx.plan, ctx.textures, static_cast<std::uint32_t>(region), override_value, p);
  height.height = h;
  height.grain = ctx.plan.regions[static_cast<std::size_t>(region)].grain;
  height.blend_grain = height.grain;
  if (override_value && !in.override_grains.empty()) {
    const float grain = override_at(in.override_grains, local).value_or(0.0f);
    if (!(grain >= 0 && grain < static_cast<float>(ctx.rules.size()))) {
      return error_in(ErrorCode::Malformed, ctx.store.tile_path(tile.id).string(),
                      "vertex " + std::to_string(local) + "'s override names no grain of the plan");
    }
    height.blend_grain = static_cast<std::uint32_t>(grain);
  }
  const double element_mm = elements != nullptr ? elements->height_at(p, in.normals[local]) : 0.0;
  height.on_element = element_mm > 0;
  const double weight = override_at(in.weights, local).value_or(1.0f);
  return displace_vertex_with_element(ctx.rules[height.grain], p, in.normals[local], h, element_mm, ctx.options.element_blend, weight);
}

struct DisplacedTile {
  Tile tile;
  ApplyFigures figures;
};

// Every local vertex of `tile` displaced (owned from the tile, ghosts from their owners) with its plan height.
// The elements whose boxes meet tile `id`'s, checked against the plan and the shapes.
Result<std::optional<ElementLookup>> tile_elements(const Context& ctx, TileId id) {
  if (ctx.element_shapes == nullptr) return std::optional<ElementLookup>();
  auto list = read_tile_elements(ctx.store.work_dir(), id);
  GRAIN_TRY(list);
  for (const ElementInstance& e : list.value()) {
    if (e.chart >= ctx.plan.regions.size() || e.shape >= ctx.element_shapes->size()) {
      return error_in(ErrorCode::Malformed, ctx.store.work_dir().string(),
                      "the elements of tile " + std::to_string(id) + " name chart " + std::to_string(e.chart) +
                          " or shape " + std::to_string(e.shape) + ", beyond the plan's regions or the shapes");
    }
  }
  return std::optional<ElementLookup>(std::in_place, ctx.plan.regions, *ctx.element_shapes, std::move(list).value());
}

Status displace_vertices(const Context& ctx, const Tile& tile, std::vector<DisplacedVertex>& out,
                         std::vector<VertexHeight>& heights) {
  auto own = vertex_inputs(ctx.store, tile, ctx.options.masked, ctx.rules.size() > 1);
  GRAIN_TRY(own);
  auto found = tile_elements(ctx, tile.id);
  GRAIN_TRY(found);
  const ElementLookup* elements = found.value() ? &*found.value() : nullptr;
  out.resize(tile.vertex_count());
  heights.resize(tile.vertex_count());
  for (std::uint32_t v = 0; v < tile.owned_count(); ++v) {
    auto d = displace_owned(ctx, tile, own.value(), v, elements, heights[v]);
    GRAIN_TRY(d);
    out[v] = d.value();
  }
  // Ghosts grouped by owner, so each owner tile is fetched once.
  std::vector<std::uint32_t> order(tile.ghost_count());
  for (std::uint32_t g = 0; g < order.size(); ++g) order[g] = g;
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return tile.ghosts[a] < tile.ghosts[b]; });
  std::shared_ptr<const Tile> owner;
  VertexInputs owner_in;
  for (const std::uint32_t g : order) {
    const GhostVertex ghost = tile.ghosts[g];
    if (owner == nullptr || owner->id != ghost.owner) {
      auto loaded = ctx.store.tile(ghost.owner);
      GRAIN_TRY(loaded);
      owner = std::move(loaded).value();
      auto in = vertex_inputs(ctx.store, *owner, ctx.options.masked, ctx.rules.size() > 1);
      GRAIN_TRY(in);
      owner_in = std::move(in).value();
    }
    if (ghost.owner_local >= owner->owned_count()) {
      return error_in(
          ErrorCode::Malformed, ctx.store.tile_path(tile.id).string(),
          "ghost " + std::to_string(g) + " refers past the owned vertices of tile " + std::to_string(ghost.owner));
    }
    auto d = displace_owned(ctx, *owner, owner_in, ghost.owner_local, elements, heights[tile.owned_count() + g]);
    GRAIN_TRY(d);
    out[tile.owned_count() + g] = d.value();
  }
  return {};
}

ApplyFigures owned_figures(const Tile& tile, const std::vector<DisplacedVertex>& displaced,
                           const std::vector<VertexHeight>& heights) {
  ApplyFigures f;
  f.tiles = 1;
  f.vertices = tile.owned_count();
  f.triangles = tile.triangle_count();
  f.offset_min_mm = std::numeric_limits<double>::infinity();
  f.offset_max_mm = -std::numeric_limits<double>::infinity();
  for (std::uint32_t v = 0; v < tile.owned_count(); ++v) {
    const double offset = displaced[v].offset_mm;
    f.offset_min_mm = std::min(f.offset_min_mm, offset);
    f.offset_max_mm = std::max(f.offset_max_mm, offset);
    f.offset_sum_mm += offset;
    f.reduced_vertices += displaced[v].reduced ? 1 : 0;
    f.element_vertices += heights[v].on_element ? 1 : 0;
    f.element_reduced_vertices += displaced[v].element_reduced ? 1 : 0;
  }
  if (f.vertices == 0) f.offset_min_mm = f.offset_max_mm = 0;
  return f;
}

// The edge p → q in the texture, pixels: projected on the (u, v) plane of `region` (the lower of its ends' regions,
// so either tile counting it finds the same), which is where its two heights are sampled a distance apart.
std::array<double, 2> texture_displacement_px(const PlanRecord& plan, std::int32_t region, Vec3f p, Vec3f q,
                                              std::optional<std::uint32_t> grain = std::nullopt) {
  const PlannedRegion& r = plan.regions[static_cast<std::size_t>(region)];
  const Vec3d d = vec_cast<double>(q) - vec_cast<double>(p);
  const double inv = 1.0 / grain_pixel_size_mm(plan.parameters, grain.value_or(r.grain));
  return {dot(d, r.u) * inv, dot(d, r.v) * inv};
}

// Whether an edge's ends take part in more than one grain: their regions' grains, or the seams that set their
// overrides (a cross-fade between grains reaches into a grain's own regions).
bool between_grains(const VertexHeight& p, const VertexHeight& q) {
  return p.grain != q.grain || p.blend_grain != p.grain || q.blend_grain != q.grain;
}

// Whether the edge p → q jumps more than its texture does: |h(p) − h(q)| > Q(d) in the grain of the lower region.
// Between grains, the jump in relief (mm) against the largest of the grains' own quantiles in relief, each at the
// edge's displacement on an end's region at that grain's pitch: a jump none of the textures makes by itself.
bool exceeds_texture(const Context& ctx, const VertexHeight& p, const VertexHeight& q, Vec3f pp, Vec3f pq) {
  if (!between_grains(p, q)) {
    const auto [dx, dy] = texture_displacement_px(ctx.plan, std::min(p.region, q.region), pp, pq);
    return std::abs(p.height - q.height) > ctx.quantiles[p.grain].at(dx, dy);
  }
  const double base = ctx.plan.parameters.height_base;
  double allowed = 0;
  for (const VertexHeight* end : {&p, &q}) {
    for (const std::uint32_t g : {end->grain, end->blend_grain}) {
      const auto [dx, dy] = texture_displacement_px(ctx.plan, end->region, pp, pq, g);
      allowed = std::max(allowed, ctx.rules[g].depth_mm * ctx.quantiles[g].at(dx, dy));
    }
  }
  const double jump = ctx.rules[p.grain].depth_mm * (p.height - base) - ctx.rules[q.grain].depth_mm * (q.height - base);
  return std::abs(jump) > allowed;
}

// The seam_excess counts of the edges this tile counts (SeamExcess in apply.hpp).
SeamEdgeCounts count_seam_edges(const Context& ctx, const Tile& tile, const std::vector<VertexHeight>& heights) {
  SeamEdgeCounts c;
  const std::vector<std::uint8_t> near = ctx.creases->near_flags(tile);
  for (const apply_detail::TileEdge& e : apply_detail::tile_edges(tile)) {
    if (!ctx.creases->counts(tile.id, e, tile.global_id(e.lo), tile.global_id(e.hi))) continue;
    const VertexHeight& p = heights[e.lo];
    const VertexHeight& q = heights[e.hi];
    if (p.region < 0 || q.region < 0) continue;  // not from a plan (a corrupt stream would be refused before)
    if (near[e.lo] != 0 || near[e.hi] != 0) {
      ++c.excluded_crease_edges;
      continue;
    }
    const bool exceeds = exceeds_texture(ctx, p, q, tile.position(e.lo), tile.position(e.hi));
    const bool border = p.region != q.region || p.has_override || q.has_override;
    ++c.all_edges;
    c.all_exceeding += exceeds ? 1 : 0;
    if (border) {
      ++c.border_edges;
      c.border_exceeding += exceeds ? 1 : 0;
    }
    if (between_grains(p, q)) {
      ++c.grain_border_edges;
      c.grain_border_exceeding += exceeds ? 1 : 0;
    }
  }
  return c;
}

Result<DisplacedTile> displace_tile(const Context& ctx, const Tile& tile) {
  std::vector<DisplacedVertex> displaced;
  std::vector<VertexHeight> heights;
  GRAIN_TRY(displace_vertices(ctx, tile, displaced, heights));
  DisplacedTile out;
  out.figures = owned_figures(tile, displaced, heights);
  out.figures.seam = count_seam_edges(ctx, tile, heights);
  Tile& t = out.tile;
  t.id = tile.id;
  t.ghosts = tile.ghosts;
  t.triangles = tile.triangles;
  t.owned_positions.resize(tile.owned_count());
  t.ghost_positions.resize(tile.ghost_count());
  std::vector<float> offsets(tile.owned_count());
  for (std::uint32_t v = 0; v < tile.vertex_count(); ++v) {
    (v < tile.owned_count() ? t.owned_positions[v] : t.ghost_positions[v - tile.owned_count()]) = displaced[v].position;
  }
  for (std::uint32_t v = 0; v < tile.owned_count(); ++v) offsets[v] = displaced[v].offset_mm;
  // The tile's box grows by the offsets (its owned vertices moved out of the partition's box).
  t.bounds_min = tile.bounds_min;
  t.bounds_max = tile.bounds_max;
  for (const Vec3f& p : t.owned_positions) {
    t.bounds_min = component_min(t.bounds_min, p);
    t.bounds_max = component_max(t.bounds_max, p);
  }
  std::vector<std::int32_t> seam_band(tile.triangle_count(), 0);
  for (std::size_t i = 0; i < tile.triangles.size(); ++i) {
    const auto& refs = tile.triangles[i];
    const Triangle original{{tile.position(refs[0]), tile.position(refs[1]), tile.position(refs[2])}};
    const double area = triangle_area(original);
    out.figures.area_mm2 += area;
    if (displaced[refs[0]].reduced || displaced[refs[1]].reduced || displaced[refs[2]].reduced) {
      out.figures.reduced_area_mm2 += area;
    }
    seam_band[i] = heights[refs[0]].has_override || heights[refs[1]].has_override || heights[refs[2]].has_override;
  }
  t.set_vertex_attribute(std::string(kDisplacementStream), std::move(offsets));
  t.set_triangle_attribute(std::string(kSeamBandStream), std::move(seam_band));
  if (const auto regions = tile.triangle_attribute<std::int32_t>(kRegionStream)) {
    t.set_triangle_attribute(std::string(kRegionStream), std::vector<std::int32_t>(regions->begin(), regions->end()));
  } else {
    return error_in(ErrorCode::Malformed, ctx.store.tile_path(tile.id).string(), "lacks the label's region stream");
  }
  return out;
}

// The record of tile `id` when it was applied with `parameters` and its tile file is there.
std::optional<ApplyFigures> done_figures(const std::filesystem::path& work_dir, TileId id,
                                         const ApplyParameters& parameters) {
  auto record = read_applied_record(work_dir, id);
  if (!record.ok() || !(record.value().parameters == parameters)) return std::nullopt;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(applied_tile_path(work_dir, id), ec)) return std::nullopt;
  return record.value().figures;
}

Status apply_tile(const Context& ctx, TileId id, ApplyFigures& figures) {
  if (ctx.options.is_cancelled && ctx.options.is_cancelled())
    return Error{ErrorCode::Cancelled, "apply stage cancelled"};
  const std::filesystem::path& dir = ctx.store.work_dir();
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  auto displaced = displace_tile(ctx, *loaded.value());
  GRAIN_TRY(displaced);
  loaded.value().reset();
  // Record removed first and written last: a record always describes a complete tile file.
  std::error_code ec;
  std::filesystem::remove(apply_detail::applied_record_path(dir, id), ec);
  GRAIN_TRY(write_tile_file(applied_tile_path(dir, id), displaced.value().tile));
  figures = displaced.value().figures;
  return apply_detail::write_applied_record(dir, {.tile = id, .parameters = ctx.parameters, .figures = figures});
}

// The hash of the folder's elements record, checked to be of this plan; 0 without elements.
Result<std::uint64_t> elements_hash(const ApplyOptions& o, const TileStore& store, std::uint64_t plan_hash) {
  if (!o.elements) return std::uint64_t{0};
  if (!store.manifest().is_stage_done(std::string(kElementsStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, o.work_dir.string(),
                            "the elements stage has not finished (run grain elements, or apply without elements)",
                            kElementsStage);
  }
  auto record = read_elements_record(o.work_dir);
  GRAIN_TRY(record);
  if (record.value().parameters.plan_hash != plan_hash) {
    return error_in(ErrorCode::InvalidArgument, o.work_dir.string(),
                    "the elements were quilted on another plan; run grain elements again");
  }
  return hash_file_contents(elements_record_path(o.work_dir));
}

// The hash of the folder's mask record; 0 without a mask.
Result<std::uint64_t> mask_hash(const ApplyOptions& o, const TileStore& store) {
  if (!o.masked) return std::uint64_t{0};
  if (!store.manifest().is_stage_done(std::string(kMaskStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, o.work_dir.string(),
                            "the mask stage has not finished (run grain mask, or apply without a mask)", kMaskStage);
  }
  return hash_file_contents(mask_record_path(o.work_dir));
}

Result<ApplyParameters> apply_parameters(const ApplyOptions& o, const TileStore& store, const PlanRecord& plan) {
  auto plan_hash = hash_file_contents(plan_path(store.work_dir()));
  GRAIN_TRY(plan_hash);
  auto elements = elements_hash(o, store, plan_hash.value());
  GRAIN_TRY(elements);
  auto mask = mask_hash(o, store);
  GRAIN_TRY(mask);
  return ApplyParameters{.depth_mm = o.rule.depth_mm,
                         .base = o.rule.base,
                         .invert = o.rule.invert,
                         .draft_deg_per_mm = o.rule.draft_deg_per_mm,
                         .eject = normalized(plan.label.eject),
                         .plan_hash = plan_hash.value(),
                         .elements_hash = elements.value(),
                         .element_blend = o.element_blend,
                         .mask_hash = mask.value()};
}

// True when every tile of the folder has a record with `parameters`.
bool all_tiles_applied(const TileStore& store, const ApplyParameters& parameters) {
  for (TileId id = 0; id < store.tile_count(); ++id) {
    if (!done_figures(store.work_dir(), id, parameters)) return false;
  }
  return true;
}

// The tiles of the call; nullopt: an empty part.
Result<std::optional<TileRange>> chosen_range(const ApplyOptions& o, const TileStore& store) {
  const TileRange all{0, store.tile_count() - 1};
  if (o.part) return tiles_of_part(*o.part, store.tile_count());
  if (!o.tiles) return std::optional(all);
  if (o.tiles->last > all.last) {
    return error_in(ErrorCode::InvalidArgument, "`tiles`",
                    std::to_string(o.tiles->first) + "-" + std::to_string(o.tiles->last) + " goes beyond the " +
                        std::to_string(store.tile_count()) + " tiles (ids 0-" + std::to_string(all.last) + ")");
  }
  return o.tiles;
}

Status run_tiles(Context& ctx, TileRange range, ApplyReport& report) {
  const std::uint32_t count = range.last - range.first + 1;
  std::vector<ApplyFigures> figures(count);
  std::vector<std::uint8_t> todo(count, 1);
  for (std::uint32_t i = 0; i < count; ++i) {
    if (auto done = done_figures(ctx.store.work_dir(), range.first + i, ctx.parameters)) {
      figures[i] = *done;
      todo[i] = 0;
      ++report.tiles_already_done;
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(applied_dir(ctx.store.work_dir()), ec);
  if (ec) return io_error(applied_dir(ctx.store.work_dir()), "cannot create the folder", ec.value());
  tbb::task_arena arena(
      detail::tiles_in_flight(ctx.store, ctx.options.memory_budget_bytes / 4, kBytesPerTriangleInFlight));
  apply_detail::CreaseField creases;
  if (std::find(todo.begin(), todo.end(), 1) != todo.end()) {
    const auto crease_start = Clock::now();
    auto found = apply_detail::kept_crease_field(
        ctx.store, arena, {.on_progress = ctx.options.on_progress, .is_cancelled = ctx.options.is_cancelled});
    GRAIN_TRY(found);
    creases = std::move(found).value();
    report.seam_excess.crease_edges = creases.crease_edges;
    if (ctx.options.on_phase_done) ctx.options.on_phase_done("creases", detail::seconds_since(crease_start));
  }
  ctx.creases = &creases;
  const auto start = Clock::now();
  GRAIN_TRY(detail::for_each_tile(
      arena, count,
      [&](TileId i) -> Status { return todo[i] ? apply_tile(ctx, range.first + i, figures[i]) : Status{}; },
      ctx.options.on_progress, "displace"));
  if (ctx.options.on_phase_done) ctx.options.on_phase_done("displace", detail::seconds_since(start));
  ctx.creases = nullptr;
  for (std::uint32_t i = 0; i < count; ++i) {
    report.tiles_applied += todo[i];
    report.figures.add(figures[i]);
  }
  const std::uint64_t crease_edges = report.seam_excess.crease_edges;
  report.seam_excess = seam_excess(report.figures.seam, ctx.quantiles.front());
  report.seam_excess.crease_edges = crease_edges;
  return {};
}

}  // namespace

Result<ApplyReport> apply_displacement(const ApplyOptions& options) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(options));
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 4);
  GRAIN_TRY(store);
  if (!store.value().manifest().is_stage_done(std::string(kPlanStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, options.work_dir.string(),
                            "the plan stage has not finished", kPlanStage);
  }
  auto plan = read_plan(options.work_dir);
  GRAIN_TRY(plan);
  auto textures = load_plan_textures(options, plan.value());
  GRAIN_TRY(textures);
  auto parameters = apply_parameters(options, store.value(), plan.value());
  GRAIN_TRY(parameters);
  auto range = chosen_range(options, store.value());
  GRAIN_TRY(range);
  auto rules = grain_rules(options, plan.value(), parameters.value().eject);
  GRAIN_TRY(rules);
  std::vector<JumpQuantileTable> quantiles;
  for (std::uint32_t k = 0; k < textures.value().size(); ++k) {
    auto table = jump_quantile_table(textures.value()[k], {});
    if (!table.ok()) {
      return error_in(ErrorCode::InvalidArgument,
                      k == 0 && !options.texture.empty() ? options.texture.string()
                                                         : plan_grain(plan.value().parameters, k).texture_path,
                      "cannot give the seam measure its jump table: " + table.error().message);
    }
    quantiles.push_back(std::move(table).value());
  }
  Context ctx{options, store.value(), plan.value(), std::move(textures).value(), std::move(rules).value(),
              parameters.value(), std::move(quantiles)};
  std::vector<ElementHeightImage> shapes;
  if (options.elements) {
    auto read = read_element_shapes(options.work_dir);
    GRAIN_TRY(read);
    shapes = std::move(read).value();
    ctx.element_shapes = &shapes;
  }
  ApplyReport report;
  report.parameters = parameters.value();
  if (range.value()) GRAIN_TRY(run_tiles(ctx, *range.value(), report));
  report.seconds = detail::seconds_since(start);
  report.peak_rss_bytes = detail::peak_rss_bytes();
  if (all_tiles_applied(store.value(), parameters.value())) {
    GRAIN_TRY(store.value().mark_stage_done(
        std::string(kApplyStage), {.done = true, .seconds = report.seconds, .peak_rss_bytes = report.peak_rss_bytes}));
  }
  return report;
}

}  // namespace grain::streaming
