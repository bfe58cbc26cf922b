// jump_quantile_table: the 99.5 % quantile of a texture's own height jumps, bucket by bucket of distance.
#include "grain/core/jump_quantiles.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/parallel_for.h>

#include "grain/core/quilting.hpp"

namespace grain {

namespace {

// Uniform in [0, 1) from the top 53 bits.
double unit_uniform(quilting::QuiltRng& rng) { return static_cast<double>(rng.next() >> 11) * 0x1.0p-53; }

Status check(const HeightMap& texture, const JumpQuantileOptions& o) {
  if (!(o.quantile > 0 && o.quantile < 1)) return error_in(ErrorCode::InvalidArgument, "jump table", "its quantile must be in (0, 1)");
  if (!(o.step_px > 0 && std::isfinite(o.step_px))) {
    return error_in(ErrorCode::InvalidArgument, "jump table", "its bucket step must be positive and finite");
  }
  if (!(o.max_distance_px >= o.step_px && o.max_distance_px / o.step_px <= 4096)) {
    return error_in(ErrorCode::InvalidArgument, "jump table", "its largest distance must be at least one step and at most 4096 steps");
  }
  if (o.directions < 1 || o.directions > 360 || o.samples_per_direction_bucket < 1000) {
    return error_in(ErrorCode::InvalidArgument, "jump table",
                    "needs 1 to 360 directions and at least 1000 samples a direction bucket");
  }
  if (o.samples_per_bucket < 1000) {
    return error_in(ErrorCode::InvalidArgument, "jump table", "needs at least 1000 samples a bucket");
  }
  const double least_side = 2 * o.max_distance_px + 2;
  if (texture.is_empty() || texture.width() < least_side || texture.height() < least_side) {
    return error_in(ErrorCode::InvalidArgument, "texture", "is empty or too small for the largest distance");
  }
  for (const float s : texture.samples()) {
    if (!std::isfinite(s)) return error_in(ErrorCode::InvalidArgument, "texture", "has a non-finite sample");
  }
  return {};
}

// Angles of a bucket's pairs: every direction, or those of one direction bucket.
struct Angles {
  double first = 0;
  double width = 2 * std::numbers::pi;
};

// The quantile of the jumps at distance d: `count` pairs drawn from stream `stream`.
double bucket_quantile(const HeightMap& texture, const JumpQuantileOptions& o, std::uint64_t stream, double d,
                       Angles angles, std::uint32_t count, std::vector<float>& jumps) {
  quilting::QuiltRng rng = quilting::QuiltRng::for_stream(o.seed, stream);
  // x kept d + 0.5 px inside, so both samples are interpolated between real pixel centres, none clamped.
  const double margin = d + 0.5;
  const double span_x = static_cast<double>(texture.width()) - 2 * margin;
  const double span_y = static_cast<double>(texture.height()) - 2 * margin;
  jumps.resize(count);
  for (float& jump : jumps) {
    const double x = margin + span_x * unit_uniform(rng);
    const double y = margin + span_y * unit_uniform(rng);
    const double angle = angles.first + angles.width * unit_uniform(rng);
    const float a = texture.sample_bilinear_px(x, y, Wrap::Clamp);
    const float b = texture.sample_bilinear_px(x + d * std::cos(angle), y + d * std::sin(angle), Wrap::Clamp);
    jump = std::abs(a - b);
  }
  // The smallest jump with at least `quantile` of the samples at or below it.
  const auto rank = static_cast<std::size_t>(std::ceil(o.quantile * static_cast<double>(jumps.size()))) - 1;
  std::nth_element(jumps.begin(), jumps.begin() + static_cast<std::ptrdiff_t>(rank), jumps.end());
  return jumps[rank];
}

}  // namespace

namespace {

double interpolate(const std::vector<double>& values, double step_px, double distance_px) {
  if (values.empty()) return 0;
  const double position = std::max(0.0, distance_px) / step_px;
  const auto below = static_cast<std::size_t>(std::floor(position));
  if (below + 1 >= values.size()) return values.back();
  const double t = position - static_cast<double>(below);
  return values[below] + t * (values[below + 1] - values[below]);
}

}  // namespace

double JumpQuantileTable::at(double distance_px) const { return interpolate(values, step_px, distance_px); }

double JumpQuantileTable::at(double dx, double dy) const {
  if (by_direction.empty()) return at(std::hypot(dx, dy));
  double angle = std::atan2(dy, dx);  // (-π, π]; a jump does not care which end comes first
  if (angle < 0) angle += std::numbers::pi;
  if (angle >= std::numbers::pi) angle -= std::numbers::pi;  // atan2 gives π for (-x, 0): the bucket of (x, 0)
  const auto k = std::min(by_direction.size() - 1,
                          static_cast<std::size_t>(angle / std::numbers::pi * static_cast<double>(by_direction.size())));
  return interpolate(by_direction[k], step_px, std::hypot(dx, dy));
}

Result<JumpQuantileTable> jump_quantile_table(const HeightMap& texture, const JumpQuantileOptions& options) {
  GRAIN_TRY(check(texture, options));
  JumpQuantileTable table;
  table.quantile = options.quantile;
  table.step_px = options.step_px;
  const auto buckets = static_cast<std::size_t>(std::floor(options.max_distance_px / options.step_px + 1e-9)) + 1;
  table.values.assign(buckets, 0.0);
  const double width = std::numbers::pi / options.directions;
  table.by_direction.assign(options.directions, std::vector<double>(buckets, 0.0));
  // Row 0: every direction; row k + 1: direction bucket k. Each bucket draws its own stream, so the table does not
  // depend on how the buckets are shared out among threads.
  const std::size_t rows = std::size_t{options.directions} + 1;
  tbb::parallel_for(std::size_t{0}, rows * buckets, [&](std::size_t cell) {
    const std::size_t row = cell / buckets, i = cell % buckets;
    if (i == 0) return;  // a point does not jump from itself
    std::vector<float> jumps;
    const double d = options.step_px * static_cast<double>(i);
    if (row == 0) {
      table.values[i] = bucket_quantile(texture, options, i, d, Angles{}, options.samples_per_bucket, jumps);
      return;
    }
    const std::size_t k = row - 1;
    const std::uint64_t stream = (std::uint64_t{k + 1} << 32) | i;  // apart from the all-direction streams
    table.by_direction[k][i] = bucket_quantile(texture, options, stream, d, Angles{width * static_cast<double>(k), width},
                                               options.samples_per_direction_bucket, jumps);
  });
  return table;
}

}  // namespace grain
