// The label stage (Miura 2011 §4.1, DESIGN.md §2.3): every triangle's smoothed normal binned on the Gaussian sphere
// around the ejection direction, regions as connected components of same-bin triangles found across tiles, small
// regions merged, a projection frame per region, optional splitting to a maximum extent; written as the triangle
// streams "region" and "bin" and the table DIR/tiles/regions.json that the planner reads.
#pragma once

#include <tbb/task_arena.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/normal_bins.hpp"
#include "grain/core/mask.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

/// The triangle streams the stage writes (AttributeType::Int32, one per triangle): the region id (0 .. regions-1),
/// and the triangle's own bin (-1: no normal, see LabelOptions).
inline constexpr std::string_view kRegionStream = "region";
inline constexpr std::string_view kBinStream = "bin";
/// The stage's name in the manifest.
inline constexpr std::string_view kLabelStage = "label";
/// The smallest memory_budget_bytes the stage accepts.
inline constexpr std::uint64_t kMinLabelMemoryBytes = std::uint64_t{64} << 20;

/// How a region's projection normal is chosen (Miura 2011 §4.1 and two alternatives).
enum class ProjectionRule {
  Paper,    ///< polar caps along the bin centre, other regions along the binning normal of their central triangle
            ///< (the triangle whose centroid is nearest the region's area centroid; ties: smallest triangle key)
  Mean,     ///< the area-weighted mean of the triangles' binning normals
  Minimax,  ///< the axis of the smallest cone holding the region's binning normals: the least largest elongation
};
/// "paper", "mean", "minimax".
std::string_view projection_rule_name(ProjectionRule rule);
/// Errors: InvalidArgument naming `projection` and the accepted names.
Result<ProjectionRule> parse_projection_rule(std::string_view name);

/// How the surface is cut into regions: the paper's connected same-bin components (Miura 2011 §4.1), or charts that
/// follow the part (docs/design.md §7, "Charts").
enum class RegionMode {
  Bins,    ///< connected components of triangles whose normals fall in the same bin of `bins`
  Charts,  ///< connected charts whose normals fit in a cone of half angle arccos(1/(1 + ε)), borders along creases
};
/// "bins", "charts".
std::string_view region_mode_name(RegionMode mode);
/// Errors: InvalidArgument naming `regions` and the accepted names.
Result<RegionMode> parse_region_mode(std::string_view name);
inline constexpr RegionMode kDefaultRegionMode = RegionMode::Charts;
/// ε of the charts, percent: 3.7 %, the worst bound of the default latlong:12x12 bins, so the two compare at equal
/// distortion.
inline constexpr double kDefaultMaxElongationPercent = 3.7;
/// Faces meeting at more than this (degrees) make a crease: charts do not grow across one before they have grown
/// everywhere else, so their borders (and the seams there) lie along creases, where relief hides them.
inline constexpr double kDefaultCreaseAngleDeg = 30.0;

/// The cone half angle θ = arccos(1/(1 + ε)) (radians) whose normals are stretched by at most ε (a fraction) by a
/// projection along the cone's axis (eq. 4.1).
double chart_half_angle_rad(double max_elongation_percent);
/// The atoms the charts are grown from: the coarsest healpix bins whose every pixel's radius is at most a third of
/// θ, so atoms are small against a chart and their borders follow the normal field closely.
BinSpec chart_atom_bins(double max_elongation_percent);

/// The projection rule when none is asked for: minimax, which measured lowest on the demo parts for both the
/// largest and the mean elongation (docs/design.md §7, "Regions").
inline constexpr ProjectionRule kDefaultProjection = ProjectionRule::Minimax;
/// The default min_region_area_mm2, mm²: about the area the planner's overlap band needs on each side of a seam
/// (21 loops of 50 µm edges ≈ 1 mm wide; 20 × 20 px at 50 µm/px). Smaller regions cannot hold a placement.
inline constexpr double kDefaultMinRegionAreaMm2 = 1.0;

struct LabelOptions {
  std::filesystem::path work_dir;  ///< a folder whose normals stage has finished
  RegionMode regions = kDefaultRegionMode;
  BinSpec bins{};                  ///< bins mode: default latlong:12x12, the paper's bins for its car part
  /// Charts mode: the largest elongation (eq. 4.1, percent, in (0, 50]) a chart's projection may give any triangle.
  double max_elongation_percent = kDefaultMaxElongationPercent;
  /// Degrees in (0, 180): edges whose two faces' geometric normals differ by more are creases (both modes count
  /// the border length along creases; charts prefer their borders there).
  double crease_angle_deg = kDefaultCreaseAngleDeg;
  Vec3d eject{0, 0, 1};            ///< ejection direction; any non-zero finite vector, normalised
  /// When set, `eject` is ignored: the pull direction is searched (search_pull_direction()) for a grain that needs
  /// this draft (degrees in [0, 90): the apply stage's depth × draft rule).
  std::optional<double> eject_auto_draft_deg;
  /// Bins mode only: charts always project along the axis of their smallest cone (minimax), which their bound needs.
  ProjectionRule projection = kDefaultProjection;
  /// Several grains: grain k + 1 is the faces grain_masks[k] holds (parse_mask(); the first mask that holds a face
  /// wins; a draft mask against the pull in force), grain 0 the rest. No region holds faces of two grains, so every
  /// grain border is a region border. Mesh and group masks select faces within grain_mask_tolerance_mm (> 0).
  std::vector<std::string> grain_masks;
  double grain_mask_tolerance_mm = kDefaultMaskToleranceMm;
  /// Bins mode: regions under this area (mm², >= 0; 0: no merging) merge into the neighbour with the longest shared
  /// boundary.
  double min_region_area_mm2 = kDefaultMinRegionAreaMm2;
  /// When set (mm, > 0): regions whose projection does not fit in a square of this side are split on a grid in
  /// their projection plane so every resulting region fits.
  std::optional<double> max_extent_mm;
  /// Bound on the memory the stage holds (tile cache, tiles in flight, the border and region tables), at least
  /// kMinLabelMemoryBytes.
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  /// Called after each phase with its name and seconds.
  std::function<void(std::string_view phase, double seconds)> on_phase_done;
  /// Asked once per tile; true stops the stage with ErrorCode::Cancelled (nothing is marked done).
  std::function<bool()> is_cancelled;
  /// Progress of each pass over the tiles, in "tiles": "ghosts", "shared" (both within phase "ghosts"), "label",
  /// "centre" (projection paper) or "cones" (projection minimax, in "regions"; both within "frames"), "extent" and
  /// "split" (max_extent_mm only), "write" (progress.hpp).
  ProgressCallback on_progress;
};

/// The parameters that decide the result; a finished stage with the same ones is not redone.
struct LabelParameters {
  RegionMode regions = kDefaultRegionMode;
  BinSpec bins{};  ///< charts: their atoms' bins (chart_atom_bins())
  double max_elongation_percent = kDefaultMaxElongationPercent;
  double crease_angle_deg = kDefaultCreaseAngleDeg;
  Vec3d eject{0, 0, 1};  ///< normalised; with eject_auto_draft_deg, the direction the search found
  std::optional<double> eject_auto_draft_deg;
  ProjectionRule projection = kDefaultProjection;
  double min_region_area_mm2 = kDefaultMinRegionAreaMm2;
  std::optional<double> max_extent_mm;
  std::uint32_t smoothing_passes = 0;  ///< of the normals the labels were made from (DIR/tiles/normals.json)
  std::vector<std::string> grain_masks;
  std::vector<std::uint64_t> grain_mask_hashes;  ///< mask_surface_hashes() of the grain masks
  double grain_mask_tolerance_mm = kDefaultMaskToleranceMm;
  friend bool operator==(const LabelParameters&, const LabelParameters&) = default;
};

struct RegionNeighbour {
  std::uint32_t region = 0;
  double shared_length_mm = 0;  ///< total length of the manifold edges the two regions share
};

/// One region of DIR/tiles/regions.json.
struct RegionRecord {
  std::uint32_t id = 0;
  std::int32_t bin = -1;   ///< the bin of its triangles (of the host after merging); -1: no triangle had a normal
  std::uint32_t part = 0;  ///< connected part of the mesh (edge-connected, ignoring bins), 0 .. parts-1
  std::uint32_t grain = 0;  ///< the grain of its faces (LabelOptions::grain_masks)
  double area_mm2 = 0;
  std::uint64_t triangles = 0;
  Vec3d normal{0, 0, 1};  ///< projection normal (unit)
  Vec3d u{1, 0, 0};       ///< in-plane axes by the global rule (plane_axes())
  Vec3d v{0, 1, 0};
  std::array<double, 2> origin_mm{0, 0};  ///< smallest projection of its vertices on u and on v (mm)
  std::array<double, 2> extent_mm{0, 0};  ///< size of the projection of its vertices along u and v
  /// Eq. 4.1 for the bin's radius θ_bin (one direction and both); nullopt when infinite or without a bin.
  std::optional<double> elongation_bound_percent;
  std::optional<double> elongation_bound2_percent;
  /// Measured over its triangles against `normal`: the largest and the area-weighted mean of (1/cos φ - 1)·100,
  /// φ the angle between a triangle's binning normal and `normal`; nullopt when infinite (φ >= 90° somewhere)
  /// or when no triangle has a normal.
  std::optional<double> elongation_max_percent;
  std::optional<double> elongation_mean_percent;
  /// Half angle of the smallest cone holding its binning normals (minimax and charts); nullopt otherwise (and when
  /// the cone search gave up, see smallest_enclosing_cone()).
  std::optional<double> cone_angle_deg;
  double border_length_mm = 0;         ///< Σ shared_length_mm: its border with other regions
  double crease_border_length_mm = 0;  ///< the part of it that runs along creases
  std::vector<RegionNeighbour> neighbours;  ///< ascending region id
};

struct LabelTotals {
  std::uint64_t triangles = 0;
  std::uint64_t regions = 0;
  std::uint64_t parts = 0;
  std::uint64_t bin_components = 0;     ///< connected same-bin components (charts: the atoms) before merging
  std::uint64_t chart_merges_refused = 0;  ///< charts: merges refused by the cone bound
  std::uint64_t merged_regions = 0;     ///< components merged into a neighbour (small, or without a normal)
  std::uint64_t split_regions = 0;      ///< regions split for max_extent_mm
  std::uint64_t boundary_edges = 0;     ///< edges of one triangle
  std::uint64_t non_manifold_edges = 0; ///< edges of three or more triangles: they connect nothing
  std::uint64_t degenerate_triangles = 0;  ///< zero area (normals.hpp's rule)
  std::uint64_t unbinned_triangles = 0;    ///< neither a smoothed nor a geometric normal: merged into a neighbour
  double border_length_mm = 0;         ///< every border between two regions, once
  double crease_border_length_mm = 0;  ///< the part of it along creases
  double seconds = 0;
  std::uint64_t peak_rss_bytes = 0;
};

/// One pull direction scored face by face (pull_direction.hpp's PullCensus).
struct PullScore {
  Vec3d direction{0, 0, 1};  ///< canonical_pull()
  bool axis = false;         ///< one of the three axes, scored whatever the search found
  double reduced_mm2 = 0, undercut_mm2 = 0, facing_mm2 = 0;
  double score = 0;          ///< PullCost::score()
};

/// What `--eject auto` found (regions.json's "pull").
struct PullSearchRecord {
  double required_draft_deg = 0;
  double area_mm2 = 0;           ///< of the faces with an area
  std::uint32_t raster_cells = 0;  ///< the undercut raster's side
  std::vector<PullScore> scored;   ///< every direction scored, best first: [0] chosen, [1] the runner-up
  /// The chosen direction's faces outside undercut by draft class: [kDraftClassEdgesDeg[c], ...[c + 1]) degrees.
  std::vector<double> class_area_mm2;
  double seconds = 0;
};

/// Everything DIR/tiles/regions.json holds.
struct RegionsRecord {
  LabelParameters parameters;
  std::optional<PullSearchRecord> pull;  ///< with eject_auto_draft_deg
  std::uint32_t bin_count = 0;
  LabelTotals totals;
  std::vector<std::pair<std::string, double>> phase_seconds;
  std::vector<RegionRecord> regions;  ///< regions[i].id == i
};

struct LabelReport {
  bool already_done = false;  ///< the folder held labels made with the same parameters: nothing was done
  RegionsRecord record;
};

/// The pull direction of the tiles of `store` for a grain that needs `required_draft_deg` of draft: candidates from
/// an area histogram of the face normals (pull_candidates()), each then scored face by face against a height raster
/// of the part along it (PullRaster, 512 cells a side) for its undercuts; the best score wins. Three passes over the
/// tiles (progress phases "pull", "undercut", "draft"), in parallel within `arena`; sums in fixed point, so the
/// result does not depend on thread count or tiling. Memory: the histogram (1 MB) and a raster of 2 MB per
/// candidate, per thread. Errors: those of the store, Cancelled.
Result<PullSearchRecord> search_pull_direction(TileStore& store, double required_draft_deg, tbb::task_arena& arena,
                                               const std::function<bool()>& is_cancelled,
                                               const ProgressCallback& on_progress);

/// Reads DIR/tiles/regions.json strictly. Errors: Io (missing, unreadable), Malformed naming the file and the key
/// ("regions[3].normal"), Unsupported (another version).
Result<RegionsRecord> read_regions(const std::filesystem::path& work_dir);

/// Labels every triangle of options.work_dir with its region and writes the region table.
///
/// Rules (docs/design.md §7, "Regions"):
///  - Binning normal of a triangle (bins): the normalised sum of its corners' smoothed normals (a ghost's from its
///    owner tile), summed in double from the corner with the smallest position key; when that sum is shorter than
///    1e-6, its geometric normal. Charts: its geometric normal, the smoothed sum for a degenerate triangle. A
///    degenerate triangle without either is "unbinned" (bin -1), joins its neighbour with the longest shared
///    boundary whatever min_region_area_mm2 says, or stays a region of bin -1 when alone.
///  - Adjacency: two triangles are adjacent when they share an edge (the same two vertices) that exactly two
///    triangles use. An edge of three or more triangles (non-manifold) is counted and connects nothing, for regions
///    and for parts alike.
///  - Regions (bins): connected components of adjacent same-bin triangles; merged (core merge_small_regions(), areas
///    and lengths in fixed point so the result does not depend on summation order).
///  - Regions (charts): atoms are the connected components of same-bin triangles of chart_atom_bins() that do not
///    cross a crease; core merge_charts() grows charts from them (largest smooth shared border first) while each
///    chart's faces' geometric normals fit in the cone of half angle chart_half_angle_rad(), then dissolves charts
///    whose atoms each fit a neighbouring chart. No chart is merged past the bound, whatever its area
///    (min_region_area_mm2 is for bins).
///  - Then, for both, with max_extent_mm, split on
///    a grid of cells of side max_extent_mm - 4/3 × the region's longest edge in its plane (each triangle by its
///    centroid, so every piece's projection fits), pieces re-split into connected components, and pieces under
///    the minimum area merged into a piece of the same region when the union still fits. Pieces keep their
///    region's projection frame.
///  - Ids: regions ordered by their smallest member triangle's key (its corners' position keys, sorted); parts
///    likewise. Ids and the per-triangle streams do not depend on tile size, thread count or budget.
/// Work: phases "ghosts" (each tile's ghost list, then the owners answer with their smoothed normals: two reads of
/// every tile), "label" (bins, local union-find, border edges), "frames" (the global join and merge; for the paper's
/// rule a read of every tile for the central triangles), "split" (max_extent_mm only: two reads), "write"; each
/// read is one pass over the tiles. Between phases: per-tile component tables and the border edges (edges whose both ends other
/// tiles also use), matched by their global vertex ids.
/// Resuming: like the normals stage: the manifest has the stage done and the table says the same parameters: nothing
/// is done (already_done); otherwise the table is removed first and everything is computed anew.
/// Memory: a quarter of the budget for the tile cache (emptied for the merge), tiles in flight so that 200 B per
/// triangle of the largest tile fit in half the budget, and tables of about 60 B per border edge side and up to
/// about 1 KB per component during the merge (outside the budget: bins of smoothed normals can speckle).
/// Errors: InvalidArgument (options, a folder without normals), those of the store, Io naming a temporary or the
/// table, Malformed (a tile without smoothed normals or with ghosts that do not fit their owners), Cancelled.
Result<LabelReport> label_regions(const LabelOptions& options);

}  // namespace grain::streaming
