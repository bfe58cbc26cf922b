// The general path of TriangleRefiner: boundary points, a layer of apex points along the sides, a lattice
// inside, their constrained Delaunay triangulation, and the repair of edges still longer than the target.
#include <algorithm>
#include <cmath>

#include "refine_workspace.hpp"

namespace grain::detail {
namespace {

constexpr double kHalfSqrt3 = 0.8660254037844386;
// Spacing rules in units of the target edge E_t (chosen by measurement, see tests/core/refine_test.cpp):
constexpr double kLayerSideGap = 0.4;       // a layer point's least distance to any side
constexpr double kLayerSpacing = 0.6;       // least distance between layer points
constexpr double kLatticeSideGap = 0.6;     // a lattice point's least distance to any side
constexpr double kLatticeLayerGap = 0.6;    // least distance from a lattice point to a layer point
constexpr double kRepairSideGap = 0.3;       // a repair circumcentre's least distance to any side
constexpr double kRepairMidpointRatio = 1.1;  // edges up to this much too long are split at their midpoint

std::int64_t to_grid(double v) { return std::llround(v); }

}  // namespace

Vec3f RefineWorkspace::to_3d(const RefinePlan& plan, GridPoint p) const {
  const double u = static_cast<double>(p.x) / plan.scale, v = static_cast<double>(p.y) / plan.scale;
  return vec_cast<float>(plan.origin + plan.e1 * u + plan.e2 * v);
}

bool RefineWorkspace::is_long(const Mesh2d::Tri& t) const {
  for (int e = 0; e < 3; ++e) {
    if (t.nb[e] == Mesh2d::kNone) continue;  // boundary segments are <= E by the per-edge rule
    const GridPoint a = mesh_.point(t.v[e]), b = mesh_.point(t.v[(e + 1) % 3]);
    const std::int64_t dx = b.x - a.x, dy = b.y - a.y;
    if (dx * dx + dy * dy > target_squared_) return true;
  }
  return false;
}

bool RefineWorkspace::insert_boundary(const RefinePlan& plan) {
  for (int s = 0; s < 3; ++s) {
    const std::uint32_t start = static_cast<std::uint32_t>(s), end = static_cast<std::uint32_t>((s + 1) % 3);
    const GridPoint a = mesh_.point(start), b = mesh_.point(end);
    const std::uint32_t n = plan.segments[s];
    std::uint32_t previous = start;
    for (std::uint32_t i = 1; i < n; ++i) {
      const double t = double(i) / double(n);
      const GridPoint p{to_grid(double(a.x) + double(b.x - a.x) * t), to_grid(double(a.y) + double(b.y - a.y) * t)};
      const std::uint32_t w = mesh_.add_vertex(p);
      if (!mesh_.split_boundary_edge(previous, end, w)) return false;
      position_.push_back(plan.side[s].point(i));
      previous = w;
    }
  }
  return true;
}

bool RefineWorkspace::conflicts(double x, double y, double radius) const {
  const double r2 = radius * radius;
  const auto cx = static_cast<std::int64_t>(std::floor(x / cell_mm_));
  const auto cy = static_cast<std::int64_t>(std::floor(y / cell_mm_));
  for (std::int64_t j = std::max<std::int64_t>(cy - 1, 0); j <= std::min<std::int64_t>(cy + 1, cells_y_ - 1); ++j) {
    for (std::int64_t i = std::max<std::int64_t>(cx - 1, 0); i <= std::min<std::int64_t>(cx + 1, cells_x_ - 1);
         ++i) {
      for (std::uint32_t k = cell_head_[j * cells_x_ + i]; k != Mesh2d::kNone; k = cell_next_[k]) {
        const double dx = cell_point_[k][0] - x, dy = cell_point_[k][1] - y;
        if (dx * dx + dy * dy < r2) return true;
      }
    }
  }
  return false;
}

void RefineWorkspace::add_to_grid(double x, double y) {
  const auto cx = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(x / cell_mm_)), 0, cells_x_ - 1);
  const auto cy = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(y / cell_mm_)), 0, cells_y_ - 1);
  const std::size_t cell = static_cast<std::size_t>(cy * cells_x_ + cx);
  cell_next_.push_back(cell_head_[cell]);
  cell_head_[cell] = static_cast<std::uint32_t>(cell_point_.size());
  cell_point_.push_back({x, y});
}

namespace {

/// The three sides in mm: start point, inward unit normal, segment length.
struct Sides {
  double ax[3], ay[3], nx[3], ny[3], h[3];

  double distance(int s, double x, double y) const { return (x - ax[s]) * nx[s] + (y - ay[s]) * ny[s]; }
  double min_distance(double x, double y) const {
    return std::min({distance(0, x, y), distance(1, x, y), distance(2, x, y)});
  }
};

Sides sides_of(const RefinePlan& plan) {
  const double cx[3] = {0.0, plan.base_mm, plan.rx_mm}, cy[3] = {0.0, 0.0, plan.ry_mm};
  Sides s{};
  for (int k = 0; k < 3; ++k) {
    const int e = (k + 1) % 3;
    const double dx = cx[e] - cx[k], dy = cy[e] - cy[k], len = std::sqrt(dx * dx + dy * dy);
    s.ax[k] = cx[k];
    s.ay[k] = cy[k];
    s.nx[k] = -dy / len;
    s.ny[k] = dx / len;
    s.h[k] = len / double(plan.segments[k]);
  }
  return s;
}

}  // namespace

void RefineWorkspace::make_layer_points(const RefinePlan& plan) {
  const Sides sides = sides_of(plan);
  const double et = plan.target_mm;
  layer_.clear();
  cell_mm_ = std::max(kLayerSpacing, kLatticeLayerGap) * et;
  cells_x_ = static_cast<std::uint32_t>(plan.base_mm / cell_mm_) + 1;
  cells_y_ = static_cast<std::uint32_t>(plan.ry_mm / cell_mm_) + 1;
  cell_head_.assign(std::size_t{cells_x_} * cells_y_, Mesh2d::kNone);
  cell_next_.clear();
  cell_point_.clear();
  const double cx[3] = {0.0, plan.base_mm, plan.rx_mm}, cy[3] = {0.0, 0.0, plan.ry_mm};
  for (int s = 1; s < 3; ++s) {  // the lattice's first row is the base's layer
    const int e = (s + 1) % 3;
    const std::uint32_t n = plan.segments[s];
    const double rise = kHalfSqrt3 * sides.h[s];
    if (rise < kLayerSideGap * et) continue;
    for (std::uint32_t i = 0; i < n; ++i) {
      const double t = (double(i) + 0.5) / double(n);
      const double x = cx[s] + (cx[e] - cx[s]) * t + sides.nx[s] * rise;
      const double y = cy[s] + (cy[e] - cy[s]) * t + sides.ny[s] * rise;
      if (sides.min_distance(x, y) < kLayerSideGap * et || conflicts(x, y, kLayerSpacing * et)) continue;
      add_to_grid(x, y);
      layer_.push_back({to_grid(x * plan.scale), to_grid(y * plan.scale)});
    }
  }
}

void RefineWorkspace::make_lattice_points(const RefinePlan& plan) {
  const Sides sides = sides_of(plan);
  const double et = plan.target_mm, pitch = plan.lattice_mm, row_pitch = kHalfSqrt3 * pitch;
  double band[3];
  for (int s = 0; s < 3; ++s) band[s] = kHalfSqrt3 * sides.h[s] + kLatticeLayerGap * et;
  lattice_.clear();
  lattice_row_start_.clear();
  for (std::uint64_t j = 1;; ++j) {
    const double y = double(j) * row_pitch;
    if (!(y < plan.ry_mm)) break;
    const double f = y / plan.ry_mm;
    const double x_left = plan.rx_mm * f, x_right = plan.base_mm + (plan.rx_mm - plan.base_mm) * f;
    const double offset = (j % 2 == 1) ? 0.5 * pitch : 0.0;
    lattice_row_start_.push_back(static_cast<std::uint32_t>(lattice_.size()));
    const double first = std::ceil((x_left - offset) / pitch), last = std::floor((x_right - offset) / pitch);
    for (double i = first; i <= last; i += 1.0) {
      const double x = i * pitch + offset;
      const double d0 = sides.distance(0, x, y), d1 = sides.distance(1, x, y), d2 = sides.distance(2, x, y);
      if (std::min({d0, d1, d2}) < kLatticeSideGap * et) continue;
      const bool near_layer = d0 < band[0] || d1 < band[1] || d2 < band[2];
      if (near_layer && conflicts(x, y, kLatticeLayerGap * et)) continue;
      lattice_.push_back({to_grid(x * plan.scale), to_grid(y * plan.scale)});
    }
  }
  lattice_row_start_.push_back(static_cast<std::uint32_t>(lattice_.size()));
}

Result<std::uint64_t> RefineWorkspace::repair(const RefinePlan& plan) {
  const Sides sides = sides_of(plan);
  const double side_gap = kRepairSideGap * plan.target_mm;
  queue_.clear();
  mesh_.clear_touched();
  const auto& tris = mesh_.triangles();
  for (std::uint32_t t = 0; t < tris.size(); ++t) {
    if (is_long(tris[t])) queue_.push_back(t);
  }
  std::uint64_t added = 0;
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const std::uint32_t t = queue_[head];
    const Mesh2d::Tri tri = mesh_.triangles()[t];
    if (!is_long(tri)) continue;
    if (added >= plan.repair_bound) {
      return error_in(ErrorCode::Internal, "refine", "edge-length repair did not converge");
    }
    const GridPoint a = mesh_.point(tri.v[0]), b = mesh_.point(tri.v[1]), c = mesh_.point(tri.v[2]);
    // The circumcentre: its empty circle keeps it at least half the long edge from every vertex.
    const double bx = double(b.x - a.x), by = double(b.y - a.y), cx = double(c.x - a.x), cy = double(c.y - a.y);
    const double d = 2.0 * (bx * cy - by * cx);
    const double b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
    const double ux = double(a.x) + (cy * b2 - by * c2) / d, uy = double(a.y) + (bx * c2 - cx * b2) / d;
    GridPoint candidates[2];
    int candidate_count = 0;
    // The midpoint of the longest interior edge: first choice for an edge just over the target (it fixes the
    // edge with two short ones), the fallback when the circumcentre is too near a side.
    int longest = -1;
    std::int64_t longest2 = 0;
    for (int e = 0; e < 3; ++e) {
      if (tri.nb[e] == Mesh2d::kNone) continue;
      const GridPoint p = mesh_.point(tri.v[e]), q = mesh_.point(tri.v[(e + 1) % 3]);
      const std::int64_t dx = q.x - p.x, dy = q.y - p.y;
      if (dx * dx + dy * dy > longest2) {
        longest2 = dx * dx + dy * dy;
        longest = e;
      }
    }
    const bool mid_first = double(longest2) < kRepairMidpointRatio * kRepairMidpointRatio * double(target_squared_);
    if (!mid_first && sides.min_distance(ux / plan.scale, uy / plan.scale) >= side_gap) {
      candidates[candidate_count++] = {to_grid(ux), to_grid(uy)};
    }
    const GridPoint p = mesh_.point(tri.v[longest]), q = mesh_.point(tri.v[(longest + 1) % 3]);
    candidates[candidate_count++] = {(p.x + q.x) / 2, (p.y + q.y) / 2};
    for (int k = 0; k < candidate_count; ++k) {
      const std::uint32_t w = mesh_.add_vertex(candidates[k]);
      if (mesh_.insert_interior(w, t) == Mesh2d::InsertOutcome::Inserted) {
        ++added;
        break;
      }
      mesh_.pop_vertex();
    }
    for (std::uint32_t s : mesh_.touched()) {
      if (is_long(mesh_.triangles()[s])) queue_.push_back(s);
    }
    mesh_.clear_touched();
  }
  for (const Mesh2d::Tri& tri : mesh_.triangles()) {
    if (is_long(tri)) return error_in(ErrorCode::Internal, "refine", "edge-length repair left a long edge");
  }
  return added;
}

Result<bool> RefineWorkspace::triangulate(const RefinePlan& plan, std::vector<Triangle>& out,
                                          std::uint64_t& steiner_count) {
  const GridPoint c0{0, 0}, c1{to_grid(plan.base_mm * plan.scale), 0},
      c2{to_grid(plan.rx_mm * plan.scale), to_grid(plan.ry_mm * plan.scale)};
  if (orient2d(c0, c1, c2) <= 0) return false;
  mesh_.reset(c0, c1, c2);
  position_.assign(plan.corner.begin(), plan.corner.end());
  const double target = std::floor(plan.target_mm * plan.scale);
  target_squared_ = static_cast<std::int64_t>(target) * static_cast<std::int64_t>(target);
  if (!insert_boundary(plan)) return false;
  first_interior_ = mesh_.vertex_count();

  make_layer_points(plan);
  make_lattice_points(plan);
  GRAIN_ASSERT(layer_.size() <= plan.layer_bound && lattice_.size() <= plan.lattice_bound);
  std::uint32_t hint = 0;
  auto insert = [&](GridPoint p) {
    const std::uint32_t w = mesh_.add_vertex(p);
    const bool inserted = mesh_.insert_interior(w, hint) == Mesh2d::InsertOutcome::Inserted;
    mesh_.clear_touched();  // only the repair reads it
    if (inserted) {
      hint = mesh_.triangle_of(w);
      return true;
    }
    mesh_.pop_vertex();
    return false;
  };
  for (GridPoint p : layer_) insert(p);
  // Lattice rows in order; each row starts its walk from the previous row's first point.
  std::uint32_t row_hint = hint;
  for (std::size_t r = 0; r + 1 < lattice_row_start_.size(); ++r) {
    hint = row_hint;
    bool first = true;
    for (std::uint32_t k = lattice_row_start_[r]; k < lattice_row_start_[r + 1]; ++k) {
      if (insert(lattice_[k]) && first) {
        row_hint = hint;
        first = false;
      }
    }
  }

  Result<std::uint64_t> repaired = repair(plan);
  GRAIN_TRY(repaired);
  steiner_count = repaired.value();

  final_points_.clear();
  for (std::uint32_t v = 0; v < mesh_.vertex_count(); ++v) final_points_.push_back(mesh_.point(v));
  final_tris_.clear();
  for (const Mesh2d::Tri& tri : mesh_.triangles()) final_tris_.push_back(tri.v);
  optimiser_.run(final_points_, first_interior_, final_tris_, target_squared_);

  position_.resize(first_interior_);
  for (std::size_t v = first_interior_; v < final_points_.size(); ++v) position_.push_back(to_3d(plan, final_points_[v]));
  for (const auto& tri : final_tris_) out.push_back(Triangle{{position_[tri[0]], position_[tri[1]], position_[tri[2]]}});
  return true;
}

}  // namespace grain::detail
