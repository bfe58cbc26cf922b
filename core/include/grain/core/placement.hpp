// Placement search of 3D image quilting: the texture offset whose heights best match the already textured overlap
// band of a region, searched coarse to fine, chosen at random within a tolerance (Miura 2011 §4.3.3; Efros & Freeman
// 2001 §2.1).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/height_map.hpp"
#include "grain/core/quilting.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Heights to match, rasterised on the texture's pixel grid (the overlap band of a region, projected into its
/// texture plane). Pixel (x, y) of the template lies on texture pixel (x + offset_x, y + offset_y).
/// weight[i] = how much sample mass fell on pixel i (0: none), weighted_value[i] = sum of weight * height there (so
/// the pixel's height is weighted_value / weight). Row-major, row 0 first, width * height entries each.
struct PlacementTemplate {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::vector<double> weight;
  std::vector<double> weighted_value;
};

/// How find_placement searches and chooses.
struct PlacementOptions {
  /// Offsets with error <= (1 + tolerance) * best qualify (Efros & Freeman); finite, >= 0. A huge tolerance gives a
  /// nearly uniform random placement.
  double tolerance = 0.1;
  /// Per coarse level: the offsets within (1 + 2 tolerance) of the level's best are refined, at least the
  /// min_candidates lowest; when more qualify, a seeded uniform sample of max_candidates of them that always holds
  /// the min_candidates lowest. 1 <= min_candidates <= max_candidates.
  std::size_t min_candidates = 32;
  std::size_t max_candidates = 256;
  /// The pyramid goes one level coarser while the exhaustive work at the coarsest level (offsets x nonzero template
  /// pixels) exceeds this, and the coarser template keeps at least min_coarse_side_px on its shorter side.
  std::uint64_t max_exhaustive_work = std::uint64_t{1} << 26;
  std::int32_t min_coarse_side_px = 8;  ///< >= 1
  /// When the coarsest level's exhaustive work still exceeds this (a small template over a large texture: the
  /// pyramid cannot go coarser without losing the template), its offsets are first searched on a lattice of step
  /// 2^k, the smallest that fits this work, and refined by halving the step around the kept candidates (3 x 3
  /// offsets each) down to single offsets. >= 1; 2^64 - 1 searches every offset of the coarsest level.
  std::uint64_t max_coarse_work = std::uint64_t{1} << 19;
  /// At most this many pyramid levels (>= 1); 1 searches every offset at full resolution.
  std::int32_t max_levels = 16;
  /// Search on the torus: the texture tiles, so every offset t in [0, W) x [0, H) is valid and template pixel p is
  /// compared with texture pixel (p + t) mod (W, H). The template may then be larger than the texture (pixels that
  /// wrap onto the same texture pixel each add their term). A coarser level is used only while the finer texture
  /// level's width and height are both even, so that halving keeps the period exact (a texture whose sides are
  /// multiples of 2^k can use k halvings).
  bool wrap = false;
};

/// What find_placement chose.
struct Placement {
  std::int32_t offset_x = 0;  ///< in [0, texture width - template width]; on the torus in [0, texture width)
  std::int32_t offset_y = 0;  ///< in [0, texture height - template height]; on the torus in [0, texture height)
  double error = 0.0;         ///< mean squared difference at the offset: sum w (H - v)^2 / sum w, = placement_error
  double best_error = 0.0;    ///< the smallest error found at full resolution
  std::size_t candidate_count = 0;    ///< full-resolution offsets within (1 + tolerance) * best_error
  std::size_t evaluated_offsets = 0;  ///< full-resolution offsets whose error was computed
  std::int32_t levels = 0;            ///< pyramid levels used (1 = exhaustive at full resolution)
};

/// One level of a PlacementTexture's pyramid: width * height samples, row-major.
struct PlacementTextureLevel {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::span<const float> samples;
};

/// A texture prepared for many placement searches (one per region): checked once (every sample finite) and its
/// pyramid built once. Level 0 is the texture itself (viewed: the HeightMap must outlive this object and stay
/// unchanged); level k halves level k - 1 by 2x2 box means (an odd last row or column dropped), down to a shorter
/// side of 1. Memory: under 1/3 of the texture's (floats). Immutable after create, so shared use is thread-safe.
class PlacementTexture {
 public:
  /// Errors: InvalidArgument for an empty texture or a non-finite sample (naming the pixel).
  static Result<PlacementTexture> create(const HeightMap& texture);
  std::int32_t width() const { return width_; }
  std::int32_t height() const { return height_; }
  std::size_t level_count() const { return 1 + coarse_.size(); }
  /// Level k < level_count() (asserted).
  PlacementTextureLevel level(std::size_t k) const;

 private:
  struct Coarse {
    std::int32_t width = 0;
    std::int32_t height = 0;
    std::vector<float> samples;
  };
  std::int32_t width_ = 0;
  std::int32_t height_ = 0;
  std::span<const float> full_;
  std::vector<Coarse> coarse_;  // level k is coarse_[k - 1]
};

/// The texture offset for a template: error(t) = sum w (H(p + t) - v)^2 / sum w over the template pixels p with
/// w > 0, v = weighted_value / weight, the whole template inside the texture (options.wrap: on the torus, H(p + t)
/// read at (p + t) mod the texture size, every t in [0, W) x [0, H)).
///
/// Coarse to fine: the texture is halved by 2x2 box averages (odd last rows and columns dropped), the template by
/// summing weights and weighted values over 2x2 cells (its size rounded up), while the work at the coarsest level
/// exceeds options.max_exhaustive_work (see PlacementOptions). The coarsest level evaluates every offset; each finer
/// level evaluates the children (2c - 1 .. 2c + 2 per axis, clamped; wrapped on the torus) of the coarser level's
/// candidates. At full
/// resolution the choice is quilting::select_within_tolerance over the evaluated offsets in raster order (offset_y
/// major), so ties are counted in raster order. The rng is used for the coarse samples (only when more than
/// max_candidates qualify) and for that final choice.
///
/// Deterministic: every error is summed in raster order of the template, so the result is bit-identical at any
/// thread count (offsets are evaluated in parallel with TBB) and `error` equals placement_error at the offset.
/// Memory: the texture's pyramid (< 1/3 of the texture as floats; built per call, see PlacementTexture), 8 bytes
/// per offset of the coarsest level, and about 24 bytes per nonzero template pixel per level. Thread-safe for
/// distinct rngs.
/// Errors (InvalidArgument, naming the input): an empty texture or template, a template larger than the texture
/// (unless options.wrap),
/// weight / weighted_value sizes other than width * height, a negative or non-finite weight, a non-finite
/// weighted_value or one without weight, no positive weight, a non-finite texture sample, or options out of range.
Result<Placement> find_placement(const HeightMap& texture, const PlacementTemplate& tmpl,
                                 const PlacementOptions& options, quilting::QuiltRng& rng);
/// The same search on a prepared texture (no per-call check of the texture or pyramid building): bit-identical
/// results to the HeightMap form. Use it when one texture serves many regions.
Result<Placement> find_placement(const PlacementTexture& texture, const PlacementTemplate& tmpl,
                                 const PlacementOptions& options, quilting::QuiltRng& rng);

/// The error at one offset, summed directly over the template in raster order (the reference find_placement agrees
/// with bit for bit). Preconditions (asserted): a valid template (as find_placement checks) and an offset that keeps
/// the template inside the texture; with `wrap` (find_placement's torus) any offset in [0, W) x [0, H) and any
/// template size, texture pixels read modulo the texture size.
double placement_error(const HeightMap& texture, const PlacementTemplate& tmpl, std::int32_t x, std::int32_t y,
                       bool wrap = false);

}  // namespace grain
