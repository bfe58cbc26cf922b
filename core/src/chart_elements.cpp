// Zhou 2006 §5 over one chart: the chart's raster, its windows quilted in rows, each planar element placed when the
// surface under its whole footprint is one sheet within the bounds; and the elements' height images for the bake.
#include "grain/core/chart_elements.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>

#include "grain/core/quilting.hpp"

namespace grain {

namespace {

constexpr float kNoDepthMin = std::numeric_limits<float>::infinity();

// Twice the signed area of (a, b, p): positive when p is left of a → b.
double edge_function(Vec2d a, Vec2d b, Vec2d p) { return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x); }

}  // namespace

Result<ChartRaster> ChartRaster::create(Vec2d lo, Vec2d hi, double step_mm, std::uint64_t max_cells) {
  if (!(step_mm > 0) || !std::isfinite(step_mm)) return error_in(ErrorCode::InvalidArgument, "raster", "needs a positive step");
  if (!(hi.x > lo.x) || !(hi.y > lo.y) || !std::isfinite(hi.x - lo.x) || !std::isfinite(hi.y - lo.y)) {
    return error_in(ErrorCode::InvalidArgument, "raster", "needs a box of positive size");
  }
  ChartRaster r;
  r.origin_ = lo;
  r.step_ = step_mm;
  r.nx_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((hi.x - lo.x) / step_mm)));
  r.ny_ = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil((hi.y - lo.y) / step_mm)));
  if (static_cast<double>(r.nx_) * static_cast<double>(r.ny_) > static_cast<double>(max_cells)) {
    return error_in(ErrorCode::TooLarge, "raster",
                    std::to_string(r.nx_) + " x " + std::to_string(r.ny_) + " cells of " + std::to_string(step_mm) +
                        " mm exceed the " + std::to_string(max_cells) + " the memory budget allows");
  }
  Cell empty;
  empty.depth_min = kNoDepthMin;
  empty.depth_max = -kNoDepthMin;
  empty.allowed_height_mm = std::numeric_limits<float>::infinity();
  r.cells_.assign(static_cast<std::size_t>(r.nx_ * r.ny_), empty);
  return r;
}

void ChartRaster::add_triangle(const std::array<Vec3d, 3>& c, bool own, double area_ratio, double allowed_height_mm) {
  Vec2d a{c[0].x, c[0].y}, b{c[1].x, c[1].y}, d{c[2].x, c[2].y};
  double area2 = edge_function(a, b, d);
  if (area2 == 0 || !std::isfinite(area2)) return;
  std::array<double, 3> z{c[0].z, c[1].z, c[2].z};
  if (area2 < 0) {
    std::swap(b, d);
    std::swap(z[1], z[2]);
    area2 = -area2;
  }
  const auto index_of = [&](double x, double o) { return static_cast<std::int64_t>(std::floor((x - o) / step_ - 0.5)); };
  const std::int64_t i0 = std::max<std::int64_t>(0, index_of(std::min({a.x, b.x, d.x}), origin_.x));
  const std::int64_t i1 = std::min<std::int64_t>(nx_ - 1, index_of(std::max({a.x, b.x, d.x}), origin_.x) + 1);
  const std::int64_t j0 = std::max<std::int64_t>(0, index_of(std::min({a.y, b.y, d.y}), origin_.y));
  const std::int64_t j1 = std::min<std::int64_t>(ny_ - 1, index_of(std::max({a.y, b.y, d.y}), origin_.y) + 1);
  for (std::int64_t j = j0; j <= j1; ++j) {
    for (std::int64_t i = i0; i <= i1; ++i) {
      const Vec2d p{origin_.x + (static_cast<double>(i) + 0.5) * step_, origin_.y + (static_cast<double>(j) + 0.5) * step_};
      const double wa = edge_function(b, d, p), wb = edge_function(d, a, p), wd = edge_function(a, b, p);
      if (wa < 0 || wb < 0 || wd < 0) continue;  // on an edge counts for both sides: min and max do not mind
      const auto depth = static_cast<float>((wa * z[0] + wb * z[1] + wd * z[2]) / area2);
      Cell& cell = cells_[static_cast<std::size_t>(j * nx_ + i)];
      cell.depth_min = std::min(cell.depth_min, depth);
      cell.depth_max = std::max(cell.depth_max, depth);
      cell.area_ratio = std::max(cell.area_ratio, static_cast<float>(area_ratio));
      cell.allowed_height_mm = std::min(cell.allowed_height_mm, static_cast<float>(allowed_height_mm));
      cell.own = cell.own || own;
    }
  }
}

const ChartRaster::Cell* ChartRaster::at(Vec2d p) const {
  const double fx = std::floor((p.x - origin_.x) / step_), fy = std::floor((p.y - origin_.y) / step_);
  if (!(fx >= 0) || !(fy >= 0) || fx >= static_cast<double>(nx_) || fy >= static_cast<double>(ny_)) return nullptr;
  return &cell(static_cast<std::int64_t>(fx), static_cast<std::int64_t>(fy));
}

void ChartQuiltingReport::add(const ChartQuiltingReport& o) {
  windows += o.windows;
  planar_elements += o.planar_elements;
  placed += o.placed;
  merged += o.merged;
  aligned += o.aligned;
  refused_outside += o.refused_outside;
  refused_distortion += o.refused_distortion;
  refused_draft += o.refused_draft;
  refused_uneven += o.refused_uneven;
  collided += o.collided;
  chosen_mismatch_sum += o.chosen_mismatch_sum;
  random_mismatch_sum += o.random_mismatch_sum;
  matched_steps += o.matched_steps;
}

namespace {

// Footprints placed so far, bucketed on a grid of the chart's plane by their boxes, so a new element meets only the
// few whose boxes meet its own.
class FootprintIndex {
 public:
  FootprintIndex(Vec2d origin, double bucket_mm) : origin_(origin), bucket_(bucket_mm) {}

  void add(std::vector<Vec2d> footprint) {
    const auto id = static_cast<std::uint32_t>(entries_.size());
    Entry e{box_of(footprint, 0), std::move(footprint)};
    for_buckets(e.box, [&](std::int64_t key) { buckets_[key].push_back(id); });
    entries_.push_back(std::move(e));
  }
  bool touches(const std::vector<Vec2d>& footprint, double clearance_mm) const {
    const Box box = box_of(footprint, clearance_mm);
    bool hit = false;
    for_buckets(box, [&](std::int64_t key) {
      const auto it = buckets_.find(key);
      if (hit || it == buckets_.end()) return;
      for (std::uint32_t id : it->second) {
        const Entry& e = entries_[id];
        if (e.box.lo.x > box.hi.x || e.box.hi.x < box.lo.x || e.box.lo.y > box.hi.y || e.box.hi.y < box.lo.y) continue;
        if (convex_polygons_overlap(footprint, e.footprint, clearance_mm)) {
          hit = true;
          return;
        }
      }
    });
    return hit;
  }

 private:
  struct Box {
    Vec2d lo, hi;
  };
  struct Entry {
    Box box;
    std::vector<Vec2d> footprint;
  };
  static Box box_of(const std::vector<Vec2d>& footprint, double grow) {
    Box b{{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()},
          {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}};
    for (Vec2d p : footprint) {
      b.lo = {std::min(b.lo.x, p.x - grow), std::min(b.lo.y, p.y - grow)};
      b.hi = {std::max(b.hi.x, p.x + grow), std::max(b.hi.y, p.y + grow)};
    }
    return b;
  }
  template <class F>
  void for_buckets(const Box& b, F&& f) const {
    if (!(b.lo.x <= b.hi.x)) return;
    const auto k = [&](double v, double o) { return static_cast<std::int64_t>(std::floor((v - o) / bucket_)); };
    for (std::int64_t j = k(b.lo.y, origin_.y); j <= k(b.hi.y, origin_.y); ++j) {
      for (std::int64_t i = k(b.lo.x, origin_.x); i <= k(b.hi.x, origin_.x); ++i) f(j * (std::int64_t{1} << 31) + i);
    }
  }

  Vec2d origin_;
  double bucket_;
  std::vector<Entry> entries_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> buckets_;
};

// The window grid over the raster: square windows in rows, numbered row-major.
struct Windows {
  Vec2d origin;
  double side = 0;
  std::int64_t nx = 0, ny = 0;
  std::int64_t index_of(Vec2d p) const {
    const auto i = static_cast<std::int64_t>(std::floor((p.x - origin.x) / side));
    const auto j = static_cast<std::int64_t>(std::floor((p.y - origin.y) / side));
    if (i < 0 || j < 0 || i >= nx || j >= ny) return -1;
    return j * nx + i;
  }
  Vec2d lo(std::int64_t w) const {
    return origin + Vec2d{static_cast<double>(w % nx) * side, static_cast<double>(w / nx) * side};
  }
};


// What the surface under a footprint is like, from the raster's cells whose centres it holds (at least the one under
// its centre).
struct UnderFootprint {
  bool outside = false;
  double depth_min = std::numeric_limits<double>::infinity(), depth_max = -std::numeric_limits<double>::infinity();
  double ratio_max = 0, ratio_sum = 0, allowed_min = std::numeric_limits<double>::infinity();
  std::uint64_t cells = 0;
};

UnderFootprint under_footprint(const ChartRaster& raster, const ElementShape& shape) {
  UnderFootprint u;
  const auto take = [&](const ChartRaster::Cell& c) {
    if (!c.covered()) {
      u.outside = true;
      return;
    }
    u.depth_min = std::min(u.depth_min, static_cast<double>(c.depth_min));
    u.depth_max = std::max(u.depth_max, static_cast<double>(c.depth_max));
    u.ratio_max = std::max(u.ratio_max, static_cast<double>(c.area_ratio));
    u.ratio_sum += c.area_ratio;
    u.allowed_min = std::min(u.allowed_min, static_cast<double>(c.allowed_height_mm));
    ++u.cells;
  };
  const double s = raster.step_mm();
  const Vec2d o = raster.origin();
  const auto first = [&](double v, double origin) { return static_cast<std::int64_t>(std::ceil((v - origin) / s - 0.5)); };
  const auto last = [&](double v, double origin) { return static_cast<std::int64_t>(std::floor((v - origin) / s - 0.5)); };
  for (std::int64_t j = first(shape.bbox_min.y, o.y); j <= last(shape.bbox_max.y, o.y) && !u.outside; ++j) {
    for (std::int64_t i = first(shape.bbox_min.x, o.x); i <= last(shape.bbox_max.x, o.x) && !u.outside; ++i) {
      const Vec2d p{o.x + (static_cast<double>(i) + 0.5) * s, o.y + (static_cast<double>(j) + 0.5) * s};
      if (!convex_polygon_contains(shape.footprint, p)) continue;
      if (i < 0 || j < 0 || i >= raster.nx() || j >= raster.ny()) {
        u.outside = true;
        continue;
      }
      take(raster.cell(i, j));
    }
  }
  for (Vec2d p : shape.footprint) {  // the hull's corners too: a thin element may hold no cell centre
    const ChartRaster::Cell* c = raster.at(p);
    if (c == nullptr) {
      u.outside = true;
    } else if (!u.outside) {
      take(*c);
    }
  }
  return u;
}

class ChartQuilter {
 public:
  ChartQuilter(const PreparedSwatch& swatch, const ChartRaster& raster, std::span<const ChartNeighbour> neighbours,
               const ChartQuiltingOptions& options)
      : swatch_(swatch), raster_(raster), neighbours_(neighbours), options_(options),
        spacing_(element_spacing_mm(swatch.swatch())),
        index_(raster.origin(), 2 * spacing_) {
    // Whole cells, so every window's step lattice is every other's and earlier windows' copies keep their blocks.
    const double cell = swatch.cell_mm();
    const double side = cell * std::max(1.0, std::round(std::sqrt(options.window_area_mm2) / cell));
    const Vec2d extent = raster.upper() - raster.origin();
    windows_ = {raster.origin(), side, std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent.x / side))),
                std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(extent.y / side)))};
    const double ratio = 1 + options.max_area_distortion;
    tan_bound_ = std::sqrt(std::max(0.0, ratio * ratio - 1));
    for (const ChartNeighbour& n : neighbours) index_.add(n.footprint);
  }

  Status run() {
    for (std::int64_t w = 0; w < windows_.nx * windows_.ny; ++w) {
      if (options_.is_cancelled && options_.is_cancelled()) return Error{ErrorCode::Cancelled, "element quilting cancelled"};
      GRAIN_TRY(quilt_window(w));
    }
    return {};
  }
  ChartQuiltingResult finish() { return std::move(result_); }

 private:
  bool window_has_chart(Vec2d lo, Vec2d hi) const {
    const double s = raster_.step_mm();
    const Vec2d o = raster_.origin();
    for (auto j = static_cast<std::int64_t>(std::floor((lo.y - o.y) / s)); j < static_cast<std::int64_t>(std::ceil((hi.y - o.y) / s)); ++j) {
      for (auto i = static_cast<std::int64_t>(std::floor((lo.x - o.x) / s)); i < static_cast<std::int64_t>(std::ceil((hi.x - o.x) / s)); ++i) {
        if (i >= 0 && j >= 0 && i < raster_.nx() && j < raster_.ny() && raster_.cell(i, j).own) return true;
      }
    }
    return false;
  }

  // The elements around the synthesis rectangle [lo, hi], moved into its coordinates.
  std::vector<QuiltedElement> existing_near(Vec2d lo, Vec2d hi) const {
    std::vector<QuiltedElement> out;
    const auto near = [&](const std::vector<Vec2d>& footprint) {
      return std::any_of(footprint.begin(), footprint.end(), [&](Vec2d p) {
        return p.x >= lo.x - spacing_ && p.x <= hi.x + spacing_ && p.y >= lo.y - spacing_ && p.y <= hi.y + spacing_;
      });
    };
    const Vec2d back{-lo.x, -lo.y};
    const PreparedSwatch::TranslationLattice lattice = swatch_.lattice();
    const auto snapped = [&](double t, double origin) {
      return std::round((t + origin) / lattice.step) * lattice.step - origin;
    };
    for (const ChartNeighbour& n : neighbours_) {
      if (!near(n.footprint)) continue;
      if (n.source && n.source->element < swatch_.swatch().elements.size()) {
        const Vec2d t = n.source->translation + back;
        const Vec2d at{snapped(t.x, lattice.origin.x), snapped(t.y, lattice.origin.y)};
        out.push_back({translated_element(swatch_.swatch().elements[n.source->element], at), {{n.source->element, at}}});
      } else {
        out.push_back({translated_element(n.mesh, back), {}});
      }
    }
    for (const ChartElement& e : result_.elements) {
      if (!near(e.shape.footprint)) continue;
      QuiltedElement q{translated_element(e.element.mesh, back), e.element.sources};
      for (ElementSource& s : q.sources) s.translation = s.translation + back;
      out.push_back(std::move(q));
    }
    return out;
  }

  Status quilt_window(std::int64_t w) {
    const Vec2d core_lo = windows_.lo(w), core_hi = core_lo + Vec2d{windows_.side, windows_.side};
    if (!window_has_chart(core_lo, core_hi)) return {};
    const double margin = 2 * swatch_.cell_mm();
    const Vec2d lo = core_lo - Vec2d{margin, margin}, hi = core_hi + Vec2d{margin, margin};
    const auto cell_state = [&](Vec2d a, Vec2d b) {
      const Vec2d c = (a + b) * 0.5 + lo;
      const ChartRaster::Cell* cell = raster_.at(c);
      if (cell == nullptr || !cell->own) return CellState::Outside;
      const std::int64_t k = windows_.index_of(c);
      if (k == w) return CellState::Quilt;
      return k >= 0 && k < w ? CellState::Done : CellState::Outside;
    };
    quilting::QuiltRng rng = quilting::QuiltRng::for_stream(options_.seed, static_cast<std::uint64_t>(w));
    ElementQuiltingOptions planar{.size = hi - lo,
                                  .cell_mm = swatch_.cell_mm(),
                                  .tolerance = options_.tolerance,
                                  .normal_weight = options_.normal_weight,
                                  .seed = rng.next(),
                                  .deform = options_.deform,
                                  .is_cancelled = options_.is_cancelled,
                                  .cell_state = cell_state,
                                  .existing = existing_near(lo, hi)};
    auto quilted = quilt_elements(swatch_, planar);
    GRAIN_TRY(quilted);
    ChartQuiltingReport& r = result_.report;
    ++r.windows;
    const ElementQuiltingReport& q = quilted.value().report;
    r.matched_steps += q.matched_steps;
    r.aligned += q.aligned;
    r.chosen_mismatch_sum += q.chosen_mismatch_mean * static_cast<double>(q.matched_steps);
    r.random_mismatch_sum += q.random_mismatch_mean * static_cast<double>(q.matched_steps);
    for (QuiltedElement& e : quilted.value().elements) place(std::move(e), lo, w);
    return {};
  }

  void place(QuiltedElement e, Vec2d lo, std::int64_t w) {
    e.mesh = translated_element(e.mesh, lo);
    for (ElementSource& s : e.sources) s.translation = s.translation + lo;
    ElementShape shape = measure_element(e.mesh);
    if (windows_.index_of(shape.centre) != w) return;  // spilled out of its window: another window's to place
    const ChartRaster::Cell* centre = raster_.at(shape.centre);
    if (centre == nullptr || !centre->own) return;
    ChartQuiltingReport& r = result_.report;
    ++r.planar_elements;
    const UnderFootprint u = under_footprint(raster_, shape);
    if (u.outside || u.cells == 0) {
      ++r.refused_outside;
      return;
    }
    const double reach = std::hypot(shape.bbox_max.x - shape.bbox_min.x, shape.bbox_max.y - shape.bbox_min.y) +
                         2 * raster_.step_mm();
    if (u.depth_max - u.depth_min > reach * tan_bound_ + 1e-3) {
      ++r.refused_uneven;
      return;
    }
    if (u.ratio_max - 1 > options_.max_area_distortion) {
      ++r.refused_distortion;
      return;
    }
    if (u.allowed_min < shape.min_z_mm + shape.height_mm) {
      ++r.refused_draft;
      return;
    }
    const double clearance = 1e-3 * spacing_;
    if (index_.touches(shape.footprint, clearance)) {
      ++r.collided;
      return;
    }
    index_.add(shape.footprint);
    ChartElement placed;
    placed.base_depth_mm = 0.5 * (static_cast<double>(centre->depth_min) + static_cast<double>(centre->depth_max));
    placed.depth_min_mm = u.depth_min;
    placed.depth_max_mm = u.depth_max;
    placed.footprint_area_ratio = u.ratio_sum / static_cast<double>(u.cells);
    placed.area_distortion = u.ratio_max - 1;
    r.merged += e.is_merge();
    ++r.placed;
    placed.element = std::move(e);
    placed.shape = std::move(shape);
    result_.elements.push_back(std::move(placed));
  }

  const PreparedSwatch& swatch_;
  const ChartRaster& raster_;
  std::span<const ChartNeighbour> neighbours_;
  const ChartQuiltingOptions& options_;
  double spacing_;
  FootprintIndex index_;
  Windows windows_;
  double tan_bound_ = 0;
  ChartQuiltingResult result_;
};

}  // namespace

Result<ChartQuiltingResult> quilt_chart(const PreparedSwatch& swatch, const ChartRaster& raster,
                                        std::span<const ChartNeighbour> neighbours,
                                        const ChartQuiltingOptions& options) {
  if (!(options.window_area_mm2 > 0) || !std::isfinite(options.window_area_mm2)) {
    return error_in(ErrorCode::InvalidArgument, "`window_area_mm2`", "must be positive and finite");
  }
  if (!(options.max_area_distortion > 0) || !std::isfinite(options.max_area_distortion)) {
    return error_in(ErrorCode::InvalidArgument, "`max_area_distortion`", "must be positive and finite");
  }
  const double cell = swatch.cell_mm();
  if (options.window_area_mm2 < cell * cell) {
    return error_in(ErrorCode::InvalidArgument, "`window_area_mm2`",
                    "must hold at least one synthesis cell (" + std::to_string(cell) + " mm square)");
  }
  ChartQuilter quilter(swatch, raster, neighbours, options);
  GRAIN_TRY(quilter.run());
  return quilter.finish();
}

double ElementHeightImage::height_at(Vec2d p) const {
  const double fx = (p.x - origin.x) / step_mm, fy = (p.y - origin.y) / step_mm;
  if (!(fx >= 0) || !(fy >= 0) || fx > nx - 1 || fy > ny - 1) return 0;
  const auto i = std::min(static_cast<std::int32_t>(fx), nx - 2), j = std::min(static_cast<std::int32_t>(fy), ny - 2);
  const double tx = fx - i, ty = fy - j;
  const auto h = [&](std::int32_t a, std::int32_t b) {
    return static_cast<double>(heights[static_cast<std::size_t>(b) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(a)]);
  };
  return (1 - ty) * ((1 - tx) * h(i, j) + tx * h(i + 1, j)) + ty * ((1 - tx) * h(i, j + 1) + tx * h(i + 1, j + 1));
}

Result<ElementHeightImage> element_height_image(const SwatchElement& element, double step_mm) {
  if (!(step_mm > 0) || !std::isfinite(step_mm)) {
    return error_in(ErrorCode::InvalidArgument, "element image", "needs a positive step");
  }
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (Vec3f p : element.positions) {
    x0 = std::min(x0, double{p.x}), y0 = std::min(y0, double{p.y});
    x1 = std::max(x1, double{p.x}), y1 = std::max(y1, double{p.y});
  }
  ElementHeightImage image;
  if (element.positions.empty()) return image;
  image.step_mm = step_mm;
  image.origin = {x0 - step_mm, y0 - step_mm};
  image.nx = static_cast<std::int32_t>(std::ceil((x1 - x0) / step_mm)) + 3;
  image.ny = static_cast<std::int32_t>(std::ceil((y1 - y0) / step_mm)) + 3;
  if (static_cast<double>(image.nx) * image.ny > static_cast<double>(1 << 22)) {
    return error_in(ErrorCode::TooLarge, "element image", "would hold more than 2^22 samples");
  }
  image.heights.assign(static_cast<std::size_t>(image.nx) * static_cast<std::size_t>(image.ny), 0.0f);
  for (const TriangleIds& t : element.triangles) {
    const Vec3d a = vec_cast<double>(element.positions[t[0]]), b = vec_cast<double>(element.positions[t[1]]),
                c = vec_cast<double>(element.positions[t[2]]);
    const double area2 = edge_function({a.x, a.y}, {b.x, b.y}, {c.x, c.y});
    if (!(area2 > 0)) continue;  // down-facing or edge-on: not the top
    const auto lo_i = static_cast<std::int32_t>(std::floor((std::min({a.x, b.x, c.x}) - image.origin.x) / step_mm));
    const auto hi_i = static_cast<std::int32_t>(std::ceil((std::max({a.x, b.x, c.x}) - image.origin.x) / step_mm));
    const auto lo_j = static_cast<std::int32_t>(std::floor((std::min({a.y, b.y, c.y}) - image.origin.y) / step_mm));
    const auto hi_j = static_cast<std::int32_t>(std::ceil((std::max({a.y, b.y, c.y}) - image.origin.y) / step_mm));
    for (std::int32_t j = std::max(0, lo_j); j <= std::min(image.ny - 1, hi_j); ++j) {
      for (std::int32_t i = std::max(0, lo_i); i <= std::min(image.nx - 1, hi_i); ++i) {
        const Vec2d p{image.origin.x + i * step_mm, image.origin.y + j * step_mm};
        const double wa = edge_function({b.x, b.y}, {c.x, c.y}, p), wb = edge_function({c.x, c.y}, {a.x, a.y}, p),
                     wc = edge_function({a.x, a.y}, {b.x, b.y}, p);
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const double z = (wa * a.z + wb * b.z + wc * c.z) / area2;
        float& h = image.heights[static_cast<std::size_t>(j) * static_cast<std::size_t>(image.nx) + static_cast<std::size_t>(i)];
        h = std::max(h, static_cast<float>(std::max(0.0, z)));
      }
    }
  }
  return image;
}

}  // namespace grain
