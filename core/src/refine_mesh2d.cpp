// Incremental constrained Delaunay triangulation on the integer grid of one refined triangle.
#include "refine_mesh2d.hpp"

#include "grain/core/assert.hpp"

namespace grain::detail {
namespace {

constexpr int next(int i) { return i == 2 ? 0 : i + 1; }
constexpr int prev(int i) { return i == 0 ? 2 : i - 1; }

}  // namespace

void Mesh2d::reset(GridPoint a, GridPoint b, GridPoint c) {
  GRAIN_ASSERT(orient2d(a, b, c) > 0);
  points_.clear();
  vertex_tri_.clear();
  tris_.clear();
  stack_.clear();
  touched_.clear();
  add_vertex(a);
  add_vertex(b);
  add_vertex(c);
  set_triangle(new_triangle(), 0, 1, 2, kNone, kNone, kNone);
}

std::uint32_t Mesh2d::add_vertex(GridPoint p) {
  GRAIN_ASSERT(p.x >= -kMaxGridCoordinate && p.x <= kMaxGridCoordinate);
  GRAIN_ASSERT(p.y >= -kMaxGridCoordinate && p.y <= kMaxGridCoordinate);
  points_.push_back(p);
  vertex_tri_.push_back(kNone);
  return static_cast<std::uint32_t>(points_.size() - 1);
}

void Mesh2d::pop_vertex() {
  GRAIN_ASSERT(!points_.empty() && vertex_tri_.back() == kNone);
  points_.pop_back();
  vertex_tri_.pop_back();
}

std::uint32_t Mesh2d::new_triangle() {
  tris_.push_back(Tri{});
  return static_cast<std::uint32_t>(tris_.size() - 1);
}

void Mesh2d::set_triangle(std::uint32_t t, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t n0,
                          std::uint32_t n1, std::uint32_t n2) {
  tris_[t] = Tri{{a, b, c}, {n0, n1, n2}};
  vertex_tri_[a] = t;
  vertex_tri_[b] = t;
  vertex_tri_[c] = t;
  touched_.push_back(t);
}

void Mesh2d::replace_neighbour(std::uint32_t t, std::uint32_t old_nb, std::uint32_t new_nb) {
  if (t == kNone) return;
  Tri& tri = tris_[t];
  for (int i = 0; i < 3; ++i) {
    if (tri.nb[i] == old_nb) {
      tri.nb[i] = new_nb;
      return;
    }
  }
  GRAIN_ASSERT(false);
}

bool Mesh2d::split_boundary_edge(std::uint32_t a, std::uint32_t b, std::uint32_t w) {
  // Turn about a until its outgoing edge is a constraint; a boundary vertex has exactly one such edge.
  std::uint32_t t = vertex_tri_[a];
  int i = 0;
  for (std::uint32_t steps = 0;; ++steps) {
    if (steps > tris_.size()) return false;
    const Tri& tri = tris_[t];
    i = tri.v[0] == a ? 0 : (tri.v[1] == a ? 1 : 2);
    GRAIN_ASSERT(tri.v[i] == a);
    if (tri.nb[i] == kNone) break;
    t = tri.nb[i];
  }
  const Tri old = tris_[t];
  if (old.v[next(i)] != b) return false;
  const std::uint32_t c = old.v[prev(i)];
  const GridPoint pw = points_[w];
  if (orient2d(pw, points_[b], points_[c]) <= 0 || orient2d(pw, points_[c], points_[a]) <= 0) return false;
  // (a, b, c) -> (w, b, c) in place and (w, c, a) new; the constraint (a, b) becomes (a, w) and (w, b).
  const std::uint32_t t2 = new_triangle();
  const std::uint32_t nb_bc = old.nb[next(i)], nb_ca = old.nb[prev(i)];
  set_triangle(t, w, b, c, kNone, nb_bc, t2);
  set_triangle(t2, w, c, a, t, nb_ca, kNone);
  replace_neighbour(nb_ca, t, t2);
  stack_.push_back(t);
  stack_.push_back(t2);
  legalize();
  return true;
}

std::uint32_t Mesh2d::locate(GridPoint p, std::uint32_t hint, int& where) {
  std::uint32_t t = hint < tris_.size() ? hint : 0;
  const std::uint64_t limit = 4 * std::uint64_t{tris_.size()} + 64;
  for (std::uint64_t steps = 0; steps < limit; ++steps) {
    const Tri& tri = tris_[t];
    std::int64_t o[3];
    int negative = -1;
    // Start the edge tests at a varying edge so the walk cannot cycle in a non-Delaunay corner.
    const int first = static_cast<int>(steps % 3);
    for (int k = 0; k < 3; ++k) {
      const int e = (first + k) % 3;
      o[e] = orient2d(points_[tri.v[e]], points_[tri.v[next(e)]], p);
      if (o[e] < 0) {
        negative = e;
        break;
      }
    }
    if (negative >= 0) {
      t = tri.nb[negative];
      if (t == kNone) return kNone;
      continue;
    }
    where = -1;
    for (int e = 0; e < 3; ++e) {
      if (o[e] != 0) continue;
      // On edge e; on its two ends as well when the next edge is zero too.
      if (o[next(e)] == 0) {
        where = 3 + next(e);
        return t;
      }
      if (o[prev(e)] == 0) {
        where = 3 + e;
        return t;
      }
      where = e;
    }
    return t;
  }
  // The walk did not converge (it cannot in a Delaunay triangulation): scan.
  for (std::uint32_t s = 0; s < tris_.size(); ++s) {
    const Tri& tri = tris_[s];
    std::int64_t o[3];
    bool inside = true;
    for (int e = 0; e < 3; ++e) {
      o[e] = orient2d(points_[tri.v[e]], points_[tri.v[next(e)]], p);
      inside = inside && o[e] >= 0;
    }
    if (!inside) continue;
    where = -1;
    for (int e = 0; e < 3; ++e) {
      if (o[e] != 0) continue;
      if (o[next(e)] == 0 || o[prev(e)] == 0) {
        where = 3;  // at a vertex: reported as duplicate
        return s;
      }
      where = e;
    }
    return s;
  }
  return kNone;
}

Mesh2d::InsertOutcome Mesh2d::insert_interior(std::uint32_t w, std::uint32_t hint) {
  int where = -1;
  const std::uint32_t t = locate(points_[w], hint, where);
  if (t == kNone) return InsertOutcome::Outside;
  if (where >= 3) return InsertOutcome::Duplicate;
  if (where >= 0) {
    if (tris_[t].nb[where] == kNone) return InsertOutcome::OnBoundary;
    split_interior_edge(t, where, w);
  } else {
    split_inside(t, w);
  }
  legalize();
  return InsertOutcome::Inserted;
}

void Mesh2d::split_inside(std::uint32_t t, std::uint32_t w) {
  const Tri old = tris_[t];
  const std::uint32_t a = old.v[0], b = old.v[1], c = old.v[2];
  const std::uint32_t t1 = new_triangle(), t2 = new_triangle();
  set_triangle(t, w, a, b, t2, old.nb[0], t1);
  set_triangle(t1, w, b, c, t, old.nb[1], t2);
  set_triangle(t2, w, c, a, t1, old.nb[2], t);
  replace_neighbour(old.nb[1], t, t1);
  replace_neighbour(old.nb[2], t, t2);
  stack_.push_back(t);
  stack_.push_back(t1);
  stack_.push_back(t2);
}

void Mesh2d::split_interior_edge(std::uint32_t t, int edge, std::uint32_t w) {
  const Tri old_t = tris_[t];
  const std::uint32_t u = old_t.nb[edge];
  const Tri old_u = tris_[u];
  const std::uint32_t a = old_t.v[edge], b = old_t.v[next(edge)], c = old_t.v[prev(edge)];
  int j = 0;
  while (old_u.v[j] != b) ++j;
  GRAIN_ASSERT(old_u.v[next(j)] == a);
  const std::uint32_t d = old_u.v[prev(j)];
  const std::uint32_t nb_bc = old_t.nb[next(edge)], nb_ca = old_t.nb[prev(edge)];
  const std::uint32_t nb_ad = old_u.nb[next(j)], nb_db = old_u.nb[prev(j)];
  // (a, b, c) + (b, a, d) -> T1 (w, b, c), T2 (w, c, a), T3 (w, a, d), T4 (w, d, b).
  const std::uint32_t t2 = new_triangle(), t4 = new_triangle();
  set_triangle(t, w, b, c, t4, nb_bc, t2);
  set_triangle(t2, w, c, a, t, nb_ca, u);
  set_triangle(u, w, a, d, t2, nb_ad, t4);
  set_triangle(t4, w, d, b, u, nb_db, t);
  replace_neighbour(nb_ca, t, t2);
  replace_neighbour(nb_db, u, t4);
  stack_.push_back(t);
  stack_.push_back(t2);
  stack_.push_back(u);
  stack_.push_back(t4);
}

void Mesh2d::legalize() {
  while (!stack_.empty()) {
    const std::uint32_t t = stack_.back();
    stack_.pop_back();
    const Tri tt = tris_[t];
    const std::uint32_t u = tt.nb[1];
    if (u == kNone) continue;
    const std::uint32_t p = tt.v[0], a = tt.v[1], b = tt.v[2];
    const Tri uu = tris_[u];
    int j = 0;
    while (uu.v[j] != b) ++j;
    GRAIN_ASSERT(uu.v[next(j)] == a);
    const std::uint32_t d = uu.v[prev(j)];
    if (!in_circle(points_[p], points_[a], points_[b], points_[d])) continue;
    // Flip (a, b) to (p, d): t = (p, a, d), u = (p, d, b).
    const std::uint32_t nt2 = tt.nb[0], nt1 = tt.nb[2];
    const std::uint32_t nu1 = uu.nb[next(j)], nu2 = uu.nb[prev(j)];
    set_triangle(t, p, a, d, nt2, nu1, u);
    set_triangle(u, p, d, b, t, nu2, nt1);
    replace_neighbour(nu1, u, t);
    replace_neighbour(nt1, t, u);
    stack_.push_back(t);
    stack_.push_back(u);
  }
}

}  // namespace grain::detail
