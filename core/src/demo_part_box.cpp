// The box demo part: a closed rounded box, six grids of a box lattice mapped onto the rounded surface.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "demo_part_strips.hpp"

namespace grain::detail {
namespace {

constexpr Vec3d kHalfExtentMm{30.0, 20.0, 15.0};
constexpr double kEdgeRadiusMm = 5.0;

// The lattice is the surface of the box with half extents inner + band, band = pi r / 4: a point q of it maps to
// c + r * normalize(tan((q - c) / r)) with c = clamp(q, -inner, inner). Each component of q - c runs over [0, band]
// across a rounding zone, so tan(.. / r) turns the normal by exactly pi/4 per band: arc length on the rounded edge
// equals lattice length (an equiangular cube-sphere mapping at the corners). Flat parts map to themselves.
class BoxLattice {
 public:
  explicit BoxLattice(double pitch_mm) {
    for (int a = 0; a < 3; ++a) {
      inner_[a] = kHalfExtentMm[a] - kEdgeRadiusMm;
      half_[a] = inner_[a] + std::numbers::pi * kEdgeRadiusMm / 4.0;
      cells_[a] = static_cast<std::uint64_t>(std::max(1.0, std::ceil(2.0 * half_[a] / pitch_mm)));
    }
  }

  std::uint64_t cells(int axis) const { return cells_[axis]; }

  // The surface point of lattice node (i0, i1, i2); one of them is 0 or cells(axis). A node shared by two or three
  // faces has the same indices on each, so every face computes the same bits for it.
  Vec3f vertex(std::array<std::uint64_t, 3> index) const {
    Vec3d c, w;
    for (int a = 0; a < 3; ++a) {
      const double n = static_cast<double>(cells_[a]);
      const double q = half_[a] * ((2.0 * static_cast<double>(index[a]) - n) / n);
      c[a] = std::clamp(q, -inner_[a], inner_[a]);
      w[a] = std::tan((q - c[a]) / kEdgeRadiusMm);
    }
    return vec_cast<float>(c + normalized(w) * kEdgeRadiusMm);
  }

 private:
  Vec3d inner_, half_;
  std::array<std::uint64_t, 3> cells_{};
};

// A face: the lattice nodes with index[fixed] == (at_max ? cells : 0), walked along u then v with u x v outward.
struct BoxFace {
  int u, v, fixed;
  bool at_max;
};
constexpr std::array<BoxFace, 6> kFaces{{{0, 1, 2, true},
                                         {1, 0, 2, false},
                                         {1, 2, 0, true},
                                         {2, 1, 0, false},
                                         {2, 0, 1, true},
                                         {0, 2, 1, false}}};

class BoxSource final : public DemoStripSource {
 public:
  explicit BoxSource(double edge_length_mm) : lattice_(quad_pitch_for_edge(edge_length_mm)) {}

  std::uint64_t triangle_count() const override {
    std::uint64_t count = 0;
    for (const BoxFace& f : kFaces) count += 2 * lattice_.cells(f.u) * lattice_.cells(f.v);
    return count;
  }

  bool next_strip(std::vector<Triangle>& out) override {
    if (face_ == kFaces.size()) return false;
    const BoxFace& f = kFaces[face_];
    const std::uint64_t nu = lattice_.cells(f.u);
    if (row_ == 0) fill_row(f, 0, lower_);
    fill_row(f, row_ + 1, upper_);
    for (std::uint64_t i = 0; i < nu; ++i) append_quad(lower_[i], lower_[i + 1], upper_[i + 1], upper_[i], out);
    lower_.swap(upper_);
    if (++row_ == lattice_.cells(f.v)) {
      row_ = 0;
      ++face_;
    }
    return true;
  }

 private:
  void fill_row(const BoxFace& f, std::uint64_t j, std::vector<Vec3f>& row) const {
    const std::uint64_t nu = lattice_.cells(f.u);
    row.resize(nu + 1);
    std::array<std::uint64_t, 3> index{};
    index[f.fixed] = f.at_max ? lattice_.cells(f.fixed) : 0;
    index[f.v] = j;
    for (std::uint64_t i = 0; i <= nu; ++i) {
      index[f.u] = i;
      row[i] = lattice_.vertex(index);
    }
  }

  BoxLattice lattice_;
  std::size_t face_ = 0;
  std::uint64_t row_ = 0;
  std::vector<Vec3f> lower_, upper_;  // vertex rows row_ and row_ + 1 of the current face
};

}  // namespace

std::unique_ptr<DemoStripSource> make_box_source(double edge_length_mm) {
  return std::make_unique<BoxSource>(edge_length_mm);
}

}  // namespace grain::detail
