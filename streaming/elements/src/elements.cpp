// quilt_die_elements: the swatch read and checked, the charts' boxes from one pass over the tiles, each chart's raster
// from the tiles over its box and its quilting, then the shapes and each tile's instances written.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

#include "element_internal.hpp"
#include "grain/core/quilting.hpp"
#include "grain/io/swatch_io.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/stage_support.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kMinEdgesPerElement = 2;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Box3 {
  Vec3d lo{kInf, kInf, kInf}, hi{-kInf, -kInf, -kInf};
  void add(Vec3d p) { lo = component_min(lo, p), hi = component_max(hi, p); }
  void add(const Box3& b) { lo = component_min(lo, b.lo), hi = component_max(hi, b.hi); }
  bool empty() const { return !(lo.x <= hi.x); }
  bool meets(const Box3& b) const {
    return lo.x <= b.hi.x && b.lo.x <= hi.x && lo.y <= b.hi.y && b.lo.y <= hi.y && lo.z <= b.hi.z && b.lo.z <= hi.z;
  }
  Box3 grown(double by) const { return {lo - Vec3d{by, by, by}, hi + Vec3d{by, by, by}}; }
};

// A chart's extent: its projection box in its (u, v) plane and its box in space.
struct ChartBox {
  Vec2d lo{kInf, kInf}, hi{-kInf, -kInf};
  Box3 space;
  void add(const ChartBox& o) {
    lo = {std::min(lo.x, o.lo.x), std::min(lo.y, o.lo.y)};
    hi = {std::max(hi.x, o.hi.x), std::max(hi.y, o.hi.y)};
    space.add(o.space);
  }
};

struct TileSummary {
  Box3 box;                              // of every position the tile holds (its ghosts too)
  std::map<std::uint32_t, ChartBox> charts;  // the charts of its triangles
};

struct Frame {
  Vec3d u, v, n;
};

Vec3d in_frame(const Frame& f, Vec3d p) { return {dot(p, f.u), dot(p, f.v), dot(p, f.n)}; }
Vec3d from_frame(const Frame& f, Vec3d q) { return f.u * q.x + f.v * q.y + f.n * q.z; }

// An element placed on the die.
struct Placed {
  std::uint32_t chart = 0, shape = 0;
  Vec2d t;  // shape coordinates + t = chart coordinates
  double base_depth = 0;
  float depth_lo = 0, depth_hi = 0;
  Box3 box;
};

Status check_options(const ElementsOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (o.swatch.empty()) return error_in(ErrorCode::InvalidArgument, "`swatch`", "is required");
  if (!(o.patch_area_mm2 >= 0) || !std::isfinite(o.patch_area_mm2)) {
    return error_in(ErrorCode::InvalidArgument, "`patch_area_mm2`", "must be 0 (from the swatch) or positive");
  }
  if (!(o.max_area_distortion > 0) || !std::isfinite(o.max_area_distortion)) {
    return error_in(ErrorCode::InvalidArgument, "`max_area_distortion`", "must be positive and finite");
  }
  if (o.draft_deg_per_mm && (!(*o.draft_deg_per_mm > 0) || !std::isfinite(*o.draft_deg_per_mm))) {
    return error_in(ErrorCode::InvalidArgument, "`draft_deg_per_mm`", "must be positive, or off");
  }
  if (!(o.tolerance >= 0) || !std::isfinite(o.tolerance)) {
    return error_in(ErrorCode::InvalidArgument, "`tolerance`", "must be 0 or positive");
  }
  if (o.memory_budget_bytes < kMinElementsMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`", "must be at least 64M");
  }
  return {};
}

}  // namespace

Result<Swatch> read_die_swatch(const std::filesystem::path& path, double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) return error_in(ErrorCode::InvalidArgument, "`scale`", "must be positive");
  auto read = io::read_swatch(path);
  GRAIN_TRY(read);
  Swatch s = std::move(read).value();
  for (SwatchElement& e : s.elements) {
    for (Vec3f& p : e.positions) p = vec_cast<float>(vec_cast<double>(p) * scale);
  }
  s.origin = s.origin * scale;
  s.size = s.size * scale;
  for (std::size_t k = 0; k < s.elements.size(); ++k) {
    const ElementShape shape = measure_element(s.elements[k]);
    if (!shape.is_height_field || !shape.stands_on_base) {
      return error_in(ErrorCode::InvalidArgument, path.string(),
                      "element " + std::to_string(k) + " (" + std::to_string(shape.triangle_count) + " triangles) " +
                          (shape.stands_on_base ? "is not a height field over the base (a vertical line meets its top "
                                                  "twice, or a face points down off the base)"
                                                : "does not stand on the base z = 0") +
                          ": the die's displacement can bake only height fields (grain inspect --swatch lists them)");
    }
  }
  return s;
}

namespace {

Frame frame_of(const PlannedRegion& r) { return {r.u, r.v, r.normal}; }

Result<TileSummary> summarise_tile(TileStore& store, const PlanRecord& plan, TileId id) {
  auto tile = store.tile(id);
  GRAIN_TRY(tile);
  const Tile& t = *tile.value();
  const auto regions = t.triangle_attribute<std::int32_t>(kRegionStream);
  if (!regions) return error_in(ErrorCode::Malformed, store.tile_path(id).string(), "lacks the label's region stream");
  TileSummary s;
  for (std::uint32_t v = 0; v < t.vertex_count(); ++v) s.box.add(vec_cast<double>(t.position(v)));
  for (std::size_t i = 0; i < t.triangles.size(); ++i) {
    const std::int32_t r = (*regions)[i];
    if (r < 0 || static_cast<std::size_t>(r) >= plan.regions.size()) {
      return error_in(ErrorCode::Malformed, store.tile_path(id).string(),
                      "triangle " + std::to_string(i) + " has region " + std::to_string(r) + ", not one of the plan's " +
                          std::to_string(plan.regions.size()));
    }
    const Frame f = frame_of(plan.regions[static_cast<std::size_t>(r)]);
    ChartBox& b = s.charts[static_cast<std::uint32_t>(r)];
    for (std::uint32_t ref : t.triangles[i]) {
      const Vec3d p = vec_cast<double>(t.position(ref));
      const Vec3d q = in_frame(f, p);
      b.lo = {std::min(b.lo.x, q.x), std::min(b.lo.y, q.y)};
      b.hi = {std::max(b.hi.x, q.x), std::max(b.hi.y, q.y)};
      b.space.add(p);
    }
  }
  return s;
}

// Boxes (of placed elements, of tiles) bucketed on a grid of space, numbered in the order added.
class BoxIndex {
 public:
  explicit BoxIndex(double cell) : cell_(cell) {}
  void add(const Box3& b) {
    const auto id = static_cast<std::uint32_t>(boxes_.size());
    boxes_.push_back(b);
    if (!b.empty()) for_cells(b, [&](std::int64_t key) { cells_[key].push_back(id); });
  }
  /// The ids of the boxes that meet b, ascending.
  std::vector<std::uint32_t> near(const Box3& b) const {
    std::vector<std::uint32_t> out;
    for_cells(b, [&](std::int64_t key) {
      const auto it = cells_.find(key);
      if (it == cells_.end()) return;
      for (std::uint32_t id : it->second) {
        if (boxes_[id].meets(b)) out.push_back(id);
      }
    });
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  template <class F>
  void for_cells(const Box3& b, F&& f) const {
    const auto c = [&](double v) { return static_cast<std::int64_t>(std::floor(v / cell_)); };
    for (std::int64_t z = c(b.lo.z); z <= c(b.hi.z); ++z) {
      for (std::int64_t y = c(b.lo.y); y <= c(b.hi.y); ++y) {
        for (std::int64_t x = c(b.lo.x); x <= c(b.hi.x); ++x) f((z * 2097152 + y) * 2097152 + x);
      }
    }
  }
  double cell_;
  std::vector<Box3> boxes_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> cells_;
};

class DieQuilter {
 public:
  DieQuilter(const ElementsOptions& o, TileStore& store, const PlanRecord& plan, const Swatch& swatch,
             const PreparedSwatch& prepared)
      : o_(o), store_(store), plan_(plan), swatch_(swatch), prepared_(prepared),
        spacing_(element_spacing_mm(swatch)), index_(8 * spacing_) {
    shapes_.assign(swatch.elements.begin(), swatch.elements.end());
    for (const SwatchElement& e : swatch.elements) {
      const ElementShape shape = measure_element(e);
      height_max_ = std::max(height_max_, shape.height_mm);
      swatch_centres_.push_back(shape.centre);
    }
    window_area_ = o.patch_area_mm2 > 0 ? o.patch_area_mm2 : 100 * spacing_ * spacing_;
    raster_step_ = spacing_ / 4;
    const double ratio = 1 + o.max_area_distortion;
    tan_bound_ = std::sqrt(ratio * ratio - 1);
    cos_bound_ = 1 / ratio;
  }

  Status summarise(tbb::task_arena& arena) {
    std::vector<TileSummary> tiles(store_.tile_count());
    const auto one = [&](TileId id) -> Status {
      auto s = summarise_tile(store_, plan_, id);
      if (!s.ok()) return s.error();
      tiles[id] = std::move(s).value();
      return {};
    };
    GRAIN_TRY(detail::for_each_tile(arena, store_.tile_count(), one, o_.on_progress, "charts"));
    charts_.assign(plan_.regions.size(), {});
    chart_tiles_.assign(plan_.regions.size(), {});
    tile_boxes_.resize(tiles.size());
    for (TileId id = 0; id < tiles.size(); ++id) {
      tile_boxes_[id] = tiles[id].box;
      for (const auto& [chart, box] : tiles[id].charts) {
        charts_[chart].add(box);
        chart_tiles_[chart].push_back(id);
      }
    }
    return {};
  }

  Status quilt_charts() {
    std::vector<std::uint32_t> order(plan_.regions.size());
    for (std::uint32_t r = 0; r < order.size(); ++r) order[r] = r;
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return std::pair(plan_.regions[a].order, a) < std::pair(plan_.regions[b].order, b);
    });
    detail::PhaseProgress progress(o_.on_progress, "elements", order.size(), "charts");
    for (std::uint32_t c : order) {
      if (o_.is_cancelled && o_.is_cancelled()) return Error{ErrorCode::Cancelled, "elements stage cancelled"};
      // A chart smaller than one synthesis cell holds no element of its own (its neighbours' may reach over it).
      if (charts_[c].space.empty() || plan_.regions[c].area_mm2 < prepared_.cell_mm() * prepared_.cell_mm()) {
        ++charts_skipped_;
      } else {
        GRAIN_TRY(quilt_chart_of(c));
      }
      progress.advance();
    }
    progress.finish();
    return {};
  }

  Status write(ElementsFigures& figures) {
    const std::filesystem::path& dir = store_.work_dir();
    std::error_code ec;
    std::filesystem::remove_all(elements_dir(dir), ec);
    std::filesystem::create_directories(elements_dir(dir), ec);
    if (ec) return io_error(elements_dir(dir), "cannot create the folder", ec.value());
    std::vector<ElementHeightImage> images;
    for (const SwatchElement& e : shapes_) {
      auto image = element_height_image(e, spacing_ / 64);
      GRAIN_TRY(image);
      images.push_back(std::move(image).value());
    }
    GRAIN_TRY(elements_detail::write_element_shapes(dir, images));
    std::vector<std::vector<ElementInstance>> per_tile(store_.tile_count());
    BoxIndex tiles(8 * spacing_);
    for (const Box3& box : tile_boxes_) tiles.add(box);
    for (const Placed& p : placed_) {
      const ElementInstance e{p.chart, p.shape, p.t.x, p.t.y, p.depth_lo, p.depth_hi,
                              vec_cast<float>(p.box.lo), vec_cast<float>(p.box.hi)};
      for (std::uint32_t id : tiles.near(p.box)) per_tile[id].push_back(e);
    }
    for (TileId id = 0; id < store_.tile_count(); ++id) {
      figures.tile_entries += per_tile[id].size();
      GRAIN_TRY(elements_detail::write_tile_elements(dir, id, per_tile[id]));
    }
    if (!o_.elements_out.empty()) GRAIN_TRY(write_review_meshes());
    figures.shapes = shapes_.size();
    figures.swatch_elements = swatch_.elements.size();
    figures.element_spacing_mm = spacing_;
    figures.window_area_mm2 = window_area_;
    figures.charts = charts_used_;
    figures.charts_skipped = charts_skipped_;
    figures.charts_with_elements = charts_with_elements_;
    figures.quilting = report_;
    figures.area_distortion_max = distortion_max_;
    figures.footprint_within_5pct = placed_.empty() ? 0 : static_cast<double>(footprint_ok_) / static_cast<double>(placed_.size());
    return {};
  }

  // Every placed element in space: x u + y v + (depth under its centre + z) n of its chart.
  Status write_review_meshes() const {
    std::vector<SwatchElement> meshes;
    meshes.reserve(placed_.size());
    for (const Placed& p : placed_) {
      const Frame f = frame_of(plan_.regions[p.chart]);
      SwatchElement e;
      e.triangles = shapes_[p.shape].triangles;
      for (Vec3f v : shapes_[p.shape].positions) {
        e.positions.push_back(vec_cast<float>(from_frame(f, {v.x + p.t.x, v.y + p.t.y, p.base_depth + v.z})));
      }
      meshes.push_back(std::move(e));
    }
    return io::write_elements(o_.elements_out, meshes, {"grain elements: placed by mesh quilting over the part"});
  }

 private:
  // The chart's raster: its own triangles and, within the distortion bound of its normal, its neighbours'.
  Result<ChartRaster> raster_of(std::uint32_t c, const Box3& reach) {
    const PlannedRegion& region = plan_.regions[c];
    const Frame f = frame_of(region);
    const double margin = 2 * spacing_;
    const std::uint64_t max_cells = o_.memory_budget_bytes / 8 / sizeof(ChartRaster::Cell);
    auto made = ChartRaster::create(charts_[c].lo - Vec2d{margin, margin}, charts_[c].hi + Vec2d{margin, margin},
                                    raster_step_, max_cells);
    if (!made.ok()) {
      return error_in(made.error().code, store_.work_dir().string(),
                      "chart " + std::to_string(c) + ": " + made.error().message +
                          "; raise `memory_budget_bytes` or give coarser elements");
    }
    ChartRaster raster = std::move(made).value();
    // The charts whose triangles may lie under this one's elements: those whose boxes meet its reach.
    std::vector<std::uint8_t> wanted(charts_.size(), 0);
    std::vector<TileId> tiles;
    for (std::size_t k = 0; k < charts_.size(); ++k) {
      wanted[k] = !charts_[k].space.empty() && charts_[k].space.meets(reach);
      if (!wanted[k]) continue;
      for (const TileId id : chart_tiles_[k]) {
        if (tile_boxes_[id].meets(reach)) tiles.push_back(id);
      }
    }
    std::sort(tiles.begin(), tiles.end());
    tiles.erase(std::unique(tiles.begin(), tiles.end()), tiles.end());
    for (const TileId id : tiles) {
      auto tile = store_.tile(id);
      GRAIN_TRY(tile);
      const Tile& t = *tile.value();
      const auto regions = t.triangle_attribute<std::int32_t>(kRegionStream);
      for (std::size_t i = 0; i < t.triangles.size(); ++i) {
        if (!wanted[static_cast<std::size_t>((*regions)[i])]) continue;  // checked in range by summarise_tile
        const bool own = (*regions)[i] == static_cast<std::int32_t>(c);
        std::array<Vec3d, 3> p{};
        Box3 b;
        for (int k = 0; k < 3; ++k) {
          p[static_cast<std::size_t>(k)] = vec_cast<double>(t.position(t.triangles[i][static_cast<std::size_t>(k)]));
          b.add(p[static_cast<std::size_t>(k)]);
        }
        if (!own && !b.meets(reach)) continue;
        const Vec3d face = normalized(cross(p[1] - p[0], p[2] - p[0]));
        const double cosine = dot(face, f.n);
        if (!own && !(cosine >= cos_bound_)) continue;
        const double ratio = cosine > 0 ? 1 / cosine : 1e9;
        const double allowed = o_.draft_deg_per_mm ? draft_angle_deg(face, plan_.label.eject) / *o_.draft_deg_per_mm : kInf;
        raster.add_triangle({in_frame(f, p[0]), in_frame(f, p[1]), in_frame(f, p[2])}, own, ratio, allowed);
      }
    }
    return raster;
  }

  // The elements placed before near `reach`, in chart c's coordinates.
  std::vector<ChartNeighbour> neighbours_of(std::uint32_t c, const Box3& reach) const {
    const Frame f = frame_of(plan_.regions[c]);
    std::vector<ChartNeighbour> out;
    for (std::uint32_t id : index_.near(reach)) {
      const Placed& p = placed_[id];
      const Frame g = frame_of(plan_.regions[p.chart]);
      const bool rigid = p.shape < swatch_.elements.size();
      ChartNeighbour n;
      std::vector<Vec2d> base;
      for (Vec3f v : shapes_[p.shape].positions) {
        const Vec3d q = in_frame(f, from_frame(g, {v.x + p.t.x, v.y + p.t.y, p.base_depth}));
        base.push_back({q.x, q.y});
        if (!rigid) n.mesh.positions.push_back({static_cast<float>(q.x), static_cast<float>(q.y), v.z});
      }
      n.footprint = convex_hull(std::move(base));
      if (rigid) {  // matched as its swatch element where that one's centre lands here; no mesh needed
        const Vec2d centre = swatch_centres_[p.shape];
        const Vec3d q = in_frame(f, from_frame(g, {centre.x + p.t.x, centre.y + p.t.y, p.base_depth}));
        n.source = ElementSource{p.shape, Vec2d{q.x, q.y} - centre};
      } else {
        n.mesh.triangles = shapes_[p.shape].triangles;
      }
      out.push_back(std::move(n));
    }
    return out;
  }

  Status quilt_chart_of(std::uint32_t c) {
    ++charts_used_;
    const Box3 reach = charts_[c].space.grown(2 * spacing_ + height_max_);
    auto raster = raster_of(c, reach);
    GRAIN_TRY(raster);
    const std::vector<ChartNeighbour> neighbours = neighbours_of(c, reach);
    quilting::QuiltRng rng = quilting::QuiltRng::for_stream(o_.seed, c);
    auto quilted = quilt_chart(prepared_, raster.value(), neighbours,
                               {.window_area_mm2 = window_area_,
                                .max_area_distortion = o_.max_area_distortion,
                                .tolerance = o_.tolerance,
                                .normal_weight = o_.normal_weight,
                                .seed = rng.next(),
                                .deform = o_.deform,
                                .is_cancelled = o_.is_cancelled});
    if (!quilted.ok()) {
      return error_in(quilted.error().code, store_.work_dir().string(), "chart " + std::to_string(c) + ": " + quilted.error().message);
    }
    report_.add(quilted.value().report);
    charts_with_elements_ += quilted.value().elements.empty() ? 0 : 1;
    for (ChartElement& e : quilted.value().elements) keep(c, std::move(e));
    return {};
  }

  void keep(std::uint32_t c, ChartElement e) {
    Placed p;
    p.chart = c;
    if (e.element.is_merge()) {
      p.shape = static_cast<std::uint32_t>(shapes_.size());
      shapes_.push_back(std::move(e.element.mesh));
    } else {
      p.shape = e.element.sources.front().element;
      p.t = e.element.sources.front().translation;
    }
    p.base_depth = e.base_depth_mm;
    const double slack = raster_step_ * tan_bound_ + 1e-3;
    p.depth_lo = static_cast<float>(e.depth_min_mm - slack);
    p.depth_hi = static_cast<float>(e.depth_max_mm + slack);
    const Frame f = frame_of(plan_.regions[c]);
    const double pad = spacing_ / 32;  // the image's one sample beyond the element, and rounding
    for (int k = 0; k < 8; ++k) {
      const double x = k & 1 ? e.shape.bbox_max.x + pad : e.shape.bbox_min.x - pad;
      const double y = k & 2 ? e.shape.bbox_max.y + pad : e.shape.bbox_min.y - pad;
      const double z = k & 4 ? double{p.depth_hi} + e.shape.height_mm + e.shape.min_z_mm : double{p.depth_lo};
      p.box.add(from_frame(f, {x, y, z}));
    }
    p.box = p.box.grown(1e-3);
    distortion_max_ = std::max(distortion_max_, e.area_distortion);
    footprint_ok_ += std::abs(e.footprint_area_ratio - 1) <= 0.05;
    index_.add(p.box);  // numbered as placed_
    placed_.push_back(p);
  }

  const ElementsOptions& o_;
  TileStore& store_;
  const PlanRecord& plan_;
  const Swatch& swatch_;
  const PreparedSwatch& prepared_;
  double spacing_;
  double height_max_ = 0, window_area_ = 0, raster_step_ = 0, tan_bound_ = 0, cos_bound_ = 0;
  std::vector<ChartBox> charts_;
  std::vector<std::vector<TileId>> chart_tiles_;  // the tiles holding each chart's triangles, ascending
  std::vector<Box3> tile_boxes_;
  std::vector<SwatchElement> shapes_;  // the swatch's elements, then the merges
  std::vector<Vec2d> swatch_centres_;  // of the swatch's elements' footprints
  std::vector<Placed> placed_;
  BoxIndex index_;  // of placed_
  ChartQuiltingReport report_;
  std::uint64_t charts_used_ = 0, charts_skipped_ = 0, charts_with_elements_ = 0, footprint_ok_ = 0;
  double distortion_max_ = 0;
};

Result<ElementsParameters> parameters_of(const ElementsOptions& o) {
  auto swatch_hash = hash_file_contents(o.swatch);
  GRAIN_TRY(swatch_hash);
  auto plan_hash = hash_file_contents(plan_path(o.work_dir));
  GRAIN_TRY(plan_hash);
  return ElementsParameters{.swatch_hash = swatch_hash.value(),
                            .swatch_path = o.swatch.string(),
                            .scale = o.scale,
                            .patch_area_mm2 = o.patch_area_mm2,
                            .max_area_distortion = o.max_area_distortion,
                            .draft_deg_per_mm = o.draft_deg_per_mm,
                            .tolerance = o.tolerance,
                            .normal_weight = o.normal_weight,
                            .seed = o.seed,
                            .deform = o.deform,
                            .plan_hash = plan_hash.value()};
}

// Equal parameters, the same swatch bytes: the stage is done (the path may differ).
bool same_run(const ElementsParameters& a, ElementsParameters b) {
  b.swatch_path = a.swatch_path;
  return a == b;
}

}  // namespace

Result<ElementsReport> quilt_die_elements(const ElementsOptions& options) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(options));
  // A quarter of the budget caches tiles, as in the other stages (the cache's count of a tile is its decoded
  // streams; the allocator's slack and the tiles in use come on top).
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 4);
  GRAIN_TRY(store);
  if (!store.value().manifest().is_stage_done(std::string(kPlanStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, options.work_dir.string(), "the plan stage has not finished",
                            kPlanStage);
  }
  auto swatch = read_die_swatch(options.swatch, options.scale);  // first: a missing or bad swatch is named as such
  GRAIN_TRY(swatch);
  auto parameters = parameters_of(options);
  GRAIN_TRY(parameters);
  // A review file asked for is written by a run (a done stage has no meshes to give).
  if (options.elements_out.empty() && store.value().manifest().is_stage_done(std::string(kElementsStage))) {
    auto done = read_elements_record(options.work_dir);
    if (done.ok() && same_run(done.value().parameters, parameters.value())) {
      return ElementsReport{.already_done = true, .record = std::move(done).value()};
    }
  }
  auto plan = read_plan(options.work_dir);
  GRAIN_TRY(plan);
  // An element a few mesh edges across cannot be carried by the displaced vertices (and its windows would be many).
  const double spacing = element_spacing_mm(swatch.value()), edge = plan.value().totals.typical_edge_mm;
  if (edge > 0 && spacing < kMinEdgesPerElement * edge) {
    char message[256];
    std::snprintf(message, sizeof message,
                  "its element spacing, %.4g mm after `scale`, is under %g of the part's %.4g mm mesh edges: the mesh "
                  "cannot carry the elements; refine the part (grain ingest --edge) or scale the swatch up",
                  spacing, kMinEdgesPerElement, edge);
    return error_in(ErrorCode::InvalidArgument, options.swatch.string(), message);
  }
  auto prepared = PreparedSwatch::create(swatch.value());
  if (!prepared.ok()) return error_in(prepared.error().code, options.swatch.string(), prepared.error().message);
  std::error_code ec;
  std::filesystem::remove(elements_record_path(options.work_dir), ec);  // stale until rewritten
  DieQuilter quilter(options, store.value(), plan.value(), swatch.value(), prepared.value());
  tbb::task_arena arena(detail::tiles_in_flight(store.value(), options.memory_budget_bytes / 4, 16));
  auto phase = Clock::now();
  GRAIN_TRY(quilter.summarise(arena));
  if (options.on_phase_done) options.on_phase_done("charts", detail::seconds_since(phase));
  phase = Clock::now();
  GRAIN_TRY(quilter.quilt_charts());
  const double quilt_seconds = detail::seconds_since(phase);
  if (options.on_phase_done) options.on_phase_done("quilt", quilt_seconds);
  phase = Clock::now();
  ElementsRecord record;
  record.parameters = parameters.value();
  GRAIN_TRY(quilter.write(record.figures));
  if (options.on_phase_done) options.on_phase_done("write", detail::seconds_since(phase));
  record.figures.elements_per_second =
      quilt_seconds > 0 ? static_cast<double>(record.figures.quilting.placed) / quilt_seconds : 0;
  record.seconds = detail::seconds_since(start);
  record.peak_rss_bytes = detail::peak_rss_bytes();
  GRAIN_TRY(elements_detail::write_elements_record(options.work_dir, record));
  GRAIN_TRY(store.value().mark_stage_done(
      std::string(kElementsStage), {.done = true, .seconds = record.seconds, .peak_rss_bytes = record.peak_rss_bytes}));
  return ElementsReport{.already_done = false, .record = std::move(record)};
}

}  // namespace grain::streaming
