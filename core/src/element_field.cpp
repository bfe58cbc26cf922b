// Surface samples of elements and the clamped distance field of Zhou 2006 §4.2's matching.
#include "element_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace grain::element_detail {

namespace {

Vec3d to_double(Vec3f p) { return vec_cast<double>(p); }


// The closest point of segment [a, b] to p, as squared distance.
double point_segment_distance2(Vec3d p, Vec3d a, Vec3d b) {
  const Vec3d ab = b - a;
  const double len2 = dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  const Vec3d d = p - (a + ab * t);
  return dot(d, d);
}

std::int8_t quantise_unit(double v) { return static_cast<std::int8_t>(std::lround(std::clamp(v, -1.0, 1.0) * 127.0)); }

}  // namespace

double point_triangle_distance2(Vec3d p, Vec3d a, Vec3d b, Vec3d c) {
  const Vec3d n = cross(b - a, c - a);
  const double n2 = dot(n, n);
  if (n2 > 0) {
    // Inside the prism over the triangle the plane distance is the distance; else the nearest edge is.
    const bool inside = dot(cross(b - a, p - a), n) >= 0 && dot(cross(c - b, p - b), n) >= 0 &&
                        dot(cross(a - c, p - c), n) >= 0;
    if (inside) {
      const double h = dot(p - a, n);
      return h * h / n2;
    }
  }
  return std::min({point_segment_distance2(p, a, b), point_segment_distance2(p, b, c), point_segment_distance2(p, c, a)});
}

std::vector<SurfaceSample> element_samples(const SwatchElement& element, std::size_t max_samples) {
  std::vector<SurfaceSample> all(element.positions.size());
  for (const TriangleIds& t : element.triangles) {
    if (is_base_face(element, t)) continue;
    const Vec3f a = element.positions[t[0]], b = element.positions[t[1]], c = element.positions[t[2]];
    const Vec3d n = cross(to_double(b) - to_double(a), to_double(c) - to_double(a));  // twice the area
    const double area = 0.5 * norm(n);
    for (std::uint32_t v : t) {
      all[v].weight += area / 3.0;
      all[v].normal += n;
    }
  }
  std::vector<SurfaceSample> visible;
  double total = 0;
  for (std::size_t v = 0; v < all.size(); ++v) {
    if (all[v].weight <= 0) continue;
    all[v].position = to_double(element.positions[v]);
    all[v].normal = normalized(all[v].normal);
    total += all[v].weight;
    visible.push_back(all[v]);
  }
  if (visible.size() <= max_samples || max_samples == 0) return visible;
  const std::size_t stride = (visible.size() + max_samples - 1) / max_samples;
  std::vector<SurfaceSample> kept;
  double kept_total = 0;
  for (std::size_t i = 0; i < visible.size(); i += stride) {
    kept.push_back(visible[i]);
    kept_total += visible[i].weight;
  }
  for (SurfaceSample& s : kept) s.weight *= total / kept_total;
  return kept;
}

DistanceField::DistanceField(const Grid& grid) : grid_(grid) {
  const std::int64_t n = grid.count[0] * grid.count[1] * grid.count[2];
  voxels_.assign(static_cast<std::size_t>(n), Voxel{static_cast<float>(grid.clamp_mm), {0, 0, 0}});
}

void DistanceField::rasterise(Vec3d a, Vec3d b, Vec3d c, Vec3d normal) {
  const Vec3d box_lo = component_min(component_min(a, b), c) - Vec3d{1, 1, 1} * grid_.clamp_mm;
  const Vec3d box_hi = component_max(component_max(a, b), c) + Vec3d{1, 1, 1} * grid_.clamp_mm;
  std::array<std::int64_t, 3> first{}, last{};
  for (int k = 0; k < 3; ++k) {
    const double from = box_lo[k], to = box_hi[k];
    // Voxel i's centre is origin + (i + 0.5) * step.
    first[k] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil((from - grid_.origin[k]) / grid_.step[k] - 0.5)));
    last[k] = std::min<std::int64_t>(grid_.count[k] - 1,
                                     static_cast<std::int64_t>(std::floor((to - grid_.origin[k]) / grid_.step[k] - 0.5)));
    if (first[k] > last[k]) return;
  }
  const double clamp2 = grid_.clamp_mm * grid_.clamp_mm;
  const std::array<std::int8_t, 3> packed{quantise_unit(normal.x), quantise_unit(normal.y), quantise_unit(normal.z)};
  for (std::int64_t z = first[2]; z <= last[2]; ++z) {
    for (std::int64_t y = first[1]; y <= last[1]; ++y) {
      for (std::int64_t x = first[0]; x <= last[0]; ++x) {
        const Vec3d p{grid_.origin.x + (static_cast<double>(x) + 0.5) * grid_.step.x,
                      grid_.origin.y + (static_cast<double>(y) + 0.5) * grid_.step.y,
                      grid_.origin.z + (static_cast<double>(z) + 0.5) * grid_.step.z};
        const double d2 = point_triangle_distance2(p, a, b, c);
        if (d2 >= clamp2) continue;
        Voxel& v = voxels_[static_cast<std::size_t>(index(x, y, z))];
        const auto d = static_cast<float>(std::sqrt(d2));
        if (d < v.distance) v = Voxel{d, packed};
      }
    }
  }
}

void DistanceField::clear(std::array<std::int64_t, 2> lo, std::array<std::int64_t, 2> hi) {
  const std::int64_t x0 = std::max<std::int64_t>(0, lo[0]), x1 = std::min(grid_.count[0], hi[0]);
  const std::int64_t y0 = std::max<std::int64_t>(0, lo[1]), y1 = std::min(grid_.count[1], hi[1]);
  for (std::int64_t z = 0; z < grid_.count[2]; ++z) {
    for (std::int64_t y = y0; y < y1; ++y) {
      for (std::int64_t x = x0; x < x1; ++x) {
        voxels_[static_cast<std::size_t>(index(x, y, z))] = Voxel{static_cast<float>(grid_.clamp_mm), {0, 0, 0}};
      }
    }
  }
}

void DistanceField::combine(const DistanceField& block, std::array<std::int64_t, 2> at, std::array<std::int64_t, 2> lo,
                            std::array<std::int64_t, 2> hi) {
  GRAIN_ASSERT(block.grid_.count[2] == grid_.count[2]);
  const std::int64_t x0 = std::max({std::int64_t{0}, lo[0], at[0]});
  const std::int64_t x1 = std::min({grid_.count[0], hi[0], at[0] + block.grid_.count[0]});
  const std::int64_t y0 = std::max({std::int64_t{0}, lo[1], at[1]});
  const std::int64_t y1 = std::min({grid_.count[1], hi[1], at[1] + block.grid_.count[1]});
  for (std::int64_t z = 0; z < grid_.count[2]; ++z) {
    for (std::int64_t y = y0; y < y1; ++y) {
      for (std::int64_t x = x0; x < x1; ++x) {
        const Voxel& from = block.voxels_[static_cast<std::size_t>(block.index(x - at[0], y - at[1], z))];
        Voxel& to = voxels_[static_cast<std::size_t>(index(x, y, z))];
        if (from.distance < to.distance) to = from;
      }
    }
  }
}

std::array<std::int64_t, 3> DistanceField::voxel_of(Vec3d p) const {
  std::array<std::int64_t, 3> v{};
  for (int k = 0; k < 3; ++k) {
    const double f = std::floor((p[k] - grid_.origin[k]) / grid_.step[k]);
    // Far outside (or NaN): one voxel beyond the box, which reads as the clamp.
    v[static_cast<std::size_t>(k)] = f >= 0 && f < static_cast<double>(grid_.count[k]) ? static_cast<std::int64_t>(f)
                                     : (f >= 0 ? grid_.count[k] : -1);
  }
  return v;
}

ElementBlock element_block(const SwatchElement& element, const DistanceField::Grid& lattice) {
  Vec2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2d hi{-lo.x, -lo.y};
  for (Vec3f p : element.positions) {
    lo = {std::min<double>(lo.x, p.x), std::min<double>(lo.y, p.y)};
    hi = {std::max<double>(hi.x, p.x), std::max<double>(hi.y, p.y)};
  }
  const auto first = [&](double v, int k) {
    return static_cast<std::int64_t>(std::floor((v - lattice.clamp_mm - lattice.origin[k]) / lattice.step[k]));
  };
  const auto last = [&](double v, int k) {
    return static_cast<std::int64_t>(std::ceil((v + lattice.clamp_mm - lattice.origin[k]) / lattice.step[k]));
  };
  ElementBlock block{DistanceField(DistanceField::Grid{}), {first(lo.x, 0), first(lo.y, 1)}};
  DistanceField::Grid grid = lattice;
  grid.origin = {lattice.origin.x + static_cast<double>(block.at[0]) * lattice.step.x,
                 lattice.origin.y + static_cast<double>(block.at[1]) * lattice.step.y, lattice.origin.z};
  grid.count = {std::max<std::int64_t>(1, last(hi.x, 0) - block.at[0]), std::max<std::int64_t>(1, last(hi.y, 1) - block.at[1]),
                lattice.count[2]};
  block.field = DistanceField(grid);
  for (const TriangleIds& t : element.triangles) {
    if (is_base_face(element, t)) continue;
    const Vec3f a = element.positions[t[0]], b = element.positions[t[1]], c = element.positions[t[2]];
    const Vec3d da = to_double(a), db = to_double(b), dc = to_double(c);
    const Vec3d n = normalized(cross(db - da, dc - da));
    if (n == Vec3d{}) continue;
    block.field.rasterise(da, db, dc, n);
  }
  return block;
}

}  // namespace grain::element_detail
