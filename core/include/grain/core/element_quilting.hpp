// Planar mesh quilting (Zhou et al. 2006 §4): patches of a swatch's elements stitched over a rectangle of the base
// plane on a grid of cells, keeping every element whole.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"

namespace grain {

/// What the synthesis does with a cell of the output grid.
enum class CellState {
  Quilt,    ///< quilt it (every cell, unless the options say otherwise)
  Done,     ///< already covered (by `existing` elements): counts as processed around a seed, never quilted
  Outside,  ///< not part of the output: neither quilted nor matched against
};

/// Where an output element came from: swatch element `element` moved by `translation` (output = swatch + t).
struct ElementSource {
  std::uint32_t element = 0;
  Vec2d translation;
  friend bool operator==(const ElementSource&, const ElementSource&) = default;
};

/// One element of the output, in output coordinates.
struct QuiltedElement {
  SwatchElement mesh;
  /// One source for a rigid copy (mesh = the swatch element's positions + translation, computed in double and
  /// rounded to float); the sources of both parties for a merge (§4.3: two corresponding elements cut by a graph
  /// cut and stitched into one).
  std::vector<ElementSource> sources;
  bool is_merge() const { return sources.size() > 1; }
};

struct ElementQuiltingOptions {
  Vec2d size;                 ///< the output rectangle [0, size], mm; > 0
  double cell_mm = 0.0;       ///< grid cell; 0 (default) is 1.5 x the swatch's element spacing
  /// Zhou 2006 §4.2 (after Efros & Freeman): the translation is drawn at random among those whose mismatch is at
  /// most (1 + tolerance) x the least one. >= 0.
  double tolerance = 0.1;
  double normal_weight = 0.5;  ///< weight of the normal difference against the squared distance in the mismatch
  std::uint64_t seed = 1;
  /// Zhou 2006 §4.3's alignment of corresponding elements before they are merged, claimed by US 7,800,627 (filed
  /// 2007, probably in force until mid-2027): off by default. Here the patch element is moved and scaled in the plane
  /// (heights kept) so its footprint's centre and area match its partner's, then the two are cut and merged as without.
  bool deform = false;
  /// Asked once per cell; true stops the synthesis with Cancelled.
  std::function<bool()> is_cancelled{};
  /// The state of the cell [lo, hi]; empty: every cell is quilted. (A patch of a curved surface quilts the cells over
  /// its uncovered part, treats those over covered triangles as done.)
  std::function<CellState(Vec2d lo, Vec2d hi)> cell_state{};
  /// Elements already in the output, in its coordinates: matched against and kept clear of (never replaced or merged
  /// with), not returned.
  std::vector<QuiltedElement> existing{};
};

/// What the synthesis did. Mismatches are the §4.2 energy per unit sample weight (0: identical surfaces).
struct ElementQuiltingReport {
  double cell_mm = 0;
  std::uint32_t cells_x = 0, cells_y = 0;  ///< output grid
  std::uint32_t swatch_cells_x = 0, swatch_cells_y = 0;
  std::uint64_t steps = 0;          ///< cells processed (one translation each)
  std::uint64_t matched_steps = 0;  ///< steps with already placed output around the seed, where matching decides
  double chosen_mismatch_mean = 0;  ///< over the matched steps: the chosen translation's mismatch
  double random_mismatch_mean = 0;  ///< over the matched steps: the mean over all candidate translations
  std::uint64_t candidates_evaluated = 0;
  // The census of patch elements (§4.3 merging).
  std::uint64_t copied = 0;    ///< no partner: copied
  std::uint64_t replaced = 0;  ///< the output partner lay wholly in the overlap and gave way
  std::uint64_t kept = 0;      ///< the patch element lay wholly in the overlap, or met an existing one: it gave way
  std::uint64_t merged = 0;    ///< both reached out of the overlap: cut and stitched into one element
  std::uint64_t aligned = 0;   ///< of the pairs merged, those aligned first (options.deform)
  std::uint64_t dropped = 0;   ///< could not be placed without touching another element (several partners, or a
                               ///< merge that would touch a third, or a partner that is not a height field)
  /// Elements per mm², of those centred at least one element spacing inside the swatch's base and the output's
  /// rectangle (so the thinning at the swatch's edges does not count).
  double swatch_density_per_mm2 = 0;
  double output_density_per_mm2 = 0;
};

struct ElementQuiltingResult {
  std::vector<QuiltedElement> elements;  ///< pairwise apart (their footprint hulls do not overlap)
  ElementQuiltingReport report;
};

/// A swatch made ready for quilting at one cell size: its elements measured, their distance-field blocks and the
/// swatch's field (8 B per voxel over its base), by translation step. Reusable for many syntheses (the patches of a
/// curved surface); read-only, so several threads may quilt with one.
class PreparedSwatch {
 public:
  /// `cell_mm` 0: 1.5 x the element spacing. Errors: InvalidArgument (no element, an empty base, a bad cell, a swatch
  /// less than 3 cells across), TooLarge (a field of more than 2^26 voxels).
  static Result<PreparedSwatch> create(const Swatch& swatch, double cell_mm = 0.0);
  PreparedSwatch(PreparedSwatch&&) noexcept;
  PreparedSwatch& operator=(PreparedSwatch&&) noexcept;
  ~PreparedSwatch();

  const Swatch& swatch() const;
  double cell_mm() const;
  /// The translations the synthesis tries, in its output's coordinates: a × step − origin for whole a (and the same in
  /// y). An existing rigid copy at one of them shares its swatch element's field block; any other is rasterised.
  struct TranslationLattice {
    double step = 0;
    Vec2d origin;
  };
  TranslationLattice lattice() const;

  struct Impl;

 private:
  explicit PreparedSwatch(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
  friend Result<ElementQuiltingResult> quilt_elements(const PreparedSwatch& swatch, const ElementQuiltingOptions& options);
};

/// Quilts `swatch` over the rectangle options.size (Zhou 2006 §4): cells in the order of §4.1 (the unprocessed cell
/// with the most processed neighbours first), for each the translation by whole cells that best matches the output
/// already placed in the processed neighbours (§4.2: distance from output surface samples to the swatch's faces
/// and back, with their normals' difference, through distance fields on voxel grids), then the §4.3 merge of the
/// patch's elements into the output. Elements are never cut: each is a rigid copy or a recorded merge of two.
///
/// Deterministic: the same swatch and options give the same elements at any thread count (the candidates are
/// scored in parallel, each on its own). Memory: the output's elements, plus a distance field of 8 B per voxel
/// over the output rectangle (voxels of spacing / 8 across, height / 6 up).
/// Errors: InvalidArgument (size, cell or tolerance out of range, a swatch less than 3 cells across, a swatch of
/// no element), TooLarge (more than 10^6 cells or 2^26 voxels), Cancelled.
Result<ElementQuiltingResult> quilt_elements(const Swatch& swatch, const ElementQuiltingOptions& options);
/// The same with a prepared swatch; options.cell_mm must be 0 or its cell (else InvalidArgument).
Result<ElementQuiltingResult> quilt_elements(const PreparedSwatch& swatch, const ElementQuiltingOptions& options);

}  // namespace grain
