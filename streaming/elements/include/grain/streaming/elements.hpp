// The elements stage (mesh quilting, Zhou 2006, over the die): between plan and apply, a swatch's elements quilted
// chart by chart over the part (core/chart_elements.hpp) and stored per tile, for apply to bake into the displacement.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/chart_elements.hpp"
#include "grain/core/displacement.hpp"
#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

inline constexpr std::string_view kElementsStage = "elements";
inline constexpr std::uint64_t kMinElementsMemoryBytes = std::uint64_t{64} << 20;

struct ElementsOptions {
  std::filesystem::path work_dir;  ///< a folder whose plan stage has finished
  std::filesystem::path swatch;    ///< the swatch (read_swatch()); every element a height field over its base
  double scale = 1.0;              ///< the swatch is scaled by this (lateral and height alike); > 0
  /// The synthesis runs in square windows of this area over each chart (its memory); 0: 100 element spacings².
  double patch_area_mm2 = 0.0;
  /// Elements are refused where the flattening (the chart's projection) stretches the surface under them by more.
  double max_area_distortion = 0.05;
  /// The draft rule apply will use (DisplacementRule): elements taller than it allows under them are refused.
  std::optional<double> draft_deg_per_mm = kDefaultDraftDegPerMm;
  double tolerance = 0.1;      ///< of the planar synthesis
  double normal_weight = 0.5;  ///< of the planar synthesis
  std::uint64_t seed = 1;
  /// Zhou 2006 §4.3's alignment of corresponding elements before a merge (ElementQuiltingOptions::deform), claimed by
  /// US 7,800,627: off by default.
  bool deform = false;
  /// For review: also write the placed elements as closed meshes in the shell over the part (binary PLY, a face
  /// property `element`), each on the plane of its chart through the surface under its centre. Held in memory while
  /// written (about 10 kB an element).
  std::filesystem::path elements_out;
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  std::function<void(std::string_view phase, double seconds)> on_phase_done;
  /// Phases "charts" (in "tiles") and "elements" (in "charts").
  ProgressCallback on_progress;
  std::function<bool()> is_cancelled;
};

/// What decides the stage's output besides the folder: a rerun with equal parameters is already done.
struct ElementsParameters {
  std::uint64_t swatch_hash = 0;  ///< hash_file_contents() of the swatch file
  std::string swatch_path;
  double scale = 1, patch_area_mm2 = 0, max_area_distortion = 0.05;
  std::optional<double> draft_deg_per_mm;
  double tolerance = 0.1, normal_weight = 0.5;
  std::uint64_t seed = 1;
  bool deform = false;
  std::uint64_t plan_hash = 0;  ///< hash_file_contents() of plan.json
  friend bool operator==(const ElementsParameters&, const ElementsParameters&) = default;
};

struct ElementsFigures {
  std::uint64_t swatch_elements = 0;
  double element_spacing_mm = 0;   ///< of the scaled swatch
  double window_area_mm2 = 0;      ///< as used
  std::uint64_t charts = 0, charts_with_elements = 0;  ///< charts quilted, and of those the ones given elements
  std::uint64_t charts_skipped = 0;  ///< smaller than one synthesis cell (their neighbours' elements may reach over)
  ChartQuiltingReport quilting;    ///< summed over the charts
  std::uint64_t shapes = 0;        ///< height images stored: the swatch's elements and the merges
  std::uint64_t tile_entries = 0;  ///< instances written to tiles (an element near a tile border is in several)
  double area_distortion_max = 0;  ///< of the placed elements
  double footprint_within_5pct = 0;  ///< fraction of placed elements whose footprint_area_ratio is within 1 ± 0.05
  double elements_per_second = 0;
};

struct ElementsRecord {
  ElementsParameters parameters;
  ElementsFigures figures;
  double seconds = 0;
  std::uint64_t peak_rss_bytes = 0;
};

struct ElementsReport {
  bool already_done = false;
  ElementsRecord record;
};

/// The swatch at `path` scaled by `scale`, every element checked to be a height field standing on z = 0 (what the bake
/// needs). Errors: those of read_swatch(); InvalidArgument naming the file and the first element that is not.
Result<Swatch> read_die_swatch(const std::filesystem::path& path, double scale);

/// Quilts the swatch over the part: charts (the label's regions, in the plan's order) one after another, each as a
/// raster of its own triangles and its neighbours' within the distortion bound (paged in from the tiles over its box),
/// quilted with the elements of the charts before it as output already there (quilt_chart()). Writes the element
/// shapes, each tile's instances (those whose box meets the tile's) and DIR/tiles/elements.json; marks the stage.
/// Deterministic: the same folder contents and options give the same files at any thread count and tile size.
/// Memory: the cache (half the budget), one chart's raster (at most an eighth) and synthesis, the placed elements (about 100 B
/// each, with the swatch's and the merges' meshes).
/// Errors: InvalidArgument (options, a folder without plan, a swatch element that is not a height field, naming it, a
/// swatch whose element spacing is under 2 of the part's typical mesh edges),
/// those of read_swatch() and the tiles, TooLarge (a chart's raster beyond an eighth of the budget), Cancelled.
Result<ElementsReport> quilt_die_elements(const ElementsOptions& options);

/// DIR/tiles/elements.json. Errors: Io, Malformed naming the key.
Result<ElementsRecord> read_elements_record(const std::filesystem::path& work_dir);

/// One placed element as a tile stores it: shape `shape` (an image over its plane) moved by (tx, ty) in the (u, v)
/// plane of plan region `chart`, over the surface whose depth p·n lies in [depth_lo, depth_hi] under it.
struct ElementInstance {
  std::uint32_t chart = 0, shape = 0;
  double tx = 0, ty = 0;
  float depth_lo = 0, depth_hi = 0;
  Vec3f box_min, box_max;  ///< the 3D box it can displace vertices in
};

/// The shapes' height images (DIR/tiles/elements/shapes.bin). Errors: Io, Malformed naming the file and offset.
Result<std::vector<ElementHeightImage>> read_element_shapes(const std::filesystem::path& work_dir);
/// Tile `id`'s instances (DIR/tiles/elements/NNNNNN.bin). Errors: Io, Malformed naming the file and offset.
Result<std::vector<ElementInstance>> read_tile_elements(const std::filesystem::path& work_dir, TileId id);

/// The height of the elements at a surface point: the one formula every copy of a vertex goes through (so shared
/// vertices move alike in every tile that holds them).
class ElementLookup {
 public:
  ElementLookup(std::span<const PlannedRegion> charts, std::span<const ElementHeightImage> shapes,
                std::vector<ElementInstance> instances);
  /// The largest height (mm, >= 0) of an instance whose box holds p, whose chart's normal is within 60° of `normal`
  /// and whose surface depth range holds p; 0 off every element. Every instance is checked for the boxes holding p.
  double height_at(Vec3f p, Vec3f normal) const;

 private:
  std::span<const PlannedRegion> charts_;
  std::span<const ElementHeightImage> shapes_;
  std::vector<ElementInstance> instances_;
  // The instances bucketed by their boxes on a square grid of (x, y), so a vertex meets only those over it.
  double cell_ = 1;
  Vec2d origin_;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::vector<std::uint32_t>> buckets_;
};

}  // namespace grain::streaming
