// Edge collapses and smoothing after the constrained Delaunay triangulation of a refined triangle.
#include "refine_optimise.hpp"

#include <algorithm>
#include <cmath>

#include "grain/core/assert.hpp"

namespace grain::detail {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Edges shorter than this fraction of the target are collapse candidates; the lattice's own edges are about
// the target, so the candidates are the crowded points of the boundary layer and the repair.
constexpr double kCollapseBelow = 0.8;
constexpr int kRounds = 3;
constexpr std::size_t kMaxCollapseFan = 24;

/// The largest cosine of the three corners: the smallest angle, as a monotone stand-in.
double largest_cosine(GridPoint a, GridPoint b, GridPoint c) {
  const GridPoint p[3] = {a, b, c};
  double worst = -1.0;
  for (int k = 0; k < 3; ++k) {
    const GridPoint o = p[k], u = p[(k + 1) % 3], w = p[(k + 2) % 3];
    const double ux = double(u.x - o.x), uy = double(u.y - o.y), wx = double(w.x - o.x), wy = double(w.y - o.y);
    const double c2 = (ux * wx + uy * wy) / std::sqrt((ux * ux + uy * uy) * (wx * wx + wy * wy));
    worst = std::max(worst, c2);
  }
  return worst;
}

std::int64_t squared_distance(GridPoint a, GridPoint b) {
  const std::int64_t dx = b.x - a.x, dy = b.y - a.y;
  return dx * dx + dy * dy;
}

bool contains(const std::array<std::uint32_t, 3>& t, std::uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; }

const double kCosineFloor = std::cos(kOptimiseMinAngleDeg * kPi / 180.0);

}  // namespace

void MeshOptimiser2d::run(std::vector<GridPoint>& points, std::uint32_t fixed_count,
                          std::vector<std::array<std::uint32_t, 3>>& tris, std::int64_t target_squared) {
  pts_.assign(points.begin(), points.end());
  tris_.assign(tris.begin(), tris.end());
  tri_alive_.assign(tris_.size(), 1);
  vertex_alive_.assign(pts_.size(), 1);
  dirty_mark_.assign(pts_.size(), 0);
  dirty_.clear();
  if (incident_.size() < pts_.size()) incident_.resize(pts_.size());
  for (std::size_t v = 0; v < pts_.size(); ++v) incident_[v].clear();
  for (std::uint32_t t = 0; t < tris_.size(); ++t) {
    for (std::uint32_t v : tris_[t]) incident_[v].push_back(t);
  }
  fixed_count_ = fixed_count;
  target_squared_ = target_squared;
  removed_ = 0;
  edges_.clear();
  for (std::uint32_t t = 0; t < tris_.size(); ++t) add_short_edges(t);
  for (int round = 0; round < kRounds && !edges_.empty(); ++round) {
    collapse_round();
    flip_changed();
    smooth_dirty();
  }
  compact(points, tris);
}

void MeshOptimiser2d::add_short_edges(std::uint32_t t) {
  const double limit = kCollapseBelow * kCollapseBelow * double(target_squared_);
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t a = tris_[t][k], b = tris_[t][(k + 1) % 3];
    if (a > b || (is_fixed(a) && is_fixed(b))) continue;  // interior edges appear once each way
    const std::int64_t d2 = squared_distance(pts_[a], pts_[b]);
    if (double(d2) < limit) edges_.push_back({std::uint64_t(d2), (std::uint64_t{a} << 32) | b});
  }
}

void MeshOptimiser2d::mark_dirty(std::uint32_t v) {
  if (dirty_mark_[v]) return;
  dirty_mark_[v] = 1;
  dirty_.push_back(v);
}

void MeshOptimiser2d::collapse_round() {
  const double limit = kCollapseBelow * kCollapseBelow * double(target_squared_);
  std::sort(edges_.begin(), edges_.end());
  edges_.erase(std::unique(edges_.begin(), edges_.end()), edges_.end());
  flip_stack_.clear();
  for (const auto& edge : edges_) {
    const auto a = static_cast<std::uint32_t>(edge[1] >> 32), b = static_cast<std::uint32_t>(edge[1] & 0xFFFFFFFFu);
    if (!vertex_alive_[a] || !vertex_alive_[b]) continue;
    if (double(squared_distance(pts_[a], pts_[b])) >= limit) continue;
    bool collapsed = false;
    std::uint32_t kept = a;
    if (is_fixed(a)) {
      collapsed = try_collapse(a, b, pts_[a]);
    } else if (is_fixed(b)) {
      collapsed = try_collapse(b, a, pts_[b]);
      kept = b;
    } else {
      const GridPoint mid{(pts_[a].x + pts_[b].x) / 2, (pts_[a].y + pts_[b].y) / 2};
      collapsed = try_collapse(a, b, mid) || try_collapse(a, b, pts_[a]);
      if (!collapsed && try_collapse(b, a, pts_[b])) {
        collapsed = true;
        kept = b;
      }
    }
    if (!collapsed) continue;
    for (std::uint32_t t : incident_[kept]) {
      flip_stack_.push_back(t);
      for (std::uint32_t v : tris_[t]) mark_dirty(v);
    }
  }
}

void MeshOptimiser2d::flip_changed() {
  // Lawson flips from the triangles the collapses changed; each flip pushes its two triangles again.
  std::size_t budget = 64 * flip_stack_.size() + 64;
  while (!flip_stack_.empty() && budget-- > 0) {
    const std::uint32_t t = flip_stack_.back();
    flip_stack_.pop_back();
    if (!tri_alive_[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t u = try_flip(t, k);
      if (u == Mesh2d::kNone) continue;
      flip_stack_.push_back(t);
      flip_stack_.push_back(u);
      for (std::uint32_t v : tris_[t]) mark_dirty(v);
      for (std::uint32_t v : tris_[u]) mark_dirty(v);
      break;
    }
  }
}

void MeshOptimiser2d::smooth_dirty() {
  // Smooth the vertices near this round's changes (in index order), then collect their short edges for the
  // next round.
  std::sort(dirty_.begin(), dirty_.end());
  for (std::uint32_t v : dirty_) {
    if (vertex_alive_[v] && !is_fixed(v)) try_smooth(v);
  }
  edges_.clear();
  for (std::uint32_t v : dirty_) {
    dirty_mark_[v] = 0;
    if (!vertex_alive_[v]) continue;
    for (std::uint32_t t : incident_[v]) add_short_edges(t);
  }
  dirty_.clear();
}

bool MeshOptimiser2d::keeps_manifold(std::uint32_t keep, std::uint32_t gone) {
  // The link condition: the two ends share exactly the two apexes of the edge's triangles.
  ring_a_.clear();
  ring_b_.clear();
  for (std::uint32_t t : incident_[keep]) {
    for (std::uint32_t v : tris_[t]) {
      if (v != keep) ring_a_.push_back(v);
    }
  }
  for (std::uint32_t t : incident_[gone]) {
    for (std::uint32_t v : tris_[t]) {
      if (v != gone && v != keep) ring_b_.push_back(v);
    }
  }
  std::sort(ring_a_.begin(), ring_a_.end());
  ring_a_.erase(std::unique(ring_a_.begin(), ring_a_.end()), ring_a_.end());
  std::sort(ring_b_.begin(), ring_b_.end());
  ring_b_.erase(std::unique(ring_b_.begin(), ring_b_.end()), ring_b_.end());
  std::size_t common = 0;
  for (std::uint32_t v : ring_b_) common += std::binary_search(ring_a_.begin(), ring_a_.end(), v) ? 1 : 0;
  return common == 2;
}

bool MeshOptimiser2d::try_collapse(std::uint32_t keep, std::uint32_t gone, GridPoint p) {
  const std::vector<std::uint32_t>& around_keep = incident_[keep];
  const std::vector<std::uint32_t>& around_gone = incident_[gone];
  // The corners of thin inputs have fans of thousands of triangles; collapses there cannot pass the checks.
  if (around_keep.size() + around_gone.size() > kMaxCollapseFan) return false;
  // The two triangles on the edge.
  std::uint32_t shared[2];
  int shared_count = 0;
  for (std::uint32_t t : around_gone) {
    if (contains(tris_[t], keep)) {
      if (shared_count == 2) return false;
      shared[shared_count++] = t;
    }
  }
  if (shared_count != 2) return false;

  // Cheap exact tests first (orientation, edge lengths), the angles only for a collapse that passes them.
  auto moved = [&](std::uint32_t t, GridPoint (&q)[3]) {
    const auto& tri = tris_[t];
    for (int k = 0; k < 3; ++k) q[k] = (tri[k] == keep || tri[k] == gone) ? p : pts_[tri[k]];
  };
  auto survives = [&](std::uint32_t t) { return t != shared[0] && t != shared[1]; };
  for (const auto* around : {&around_keep, &around_gone}) {
    for (std::uint32_t t : *around) {
      if (!survives(t)) continue;
      GridPoint q[3];
      moved(t, q);
      if (orient2d(q[0], q[1], q[2]) <= 0) return false;
      for (int k = 0; k < 3; ++k) {
        if (squared_distance(q[k], q[(k + 1) % 3]) > target_squared_) return false;
      }
    }
  }
  double old_cosine = -1.0, new_cosine = -1.0;
  for (const auto* around : {&around_keep, &around_gone}) {
    for (std::uint32_t t : *around) {
      const auto& tri = tris_[t];
      if (around == &around_gone && contains(tri, keep)) continue;  // counted with keep's
      old_cosine = std::max(old_cosine, largest_cosine(pts_[tri[0]], pts_[tri[1]], pts_[tri[2]]));
      if (!survives(t)) continue;
      GridPoint q[3];
      moved(t, q);
      new_cosine = std::max(new_cosine, largest_cosine(q[0], q[1], q[2]));
    }
  }
  if (new_cosine > std::max(old_cosine, kCosineFloor)) return false;
  if (!keeps_manifold(keep, gone)) return false;

  // Apply: gone's triangles now use keep, the two on the edge die, keep moves to p.
  for (std::uint32_t t : shared) {
    tri_alive_[t] = 0;
    for (std::uint32_t v : tris_[t]) {
      if (v == keep || v == gone) continue;
      auto& list = incident_[v];
      list.erase(std::find(list.begin(), list.end(), t));
    }
  }
  changed_.clear();
  for (std::uint32_t t : around_keep) {
    if (tri_alive_[t]) changed_.push_back(t);
  }
  for (std::uint32_t t : around_gone) {
    if (!tri_alive_[t]) continue;
    for (std::uint32_t& v : tris_[t]) {
      if (v == gone) v = keep;
    }
    changed_.push_back(t);
  }
  incident_[keep].swap(changed_);
  incident_[gone].clear();
  vertex_alive_[gone] = 0;
  pts_[keep] = p;
  ++removed_;
  return true;
}

std::uint32_t MeshOptimiser2d::try_flip(std::uint32_t t, int k) {
  const std::uint32_t a = tris_[t][k], b = tris_[t][(k + 1) % 3], c = tris_[t][(k + 2) % 3];
  std::uint32_t u = Mesh2d::kNone;
  for (std::uint32_t s : incident_[a]) {
    if (s != t && contains(tris_[s], b)) {
      u = s;
      break;
    }
  }
  if (u == Mesh2d::kNone) return u;  // a side of the input triangle
  const auto& other = tris_[u];
  const std::uint32_t d = other[0] != a && other[0] != b ? other[0] : (other[1] != a && other[1] != b ? other[1] : other[2]);
  if (!in_circle(pts_[a], pts_[b], pts_[c], pts_[d])) return Mesh2d::kNone;
  if (orient2d(pts_[c], pts_[a], pts_[d]) <= 0 || orient2d(pts_[d], pts_[b], pts_[c]) <= 0) return Mesh2d::kNone;
  if (squared_distance(pts_[c], pts_[d]) > target_squared_) return Mesh2d::kNone;
  tris_[t] = {c, a, d};
  tris_[u] = {d, b, c};
  auto& at_a = incident_[a];
  at_a.erase(std::find(at_a.begin(), at_a.end(), u));
  auto& at_b = incident_[b];
  at_b.erase(std::find(at_b.begin(), at_b.end(), t));
  incident_[c].push_back(u);
  incident_[d].push_back(t);
  return u;
}

bool MeshOptimiser2d::try_smooth(std::uint32_t v) {
  const std::vector<std::uint32_t>& around = incident_[v];
  if (around.empty()) return false;
  // Each neighbour of an interior vertex is in exactly two of its triangles, so the mean over the triangles'
  // other corners is the mean of the neighbours.
  double sx = 0, sy = 0;
  for (std::uint32_t t : around) {
    for (std::uint32_t w : tris_[t]) {
      if (w == v) continue;
      sx += double(pts_[w].x);
      sy += double(pts_[w].y);
    }
  }
  const double n = 2.0 * double(around.size());
  const GridPoint p{std::llround(sx / n), std::llround(sy / n)};
  double old_cosine = -1.0, new_cosine = -1.0;
  for (std::uint32_t t : around) {
    const auto& tri = tris_[t];
    old_cosine = std::max(old_cosine, largest_cosine(pts_[tri[0]], pts_[tri[1]], pts_[tri[2]]));
    GridPoint q[3];
    for (int k = 0; k < 3; ++k) q[k] = tri[k] == v ? p : pts_[tri[k]];
    if (orient2d(q[0], q[1], q[2]) <= 0) return false;
    for (int k = 0; k < 3; ++k) {
      if (squared_distance(q[k], q[(k + 1) % 3]) > target_squared_) return false;
    }
    new_cosine = std::max(new_cosine, largest_cosine(q[0], q[1], q[2]));
  }
  if (!(new_cosine < old_cosine)) return false;
  pts_[v] = p;
  return true;
}

void MeshOptimiser2d::compact(std::vector<GridPoint>& points, std::vector<std::array<std::uint32_t, 3>>& tris) {
  remap_.assign(pts_.size(), Mesh2d::kNone);
  points.clear();
  for (std::uint32_t v = 0; v < pts_.size(); ++v) {
    if (!vertex_alive_[v]) continue;
    remap_[v] = static_cast<std::uint32_t>(points.size());
    points.push_back(pts_[v]);
  }
  tris.clear();
  for (std::uint32_t t = 0; t < tris_.size(); ++t) {
    if (!tri_alive_[t]) continue;
    const auto& tri = tris_[t];
    GRAIN_ASSERT(vertex_alive_[tri[0]] && vertex_alive_[tri[1]] && vertex_alive_[tri[2]]);
    tris.push_back({remap_[tri[0]], remap_[tri[1]], remap_[tri[2]]});
  }
}

}  // namespace grain::detail
