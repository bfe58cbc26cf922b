// Mesh quilting over one chart of the die (Zhou 2006 §5 with the chart's own projection as the flattening): the
// chart seen as a raster in its projection plane, quilted window by window, and the elements that lie over it whole.
// The stage over the tile store (streaming/elements) builds the rasters from the tiles and keeps the elements.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "grain/core/element_quilting.hpp"
#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"

namespace grain {

/// A chart's surface seen down its projection normal n: square cells of `step_mm` over [origin, origin + count ×
/// step] of its (u, v) plane, each telling what of the surface lies under the cell's centre. Every value is a
/// minimum, a maximum or an "or" over the triangles added, so the raster does not depend on their order (nor on the
/// tiling that delivered them).
class ChartRaster {
 public:
  struct Cell {
    float depth_min = 0, depth_max = 0;  ///< p·n of the surface under the centre (min > max: nothing under it)
    float area_ratio = 0;                ///< largest surface area / projected area (1 / cos) of a triangle here
    float allowed_height_mm = 0;         ///< smallest height the draft rule allows here
    bool own = false;                    ///< a triangle of the chart itself lies under the centre
    bool covered() const { return depth_min <= depth_max; }
  };

  /// Errors: InvalidArgument (a step not positive, an empty box), TooLarge (more than `max_cells` cells).
  static Result<ChartRaster> create(Vec2d lo, Vec2d hi, double step_mm, std::uint64_t max_cells);

  /// Adds a triangle given in chart coordinates (x = p·u, y = p·v, z = p·n) to every cell whose centre it covers.
  /// Triangles seen edge-on (no projected area) cover nothing.
  void add_triangle(const std::array<Vec3d, 3>& corners, bool own, double area_ratio, double allowed_height_mm);

  Vec2d origin() const { return origin_; }
  double step_mm() const { return step_; }
  std::int64_t nx() const { return nx_; }
  std::int64_t ny() const { return ny_; }
  Vec2d upper() const { return origin_ + Vec2d{static_cast<double>(nx_) * step_, static_cast<double>(ny_) * step_}; }
  /// The cell holding p; nullptr outside the raster.
  const Cell* at(Vec2d p) const;
  const Cell& cell(std::int64_t i, std::int64_t j) const { return cells_[static_cast<std::size_t>(j * nx_ + i)]; }

 private:
  Vec2d origin_;
  double step_ = 0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<Cell> cells_;
};

/// An element already on the die, in the chart's coordinates: its footprint hull for keeping clear, and for matching
/// either its swatch source or (a merge) its mesh (x, y in the plane, z the height over the surface).
struct ChartNeighbour {
  SwatchElement mesh;  ///< empty when `source` is given
  std::vector<Vec2d> footprint;
  /// For a rigid copy of a swatch element: the translation that puts the swatch element's footprint centre where
  /// this one's is. The matching then takes the copy at the nearest translation it tries (its field block shared,
  /// nothing rasterised); the footprint above still keeps new elements clear.
  std::optional<ElementSource> source;
};

struct ChartQuiltingOptions {
  /// The synthesis runs window by window (square, this area) so its distance field stays small; each window matches
  /// the elements the earlier ones placed. > 0.
  double window_area_mm2 = 400;
  /// Elements are refused where a triangle under them has a larger area_ratio - 1 (the flattening's distortion).
  double max_area_distortion = 0.05;
  double tolerance = 0.1;      ///< of the planar synthesis
  double normal_weight = 0.5;  ///< of the planar synthesis
  std::uint64_t seed = 1;
  bool deform = false;  ///< of the planar synthesis (ElementQuiltingOptions::deform; patent-claimed, off by default)
  std::function<bool()> is_cancelled{};
};

/// One element placed on the chart.
struct ChartElement {
  QuiltedElement element;            ///< in chart coordinates (x, y in the plane, z over the surface)
  ElementShape shape;                ///< measured there
  double base_depth_mm = 0;          ///< the surface's depth (p·n) under the footprint centre
  double depth_min_mm = 0, depth_max_mm = 0;  ///< of the surface under the footprint
  double footprint_area_ratio = 1;   ///< surface area under the footprint / planar footprint area (mean over cells)
  double area_distortion = 0;        ///< largest area_ratio - 1 under the footprint
};

struct ChartQuiltingReport {
  std::uint64_t windows = 0;
  std::uint64_t planar_elements = 0;   ///< made by the windows' syntheses and centred in their window
  std::uint64_t placed = 0;
  std::uint64_t merged = 0;            ///< placed elements that are merges
  std::uint64_t aligned = 0;           ///< pairs aligned before their merge (the syntheses', options.deform)
  std::uint64_t refused_outside = 0;   ///< part of the footprint over no surface (the part's edge, a crease)
  std::uint64_t refused_distortion = 0;
  std::uint64_t refused_draft = 0;     ///< taller than the draft rule allows somewhere under it
  std::uint64_t refused_uneven = 0;    ///< the surface under it is not one sheet (a step, a wall)
  std::uint64_t collided = 0;          ///< would touch an element placed before
  double chosen_mismatch_sum = 0, random_mismatch_sum = 0;
  std::uint64_t matched_steps = 0;
  void add(const ChartQuiltingReport& other);
};

struct ChartQuiltingResult {
  std::vector<ChartElement> elements;
  ChartQuiltingReport report;
};

/// Quilts `swatch` over the chart: windows in rows over the raster, each a planar synthesis (quilt_elements) whose
/// cells over the chart's own surface are quilted, those of earlier windows count as done, and whose output starts
/// from `neighbours` and the elements of the earlier windows. An element is placed when its footprint centre lies in
/// its window over the chart, and under every cell of its footprint there is one sheet of surface (the chart's or a
/// neighbour's that the raster was given) within the distortion bound and tall enough for the draft rule, and it
/// keeps clear of every element placed before. Deterministic at any thread count.
/// Errors: InvalidArgument (options), those of quilt_elements, Cancelled.
Result<ChartQuiltingResult> quilt_chart(const PreparedSwatch& swatch, const ChartRaster& raster,
                                        std::span<const ChartNeighbour> neighbours,
                                        const ChartQuiltingOptions& options);

/// An element's top as a height field over its plane, sampled on a grid fine enough for the die (for the
/// displacement): height(x, y) >= 0, 0 off the element.
struct ElementHeightImage {
  Vec2d origin;
  double step_mm = 0;
  std::int32_t nx = 0, ny = 0;
  std::vector<float> heights;  ///< row-major, sample (i, j) at origin + (i, j) × step
  /// Bilinear between the samples; 0 outside the grid.
  double height_at(Vec2d p) const;
};

/// The image of a height-field element: its up-facing faces rasterised at `step_mm` (the largest z over each
/// sample), over its bounding box and one sample beyond, so the walls fall to 0 within one step.
/// Errors: InvalidArgument (a step not positive), TooLarge (more than 2^22 samples).
Result<ElementHeightImage> element_height_image(const SwatchElement& element, double step_mm);

}  // namespace grain
