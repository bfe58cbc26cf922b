// Choosing a die's pull (ejection) direction (`--eject auto`): the direction that leaves the least area needing
// reduced grain depth plus the least area in undercut. The draft rule is two-sided, as in a two-plate mold: a face
// pointing along -d is on the other half, pulled along -d, so d and -d are the same pull.
//
// The search runs on an area histogram of the face normals; a short list of its best directions (and the three
// axes) is then scored exactly, face by face, with undercuts found on a height raster along each direction.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "grain/core/geometry.hpp"

namespace grain {

/// Areas are summed in fixed point (2^-32 mm²) so that sums over tiles taken in any order have the same bits.
using AreaUnits = std::int64_t;
AreaUnits area_units(double mm2);
double area_mm2(AreaUnits units);

/// The cost of a pull direction d, from areas in mm² (eq. in docs/design.md §7, "Pull direction").
struct PullCost {
  double reduced_mm2 = 0;    ///< faces whose draft against ±d is below the draft the grain needs
  double undercut_mm2 = 0;   ///< faces with enough draft that something lies over them along their side of ±d
  /// |Σ area (n·d)|: the surface's net area facing the pull. An open surface (a die half) faces it most when d is
  /// its area vector; a closed one faces every direction equally (0).
  double facing_mm2 = 0;
  /// reduced + undercut, plus a thousandth of (total − facing) so that among directions that tie (a plateau of the
  /// step functions) the one the surface faces most wins: the die's own pull, not a tilt that moves walls to the
  /// other mold half.
  double score(double total_mm2) const;
};

/// The draft angle (degrees in [0, 90]) of a face with unit normal n against the pull d: asin |n·d|.
double pull_draft_deg(Vec3d unit_normal, Vec3d d);

/// The surface's area by face normal, on a cube map of 6 × kSide² cells (at most 1.4° across), each with its
/// area-weighted mean normal: exact for planar faces, within a cell for curved ones.
class NormalAreaHistogram {
 public:
  static constexpr int kSide = 64;
  struct Cell {
    Vec3d normal;  ///< unit, the cell's area-weighted mean
    double area_mm2 = 0;
  };

  NormalAreaHistogram();
  /// A face of unit normal `unit_normal` and `area` mm² (non-finite or zero-area faces are ignored).
  void add(Vec3d unit_normal, double area);
  /// Adds another histogram's sums (integer sums: the order does not matter).
  void merge(const NormalAreaHistogram& other);
  /// The cells holding area, in cell order.
  std::vector<Cell> cells() const;
  double total_mm2() const;

 private:
  struct Sum {
    AreaUnits area = 0;
    std::array<AreaUnits, 3> normal{};  // area × n
  };
  std::vector<Sum> sums_;
};

/// The histogram's cost of pull d (undercut_mm2 is 0: the histogram cannot see occlusion).
PullCost histogram_pull_cost(const std::vector<NormalAreaHistogram::Cell>& cells, Vec3d d, double required_draft_deg);

/// d or -d, whichever has its first non-zero coordinate of (z, y, x) positive: one name for a two-sided pull.
Vec3d canonical_pull(Vec3d d);

/// Candidates for the exact scoring: up to `optima` distinct directions (more than 10° apart) best by the histogram,
/// each found on a Fibonacci grid of the hemisphere (~2.7° apart) and refined by a pattern search to 0.01°, then the
/// three axes (+z, +y, +x) unless one of the optima is within 0.01° of one. Every direction is canonical_pull().
std::vector<Vec3d> pull_candidates(const NormalAreaHistogram& histogram, double required_draft_deg, int optima = 4);

/// Draft classes of the report: area per draft angle range, degrees.
inline constexpr std::array<double, 9> kDraftClassEdgesDeg{0, 1, 2, 3, 5, 10, 20, 45, 90};

/// Heights along a direction d on a square grid over the part's projection: per cell the highest and the lowest
/// point of the surface seen from +d and from -d, to find the faces something lies over.
class PullRaster {
 public:
  /// A grid of at most `cells` × `cells` over the projection of the box [box_min, box_max] on the plane ⟂ d.
  PullRaster(Vec3d d, Vec3d box_min, Vec3d box_max, int cells);
  /// An empty raster on the same grid.
  PullRaster empty_copy() const;
  /// The triangle's heights at the cell centres it covers, and at its centroid's cell (or, when it covers no centre,
  /// at its corners' cells).
  void add(const Triangle& t);
  /// Cell-wise max and min with another raster of the same grid (order-free).
  void merge(const PullRaster& other);
  /// Whether the face (unit normal n, n·d ≠ 0) has surface over it on its own side (+d when n·d > 0, else -d):
  /// at its centroid's cell, a height beyond the face's plane by more than the cell's span of that plane.
  bool covered(const Triangle& t, Vec3d unit_normal) const;
  Vec3d direction() const { return d_; }

 private:
  struct Cell2 {
    int i, j;
  };
  std::array<double, 3> local(Vec3f p) const;  // (x, y) in cells, h in mm
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }
  void put(int i, int j, double h);

  Vec3d d_, u_, v_;
  double u0_ = 0, v0_ = 0, cell_ = 1;
  int nx_ = 1, ny_ = 1;
  std::vector<float> high_, low_;
};

/// The exact cost of one pull direction, face by face.
struct PullCensus {
  Vec3d direction;
  AreaUnits reduced = 0, undercut = 0, total = 0;
  AreaUnits facing = 0;  ///< Σ area (n·d), signed
  std::array<AreaUnits, kDraftClassEdgesDeg.size() - 1> classes{};  ///< faces not in undercut, by draft class
  /// A face of the part, scored against raster.direction(): reduced when its draft is below `required_draft_deg`,
  /// else in undercut when the raster has surface over it, else in its draft class. Degenerate faces are ignored.
  void add(const Triangle& t, const PullRaster& raster, double required_draft_deg);
  void merge(const PullCensus& other);
  PullCost cost() const;
};

}  // namespace grain
