// Smallest enclosing cone of unit directions (Welzl's randomised incremental algorithm on the sphere) and the
// convex-hull reduction in the gnomonic projection that lets a streaming stage keep only a few directions per tile.
#include "grain/core/direction_cone.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

#include "grain/core/normal_bins.hpp"

namespace grain {

namespace {

using Bits = std::array<std::uint64_t, 3>;

Bits bits_of(const Vec3d& v) {
  return {std::bit_cast<std::uint64_t>(v.x), std::bit_cast<std::uint64_t>(v.y), std::bit_cast<std::uint64_t>(v.z)};
}

// A cone with the directions that define it (1 to 3).
struct Support {
  DirectionCone cone;
  std::array<Vec3d, 3> points{};
  int count = 0;
};

// Directions on the cone's rim count as inside: the tolerance absorbs the rounding of the rim's construction.
constexpr double kInsideTolerance = 1e-12;

bool holds(const DirectionCone& cone, const Vec3d& d) {
  return angle_between(cone.axis, d) <= cone.half_angle_rad + kInsideTolerance;
}

Support cone_of(const Vec3d& a) { return {{a, 0.0}, {a, {}, {}}, 1}; }

// The cone whose diameter joins a and b; nullopt when they are (nearly) opposite.
std::optional<Support> cone_of(const Vec3d& a, const Vec3d& b) {
  const Vec3d mid = a + b;
  if (norm(mid) < 1e-12) return std::nullopt;
  const Vec3d axis = normalized(mid);
  return Support{{axis, std::max(angle_between(axis, a), angle_between(axis, b))}, {a, b, {}}, 2};
}

// The cone whose rim passes through a, b and c: its axis is normal to their plane, on their side. nullopt when the
// three are (nearly) on one great circle, or the cone would not be narrower than a hemisphere.
std::optional<Support> cone_of(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  Vec3d n = cross(b - a, c - a);
  const double length = norm(n);
  if (!(length > 1e-300)) return std::nullopt;
  n = n / length;
  if (dot(n, a) < 0) n = n * -1.0;
  const double angle = std::max({angle_between(n, a), angle_between(n, b), angle_between(n, c)});
  if (!(angle < 3.14159265358979323846 / 2)) return std::nullopt;
  return Support{{n, angle}, {a, b, c}, 3};
}

// splitmix64: a fixed, portable sequence for the shuffle (std::shuffle's draws differ between libraries).
std::uint64_t next_random(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// The cone from `s`'s support points in the order of their bits: the same bits for the same support set.
std::optional<DirectionCone> canonical(Support s) {
  // Insertion sort of at most three (std::sort over a run-time prefix of the array trips -Warray-bounds in GCC 12).
  for (int i = 1; i < s.count; ++i) {
    for (int j = i; j > 0 && bits_of(s.points[j]) < bits_of(s.points[j - 1]); --j) {
      std::swap(s.points[j], s.points[j - 1]);
    }
  }
  if (s.count == 1) return cone_of(s.points[0]).cone;
  if (s.count == 2) {
    const auto two = cone_of(s.points[0], s.points[1]);
    return two ? std::optional(two->cone) : std::nullopt;
  }
  const auto three = cone_of(s.points[0], s.points[1], s.points[2]);
  return three ? std::optional(three->cone) : std::nullopt;
}

}  // namespace

constexpr double kHalfPi = 3.14159265358979323846 / 2;

std::optional<DirectionCone> smallest_enclosing_cone(std::span<const Vec3d> directions) {
  std::vector<Vec3d> p;
  p.reserve(directions.size());
  for (const Vec3d& d : directions) {
    const Vec3d u = normalized(d);
    if (u != Vec3d{}) p.push_back(u);
  }
  if (p.empty()) return std::nullopt;
  std::sort(p.begin(), p.end(), [](const Vec3d& a, const Vec3d& b) { return bits_of(a) < bits_of(b); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  std::uint64_t state = 0x5eed;
  for (std::size_t i = p.size(); i > 1; --i) std::swap(p[i - 1], p[next_random(state) % i]);

  // Welzl's algorithm is expected linear on shuffled points. Near-degenerate rims (many normals on one small circle,
  // as on a cone or cylinder) make three-point cones ill-conditioned, points keep failing the rim tolerance, and it
  // degrades towards cubic: past this many steps it gives up and the caller falls back (to the mean normal).
  const std::uint64_t step_limit = 64 * static_cast<std::uint64_t>(p.size()) + 4096;
  std::uint64_t steps = 0;
  Support s = cone_of(p[0]);
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (holds(s.cone, p[i])) continue;
    s = cone_of(p[i]);
    for (std::size_t j = 0; j < i; ++j) {
      if (holds(s.cone, p[j])) continue;
      const auto two = cone_of(p[i], p[j]);
      if (!two) return std::nullopt;
      s = *two;
      for (std::size_t k = 0; k < j; ++k) {
        if (holds(s.cone, p[k])) continue;
        if (++steps > step_limit) return std::nullopt;
        const auto three = cone_of(p[i], p[j], p[k]);
        if (!three) return std::nullopt;
        s = *three;
        // Every cone met here encloses a subset with some points on its rim, so it is no wider than the answer:
        // once one reaches 90° there is no answer, and near-great-circle normals (a cylinder's) would otherwise
        // keep failing the rounding tolerance in every loop (cubic time; 21 s on fandisk.obj).
        if (!(s.cone.half_angle_rad < kHalfPi)) return std::nullopt;
      }
      if (!(s.cone.half_angle_rad < kHalfPi)) return std::nullopt;
    }
  }
  auto cone = canonical(s);
  if (!cone || !(cone->half_angle_rad < kHalfPi)) return std::nullopt;
  // The canonical recomputation may move the rim by rounding; widen it to hold every direction.
  for (const Vec3d& d : p) cone->half_angle_rad = std::max(cone->half_angle_rad, angle_between(cone->axis, d));
  return cone;
}

namespace {

// Akl and Toussaint's throw-away step: the points extreme in eight directions span a convex polygon inside the
// hull, and a point strictly inside it is no hull vertex. On the many near-equal normals of a refined face this
// leaves the sort a handful of points.
template <class Point, class Turn>
void drop_inside_extremes(std::vector<Point>& points, const Turn& turn) {
  if (points.size() < 16) return;
  // Extremes of x, x + y, y, y - x, -x, -x - y, -y, x - y: counter-clockwise around the set.
  const std::array<std::pair<double, double>, 8> dirs = {
      {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}}};
  std::array<std::size_t, 8> extreme{};
  for (std::size_t k = 0; k < 8; ++k) {
    const auto [dx, dy] = dirs[k];
    for (std::size_t i = 1; i < points.size(); ++i) {
      if (dx * points[i].x + dy * points[i].y > dx * points[extreme[k]].x + dy * points[extreme[k]].y) extreme[k] = i;
    }
  }
  std::vector<Point> polygon;
  for (const std::size_t i : extreme) {
    const Point& p = points[i];
    if (polygon.empty() || p.x != polygon.back().x || p.y != polygon.back().y) polygon.push_back(p);
  }
  while (polygon.size() > 1 && polygon.front().x == polygon.back().x && polygon.front().y == polygon.back().y) {
    polygon.pop_back();
  }
  if (polygon.size() < 3) return;
  const auto strictly_inside = [&](const Point& p) {
    for (std::size_t k = 0; k < polygon.size(); ++k) {
      if (!(turn(polygon[k], polygon[(k + 1) % polygon.size()], p) > 0)) return false;
    }
    return true;
  };
  points.erase(std::remove_if(points.begin(), points.end(), strictly_inside), points.end());
}

}  // namespace

std::vector<Vec3d> cone_support_candidates(std::span<const Vec3d> directions, Vec3d centre) {
  const Vec3d c = normalized(centre);
  // Any orthonormal tangent basis at c will do: convexity does not depend on it.
  const Vec3d r = std::abs(c.x) > 0.9 ? Vec3d{0, 1, 0} : Vec3d{1, 0, 0};
  const Vec3d e1 = normalized(r - c * dot(r, c));
  const Vec3d e2 = cross(c, e1);
  const double min_cos = std::cos(kGnomonicLimitRad);

  struct Projected {
    double x, y;
    std::size_t index;
  };
  std::vector<Projected> points;
  std::vector<Vec3d> out;
  points.reserve(directions.size());
  for (std::size_t i = 0; i < directions.size(); ++i) {
    const Vec3d d = normalized(directions[i]);
    if (d == Vec3d{}) continue;
    const double h = dot(d, c);
    if (h < min_cos * norm(d)) {
      out.push_back(d);
      continue;
    }
    points.push_back({dot(d, e1) / h, dot(d, e2) / h, i});
  }
  const auto turn = [](const Projected& o, const Projected& a, const Projected& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  drop_inside_extremes(points, turn);
  std::sort(points.begin(), points.end(), [](const Projected& a, const Projected& b) {
    return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.index < b.index);
  });
  points.erase(std::unique(points.begin(), points.end(),
                           [](const Projected& a, const Projected& b) { return a.x == b.x && a.y == b.y; }),
               points.end());
  // Andrew's monotone chain; collinear points are dropped (they lie on a hull edge, inside any cone of its ends).
  std::vector<Projected> hull;
  if (points.size() <= 2) {
    hull.swap(points);  // (not a copy: GCC 12 at -O3 warns falsely of a bad free in the copy)
  } else {
    hull.reserve(2 * points.size());
    for (int pass = 0; pass < 2; ++pass) {
      const std::size_t floor = hull.size();
      for (std::size_t k = 0; k < points.size(); ++k) {
        const Projected& pt = pass == 0 ? points[k] : points[points.size() - 1 - k];
        while (hull.size() >= floor + 2 && turn(hull[hull.size() - 2], hull.back(), pt) <= 0) hull.pop_back();
        hull.push_back(pt);
      }
      hull.pop_back();  // the last point of each chain starts the other
    }
  }
  for (const Projected& h : hull) out.push_back(normalized(directions[h.index]));
  return out;
}

}  // namespace grain
