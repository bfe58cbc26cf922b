// HeightMap construction, value-range helpers, bicubic sampling and normalisation.
#include "grain/core/height_map.hpp"

#include <cmath>
#include <cstddef>
#include <limits>
#include <new>
#include <string>

namespace grain {

HeightMap::HeightMap(std::int32_t width, std::int32_t height, double pixel_pitch_mm, std::vector<float> samples)
    : width_(width),
      height_(height),
      inv_width_(1.0 / static_cast<double>(width)),
      inv_height_(1.0 / static_cast<double>(height)),
      samples_(std::move(samples)) {
  set_pixel_pitch_mm(pixel_pitch_mm);
}

Result<HeightMap> HeightMap::create(std::int32_t width, std::int32_t height, double pixel_pitch_mm, float fill) {
  if (width <= 0 || height <= 0) {
    return Error{ErrorCode::InvalidArgument, "height map size " + std::to_string(width) + " x " +
                                                 std::to_string(height) + " is not positive"};
  }
  if (!std::isfinite(pixel_pitch_mm) || pixel_pitch_mm < 0.0) {
    return Error{ErrorCode::InvalidArgument, "height map pixel pitch must be finite and >= 0 mm"};
  }
  // Both factors are below 2^31, so the pixel count fits in 64 bits; the byte count is checked against size_t.
  const std::uint64_t pixels = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height);
  const std::uint64_t max_pixels =
      static_cast<std::uint64_t>(std::numeric_limits<std::ptrdiff_t>::max()) / sizeof(float);
  if (pixels > max_pixels) {
    return Error{ErrorCode::TooLarge, "height map " + std::to_string(width) + " x " + std::to_string(height) +
                                          " does not fit in memory"};
  }
  std::vector<float> samples;
  try {
    samples.assign(static_cast<std::size_t>(pixels), fill);
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::TooLarge, "height map " + std::to_string(width) + " x " + std::to_string(height) +
                                          ": cannot allocate " + std::to_string(pixels * sizeof(float)) + " bytes"};
  } catch (const std::length_error&) {
    return Error{ErrorCode::TooLarge, "height map " + std::to_string(width) + " x " + std::to_string(height) +
                                          " does not fit in memory"};
  }
  return HeightMap(width, height, pixel_pitch_mm, std::move(samples));
}

void HeightMap::set_pixel_pitch_mm(double pixel_pitch_mm) {
  GRAIN_ASSERT(std::isfinite(pixel_pitch_mm) && pixel_pitch_mm >= 0.0);
  pixel_pitch_mm_ = pixel_pitch_mm;
  inv_pitch_ = pixel_pitch_mm > 0.0 ? 1.0 / pixel_pitch_mm : 0.0;
}

std::span<float> HeightMap::row(std::int32_t y) {
  GRAIN_ASSERT(y >= 0 && y < height_);
  const std::size_t w = static_cast<std::size_t>(width_);
  return std::span<float>(samples_).subspan(static_cast<std::size_t>(y) * w, w);
}

std::span<const float> HeightMap::row(std::int32_t y) const {
  GRAIN_ASSERT(y >= 0 && y < height_);
  const std::size_t w = static_cast<std::size_t>(width_);
  return std::span<const float>(samples_).subspan(static_cast<std::size_t>(y) * w, w);
}

float HeightMap::min() const {
  if (samples_.empty()) return 0.0f;
  float lo = std::numeric_limits<float>::quiet_NaN();
  for (const float s : samples_) {
    lo = (s < lo || std::isnan(lo)) ? s : lo;  // NaN s never wins the comparison
  }
  return lo;
}

float HeightMap::max() const {
  if (samples_.empty()) return 0.0f;
  float hi = std::numeric_limits<float>::quiet_NaN();
  for (const float s : samples_) {
    hi = (s > hi || std::isnan(hi)) ? s : hi;
  }
  return hi;
}

double HeightMap::mean() const {
  if (samples_.empty()) return 0.0;
  // Row sums first: keeps the rounding error of the double accumulation at O(width + height) ulps.
  double total = 0.0;
  for (std::int32_t y = 0; y < height_; ++y) {
    double row_sum = 0.0;
    for (const float s : row(y)) row_sum += static_cast<double>(s);
    total += row_sum;
  }
  return total / static_cast<double>(samples_.size());
}

namespace {

// Catmull-Rom weights for fraction t in [0, 1]: (0, 1, 0, 0) at t = 0, and they reproduce linear functions.
struct CubicWeights {
  float w[4];
};

CubicWeights catmull_rom(float t) {
  const float t2 = t * t;
  const float t3 = t2 * t;
  return {{0.5f * (-t3 + 2.0f * t2 - t), 0.5f * (3.0f * t3 - 5.0f * t2 + 2.0f), 0.5f * (-3.0f * t3 + 4.0f * t2 + t),
           0.5f * (t3 - t2)}};
}

// The four sample indices i0-1 .. i0+2 around a lattice position, clamped or wrapped into [0, n).
void cubic_indices(std::int32_t i0, std::int32_t n, Wrap wrap, std::size_t out[4]) {
  for (int k = 0; k < 4; ++k) {
    const std::int64_t i = static_cast<std::int64_t>(i0) + k - 1;
    std::int64_t j = 0;
    if (wrap == Wrap::Repeat) {
      j = (i + n) % n;  // i >= -1, so i + n >= 0
    } else {
      j = i < 0 ? 0 : (i >= n ? n - 1 : i);
    }
    out[k] = static_cast<std::size_t>(j);
  }
}

}  // namespace

float HeightMap::sample_bicubic_px(double x, double y, Wrap wrap) const {
  GRAIN_ASSERT(!samples_.empty());
  const detail::Lattice lx = detail::lattice(x, width_, inv_width_, wrap);
  const detail::Lattice ly = detail::lattice(y, height_, inv_height_, wrap);
  std::size_t xs[4];
  std::size_t ys[4];
  cubic_indices(lx.i0, width_, wrap, xs);
  cubic_indices(ly.i0, height_, wrap, ys);
  const CubicWeights wx = catmull_rom(lx.t);
  const CubicWeights wy = catmull_rom(ly.t);
  const std::size_t w = static_cast<std::size_t>(width_);
  float result = 0.0f;
  for (int r = 0; r < 4; ++r) {
    const float* row_ptr = samples_.data() + ys[r] * w;
    const float across = wx.w[0] * row_ptr[xs[0]] + wx.w[1] * row_ptr[xs[1]] + wx.w[2] * row_ptr[xs[2]] +
                         wx.w[3] * row_ptr[xs[3]];
    result += wy.w[r] * across;
  }
  return result;
}

void normalize_to_unit_range(HeightMap& map) {
  if (map.is_empty()) return;
  const double lo = static_cast<double>(map.min());
  const double hi = static_cast<double>(map.max());
  GRAIN_ASSERT(std::isfinite(lo) && std::isfinite(hi));
  const double range = hi - lo;
  for (float& s : map.samples()) {
    if (range > 0.0) {
      // (s - lo) and range are exact in double for float inputs, so lo -> 0 and hi -> 1 exactly.
      const double t = (static_cast<double>(s) - lo) / range;
      s = static_cast<float>(t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t));
    } else {
      s = 0.0f;
    }
  }
}

}  // namespace grain
