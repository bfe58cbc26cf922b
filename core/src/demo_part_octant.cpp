// The octant demo part: the 1/8 sphere of Miura 2011's examples as a subdivided spherical triangle.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "demo_part_strips.hpp"

namespace grain::detail {
namespace {

constexpr double kRadiusMm = 25.0;

// Vertex k (from the pole, 0..n) and i (0..k) of the octant's triangular grid. Barycentric coordinates
// (a, b, c) = ((k - i) / n, i / n, (n - k) / n) towards (R,0,0), (0,R,0), (0,0,R) are warped by sin(pi/2 t) before
// normalising: the three arcs are then divided into equal angles and the interior stays near-uniform (edges within
// about 0.82..1.2 of the mean, angles >= 45 deg), unlike central projection of a flat triangle (up to 1.7x).
// sin(0) == 0 exactly, so the boundary vertices lie exactly in the coordinate planes.
Vec3f octant_vertex(std::uint64_t n, std::uint64_t k, std::uint64_t i) {
  const double dn = static_cast<double>(n);
  const double a = static_cast<double>(k - i) / dn, b = static_cast<double>(i) / dn;
  const double c = static_cast<double>(n - k) / dn;
  constexpr double kQuarter = std::numbers::pi / 2.0;
  const Vec3d p{std::sin(kQuarter * a), std::sin(kQuarter * b), std::sin(kQuarter * c)};
  return vec_cast<float>(normalized(p) * kRadiusMm);
}

class OctantSource final : public DemoStripSource {
 public:
  explicit OctantSource(double edge_length_mm) {
    // n^2 triangles cover the area pi R^2 / 2; choose n so they have about the area of equilateral ones of edge E.
    const double area = std::numbers::pi * kRadiusMm * kRadiusMm / 2.0;
    const double equilateral = std::sqrt(3.0) / 4.0 * edge_length_mm * edge_length_mm;
    n_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(std::sqrt(area / equilateral))));
  }

  std::uint64_t triangle_count() const override { return n_ * n_; }

  bool next_strip(std::vector<Triangle>& out) override {
    if (row_ == n_) return false;
    if (row_ == 0) upper_.assign(1, octant_vertex(n_, 0, 0));
    lower_.resize(row_ + 2);
    for (std::uint64_t i = 0; i <= row_ + 1; ++i) lower_[i] = octant_vertex(n_, row_ + 1, i);
    // Row r holds r + 1 "up" triangles and r "down" ones, all counter-clockwise seen from outside.
    for (std::uint64_t i = 0; i <= row_; ++i) {
      out.push_back(Triangle{{upper_[i], lower_[i], lower_[i + 1]}});
      if (i < row_) out.push_back(Triangle{{upper_[i], lower_[i + 1], upper_[i + 1]}});
    }
    upper_.swap(lower_);
    ++row_;
    return true;
  }

 private:
  std::uint64_t n_ = 1;
  std::uint64_t row_ = 0;
  std::vector<Vec3f> upper_, lower_;  // vertex rows row_ and row_ + 1
};

}  // namespace

std::unique_ptr<DemoStripSource> make_octant_source(double edge_length_mm) {
  return std::make_unique<OctantSource>(edge_length_mm);
}

}  // namespace grain::detail
