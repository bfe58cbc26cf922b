// The pull direction search (pull_direction.hpp).
#include "grain/core/pull_direction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace grain {

namespace {

constexpr double kUnitsPerMm2 = 4294967296.0;  // 2^32
constexpr double kDegree = std::numbers::pi / 180.0;
constexpr double kTieWeight = 1e-3;

// Sine of the required draft: a face needs reduced depth when |n·d| is below it.
double required_sine(double required_draft_deg) { return std::sin(std::clamp(required_draft_deg, 0.0, 90.0) * kDegree); }

// Two unit vectors completing d (unit) to a right-handed frame.
std::array<Vec3d, 2> plane_basis(Vec3d d) {
  const Vec3d a = std::abs(d.x) < 0.6 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
  const Vec3d u = normalized(cross(a, d));
  return {u, cross(d, u)};
}

// The direction `step_rad` away from d towards angle phi in d's tangent plane.
Vec3d tilted(Vec3d d, double step_rad, double phi) {
  const auto [a, b] = plane_basis(d);
  return normalized(d + (a * std::cos(phi) + b * std::sin(phi)) * std::tan(step_rad));
}

// Points of a Fibonacci lattice on the sphere, those on the canonical hemisphere.
std::vector<Vec3d> hemisphere_grid(int sphere_points) {
  std::vector<Vec3d> out;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < sphere_points; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / sphere_points;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Vec3d p{r * std::cos(golden * i), r * std::sin(golden * i), z};
    if (canonical_pull(p) == p) out.push_back(p);
  }
  return out;
}

// Pattern search from d: the best of 8 tilts at the current step, halving the step when none improves.
Vec3d refine(const std::vector<NormalAreaHistogram::Cell>& cells, Vec3d d, double required_draft_deg, double total) {
  double best = histogram_pull_cost(cells, d, required_draft_deg).score(total);
  for (double step = 2.0 * kDegree; step >= 0.01 * kDegree;) {
    Vec3d next = d;
    for (int k = 0; k < 8; ++k) {
      const Vec3d trial = tilted(d, step, k * std::numbers::pi / 4);
      const double score = histogram_pull_cost(cells, trial, required_draft_deg).score(total);
      if (score < best) best = score, next = trial;
    }
    if (next == d) {
      step /= 2;
    } else {
      d = next;
    }
  }
  return canonical_pull(d);
}

bool within_deg(Vec3d a, Vec3d b, double deg) { return std::abs(dot(a, b)) >= std::cos(deg * kDegree); }

}  // namespace

AreaUnits area_units(double mm2) { return std::llround(mm2 * kUnitsPerMm2); }
double area_mm2(AreaUnits units) { return static_cast<double>(units) / kUnitsPerMm2; }

double PullCost::score(double total_mm2) const {
  return reduced_mm2 + undercut_mm2 + kTieWeight * (total_mm2 - facing_mm2);
}

double pull_draft_deg(Vec3d unit_normal, Vec3d d) {
  return std::asin(std::min(1.0, std::abs(dot(unit_normal, d)))) / kDegree;
}

NormalAreaHistogram::NormalAreaHistogram() : sums_(6 * kSide * kSide) {}

void NormalAreaHistogram::add(Vec3d n, double area) {
  if (!(area > 0) || !std::isfinite(area) || !(dot(n, n) > 0)) return;
  int axis = 0;
  for (int k = 1; k < 3; ++k) {
    if (std::abs(n[k]) > std::abs(n[axis])) axis = k;
  }
  const double major = std::abs(n[axis]);
  const auto cell_of = [&](double c) { return std::min(kSide - 1, static_cast<int>((c / major + 1) / 2 * kSide)); };
  const int face = 2 * axis + (n[axis] < 0 ? 1 : 0);
  const int a = cell_of(n[(axis + 1) % 3]), b = cell_of(n[(axis + 2) % 3]);
  Sum& s = sums_[(static_cast<std::size_t>(face) * kSide + b) * kSide + a];
  s.area += area_units(area);
  for (int k = 0; k < 3; ++k) s.normal[k] += area_units(area * n[k]);
}

void NormalAreaHistogram::merge(const NormalAreaHistogram& other) {
  for (std::size_t i = 0; i < sums_.size(); ++i) {
    sums_[i].area += other.sums_[i].area;
    for (int k = 0; k < 3; ++k) sums_[i].normal[k] += other.sums_[i].normal[k];
  }
}

std::vector<NormalAreaHistogram::Cell> NormalAreaHistogram::cells() const {
  std::vector<Cell> out;
  for (const Sum& s : sums_) {
    const Vec3d n = normalized(Vec3d{area_mm2(s.normal[0]), area_mm2(s.normal[1]), area_mm2(s.normal[2])});
    if (s.area > 0 && dot(n, n) > 0) out.push_back({n, area_mm2(s.area)});
  }
  return out;
}

double NormalAreaHistogram::total_mm2() const {
  AreaUnits total = 0;
  for (const Sum& s : sums_) total += s.area;
  return area_mm2(total);
}

PullCost histogram_pull_cost(const std::vector<NormalAreaHistogram::Cell>& cells, Vec3d d, double required_draft_deg) {
  const double needed = required_sine(required_draft_deg);
  PullCost cost;
  for (const NormalAreaHistogram::Cell& c : cells) {
    const double s = dot(c.normal, d);
    cost.facing_mm2 += c.area_mm2 * s;
    if (std::abs(s) < needed) cost.reduced_mm2 += c.area_mm2;
  }
  cost.facing_mm2 = std::abs(cost.facing_mm2);
  return cost;
}

Vec3d canonical_pull(Vec3d d) {
  for (const int k : {2, 1, 0}) {
    if (d[k] != 0) return d[k] > 0 ? d : d * -1.0;
  }
  return d;
}

std::vector<Vec3d> pull_candidates(const NormalAreaHistogram& histogram, double required_draft_deg, int optima) {
  const std::vector<NormalAreaHistogram::Cell> cells = histogram.cells();
  const double total = histogram.total_mm2();
  const std::vector<Vec3d> grid = hemisphere_grid(5600);
  std::vector<std::pair<double, std::size_t>> ranked;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    ranked.emplace_back(histogram_pull_cost(cells, grid[i], required_draft_deg).score(total), i);
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<Vec3d> seeds;
  for (const auto& entry : ranked) {
    if (static_cast<int>(seeds.size()) == optima) break;
    const Vec3d d = grid[entry.second];
    if (std::none_of(seeds.begin(), seeds.end(), [&](Vec3d s) { return within_deg(s, d, 10.0); })) seeds.push_back(d);
  }
  std::vector<Vec3d> out;
  for (const Vec3d seed : seeds) {
    const Vec3d d = refine(cells, seed, required_draft_deg, total);
    if (std::none_of(out.begin(), out.end(), [&](Vec3d o) { return within_deg(o, d, 0.5); })) out.push_back(d);
  }
  for (const Vec3d axis : {Vec3d{0, 0, 1}, Vec3d{0, 1, 0}, Vec3d{1, 0, 0}}) {
    if (std::none_of(out.begin(), out.end(), [&](Vec3d o) { return within_deg(o, axis, 0.01); })) out.push_back(axis);
  }
  return out;
}

PullRaster::PullRaster(Vec3d d, Vec3d box_min, Vec3d box_max, int cells) : d_(normalized(d)) {
  const auto [u, v] = plane_basis(d_);
  u_ = u, v_ = v;
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo, v_lo = u_lo, v_hi = -u_lo;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d p{corner & 1 ? box_max.x : box_min.x, corner & 2 ? box_max.y : box_min.y,
                  corner & 4 ? box_max.z : box_min.z};
    u_lo = std::min(u_lo, dot(p, u_)), u_hi = std::max(u_hi, dot(p, u_));
    v_lo = std::min(v_lo, dot(p, v_)), v_hi = std::max(v_hi, dot(p, v_));
  }
  const double extent = std::max(u_hi - u_lo, v_hi - v_lo);
  cell_ = extent > 0 ? extent / std::max(1, cells) : 1.0;
  u0_ = u_lo, v0_ = v_lo;
  nx_ = std::min(cells, static_cast<int>((u_hi - u_lo) / cell_)) + 1;
  ny_ = std::min(cells, static_cast<int>((v_hi - v_lo) / cell_)) + 1;
  high_.assign(static_cast<std::size_t>(nx_) * ny_, -std::numeric_limits<float>::infinity());
  low_.assign(high_.size(), std::numeric_limits<float>::infinity());
}

PullRaster PullRaster::empty_copy() const {
  PullRaster out = *this;
  std::fill(out.high_.begin(), out.high_.end(), -std::numeric_limits<float>::infinity());
  std::fill(out.low_.begin(), out.low_.end(), std::numeric_limits<float>::infinity());
  return out;
}

std::array<double, 3> PullRaster::local(Vec3f p) const {
  const Vec3d q = vec_cast<double>(p);
  return {(dot(q, u_) - u0_) / cell_, (dot(q, v_) - v0_) / cell_, dot(q, d_)};
}

void PullRaster::put(int i, int j, double h) {
  i = std::clamp(i, 0, nx_ - 1), j = std::clamp(j, 0, ny_ - 1);
  const std::size_t k = index(i, j);
  high_[k] = std::max(high_[k], static_cast<float>(h));
  low_[k] = std::min(low_[k], static_cast<float>(h));
}

void PullRaster::add(const Triangle& t) {
  const std::array<std::array<double, 3>, 3> p{local(t.v[0]), local(t.v[1]), local(t.v[2])};
  const double area2 = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]);
  bool covered_a_centre = false;
  if (std::abs(area2) > 1e-12) {
    const int i0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0][0], p[1][0], p[2][0]}) - 0.5)));
    const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor(std::max({p[0][0], p[1][0], p[2][0]}) - 0.5)));
    const int j0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0][1], p[1][1], p[2][1]}) - 0.5)));
    const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor(std::max({p[0][1], p[1][1], p[2][1]}) - 0.5)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const double x = i + 0.5 - p[0][0], y = j + 0.5 - p[0][1];
        const double w1 = (x * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * y) / area2;
        const double w2 = ((p[1][0] - p[0][0]) * y - x * (p[1][1] - p[0][1])) / area2;
        const double w0 = 1 - w1 - w2;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        put(i, j, w0 * p[0][2] + w1 * p[1][2] + w2 * p[2][2]);
        covered_a_centre = true;
      }
    }
  }
  if (!covered_a_centre) {
    for (const auto& q : p) put(static_cast<int>(std::floor(q[0])), static_cast<int>(std::floor(q[1])), q[2]);
  }
  const double cx = (p[0][0] + p[1][0] + p[2][0]) / 3, cy = (p[0][1] + p[1][1] + p[2][1]) / 3;
  put(static_cast<int>(std::floor(cx)), static_cast<int>(std::floor(cy)), (p[0][2] + p[1][2] + p[2][2]) / 3);
}

void PullRaster::merge(const PullRaster& other) {
  for (std::size_t k = 0; k < high_.size(); ++k) {
    high_[k] = std::max(high_[k], other.high_[k]);
    low_[k] = std::min(low_[k], other.low_[k]);
  }
}

bool PullRaster::covered(const Triangle& t, Vec3d n) const {
  const double s = dot(n, d_);
  if (std::abs(s) < 1e-9) return false;
  const std::array<std::array<double, 3>, 3> p{local(t.v[0]), local(t.v[1]), local(t.v[2])};
  const double cx = (p[0][0] + p[1][0] + p[2][0]) / 3, cy = (p[0][1] + p[1][1] + p[2][1]) / 3;
  const double ch = (p[0][2] + p[1][2] + p[2][2]) / 3;
  const int i = std::clamp(static_cast<int>(std::floor(cx)), 0, nx_ - 1);
  const int j = std::clamp(static_cast<int>(std::floor(cy)), 0, ny_ - 1);
  // The face's plane at the cell centre: h changes by -(n·u)/s per mm along u (and likewise along v).
  const double du = (i + 0.5 - cx) * cell_, dv = (j + 0.5 - cy) * cell_;
  const double h = ch - (du * dot(n, u_) + dv * dot(n, v_)) / s;
  // How far the plane can be off the raster's sample within one cell: the cell's diagonal times the slope, capped
  // (steeper faces are below any draft a grain needs and are never asked about).
  const double slope = std::sqrt(std::max(0.0, 1 - s * s)) / std::abs(s);
  const double tolerance = cell_ * (std::sqrt(2.0) * std::min(slope, 20.0) + 0.01);
  const std::size_t k = index(i, j);
  return s > 0 ? high_[k] > h + tolerance : low_[k] < h - tolerance;
}

void PullCensus::add(const Triangle& t, const PullRaster& raster, double required_draft_deg) {
  const Vec3d n = triangle_normal(t);
  const double area = triangle_area(t);
  if (!(area > 0) || !std::isfinite(area) || !(dot(n, n) > 0)) return;
  const AreaUnits units = area_units(area);
  const double s = std::abs(dot(n, raster.direction()));
  total += units;
  facing += area_units(area * dot(n, raster.direction()));
  if (s < required_sine(required_draft_deg)) {
    reduced += units;
  } else if (raster.covered(t, n)) {
    undercut += units;
    return;
  }
  const double draft = pull_draft_deg(n, raster.direction());
  std::size_t c = 0;
  while (c + 2 < kDraftClassEdgesDeg.size() && draft >= kDraftClassEdgesDeg[c + 1]) ++c;
  classes[c] += units;
}

void PullCensus::merge(const PullCensus& other) {
  reduced += other.reduced, undercut += other.undercut, facing += other.facing, total += other.total;
  for (std::size_t c = 0; c < classes.size(); ++c) classes[c] += other.classes[c];
}

PullCost PullCensus::cost() const {
  return {.reduced_mm2 = area_mm2(reduced), .undercut_mm2 = area_mm2(undercut), .facing_mm2 = std::abs(area_mm2(facing))};
}

}  // namespace grain
