// Zhou 2006 §5 on curved surfaces: breadth-first patches, their discrete conformal map with a free boundary
// (Desbrun et al. 2002; Lévy et al. 2002's least-squares form), and the embedding of parameter points in the shell.
#include "grain/core/conformal_map.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <utility>

namespace grain {

namespace {

double area_of(const SurfaceMesh& m, const TriangleIds& t) {
  return 0.5 * norm(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
}

double uv_area(std::span<const Vec2d> uv, const TriangleIds& t) {
  const Vec2d a = uv[t[0]], b = uv[t[1]], c = uv[t[2]];
  return 0.5 * ((b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x));
}

using Edge = std::pair<std::uint32_t, std::uint32_t>;

// Every undirected edge once, (smaller id, larger id) in order, with how many triangles use it.
std::vector<std::pair<Edge, int>> edge_uses(const SurfaceMesh& m) {
  std::vector<Edge> sides;
  sides.reserve(3 * m.triangles.size());
  for (const TriangleIds& t : m.triangles) {
    for (int k = 0; k < 3; ++k) sides.push_back(std::minmax(t[k], t[(k + 1) % 3]));
  }
  std::sort(sides.begin(), sides.end());
  std::vector<std::pair<Edge, int>> out;
  for (const Edge& e : sides) {
    if (out.empty() || out.back().first != e) out.push_back({e, 0});
    ++out.back().second;
  }
  return out;
}

// The boundary vertices (ends of edges used by one triangle), in id order.
std::vector<std::uint32_t> boundary_vertices(const SurfaceMesh& m) {
  std::vector<std::uint32_t> out;
  for (const auto& [edge, count] : edge_uses(m)) {
    if (count == 1) {
      out.push_back(edge.first);
      out.push_back(edge.second);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Two boundary vertices far apart: the farthest from the first, then the farthest from that one.
std::pair<std::uint32_t, std::uint32_t> pinned_pair(const SurfaceMesh& m, const std::vector<std::uint32_t>& boundary) {
  const auto farthest = [&](std::uint32_t from) {
    std::uint32_t best = from;
    double best_d = -1;
    for (std::uint32_t v : boundary) {
      const Vec3d d = m.positions[v] - m.positions[from];
      if (dot(d, d) > best_d) {
        best_d = dot(d, d);
        best = v;
      }
    }
    return best;
  };
  const std::uint32_t a = farthest(boundary.front());
  return {a, farthest(a)};
}

// Euler characteristic V - E + F of the patch (1 for a disc).
std::int64_t euler_characteristic(const SurfaceMesh& m) {
  std::vector<std::uint8_t> used(m.positions.size(), 0);
  for (const TriangleIds& t : m.triangles) {
    for (std::uint32_t v : t) used[v] = 1;
  }
  const auto v = std::count(used.begin(), used.end(), 1);
  return static_cast<std::int64_t>(v) - static_cast<std::int64_t>(edge_uses(m).size()) +
         static_cast<std::int64_t>(m.triangles.size());
}

}  // namespace

Result<ConformalMap> conformal_map(const SurfaceMesh& patch) {
  const std::size_t n = patch.positions.size();
  if (patch.triangles.empty()) return error_in(ErrorCode::InvalidArgument, "conformal map", "the patch has no triangle");
  for (const TriangleIds& t : patch.triangles) {
    if (t[0] >= n || t[1] >= n || t[2] >= n) {
      return error_in(ErrorCode::InvalidArgument, "conformal map", "a vertex id is out of range");
    }
  }
  const std::vector<std::uint32_t> boundary = boundary_vertices(patch);
  if (boundary.size() < 2) return error_in(ErrorCode::InvalidArgument, "conformal map", "the patch has no boundary");
  const auto [pin_a, pin_b] = pinned_pair(patch, boundary);
  const double pin_distance = norm(patch.positions[pin_b] - patch.positions[pin_a]);

  // Unknowns: u then v of every vertex but the two pinned ones.
  std::vector<std::int64_t> unknown(n, -1);
  std::int64_t count = 0;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (v != pin_a && v != pin_b) unknown[v] = count++;
  }
  std::vector<Vec2d> pinned(n);
  pinned[pin_a] = {0, 0};
  pinned[pin_b] = {pin_distance, 0};

  // Two rows per triangle, the Cauchy-Riemann residuals u_x - v_y and u_y + v_x weighted by sqrt(area), in the
  // triangle's own frame: gradient of the hat function of corner j = R90(opposite edge) / (2 area).
  std::vector<Eigen::Triplet<double>> entries;
  std::vector<double> rhs;
  std::int64_t row = 0;
  for (const TriangleIds& t : patch.triangles) {
    const Vec3d a = patch.positions[t[0]], b = patch.positions[t[1]], c = patch.positions[t[2]];
    const Vec3d e1 = normalized(b - a);
    const Vec3d normal = normalized(cross(b - a, c - a));
    if (e1 == Vec3d{} || normal == Vec3d{}) continue;
    const Vec3d e2 = cross(normal, e1);
    const std::array<Vec2d, 3> p{Vec2d{0, 0}, Vec2d{dot(b - a, e1), 0}, Vec2d{dot(c - a, e1), dot(c - a, e2)}};
    const double area = 0.5 * (p[1].x * p[2].y - p[1].y * p[2].x);
    if (!(area > 0)) continue;
    const double w = 1.0 / (2.0 * std::sqrt(area));
    double b1 = 0, b2 = 0;
    for (int j = 0; j < 3; ++j) {
      const Vec2d e = p[static_cast<std::size_t>((j + 2) % 3)] - p[static_cast<std::size_t>((j + 1) % 3)];
      // Row 1: -e.y u_j - e.x v_j; row 2: e.x u_j - e.y v_j (times w).
      const double cu1 = -e.y * w, cv1 = -e.x * w, cu2 = e.x * w, cv2 = -e.y * w;
      const std::uint32_t v = t[static_cast<std::size_t>(j)];
      if (unknown[v] >= 0) {
        entries.emplace_back(row, unknown[v], cu1);
        entries.emplace_back(row, count + unknown[v], cv1);
        entries.emplace_back(row + 1, unknown[v], cu2);
        entries.emplace_back(row + 1, count + unknown[v], cv2);
      } else {
        b1 -= cu1 * pinned[v].x + cv1 * pinned[v].y;
        b2 -= cu2 * pinned[v].x + cv2 * pinned[v].y;
      }
    }
    rhs.push_back(b1);
    rhs.push_back(b2);
    row += 2;
  }
  ConformalMap map;
  map.uv.assign(n, Vec2d{});
  map.uv[pin_a] = pinned[pin_a];
  map.uv[pin_b] = pinned[pin_b];
  if (count > 0) {
    Eigen::SparseMatrix<double> a(row, 2 * count);
    a.setFromTriplets(entries.begin(), entries.end());
    const Eigen::VectorXd b = Eigen::Map<const Eigen::VectorXd>(rhs.data(), static_cast<Eigen::Index>(rhs.size()));
    const Eigen::SparseMatrix<double> normal_matrix = a.transpose() * a;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal_matrix);
    if (solver.info() != Eigen::Success) {
      return error_in(ErrorCode::Internal, "conformal map", "the normal equations could not be factored");
    }
    const Eigen::VectorXd x = solver.solve(a.transpose() * b);
    if (solver.info() != Eigen::Success) return error_in(ErrorCode::Internal, "conformal map", "the solve failed");
    for (std::uint32_t v = 0; v < n; ++v) {
      if (unknown[v] >= 0) map.uv[v] = {x[unknown[v]], x[count + unknown[v]]};
    }
  }
  // Scale so the parameter area equals the surface area, then each triangle's share of it.
  double surface = 0, parameter = 0;
  for (const TriangleIds& t : patch.triangles) {
    surface += area_of(patch, t);
    parameter += uv_area(map.uv, t);
  }
  if (parameter > 0 && surface > 0) {
    const double scale = std::sqrt(surface / parameter);
    for (Vec2d& p : map.uv) p = p * scale;
  }
  map.area_distortion.reserve(patch.triangles.size());
  for (const TriangleIds& t : patch.triangles) {
    const double s3 = area_of(patch, t), s2 = uv_area(map.uv, t);
    if (!(s2 > 0)) ++map.flipped_triangles;
    const double s = s3 > 0 && s2 > 0 ? s2 / s3 : 0;
    const double d = s > 0 ? std::max(s, 1 / s) - 1 : std::numeric_limits<double>::infinity();
    map.area_distortion.push_back(s3 > 0 ? d : 0);
    map.max_area_distortion = std::max(map.max_area_distortion, map.area_distortion.back());
  }
  return map;
}

std::vector<std::array<std::uint32_t, 3>> triangle_neighbours(const SurfaceMesh& mesh) {
  std::vector<std::array<std::uint32_t, 3>> out(mesh.triangles.size(), {kNoTriangle, kNoTriangle, kNoTriangle});
  std::vector<std::pair<std::pair<std::uint32_t, std::uint32_t>, std::uint64_t>> sides;  // (edge, triangle * 3 + k)
  sides.reserve(3 * mesh.triangles.size());
  for (std::uint32_t f = 0; f < mesh.triangles.size(); ++f) {
    const TriangleIds& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) sides.push_back({std::minmax(t[k], t[(k + 1) % 3]), std::uint64_t{f} * 3 + k});
  }
  std::sort(sides.begin(), sides.end());
  for (std::size_t i = 0; i < sides.size();) {
    std::size_t j = i;
    while (j < sides.size() && sides[j].first == sides[i].first) ++j;
    if (j - i == 2) {
      const std::uint64_t p = sides[i].second, q = sides[i + 1].second;
      out[p / 3][p % 3] = static_cast<std::uint32_t>(q / 3);
      out[q / 3][q % 3] = static_cast<std::uint32_t>(p / 3);
    }
    i = j;
  }
  return out;
}

namespace {

SurfacePatch patch_of(const SurfaceMesh& base, std::vector<std::uint32_t> triangles) {
  SurfacePatch patch;
  std::map<std::uint32_t, std::uint32_t> local;
  for (std::uint32_t f : triangles) {
    TriangleIds ids{};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = base.triangles[f][static_cast<std::size_t>(k)];
      auto [it, fresh] = local.emplace(v, static_cast<std::uint32_t>(patch.vertices.size()));
      if (fresh) {
        patch.vertices.push_back(v);
        patch.mesh.positions.push_back(base.positions[v]);
      }
      ids[static_cast<std::size_t>(k)] = it->second;
    }
    patch.mesh.triangles.push_back(ids);
    patch.area_mm2 += area_of(base, base.triangles[f]);
  }
  patch.triangles = std::move(triangles);
  return patch;
}

}  // namespace

Result<SurfacePatch> grow_patch(const SurfaceMesh& base, std::span<const std::array<std::uint32_t, 3>> neighbours,
                                std::uint32_t seed, std::span<const std::uint8_t> is_taken, const PatchOptions& options) {
  const auto taken = [&](std::uint32_t f) { return !is_taken.empty() && is_taken[f]; };
  if (seed >= base.triangles.size() || taken(seed) || neighbours.size() != base.triangles.size()) {
    return error_in(ErrorCode::InvalidArgument, "patch", "the seed triangle is out of range or taken");
  }
  if (!(options.max_area_mm2 > 0) || !(options.max_area_distortion > 0)) {
    return error_in(ErrorCode::InvalidArgument, "`max_area_mm2`", "and `max_area_distortion` must be positive");
  }
  // Zhou 2006 §5: breadth-first from the seed up to the area limit.
  std::vector<std::uint32_t> order{seed};
  std::vector<std::uint8_t> queued(base.triangles.size(), 0);
  queued[seed] = 1;
  double area = 0;
  for (std::size_t head = 0; head < order.size(); ++head) {
    const std::uint32_t f = order[head];
    const double a = area_of(base, base.triangles[f]);
    if (head > 0 && area + a > options.max_area_mm2) {
      order.resize(head);
      break;
    }
    area += a;
    for (std::uint32_t g : neighbours[f]) {
      if (g != kNoTriangle && !queued[g] && !taken(g)) {
        queued[g] = 1;
        order.push_back(g);
      }
    }
  }
  // Zhou 2006 §5 shrinks the patch where the distortion is too large. The distortion is relative to the patch's
  // mean scale, so the outer rings are cut: the longest prefix of the growth order that fits, found by bisection
  // (to a 64th of the order) rather than ring by ring.
  const auto min_size = std::max<std::size_t>(1, options.min_triangles);
  std::uint32_t steps = 0;
  const auto flattened = [&](std::size_t size) -> Result<SurfacePatch> {
    SurfacePatch patch = patch_of(base, {order.begin(), order.begin() + static_cast<std::ptrdiff_t>(size)});
    auto map = conformal_map(patch.mesh);
    GRAIN_TRY(map);
    patch.map = std::move(map.value());
    patch.shrink_steps = steps++;
    return patch;
  };
  const auto fits = [&](const SurfacePatch& p) {
    return p.map.max_area_distortion <= options.max_area_distortion && p.map.flipped_triangles == 0 &&
           euler_characteristic(p.mesh) == 1;
  };
  auto whole = flattened(order.size());
  GRAIN_TRY(whole);
  if (fits(whole.value()) || order.size() <= min_size) return whole;
  std::size_t lo = min_size, hi = order.size();
  std::optional<SurfacePatch> best;
  const std::size_t resolution = std::max<std::size_t>(1, order.size() / 64);
  while (hi - lo > resolution) {
    const std::size_t mid = lo + (hi - lo) / 2;
    auto patch = flattened(mid);
    GRAIN_TRY(patch);
    if (fits(patch.value())) {
      lo = mid;
      best = std::move(patch.value());
    } else {
      hi = mid;
    }
  }
  if (best) {
    best->shrink_steps = steps;
    return std::move(*best);
  }
  auto smallest = flattened(lo);
  GRAIN_TRY(smallest);
  smallest.value().shrink_steps = steps;
  return smallest;
}

PatchEmbedding::PatchEmbedding(const SurfacePatch& patch, std::span<const Vec3d> normals)
    : patch_(patch), normals_(normals) {
  Vec2d hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  lo_ = {-hi.x, -hi.y};
  for (Vec2d p : patch.map.uv) {
    lo_ = {std::min(lo_.x, p.x), std::min(lo_.y, p.y)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  }
  const double extent = std::max(hi.x - lo_.x, hi.y - lo_.y);
  const double side = std::max(1.0, std::sqrt(static_cast<double>(patch.mesh.triangles.size())));
  cell_ = extent > 0 ? extent / side : 1.0;
  nx_ = static_cast<std::int64_t>((hi.x - lo_.x) / cell_) + 1;
  ny_ = static_cast<std::int64_t>((hi.y - lo_.y) / cell_) + 1;
  buckets_.assign(static_cast<std::size_t>(nx_ * ny_), {});
  for (std::uint32_t f = 0; f < patch.mesh.triangles.size(); ++f) {
    const TriangleIds& t = patch.mesh.triangles[f];
    Vec2d a = patch.map.uv[t[0]], b = a;
    for (std::uint32_t v : t) {
      a = {std::min(a.x, patch.map.uv[v].x), std::min(a.y, patch.map.uv[v].y)};
      b = {std::max(b.x, patch.map.uv[v].x), std::max(b.y, patch.map.uv[v].y)};
    }
    for (auto j = static_cast<std::int64_t>((a.y - lo_.y) / cell_); j <= static_cast<std::int64_t>((b.y - lo_.y) / cell_); ++j) {
      for (auto i = static_cast<std::int64_t>((a.x - lo_.x) / cell_); i <= static_cast<std::int64_t>((b.x - lo_.x) / cell_); ++i) {
        buckets_[static_cast<std::size_t>(j * nx_ + i)].push_back(f);
      }
    }
  }
}

std::optional<PatchEmbedding::Location> PatchEmbedding::locate(Vec2d p) const {
  const double fx = std::floor((p.x - lo_.x) / cell_), fy = std::floor((p.y - lo_.y) / cell_);
  if (!(fx >= 0 && fy >= 0 && fx < static_cast<double>(nx_) && fy < static_cast<double>(ny_))) return std::nullopt;
  for (std::uint32_t f : buckets_[static_cast<std::size_t>(static_cast<std::int64_t>(fy) * nx_ + static_cast<std::int64_t>(fx))]) {
    const TriangleIds& t = patch_.mesh.triangles[f];
    const Vec2d a = patch_.map.uv[t[0]], b = patch_.map.uv[t[1]], c = patch_.map.uv[t[2]];
    const double d = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (!(d > 0)) continue;
    const double wb = ((p.x - a.x) * (c.y - a.y) - (p.y - a.y) * (c.x - a.x)) / d;
    const double wc = ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / d;
    const double wa = 1 - wb - wc;
    constexpr double kSlack = -1e-12;
    if (wa >= kSlack && wb >= kSlack && wc >= kSlack) return Location{f, {wa, wb, wc}};
  }
  return std::nullopt;
}

std::optional<Vec3d> PatchEmbedding::embed(Vec2d p, double height) const {
  const auto at = locate(p);
  if (!at) return std::nullopt;
  return embed(*at, height);
}

Vec3d PatchEmbedding::embed(const Location& at, double height) const {
  const TriangleIds& t = patch_.mesh.triangles[at.triangle];
  Vec3d point{}, normal{};
  for (std::size_t k = 0; k < 3; ++k) {
    point += patch_.mesh.positions[t[k]] * at.barycentric[k];
    normal += normals_[t[k]] * at.barycentric[k];
  }
  return point + normalized(normal) * height;
}

}  // namespace grain
