// What a swatch element is (footprint, height, closed, height field) and the plane geometry the element quilting
// needs: convex hulls and their overlap.
#include "grain/core/swatch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "grain/core/union_find.hpp"

namespace grain {

namespace {

double cross2(Vec2d o, Vec2d a, Vec2d b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

Vec2d planar(Vec3f p) { return {p.x, p.y}; }

// Every directed edge once in each direction and no other use: closed and consistently oriented.
bool is_closed_oriented(const SwatchElement& e) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> directed;
  directed.reserve(3 * e.triangles.size());
  for (const TriangleIds& t : e.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (t[k] == t[(k + 1) % 3]) return false;
      directed.emplace_back(t[k], t[(k + 1) % 3]);
    }
  }
  std::sort(directed.begin(), directed.end());
  if (std::adjacent_find(directed.begin(), directed.end()) != directed.end()) return false;
  for (const auto& [a, b] : directed) {
    if (!std::binary_search(directed.begin(), directed.end(), std::pair{b, a})) return false;
  }
  return !directed.empty();
}

// Centroid of a polygon by its signed-area moments (the mean of its points when it has no area).
Vec2d polygon_centroid(std::span<const Vec2d> poly) {
  double a = 0, cx = 0, cy = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2d p = poly[i], q = poly[(i + 1) % poly.size()];
    const double w = p.x * q.y - q.x * p.y;
    a += w;
    cx += (p.x + q.x) * w;
    cy += (p.y + q.y) * w;
  }
  if (std::abs(a) > 0) return {cx / (3 * a), cy / (3 * a)};
  Vec2d mean;
  for (Vec2d p : poly) mean = mean + p * (1.0 / static_cast<double>(poly.size()));
  return mean;
}

// The projections of two convex polygons onto the axis `n`.
std::pair<double, double> project(std::span<const Vec2d> poly, Vec2d n) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (Vec2d p : poly) {
    const double d = p.x * n.x + p.y * n.y;
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return {lo, hi};
}

// The largest separation of b from a along the unit edge normals of a.
double separation_along_edges(std::span<const Vec2d> a, std::span<const Vec2d> b) {
  double best = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec2d e = a[(i + 1) % a.size()] - a[i];
    const double len = std::hypot(e.x, e.y);
    if (len == 0) continue;
    const Vec2d n{e.y / len, -e.x / len};
    const auto [alo, ahi] = project(a, n);
    const auto [blo, bhi] = project(b, n);
    best = std::max({best, blo - ahi, alo - bhi});
  }
  return best;
}

}  // namespace

std::vector<Vec2d> convex_hull(std::vector<Vec2d> points) {
  std::sort(points.begin(), points.end(), [](Vec2d a, Vec2d b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Vec2d> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross2(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

double polygon_area(std::span<const Vec2d> polygon) {
  double twice = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Vec2d p = polygon[i], q = polygon[(i + 1) % polygon.size()];
    twice += p.x * q.y - q.x * p.y;
  }
  return 0.5 * twice;
}

double convex_polygon_gap(std::span<const Vec2d> a, std::span<const Vec2d> b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  return std::max(separation_along_edges(a, b), separation_along_edges(b, a));
}

bool convex_polygons_overlap(std::span<const Vec2d> a, std::span<const Vec2d> b, double clearance_mm) {
  return convex_polygon_gap(a, b) < clearance_mm;
}

bool convex_polygon_contains(std::span<const Vec2d> polygon, Vec2d p) {
  if (polygon.size() < 3) return false;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    if (cross2(polygon[i], polygon[(i + 1) % polygon.size()], p) < 0) return false;
  }
  return true;
}

bool is_base_face(const SwatchElement& element, const TriangleIds& face, double base_tolerance_mm) {
  return std::abs(element.positions[face[0]].z) <= base_tolerance_mm &&
         std::abs(element.positions[face[1]].z) <= base_tolerance_mm &&
         std::abs(element.positions[face[2]].z) <= base_tolerance_mm;
}

ElementShape measure_element(const SwatchElement& element, double base_tolerance_mm) {
  ElementShape s;
  s.triangle_count = element.triangles.size();
  if (element.positions.empty() || element.triangles.empty()) return s;
  std::vector<Vec2d> projected;
  projected.reserve(element.positions.size());
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  s.bbox_min = {zmin, zmin};
  s.bbox_max = {zmax, zmax};
  for (Vec3f p : element.positions) {
    projected.push_back(planar(p));
    zmin = std::min<double>(zmin, p.z);
    zmax = std::max<double>(zmax, p.z);
    s.bbox_min = {std::min<double>(s.bbox_min.x, p.x), std::min<double>(s.bbox_min.y, p.y)};
    s.bbox_max = {std::max<double>(s.bbox_max.x, p.x), std::max<double>(s.bbox_max.y, p.y)};
  }
  s.min_z_mm = zmin;
  s.height_mm = zmax;
  s.stands_on_base = std::abs(zmin) <= base_tolerance_mm;
  s.footprint = convex_hull(std::move(projected));
  s.footprint_area_mm2 = polygon_area(s.footprint);
  s.centre = polygon_centroid(s.footprint);
  s.is_closed = is_closed_oriented(element);

  // Zhou 2006 §5 embeds elements along the base normal: single-valued means every down-facing face is on the base
  // and the top covers the footprint exactly once.
  double up_area = 0;
  bool down_only_on_base = true;
  for (const TriangleIds& t : element.triangles) {
    const Vec3f a = element.positions[t[0]], b = element.positions[t[1]], c = element.positions[t[2]];
    const double projected_area = 0.5 * cross2(planar(a), planar(b), planar(c));
    const bool on_base = is_base_face(element, t, base_tolerance_mm);
    if (projected_area > 0) {
      up_area += projected_area;
    } else if (projected_area < 0) {
      if (on_base) {
        s.base_area_mm2 -= projected_area;
      } else {
        down_only_on_base = false;
      }
    }
  }
  s.is_height_field = s.is_closed && s.stands_on_base && down_only_on_base && s.base_area_mm2 > 0 &&
                      std::abs(up_area - s.base_area_mm2) <= 1e-6 * s.base_area_mm2;
  return s;
}

Result<Swatch> swatch_from_mesh(const WeldedMesh& mesh) {
  if (mesh.triangles.empty()) return error_in(ErrorCode::InvalidArgument, "swatch", "has no triangles");
  const std::size_t n = mesh.positions.size();
  UnionFind sets(n);
  for (const TriangleIds& t : mesh.triangles) {
    sets.unite(t[0], t[1]);
    sets.unite(t[1], t[2]);
  }
  Swatch swatch;
  std::vector<std::uint32_t> element_of_root(n, UnionFind::kUnset);
  std::vector<std::uint32_t> local_id(n, UnionFind::kUnset);
  Vec2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  Vec2d hi{-lo.x, -lo.y};
  for (const TriangleIds& t : mesh.triangles) {
    const std::uint32_t root = sets.find(t[0]);
    if (element_of_root[root] == UnionFind::kUnset) {
      element_of_root[root] = static_cast<std::uint32_t>(swatch.elements.size());
      swatch.elements.emplace_back();
    }
    SwatchElement& e = swatch.elements[element_of_root[root]];
    TriangleIds local{};
    for (int k = 0; k < 3; ++k) {
      if (local_id[t[k]] == UnionFind::kUnset) {
        local_id[t[k]] = static_cast<std::uint32_t>(e.positions.size());
        const Vec3f p = mesh.positions[t[k]];
        e.positions.push_back(p);
        lo = {std::min<double>(lo.x, p.x), std::min<double>(lo.y, p.y)};
        hi = {std::max<double>(hi.x, p.x), std::max<double>(hi.y, p.y)};
      }
      local[k] = local_id[t[k]];
    }
    e.triangles.push_back(local);
  }
  swatch.origin = lo;
  swatch.size = hi - lo;
  return swatch;
}

double element_spacing_mm(const Swatch& swatch) {
  if (swatch.elements.empty()) return 0.0;
  return std::sqrt(swatch.size.x * swatch.size.y / static_cast<double>(swatch.elements.size()));
}

SwatchElement translated_element(const SwatchElement& element, Vec2d by) {
  SwatchElement out = element;
  for (Vec3f& p : out.positions) {
    p.x = static_cast<float>(static_cast<double>(p.x) + by.x);
    p.y = static_cast<float>(static_cast<double>(p.y) + by.y);
  }
  return out;
}

WeldedMesh swatch_mesh(const Swatch& swatch) {
  WeldedMesh mesh;
  for (const SwatchElement& e : swatch.elements) {
    const auto base = static_cast<std::uint32_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), e.positions.begin(), e.positions.end());
    for (const TriangleIds& t : e.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  return mesh;
}

}  // namespace grain
