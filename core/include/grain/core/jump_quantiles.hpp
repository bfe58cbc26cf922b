// The texture's own height jumps by distance: the yardstick of the apply stage's seam_excess measure (a mesh edge
// whose height jump exceeds what the sample itself shows at that distance is a visible seam).
#pragma once

#include <cstdint>
#include <vector>

#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"

namespace grain {

struct JumpQuantileOptions {
  double quantile = 0.995;   ///< in (0, 1): the share of the sample's own jumps at or below the table's value
  double step_px = 0.25;     ///< > 0: distance between buckets, pixels
  double max_distance_px = 8.0;  ///< >= step_px: the last bucket's distance (longer distances use it)
  std::uint32_t samples_per_bucket = 32768;  ///< >= 1000 (at 99.5 % that leaves 5 samples above the quantile)
  /// Direction buckets over [0, 180°) for the directional table (>= 1): a grain with a direction (wrinkles, a
  /// brushed finish) jumps more across it than along it, and a mesh's edges need not point every way alike.
  std::uint32_t directions = 12;
  std::uint32_t samples_per_direction_bucket = 8192;  ///< >= 1000
  std::uint64_t seed = 1;    ///< quilting::QuiltRng::for_stream(seed, bucket): the table is a pure function of its inputs
};

/// Q(d): per distance bucket d = i × step_px (i = 0 .. max_distance_px / step_px, rounded down), the `quantile` of
/// |t(x) − t(y)| over `samples_per_bucket` pairs: x uniform in the texture (pixel coordinates, kept d + 0.5 px away
/// from its edges so no sample is clamped), y = x + d (cos a, sin a) with a uniform, t bilinear (HeightMap's
/// convention). Bucket 0 is 0 (a point does not jump from itself). Heights in texture units.
/// The directional table: the same per direction bucket k (angles (k + u) × 180° / directions, u uniform), so an
/// edge is measured against the texture's jumps in its own direction.
struct JumpQuantileTable {
  double quantile = 0.995;
  double step_px = 0.25;
  std::vector<double> values;  ///< values[i] at distance i × step_px; non-decreasing is typical, not enforced
  std::vector<std::vector<double>> by_direction;  ///< by_direction[k][i]: direction bucket k, distance i × step_px
  /// Q at `distance_px` >= 0: linear between the two buckets around it, the last bucket's value beyond the table.
  double at(double distance_px) const;
  /// Q of the pixel displacement (dx, dy): its direction's bucket, linear in its length as at().
  double at(double dx, double dy) const;
  double max_distance_px() const { return step_px * static_cast<double>(values.empty() ? 0 : values.size() - 1); }
};

/// Builds the table. Deterministic (the same bits for the same texture and options on one platform), single
/// threaded, about 2 × samples_per_bucket × buckets bilinear samples (33 buckets: about 2 M samples, a few ms);
/// memory: one bucket's jumps (4 B a sample).
/// Errors: InvalidArgument (options out of range; an empty texture, or one too small to hold a pair at the
/// largest distance: sides under 2 × max_distance_px + 2 px; a non-finite sample).
Result<JumpQuantileTable> jump_quantile_table(const HeightMap& texture, const JumpQuantileOptions& options = {});

}  // namespace grain
