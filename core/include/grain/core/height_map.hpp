// HeightMap: a row-major grid of float heights with a physical pixel pitch, and fast bilinear/bicubic sampling.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/status.hpp"

namespace grain {

/// What sampling does outside the grid: Clamp repeats the border pixels, Repeat wraps (a tileable texture).
enum class Wrap { Clamp, Repeat };

/// A height map (a grayscale image of heights).
///
/// Storage: `width() * height()` floats, row-major, row 0 first; row 0 is the TOP row of the image as written to or
/// read from an image file. Memory: exactly `4 * width * height` bytes of samples.
///
/// Coordinates (one convention everywhere in grain):
/// - pixel coordinates (x, y): x grows to the right along a row, y grows DOWN the image (towards higher rows);
///   the centre of pixel (column i, row j) is at (i + 0.5, j + 0.5); the grid covers [0, width] x [0, height].
/// - millimetres (u, v): u = x * pixel_pitch_mm, v = y * pixel_pitch_mm (u right, v down, origin at the top-left
///   corner of the top-left pixel). Pixel centres are at ((i + 0.5) * pitch, (j + 0.5) * pitch).
///
/// A default-constructed map is empty (0 x 0). A non-empty map has width > 0 and height > 0.
/// Not internally synchronised: concurrent const use (sampling) is safe; mutation needs exclusive access.
class HeightMap {
 public:
  HeightMap() = default;

  /// A width x height map filled with `fill`. pixel_pitch_mm is the size of one pixel in mm (0 = unknown).
  /// Errors: InvalidArgument if width or height is not positive, or the pitch is negative or not finite;
  /// TooLarge if 4 * width * height overflows or cannot be allocated.
  static Result<HeightMap> create(std::int32_t width, std::int32_t height, double pixel_pitch_mm, float fill = 0.0f);

  std::int32_t width() const { return width_; }
  std::int32_t height() const { return height_; }
  bool is_empty() const { return samples_.empty(); }
  /// width * height.
  std::size_t pixel_count() const { return samples_.size(); }
  /// Size of one (square) pixel in mm; 0 when unknown.
  double pixel_pitch_mm() const { return pixel_pitch_mm_; }
  /// Sets the pitch; must be finite and >= 0 (asserted).
  void set_pixel_pitch_mm(double pixel_pitch_mm);

  /// All samples, row-major, row 0 (top) first.
  std::span<float> samples() { return samples_; }
  std::span<const float> samples() const { return samples_; }
  /// Row `y` (0 = top); y in [0, height).
  std::span<float> row(std::int32_t y);
  std::span<const float> row(std::int32_t y) const;
  /// The sample of column x, row y; both in range (asserted).
  float at(std::int32_t x, std::int32_t y) const {
    GRAIN_ASSERT(x >= 0 && x < width_ && y >= 0 && y < height_);
    return samples_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
  }
  float& at(std::int32_t x, std::int32_t y) {
    GRAIN_ASSERT(x >= 0 && x < width_ && y >= 0 && y < height_);
    return samples_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)];
  }

  /// Smallest / largest sample; 0 for an empty map. NaN samples are ignored (all-NaN gives NaN).
  float min() const;
  float max() const;
  /// Arithmetic mean, accumulated in double; 0 for an empty map.
  double mean() const;

  /// Bilinear interpolation at pixel coordinates (x, y) (see the class comment: pixel centres at i + 0.5).
  /// Exact at pixel centres. Precondition: non-empty map (asserted). Any input (huge, infinite or NaN coordinates)
  /// reads only inside the grid; a NaN coordinate gives an unspecified sample value.
  /// Thread-safe, allocation-free, no branches on the coordinates beyond min/max selections.
  float sample_bilinear_px(double x, double y, Wrap wrap) const;
  /// Bilinear interpolation at (u, v) in mm; needs pixel_pitch_mm() > 0 (asserted).
  float sample_bilinear_mm(double u_mm, double v_mm, Wrap wrap) const {
    GRAIN_ASSERT(pixel_pitch_mm_ > 0.0);
    return sample_bilinear_px(u_mm * inv_pitch_, v_mm * inv_pitch_, wrap);
  }
  /// Catmull-Rom bicubic interpolation (4x4 neighbours); exact at pixel centres and reproduces linear ramps away
  /// from Clamp borders. May overshoot the sample range near steps. Same preconditions and safety as bilinear.
  float sample_bicubic_px(double x, double y, Wrap wrap) const;
  float sample_bicubic_mm(double u_mm, double v_mm, Wrap wrap) const {
    GRAIN_ASSERT(pixel_pitch_mm_ > 0.0);
    return sample_bicubic_px(u_mm * inv_pitch_, v_mm * inv_pitch_, wrap);
  }

 private:
  HeightMap(std::int32_t width, std::int32_t height, double pixel_pitch_mm, std::vector<float> samples);

  std::int32_t width_ = 0;
  std::int32_t height_ = 0;
  double pixel_pitch_mm_ = 0.0;
  double inv_pitch_ = 0.0;  // 1 / pitch, 0 when the pitch is unknown
  double inv_width_ = 0.0;  // 1 / width and 1 / height, for Repeat without divisions
  double inv_height_ = 0.0;
  std::vector<float> samples_;
};

/// Maps the samples linearly so that min() becomes 0 and max() becomes 1 exactly (a constant map becomes all 0).
/// Precondition: all samples finite (asserted in debug builds).
void normalize_to_unit_range(HeightMap& map);

namespace detail {

// Floor of a double already limited to |v| < 2^31, without a libm call (baseline x86-64 has no roundsd).
inline std::int32_t floor_to_int(double v) {
  const auto t = static_cast<std::int32_t>(v);  // truncates towards zero
  return t - static_cast<std::int32_t>(v < static_cast<double>(t));
}

// The lattice position of a pixel coordinate along one axis of length n: the index i0 of the sample at or left of
// it, its neighbour i1 (i0 + 1, clamped or wrapped) and the fraction t in [0, 1] between them. NaN-safe: the
// comparisons are written so that NaN falls to a bound, so indices are always in [0, n).
struct Lattice {
  std::int32_t i0;
  std::int32_t i1;
  float t;
};

inline Lattice lattice_clamp(double coord, std::int32_t n) {
  double c = coord - 0.5;  // sample i sits at i + 0.5
  const double hi = static_cast<double>(n - 1);
  c = c > 0.0 ? c : 0.0;  // NaN -> 0
  c = c < hi ? c : hi;
  const std::int32_t i0 = floor_to_int(c);
  const std::int32_t i1 = i0 + 1 < n ? i0 + 1 : n - 1;
  return {i0, i1, static_cast<float>(c - static_cast<double>(i0))};
}

// Reduces a coordinate into [0, n) for Repeat; |coord| beyond 2^30 periods loses all meaning and is clamped first.
// Multiplies by 1/n instead of dividing (a division costs as much as the rest of the sample); when rounding puts the
// quotient on the wrong side of an integer, c lands just outside [0, n) and the final selections bring it to 0,
// the same point of the periodic map.
inline double wrap_coordinate(double c, std::int32_t n, double inv_n) {
  const double period = static_cast<double>(n);
  double q = c * inv_n;
  q = q > -1073741824.0 ? q : -1073741824.0;  // NaN -> bound
  q = q < 1073741824.0 ? q : 1073741824.0;
  c -= static_cast<double>(floor_to_int(q)) * period;
  c = c > 0.0 ? c : 0.0;  // rounding (and NaN) may leave c just outside [0, n)
  return c < period ? c : 0.0;
}

inline Lattice lattice_repeat(double coord, std::int32_t n, double inv_n) {
  const double c = wrap_coordinate(coord - 0.5, n, inv_n);
  const std::int32_t i0 = floor_to_int(c);
  const std::int32_t i1 = i0 + 1 < n ? i0 + 1 : 0;
  return {i0, i1, static_cast<float>(c - static_cast<double>(i0))};
}

inline Lattice lattice(double coord, std::int32_t n, double inv_n, Wrap wrap) {
  return wrap == Wrap::Repeat ? lattice_repeat(coord, n, inv_n) : lattice_clamp(coord, n);
}

}  // namespace detail

inline float HeightMap::sample_bilinear_px(double x, double y, Wrap wrap) const {
  GRAIN_ASSERT(!samples_.empty());
  const detail::Lattice lx = detail::lattice(x, width_, inv_width_, wrap);
  const detail::Lattice ly = detail::lattice(y, height_, inv_height_, wrap);
  const std::size_t w = static_cast<std::size_t>(width_);
  const float* r0 = samples_.data() + static_cast<std::size_t>(ly.i0) * w;
  const float* r1 = samples_.data() + static_cast<std::size_t>(ly.i1) * w;
  const float a = r0[lx.i0] + (r0[lx.i1] - r0[lx.i0]) * lx.t;
  const float b = r1[lx.i0] + (r1[lx.i1] - r1[lx.i0]) * lx.t;
  return a + (b - a) * ly.t;
}

}  // namespace grain
