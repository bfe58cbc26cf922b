// The apply stage (DESIGN.md §2.5): every vertex moved along its smoothed normal by the grain's height from the plan,
// tile by tile, into displaced tiles beside the originals (merge.hpp assembles them into one STL or PLY).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/displacement.hpp"
#include "grain/core/jump_quantiles.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

inline constexpr std::string_view kApplyStage = "apply";
inline constexpr std::uint64_t kMinApplyMemoryBytes = std::uint64_t{64} << 20;
/// The streams of a displaced tile besides its geometry: the offset applied to each owned vertex along its normal
/// (Float32, mm), the label region of each triangle (Int32, copied) and whether a triangle has a corner with a
/// height override, i.e. lies in a blended seam band (Int32 0/1).
inline constexpr std::string_view kDisplacementStream = "displacement";
inline constexpr std::string_view kSeamBandStream = "seam_band";

/// An inclusive range of tile ids, "A-B" as text.
struct TileRange {
  TileId first = 0, last = 0;
};
/// Parses "A-B" or "A" (decimal, A <= B). Errors: InvalidArgument naming `tiles`.
Result<TileRange> parse_tile_range(std::string_view text);

/// Part `index` (from 0) of `count` runs of consecutive tile ids as equal as can be, "K/N" as text: a job array
/// task's share of the tiles, whatever their number turns out to be after ingest.
struct TilePart {
  std::uint32_t index = 0, count = 1;
};
/// Parses "K/N" (decimal, K < N). Errors: InvalidArgument naming `tiles`.
Result<TilePart> parse_tile_part(std::string_view text);
/// The ids of `part` among `tile_count` tiles: [floor(K T / N), floor((K + 1) T / N)); nullopt when that is empty
/// (more parts than tiles).
std::optional<TileRange> tiles_of_part(TilePart part, std::uint32_t tile_count);

struct ApplyOptions {
  std::filesystem::path work_dir;  ///< a folder whose plan stage has finished
  /// The plan's tiled texture; empty: the one the plan stored (DIR/tiles/plan_texture.f32, read_plan_texture()).
  /// Its size and samples must be the plan's tiled texture's.
  std::filesystem::path texture;
  /// depth, base, invert and draft rule; `eject` is ignored: the plan's label stage decides it.
  DisplacementRule rule;
  /// The tiles to apply; nullopt: all. A cluster job gives each task its own range; merge needs them all.
  std::optional<TileRange> tiles;
  /// Instead of `tiles`: a part of the tiles (tiles_of_part); an empty part applies nothing.
  std::optional<TilePart> part;
  /// Bake the folder's quilted elements (the elements stage, which must have run on this plan) into the displacement.
  bool elements = false;
  ElementBlend element_blend = ElementBlend::Union;
  /// Scale each vertex's offset by its weight from the mask stage (which must have run): 0 outside the grained
  /// set, the fade inside its border.
  bool masked = false;
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  std::function<void(std::string_view phase, double seconds)> on_phase_done;
  /// Phase "displace" in "tiles" of the range (progress.hpp).
  ProgressCallback on_progress;
  std::function<bool()> is_cancelled;
};

/// What decides a displaced tile besides the tile itself: the rule and the plan it was applied with.
struct ApplyParameters {
  double depth_mm = 0;
  GrainBase base = GrainBase::Raise;
  bool invert = false;
  std::optional<double> draft_deg_per_mm;
  Vec3d eject{0, 0, 1};
  std::uint64_t plan_hash = 0;  ///< hash_file_contents() of plan.json
  std::uint64_t elements_hash = 0;  ///< hash_file_contents() of elements.json; 0: no elements baked
  ElementBlend element_blend = ElementBlend::Union;
  std::uint64_t mask_hash = 0;  ///< hash_file_contents() of mask.json; 0: not masked
  friend bool operator==(const ApplyParameters&, const ApplyParameters&) = default;
};

/// The edge counts behind seam_excess (see SeamExcess), over a set of tiles; each mesh edge is counted in one tile.
struct SeamEdgeCounts {
  std::uint64_t border_edges = 0, border_exceeding = 0;  ///< edges at region borders and in seam bands
  /// Of the border edges, those between grains: their ends' regions are of two grains (PlanOptions::grains), or an
  /// end's override was set by a seam of another grain than its region's (the cross-fade between grains).
  std::uint64_t grain_border_edges = 0, grain_border_exceeding = 0;
  std::uint64_t all_edges = 0, all_exceeding = 0;        ///< every measured edge (the border ones included)
  std::uint64_t excluded_crease_edges = 0;  ///< left out: an end within 0.3 mm of a crease (in neither set)
  void add(const SeamEdgeCounts& other);
  friend bool operator==(const SeamEdgeCounts&, const SeamEdgeCounts&) = default;
};

/// Figures of a set of displaced tiles (one tile's record, or summed over tiles in tile order).
struct ApplyFigures {
  std::uint64_t tiles = 0, vertices = 0, triangles = 0;
  /// Offsets of the owned vertices along their normals, mm (min and max are 0 when there are no vertices).
  double offset_min_mm = 0, offset_max_mm = 0, offset_sum_mm = 0;
  std::uint64_t reduced_vertices = 0;  ///< vertices whose depth the draft limit lowered
  std::uint64_t element_vertices = 0;  ///< vertices under a quilted element (its height there > 0)
  std::uint64_t element_reduced_vertices = 0;  ///< of those, where the draft rule lowered the element's height
  double area_mm2 = 0;                 ///< of the triangles before displacement
  double reduced_area_mm2 = 0;         ///< of the triangles with a corner of lowered depth
  SeamEdgeCounts seam;
  double offset_mean_mm() const { return vertices > 0 ? offset_sum_mm / static_cast<double>(vertices) : 0.0; }
  /// Adds `other` (min / max over both, sums added).
  void add(const ApplyFigures& other);
};

/// How visible the seams are. For a mesh edge (p, q): its height jump |h(p) − h(q)| (plan_height(), texture units,
/// before depth, base, invert and the draft limit) against Q(d), the texture's own 99.5 % jump quantile at the same
/// displacement d in pixels: the edge projected on the (u, v) plane of the lower of its ends' regions, its length
/// and its direction (jump_quantile_table()'s directional table: 12 direction buckets, linear between distance
/// buckets of 0.25 px up to 8 px, the last bucket beyond; a grain with a direction jumps more across it than along
/// it); the edge exceeds when its jump > Q(d). An edge between grains (SeamEdgeCounts::grain_border_edges) compares
/// its jump in relief (mm: depth × (h − height_base) at each end) with the largest Q(d) in relief of the grains it
/// takes part in, each at the edge's displacement on an end's region: it exceeds when no texture there jumps as much. seam_excess of a set of edges = (share of them that
/// exceed) / 0.005, so a quilt without visible seams scores about 1. Sets: `border` = edges whose ends take their
/// heights from different plan regions or where an end has a height override (the seam and its blend band);
/// `all` = every edge. Both leave out edges with an end within 0.3 mm (shortest path over mesh edges) of a crease
/// vertex, an end of an edge whose two triangles' geometric normals differ by more than 30° (three or more
/// triangles: a crease too). Every edge is counted once, in one tile; the figures do not depend on the tiling or
/// the thread count (exact for meshes whose edges have at most two triangles).
struct SeamExcess {
  SeamEdgeCounts counts;
  std::optional<double> border, all;  ///< nullopt for an empty set
  /// Over the edges inside one region, in no band (all but border): no seam touches them, so this is the part's own
  /// baseline, 1 only as far as the texture under the part is like the whole texture (a small part reads a small
  /// patch of it, whose tail may be heavier or lighter).
  std::optional<double> interior;
  /// Several grains: over the border edges between grains, and over the other border edges, within one grain.
  std::optional<double> across_grains, within_grain;
  std::uint64_t crease_edges = 0;     ///< found over the whole mesh; 0 when every tile was already applied
  JumpQuantileTable quantiles;
};
/// The share of exceeding edges that scores 1: the quantile's complement.
inline constexpr double kSeamExcessShare = 0.005;
/// seam_excess of `counts` with the table `quantiles`.
SeamExcess seam_excess(const SeamEdgeCounts& counts, JumpQuantileTable quantiles);

struct ApplyReport {
  std::uint64_t tiles_applied = 0;       ///< displaced in this call
  std::uint64_t tiles_already_done = 0;  ///< of the range, found done with the same parameters
  ApplyParameters parameters;
  ApplyFigures figures;                  ///< over the whole range (done now or before)
  SeamExcess seam_excess;                ///< over the range's figures.seam
  std::uint64_t peak_rss_bytes = 0;
  double seconds = 0;
};

/// Displaces the tiles of options.tiles (all by default). For each tile: every local vertex, owned or ghost, gets
/// displace_vertex(rule, position, smoothed normal, plan_height(...)) from the data of the tile that owns it (a
/// ghost's owner is read through the store's cache), so every copy of a vertex has the same bits and the output
/// welds exactly where the input did. A vertex without a plan region (isolated) and a zero normal do not move.
/// The displaced tile keeps the tile's ids, ghosts and triangles, with the displaced positions and the streams
/// kDisplacementStream, the label "region" and kSeamBandStream; it is written atomically, then its record.
/// Resuming: a tile whose record has the same parameters is skipped (counted in tiles_already_done), so a killed
/// run continues and ranges may run as separate processes on one shared folder. The manifest's "apply" stage is
/// marked done when every tile of the folder is applied with one set of parameters.
/// Before displacing, when a tile of the range is to be applied: the crease field of the whole mesh for seam_excess
/// (one read of every tile, then of the tiles near creases per relaxation pass; phase "creases"); each tile's
/// record holds its seam edge counts, so a resumed or split run sums them.
/// Deterministic: the same files at any thread count, tile range split or memory budget.
/// Memory: the texture, a quarter of the budget for the tile cache, per tile in flight the tile and its copy, and
/// the crease field (12 B per vertex within 0.3 mm of a crease, about 70 B per edge on a tile border while found).
/// Errors: InvalidArgument (options, a folder without a finished plan, a range beyond the tiles, a texture under
/// 18 px a side, which gives no seam_excess jump table), TooLarge (the
/// texture does not fit half the budget), Malformed (the texture is not the plan's, naming it), those of the store,
/// the texture reader and the tile writer (naming the files), Cancelled.
Result<ApplyReport> apply_displacement(const ApplyOptions& options);

/// The record of displaced tile `id`, when it exists and reads cleanly. Errors: Io, Malformed naming the file.
struct AppliedTileRecord {
  TileId tile = 0;
  ApplyParameters parameters;
  ApplyFigures figures;
};
Result<AppliedTileRecord> read_applied_record(const std::filesystem::path& work_dir, TileId id);

}  // namespace grain::streaming
