// Zhou 2006 §4.3: two corresponding elements that both reach out of the overlap are cut where their surfaces differ
// least and stitched into one element. Both are height fields here, so the cut runs on a pixel grid of their tops
// (the graph cut of quilting.hpp) and the merged element is meshed anew over the union of their footprints.
#include "element_merge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "grain/core/quilting.hpp"

namespace grain::element_detail {

namespace {

constexpr float kOutside = -std::numeric_limits<float>::infinity();

// A pixel grid over a rectangle of the base: pixel (x, y) has its centre at origin + (x + 0.5, y + 0.5) * step.
struct PixelGrid {
  Vec2d origin;
  double step = 0;
  int width = 0, height = 0;
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x); }
  std::size_t size() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
};

// The top of a height-field element on the grid: per pixel the highest up-facing face over its centre, kOutside
// where none covers it.
std::vector<float> top_heights(const SwatchElement& e, const PixelGrid& g) {
  std::vector<float> h(g.size(), kOutside);
  for (const TriangleIds& t : e.triangles) {
    const Vec3d a = vec_cast<double>(e.positions[t[0]]), b = vec_cast<double>(e.positions[t[1]]),
                c = vec_cast<double>(e.positions[t[2]]);
    const double area2 = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area2 <= 0) continue;  // only the top faces
    const int x0 = std::max(0, static_cast<int>(std::floor((std::min({a.x, b.x, c.x}) - g.origin.x) / g.step - 0.5)));
    const int x1 = std::min(g.width - 1, static_cast<int>(std::ceil((std::max({a.x, b.x, c.x}) - g.origin.x) / g.step - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::floor((std::min({a.y, b.y, c.y}) - g.origin.y) / g.step - 0.5)));
    const int y1 = std::min(g.height - 1, static_cast<int>(std::ceil((std::max({a.y, b.y, c.y}) - g.origin.y) / g.step - 0.5)));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double px = g.origin.x + (x + 0.5) * g.step, py = g.origin.y + (y + 0.5) * g.step;
        const double wa = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area2;
        const double wb = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area2;
        const double wc = 1.0 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        float& cell = h[g.index(x, y)];
        cell = std::max(cell, static_cast<float>(wa * a.z + wb * b.z + wc * c.z));
      }
    }
  }
  return h;
}

PixelGrid grid_over(const ElementShape& a, const ElementShape& b, int pixels_across) {
  const double extent = std::min(std::max(a.bbox_max.x - a.bbox_min.x, a.bbox_max.y - a.bbox_min.y),
                                 std::max(b.bbox_max.x - b.bbox_min.x, b.bbox_max.y - b.bbox_min.y));
  PixelGrid g;
  g.step = extent / pixels_across;
  // One empty pixel all round, so the mask's border is a closed walk of pixel sides.
  g.origin = Vec2d{std::min(a.bbox_min.x, b.bbox_min.x), std::min(a.bbox_min.y, b.bbox_min.y)} - Vec2d{g.step, g.step};
  const Vec2d hi = Vec2d{std::max(a.bbox_max.x, b.bbox_max.x), std::max(a.bbox_max.y, b.bbox_max.y)} + Vec2d{g.step, g.step};
  g.width = static_cast<int>(std::ceil((hi.x - g.origin.x) / g.step));
  g.height = static_cast<int>(std::ceil((hi.y - g.origin.y) / g.step));
  return g;
}

// The cut: 1 where the merged top takes the new element, per pixel of the grid (outside both: 0).
Result<std::vector<std::uint8_t>> cut_tops(const PixelGrid& g, const std::vector<float>& h_old, const std::vector<float>& h_new) {
  std::vector<std::uint32_t> node_of(g.size(), UINT32_MAX);
  std::vector<std::size_t> pixel_of;
  std::vector<double> error;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (h_old[i] == kOutside || h_new[i] == kOutside) continue;
    node_of[i] = static_cast<std::uint32_t>(pixel_of.size());
    pixel_of.push_back(i);
    error.push_back(std::abs(static_cast<double>(h_old[i]) - h_new[i]));
  }
  std::vector<std::uint8_t> is_new(g.size(), 0);
  for (std::size_t i = 0; i < g.size(); ++i) is_new[i] = h_old[i] == kOutside && h_new[i] != kOutside;
  if (pixel_of.empty()) return error_in(ErrorCode::InvalidArgument, "element merge", "the two footprints do not meet");

  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::uint32_t> old_nodes, new_nodes;
  for (std::uint32_t n = 0; n < pixel_of.size(); ++n) {
    const int x = static_cast<int>(pixel_of[n] % static_cast<std::size_t>(g.width));
    const int y = static_cast<int>(pixel_of[n] / static_cast<std::size_t>(g.width));
    bool by_old = false, by_new = false;
    const std::pair<int, int> steps[] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (auto [dx, dy] : steps) {
      const std::size_t j = g.index(x + dx, y + dy);  // in range: the grid has an empty rim
      if (node_of[j] != UINT32_MAX) {
        if (node_of[j] > n) edges.emplace_back(n, node_of[j]);
      } else if (h_old[j] != kOutside) {
        by_old = true;
      } else if (h_new[j] != kOutside) {
        by_new = true;
      }
    }
    if (by_old && !by_new) old_nodes.push_back(n);
    if (by_new && !by_old) new_nodes.push_back(n);
  }
  std::vector<std::uint8_t> node_is_new(pixel_of.size(), new_nodes.empty() ? 0 : 1);
  if (!old_nodes.empty() && !new_nodes.empty()) {
    const quilting::SeamAdjacency adjacency = quilting::make_seam_adjacency(pixel_of.size(), edges);
    const quilting::SeamGraph graph{error, adjacency.offsets, adjacency.neighbours};
    auto cut = quilting::minimum_error_cut(graph, old_nodes, new_nodes);
    GRAIN_TRY(cut);
    node_is_new = std::move(cut.value().is_new);
  }
  for (std::uint32_t n = 0; n < pixel_of.size(); ++n) is_new[pixel_of[n]] = node_is_new[n];
  return is_new;
}

// Pixels that touch only diagonally would meet in one vertex and one wall edge of four faces: fill the gap with
// the mean of the two, until no such pair is left.
void fill_diagonal_pinches(const PixelGrid& g, std::vector<float>& top) {
  for (bool changed = true; changed;) {
    changed = false;
    for (int y = 0; y + 1 < g.height; ++y) {
      for (int x = 0; x + 1 < g.width; ++x) {
        float& a = top[g.index(x, y)];
        float& b = top[g.index(x + 1, y)];
        float& c = top[g.index(x, y + 1)];
        float& d = top[g.index(x + 1, y + 1)];
        const auto in = [](float v) { return v != kOutside; };
        if (in(a) && in(d) && !in(b) && !in(c)) {
          b = 0.5f * (a + d);
          changed = true;
        } else if (in(b) && in(c) && !in(a) && !in(d)) {
          a = 0.5f * (b + c);
          changed = true;
        }
      }
    }
  }
}

// A closed height-field mesh over the pixels of `top` that are inside: a top vertex per used pixel corner at the mean
// height of its pixels (at least `min_height`), a bottom vertex below it on z = 0, two faces per pixel up and down,
// and a vertical wall along every pixel side between inside and outside.
SwatchElement mesh_height_pixels(const PixelGrid& g, const std::vector<float>& top, float min_height) {
  const int cw = g.width + 1;
  const auto corner = [cw](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(cw) + static_cast<std::size_t>(x); };
  std::vector<double> sum(static_cast<std::size_t>(cw) * static_cast<std::size_t>(g.height + 1), 0.0);
  std::vector<int> count(sum.size(), 0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const float h = top[g.index(x, y)];
      if (h == kOutside) continue;
      for (auto [cx, cy] : {std::pair{x, y}, {x + 1, y}, {x, y + 1}, {x + 1, y + 1}}) {
        sum[corner(cx, cy)] += h;
        ++count[corner(cx, cy)];
      }
    }
  }
  SwatchElement e;
  std::vector<std::uint32_t> top_id(sum.size(), UINT32_MAX), bottom_id(sum.size(), UINT32_MAX);
  for (int y = 0; y <= g.height; ++y) {
    for (int x = 0; x <= g.width; ++x) {
      const std::size_t c = corner(x, y);
      if (count[c] == 0) continue;
      const auto px = static_cast<float>(g.origin.x + x * g.step), py = static_cast<float>(g.origin.y + y * g.step);
      top_id[c] = static_cast<std::uint32_t>(e.positions.size());
      e.positions.push_back({px, py, std::max(min_height, static_cast<float>(sum[c] / count[c]))});
      bottom_id[c] = static_cast<std::uint32_t>(e.positions.size());
      e.positions.push_back({px, py, 0.0f});
    }
  }
  const auto inside = [&](int x, int y) { return x >= 0 && y >= 0 && x < g.width && y < g.height && top[g.index(x, y)] != kOutside; };
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!inside(x, y)) continue;
      // The pixel's corners counter-clockwise seen from above, and the neighbour beyond each side.
      const std::size_t c[4] = {corner(x, y), corner(x + 1, y), corner(x + 1, y + 1), corner(x, y + 1)};
      const std::pair<int, int> beyond[4] = {{x, y - 1}, {x + 1, y}, {x, y + 1}, {x - 1, y}};
      e.triangles.push_back({top_id[c[0]], top_id[c[1]], top_id[c[2]]});
      e.triangles.push_back({top_id[c[0]], top_id[c[2]], top_id[c[3]]});
      e.triangles.push_back({bottom_id[c[0]], bottom_id[c[2]], bottom_id[c[1]]});
      e.triangles.push_back({bottom_id[c[0]], bottom_id[c[3]], bottom_id[c[2]]});
      for (int s = 0; s < 4; ++s) {
        if (inside(beyond[s].first, beyond[s].second)) continue;
        const std::size_t p = c[s], q = c[(s + 1) % 4];
        e.triangles.push_back({bottom_id[p], bottom_id[q], top_id[q]});
        e.triangles.push_back({bottom_id[p], top_id[q], top_id[p]});
      }
    }
  }
  return e;
}

}  // namespace

Result<SwatchElement> merge_elements(const SwatchElement& old_element, const SwatchElement& new_element, int pixels_across) {
  const ElementShape a = measure_element(old_element), b = measure_element(new_element);
  if (!a.is_height_field || !b.is_height_field) {
    return error_in(ErrorCode::InvalidArgument, "element merge", "both elements must be height fields over the base");
  }
  const PixelGrid g = grid_over(a, b, pixels_across);
  const std::vector<float> h_old = top_heights(old_element, g), h_new = top_heights(new_element, g);
  auto is_new = cut_tops(g, h_old, h_new);
  GRAIN_TRY(is_new);
  std::vector<float> top(g.size(), kOutside);
  for (std::size_t i = 0; i < g.size(); ++i) top[i] = is_new.value()[i] ? h_new[i] : h_old[i];
  fill_diagonal_pinches(g, top);
  const auto min_height = static_cast<float>(0.02 * std::max(a.height_mm, b.height_mm));
  return mesh_height_pixels(g, top, min_height);
}

SwatchElement aligned_to(const SwatchElement& moving, const SwatchElement& target) {
  const ElementShape m = measure_element(moving), t = measure_element(target);
  if (!(m.footprint_area_mm2 > 0) || !(t.footprint_area_mm2 > 0)) return moving;
  const double k = std::sqrt(t.footprint_area_mm2 / m.footprint_area_mm2);
  SwatchElement out = moving;
  for (Vec3f& p : out.positions) {
    p.x = static_cast<float>(t.centre.x + (static_cast<double>(p.x) - m.centre.x) * k);
    p.y = static_cast<float>(t.centre.y + (static_cast<double>(p.y) - m.centre.y) * k);
  }
  return out;
}

}  // namespace grain::element_detail
