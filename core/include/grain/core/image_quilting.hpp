// 2D image quilting (Efros & Freeman 2001): a larger height map from a small sample, block by block, with random
// blocks, overlap-matched blocks, or overlap-matched blocks joined along the minimum-error boundary cut (`grain synth`).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// The three panels of Efros & Freeman's Fig. 2 (Miura 2011 Fig. 3).
enum class QuiltMode {
  Random,   ///< each block taken from a random place of the sample and pasted over the overlap
  Overlap,  ///< each block chosen among those matching the already filled overlap (within the tolerance), pasted
  Cut,      ///< chosen as Overlap, then joined along the minimum-error boundary cut through the overlap
};

/// "random", "overlap", "cut".
std::string_view quilt_mode_name(QuiltMode mode);
std::optional<QuiltMode> parse_quilt_mode(std::string_view name);

/// Parameters of quilt_image. Sizes in pixels.
struct ImageQuiltingOptions {
  std::int32_t width = 0;         ///< output size, >= 1
  std::int32_t height = 0;
  std::int32_t block_px = 64;     ///< block side; <= the sample's width and height
  std::int32_t overlap_px = 11;   ///< overlap between neighbouring blocks; 1 <= overlap <= block / 2
  QuiltMode mode = QuiltMode::Cut;
  double tolerance = 0.1;         ///< candidates with error <= (1 + tolerance) * best are chosen from; >= 0
  std::uint64_t seed = 1;
  /// Wrap in both directions: the last column and row of blocks overlap, and are matched and cut against, the
  /// first ones, so the output tiles seamlessly. Block positions are then spread evenly over the output (overlaps
  /// between `overlap_px` and block / 2); needs at least two blocks each way.
  bool tileable = false;
  /// Cut mode: blend old and new over this many pixels on either side of the seam (quilting::blend_weight) inside
  /// the overlap; 0 = the paper's hard cut. <= overlap_px.
  double blend_px = 0.0;
  /// Search every window of the sample at full resolution even for a large sample. By default a sample larger than
  /// 256 px is searched coarse to fine: every window of a 2^L-downsampled copy (L halvings, each leaving at least
  /// 128 px and a coarse block of at least 8 px), then the exact SSD of the full-resolution windows near the best
  /// coarse ones.
  bool exhaustive_search = false;

  static constexpr std::uint64_t kMaxOutputPixels = std::uint64_t{1} << 26;  ///< 8192 x 8192
  static constexpr std::uint64_t kMaxSamplePixels = std::uint64_t{1} << 22;  ///< 2048 x 2048
};

/// Seam statistics of a quilted map (see quilt_image for the definitions).
struct SeamStatistics {
  std::uint64_t seam_pairs = 0;       ///< adjacent output pixel pairs (not across the wrap) owned by different blocks
  double seam_rms = 0.0;              ///< RMS of their height differences (0 when there are none)
  std::uint64_t wrap_seam_pairs = 0;  ///< wrap-around pairs (last column/first column, last row/first row) ...
  double wrap_seam_rms = 0.0;         ///< ... owned by different blocks, and the RMS of their differences
  double neighbour_rms = 0.0;         ///< RMS difference over all adjacent pairs not across the wrap
  double wrap_rms = 0.0;              ///< RMS difference over all wrap-around pairs
  /// Per line of pairs (the pairs between columns x and x + 1, or rows y and y + 1): the largest RMS difference over
  /// the lines inside the map, and over the two wrap-around lines (last/first column, last/first row). A map that
  /// tiles has a wrap line no rougher than the lines inside it.
  double line_rms_max = 0.0;
  double wrap_line_rms_max = 0.0;
};

/// What a quilting run did.
struct ImageQuiltingStats {
  std::int32_t blocks_x = 0;
  std::int32_t blocks_y = 0;
  std::uint64_t blocks_with_overlap = 0;
  /// Mean over the blocks that had an overlap of the chosen block's mean squared difference per overlap pixel.
  double mean_overlap_error = 0.0;
  /// Mean number of candidates within the tolerance (Overlap and Cut modes).
  double mean_candidates = 0.0;
  SeamStatistics seams;
};

struct ImageQuiltingResult {
  HeightMap map;  ///< width x height, the sample's pixel pitch; every value lies in the sample's [min, max]
  ImageQuiltingStats stats;
};

/// Quilts `sample` into a width x height map.
///
/// Layout: blocks of block_px on a grid of step block_px - overlap_px, in raster order (left to right, top to
/// bottom); without `tileable` the grid covers the output and is cropped to it. A block's overlap is the part of it
/// already filled (strips along its left and top, plus right and bottom for the wrapping last column and row).
/// Search: the sum of squared differences over the overlap against every block position of the sample (by FFT,
/// exact near the decisions; coarse to fine for samples above 256 px, see exhaustive_search); windows that would
/// continue an overlapping neighbour's window verbatim are ruled out; the choice is
/// quilting::select_within_tolerance over the positions in raster order of the sample, with a generator seeded by
/// (seed, block index). The cut is quilting::min_error_boundary_cut
/// for left/top overlaps and quilting::minimum_error_cut over the block's pixel graph for the wrapping blocks.
/// Seams: a pixel is owned by the block whose cut side it ended on; seam_rms is the RMS over every pair of 4-adjacent
/// output pixels owned by different blocks of the difference of their final values; the wrap-around pairs (for
/// tileable output the neighbours across the edges) are counted apart.
/// Deterministic: the same sample and options give the same bits at any thread count (independent blocks run in
/// parallel waves; each block's result depends only on blocks placed before it in raster order).
/// Memory: about 9 bytes per output pixel, plus about 50 bytes per sample pixel of spectra and buffers.
/// Errors: InvalidArgument for an option out of range (naming the field, e.g. `block_px`, or `width x height`);
/// TooLarge for an output above kMaxOutputPixels or a sample above kMaxSamplePixels; InvalidArgument when the sample
/// is smaller than a block or not finite.
Result<ImageQuiltingResult> quilt_image(const HeightMap& sample, const ImageQuiltingOptions& options);

/// Seam statistics of `map` given the owner (block index) of every pixel, as defined for quilt_image; the wrap
/// figures are always computed (for a map that does not tile they measure how badly it would).
/// Precondition: owners.size() == map.pixel_count() (asserted).
SeamStatistics measure_seams(const HeightMap& map, std::span<const std::int32_t> owners);

}  // namespace grain
