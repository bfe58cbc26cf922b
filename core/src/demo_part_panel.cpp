// The panel demo part: a doubly-curved top over a rectangle, swept into a fillet and draft walls all around.
//
// Layout: the top is a quad grid over |x| <= A, |y| <= B on z = h(x, y). Around it a band of "rulings" leaves the
// top's boundary nodes outward: each ruling is the cross-section (fillet arc tangent to the top, then a straight
// wall at the side's draft) in the vertical plane through its base node and outward normal. Band row 0 is the top's
// boundary itself (the same function, the same bits); row R is the rim at z = 0. At the four corners of the
// rectangle the rulings fan around the corner node, with more rulings in outer rows (zipper triangulation).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "demo_part_strips.hpp"

namespace grain::detail {
namespace {

constexpr double kTopHalfXMm = 68.0;
constexpr double kTopHalfYMm = 43.0;
constexpr double kTopCentreZMm = 28.0;
constexpr double kFilletRadiusMm = 5.0;
constexpr double kRimZMm = 0.0;
constexpr double kPi = std::numbers::pi;
// Sides in loop order (counter-clockwise seen from +z): y = -B, x = +A, y = +B, x = -A.
constexpr std::array<double, 4> kSideDraftDeg{3.0, 5.0, 7.0, 10.0};

struct Vec2d {
  double x = 0, y = 0;
};

// Quarter turns counter-clockwise, exact.
Vec2d rotate_quarter(Vec2d v, int turns) {
  for (int t = 0; t < turns; ++t) v = {-v.y, v.x};
  return v;
}
// Outward normal of side s: (0,-1), (1,0), (0,1), (-1,0).
Vec2d side_normal(int s) { return rotate_quarter({0.0, -1.0}, s); }

// The top: a gentle dome with a slight twist, 28 mm at the centre, about 24 mm at the corners.
double top_height(double x, double y) {
  const double u = x / kTopHalfXMm, v = y / kTopHalfYMm;
  return kTopCentreZMm - 2.5 * u * u - 1.5 * v * v + 0.5 * u * v;
}
Vec2d top_gradient(double x, double y) {
  const double u = x / kTopHalfXMm, v = y / kTopHalfYMm;
  return {(-5.0 * u + 0.5 * v) / kTopHalfXMm, (-3.0 * v + 0.5 * u) / kTopHalfYMm};
}

// A ruling leaves base point (x, y, h(x, y)) in the outward plan direction n with wall draft `draft_rad`.
struct Ruling {
  double x = 0, y = 0;
  Vec2d n;
  double draft_rad = 0;
};

// The cross-section of a ruling in (xi = outward offset, z): a fillet of radius rf tangent to the top's slope
// along n, turning down until the wall direction (sin a, -cos a), then the wall down to the rim.
class Profile {
 public:
  explicit Profile(const Ruling& ruling) : draft_(ruling.draft_rad) {
    const Vec2d g = top_gradient(ruling.x, ruling.y);
    start_angle_ = std::atan(g.x * ruling.n.x + g.y * ruling.n.y);
    const double end_angle = -(kPi / 2.0 - draft_);
    centre_xi_ = kFilletRadiusMm * std::sin(start_angle_);
    centre_z_ = top_height(ruling.x, ruling.y) - kFilletRadiusMm * std::cos(start_angle_);
    end_xi_ = centre_xi_ - kFilletRadiusMm * std::sin(end_angle);
    end_z_ = centre_z_ + kFilletRadiusMm * std::cos(end_angle);
    fillet_length_ = kFilletRadiusMm * (start_angle_ - end_angle);
    wall_length_ = (end_z_ - kRimZMm) / std::cos(draft_);
  }

  double length() const { return fillet_length_ + wall_length_; }

  // Point at fraction `fraction` (0 < fraction <= 1) of the profile's length; 1 is exactly on the rim.
  void at(double fraction, bool is_rim, double& xi, double& z) const {
    if (is_rim) {
      xi = end_xi_ + wall_length_ * std::sin(draft_);
      z = kRimZMm;
      return;
    }
    const double sigma = length() * fraction;
    if (sigma <= fillet_length_) {
      const double angle = start_angle_ - sigma / kFilletRadiusMm;
      xi = centre_xi_ - kFilletRadiusMm * std::sin(angle);
      z = centre_z_ + kFilletRadiusMm * std::cos(angle);
    } else {
      const double w = sigma - fillet_length_;
      xi = end_xi_ + w * std::sin(draft_);
      z = end_z_ - w * std::cos(draft_);
    }
  }

 private:
  double draft_, start_angle_, centre_xi_, centre_z_, end_xi_, end_z_, fillet_length_, wall_length_;
};

class PanelSource final : public DemoStripSource {
 public:
  explicit PanelSource(double edge_length_mm) : pitch_(quad_pitch_for_edge(edge_length_mm)) {
    nx_ = cells_over(2.0 * kTopHalfXMm);
    ny_ = cells_over(2.0 * kTopHalfYMm);
    plan_rows();
    plan_corners();
  }

  std::uint64_t triangle_count() const override {
    std::uint64_t count = 2 * nx_ * ny_;
    for (std::uint64_t r = 0; r < rows_; ++r) count += band_strip_triangles(r);
    return count;
  }

  bool next_strip(std::vector<Triangle>& out) override {
    if (strip_ < ny_) {
      emit_top_strip(strip_, out);
    } else if (strip_ < ny_ + rows_) {
      emit_band_strip(strip_ - ny_, out);
    } else {
      return false;
    }
    ++strip_;
    return true;
  }

 private:
  std::uint64_t cells_over(double length_mm) const {
    return static_cast<std::uint64_t>(std::max(1.0, std::ceil(length_mm / pitch_)));
  }

  // Top grid node (i, j), 0 <= i <= nx, 0 <= j <= ny, in plan.
  double node_x(std::uint64_t i) const {
    return kTopHalfXMm * ((2.0 * static_cast<double>(i) - static_cast<double>(nx_)) / static_cast<double>(nx_));
  }
  double node_y(std::uint64_t j) const {
    return kTopHalfYMm * ((2.0 * static_cast<double>(j) - static_cast<double>(ny_)) / static_cast<double>(ny_));
  }
  static Vec3f top_vertex(double x, double y) { return vec_cast<float>(Vec3d{x, y, top_height(x, y)}); }

  // Corner c (0..3, at (-A,-B), (A,-B), (A,B), (-A,B)) lies between side c-1 and side c; its ruling k of m turns
  // the normal from side c-1's to side c's and blends the drafts with a smoothstep.
  Ruling corner_ruling(int c, std::uint64_t k, std::uint64_t m) const {
    Ruling ruling;
    ruling.x = (c == 1 || c == 2) ? node_x(nx_) : node_x(0);
    ruling.y = (c >= 2) ? node_y(ny_) : node_y(0);
    const double t = m == 0 ? 0.0 : static_cast<double>(k) / static_cast<double>(m);
    Vec2d local{1.0, 0.0};
    if (k == m && m > 0) {
      local = {0.0, 1.0};
    } else if (k > 0) {
      local = {std::cos(kPi / 2.0 * t), std::sin(kPi / 2.0 * t)};
    }
    ruling.n = rotate_quarter(local, (c + 2) % 4);
    const double blend = t * t * (3.0 - 2.0 * t);
    const double prev = kSideDraftDeg[(c + 3) % 4], next = kSideDraftDeg[c];
    ruling.draft_rad = (prev + (next - prev) * blend) * kPi / 180.0;
    return ruling;
  }

  // Interior node t (1..cells-1) of side s, walked counter-clockwise.
  Ruling side_ruling(int s, std::uint64_t t) const {
    Ruling ruling;
    switch (s) {
      case 0: ruling.x = node_x(t), ruling.y = node_y(0); break;
      case 1: ruling.x = node_x(nx_), ruling.y = node_y(t); break;
      case 2: ruling.x = node_x(nx_ - t), ruling.y = node_y(ny_); break;
      default: ruling.x = node_x(0), ruling.y = node_y(ny_ - t); break;
    }
    ruling.n = side_normal(s);
    ruling.draft_rad = kSideDraftDeg[s] * kPi / 180.0;
    return ruling;
  }
  std::uint64_t side_cells(int s) const { return s % 2 == 0 ? nx_ : ny_; }

  Vec3f ruling_vertex(const Ruling& ruling, std::uint64_t r) const {
    if (r == 0) return top_vertex(ruling.x, ruling.y);  // the top's own boundary node, bit for bit
    double xi = 0, z = 0;
    Profile(ruling).at(static_cast<double>(r) / static_cast<double>(rows_), r == rows_, xi, z);
    return vec_cast<float>(Vec3d{ruling.x + xi * ruling.n.x, ruling.y + xi * ruling.n.y, z});
  }

  // Rows: enough that the longest sampled profile has rows no longer than the pitch.
  void plan_rows() {
    double longest = 0;
    for (int c = 0; c < 4; ++c) {
      for (std::uint64_t k = 0; k <= 4; ++k) longest = std::max(longest, Profile(corner_ruling(c, k, 4)).length());
      if (side_cells(c) < 2) continue;
      for (std::uint64_t eighth = 1; eighth < 8; ++eighth) {
        const std::uint64_t t = std::clamp<std::uint64_t>(side_cells(c) * eighth / 8, 1, side_cells(c) - 1);
        longest = std::max(longest, Profile(side_ruling(c, t)).length());
      }
    }
    rows_ = cells_over(longest);
  }

  // Corner fan segments per row: the quarter circle at the ruling's largest sampled outward offset, at the pitch.
  void plan_corners() {
    for (int c = 0; c < 4; ++c) {
      corner_segments_[c].assign(rows_ + 1, 0);
      for (std::uint64_t r = 1; r <= rows_; ++r) {
        double widest = 0;
        for (std::uint64_t k = 0; k <= 4; ++k) {
          double xi = 0, z = 0;
          Profile(corner_ruling(c, k, 4)).at(static_cast<double>(r) / static_cast<double>(rows_), r == rows_, xi, z);
          widest = std::max(widest, xi);
        }
        corner_segments_[c][r] = cells_over(widest * kPi / 2.0);
      }
    }
  }

  std::uint64_t band_strip_triangles(std::uint64_t r) const {
    std::uint64_t count = 4 * (nx_ + ny_);
    for (int c = 0; c < 4; ++c) count += corner_segments_[c][r] + corner_segments_[c][r + 1];
    return count;
  }

  void emit_top_strip(std::uint64_t j, std::vector<Triangle>& out) {
    if (j == 0) fill_top_row(0, lower_);
    fill_top_row(j + 1, upper_);
    for (std::uint64_t i = 0; i < nx_; ++i) append_quad(lower_[i], lower_[i + 1], upper_[i + 1], upper_[i], out);
    lower_.swap(upper_);
  }
  void fill_top_row(std::uint64_t j, std::vector<Vec3f>& row) const {
    row.resize(nx_ + 1);
    for (std::uint64_t i = 0; i <= nx_; ++i) row[i] = top_vertex(node_x(i), node_y(j));
  }

  // Loop r: corner 0 (m + 1 rulings), side 0's interior, corner 1, side 1, ... counter-clockwise from +z.
  void fill_loop(std::uint64_t r, std::vector<Vec3f>& loop) const {
    loop.clear();
    for (int c = 0; c < 4; ++c) {
      const std::uint64_t m = corner_segments_[c][r];
      for (std::uint64_t k = 0; k <= m; ++k) loop.push_back(ruling_vertex(corner_ruling(c, k, m), r));
      for (std::uint64_t t = 1; t < side_cells(c); ++t) loop.push_back(ruling_vertex(side_ruling(c, t), r));
    }
  }

  // Strip between loop r (inner_) and loop r + 1 (outer_), segment by segment.
  void emit_band_strip(std::uint64_t r, std::vector<Triangle>& out) {
    if (r == 0) fill_loop(0, inner_);
    fill_loop(r + 1, outer_);
    std::size_t inner_start = 0, outer_start = 0;
    for (int c = 0; c < 4; ++c) {
      const std::size_t p = corner_segments_[c][r], q = corner_segments_[c][r + 1];
      zip(inner_start, p, outer_start, q, out);
      inner_start += p;
      outer_start += q;
      zip(inner_start, side_cells(c), outer_start, side_cells(c), out);
      inner_start += side_cells(c);
      outer_start += side_cells(c);
    }
    inner_.swap(outer_);
  }

  // Triangulates inner_[a .. a+p] against outer_[b .. b+q] (indices modulo the loop sizes), advancing on the side
  // whose next segment midpoint comes first; equal counts give quads. Inner runs forward, outer lies outside.
  void zip(std::size_t a, std::size_t p, std::size_t b, std::size_t q, std::vector<Triangle>& out) const {
    const std::size_t ni = inner_.size(), no = outer_.size();
    std::size_t i = 0, j = 0;
    while (i < p || j < q) {
      const Vec3f ai = inner_[(a + i) % ni], bj = outer_[(b + j) % no];
      const bool advance_inner = j == q || (i < p && (2 * i + 1) * q <= (2 * j + 1) * p);
      if (advance_inner) {
        out.push_back(Triangle{{ai, bj, inner_[(a + i + 1) % ni]}});
        ++i;
      } else {
        out.push_back(Triangle{{ai, bj, outer_[(b + j + 1) % no]}});
        ++j;
      }
    }
  }

  double pitch_;
  std::uint64_t nx_ = 1, ny_ = 1, rows_ = 1;
  std::array<std::vector<std::uint64_t>, 4> corner_segments_;  // [corner][row], 0 at row 0
  std::uint64_t strip_ = 0;
  std::vector<Vec3f> lower_, upper_;  // top rows
  std::vector<Vec3f> inner_, outer_;  // band loops
};

}  // namespace

std::unique_ptr<DemoStripSource> make_panel_source(double edge_length_mm) {
  return std::make_unique<PanelSource>(edge_length_mm);
}

}  // namespace grain::detail
