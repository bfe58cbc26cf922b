// Private parts of the label stage: fixed-point measures, triangle keys, the per-tile primitives (binning normals,
// edge classes), the tables the phases hand on, and the phases themselves.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "grain/core/chart_merge.hpp"
#include "grain/core/direction_cone.hpp"
#include "grain/core/mask.hpp"
#include "grain/core/normal_bins.hpp"
#include "grain/core/region_merge.hpp"
#include "grain/core/status.hpp"
#include "grain/core/union_find.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming::regions_detail {

__extension__ using Int128 = __int128;

/// Areas (mm²), lengths (mm) and moments in units of 2^-32: sums of integers do not depend on their order, so the
/// merge decisions and centroids do not depend on how the mesh was tiled.
inline std::int64_t to_fixed(double x) { return std::llround(x * 4294967296.0); }
inline double from_fixed(Int128 x) { return static_cast<double>(x) / 4294967296.0; }

/// A triangle's identity independent of tiles: its corners' position keys (normals.hpp), sorted. Orders regions.
using TriangleKey = std::array<std::uint32_t, 9>;
inline constexpr TriangleKey kMaxTriangleKey{~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u, ~0u};
TriangleKey triangle_key(Vec3f a, Vec3f b, Vec3f c);

inline constexpr std::uint32_t kNoBin = std::numeric_limits<std::uint32_t>::max();
inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// What one tile's triangles are, for binning and measuring.
struct TriangleData {
  std::vector<Vec3d> normal;          ///< the binning normal (unit) where has_normal
  std::vector<std::uint8_t> has_normal;
  std::vector<double> area;           ///< mm²; 0 for degenerate triangles
  std::vector<Vec3d> centroid;        ///< mean of the corners, summed from the corner of smallest position key
  std::vector<Vec3d> face_normal;     ///< the geometric normal (unit; zero for degenerate triangles), for creases
  std::uint64_t degenerate = 0;
  std::uint64_t unbinned = 0;
};
/// Where a triangle's binning normal comes from: its corners' smoothed normals (bins, as the paper), or its own
/// geometric normal (charts: the projection stretches a face by its true normal, and smoothing across a crease
/// would spread a fan of normals over the faces beside it), the smoothed ones for degenerate faces.
enum class NormalSource { Smoothed, Geometric };
/// The binning normals (see label_regions()) from the tile's smoothed normals and its ghosts' (ghost_normals,
/// aligned with tile.ghosts). Errors: Malformed when the tile lacks a smoothed_normal stream of the right length.
Result<TriangleData> triangle_data(const Tile& tile, std::span<const Vec3f> ghost_normals,
                                   const std::filesystem::path& tile_path, NormalSource source);

/// An edge two triangles of the tile share and no other tile can use (an end only this tile holds).
struct InteriorEdge {
  std::uint32_t t0 = 0, t1 = 0;
  std::int64_t length = 0;  ///< fixed point
  std::uint8_t crease = 0;  ///< set by mark_creases()
};
/// Whether two faces' geometric normals (unit, or zero for a degenerate face: never a crease) meet at a crease:
/// their angle is larger than the one whose cosine is crease_cos.
inline bool is_crease(Vec3d n0, Vec3d n1, double crease_cos) {
  return dot(n0, n0) > 0 && dot(n1, n1) > 0 && dot(n0, n1) < crease_cos;
}
struct TriangleData;
/// Sets every edge's crease flag from its triangles' face normals.
void mark_creases(std::vector<InteriorEdge>& edges, const TriangleData& d, double crease_cos);
/// One triangle's side along an edge whose both ends other tiles also hold: matched between tiles by the ends'
/// global ids (a < b).
struct BorderSide {
  std::uint64_t a = 0, b = 0;
  TileId tile = 0;
  std::uint32_t triangle = 0;
  std::int64_t length = 0;
  std::uint32_t label = 0;  ///< the triangle's label in the phase that made the side (its component)
  Vec3d face_normal{};      ///< the triangle's geometric normal (set by the label phase; zero elsewhere)
};
struct TileEdges {
  std::vector<InteriorEdge> interior;
  std::vector<BorderSide> border;  ///< sorted by (a, b, triangle): the same order in every phase
  std::uint64_t boundary_edges = 0;      ///< among the edges only this tile holds
  std::uint64_t non_manifold_edges = 0;  ///< idem
};
/// The tile's edges by class. `shared` flags the local vertices other tiles also hold (every ghost, and owned
/// vertices some other tile has as a ghost). The census is for_each_tile_edge(); the border sort O(B log B).
TileEdges tile_edges(const Tile& tile, std::span<const std::uint8_t> shared);

/// Flags of a tile's local vertices that other tiles also hold (see tile_edges()).
std::vector<std::uint8_t> shared_flags(const Tile& tile, std::span<const std::uint32_t> shared_owned);

/// Connected components of the tile's triangles over interior edges whose two triangles have equal `key`s:
/// component ids 0.. in the order of their first triangle.
std::vector<std::uint32_t> local_components(std::span<const std::uint64_t> key, std::span<const InteriorEdge> edges,
                                            std::uint32_t& count);

/// Ids of the union-find's sets, 0.. in the order of the smallest key of their members (ties: the root index);
/// `count` receives the number of sets. key.size() == uf.size().
std::vector<std::uint32_t> canonical_ids(UnionFind& uf, std::span<const TriangleKey> key, std::uint32_t& count);

/// Whole-file I/O of a per-triangle u32 array in DIR/tmp/label (native byte order; same run only).
std::filesystem::path label_tmp_dir(const std::filesystem::path& work_dir);
std::filesystem::path labels_path(const std::filesystem::path& work_dir, const char* kind, TileId tile);
Status write_labels(const std::filesystem::path& path, std::span<const std::uint32_t> values);
Result<std::vector<std::uint32_t>> read_labels(const std::filesystem::path& path, std::uint32_t count);

// ---- The tables the phases hand on ----

/// A region's running totals (fixed point), from triangles up to merged regions.
struct Measures {
  std::uint64_t triangles = 0;
  Int128 area = 0;
  std::array<Int128, 3> normal{0, 0, 0};    ///< Σ area · binning normal
  std::array<Int128, 3> centroid{0, 0, 0};  ///< Σ area · centroid
  TriangleKey key = kMaxTriangleKey;        ///< smallest member
  void add(const Measures& m);
};

/// A same-bin component of one tile's triangles.
struct Component {
  std::uint32_t bin = kNoBin;
  std::uint32_t grain = 0;
  std::uint32_t local_part = 0;  ///< component of the tile's triangles ignoring bins
  Measures measures;
  std::vector<Vec3d> cone_points;  ///< minimax only: the normals that can support its smallest cone
};

/// A boundary between two components (or pieces, or regions) of one tile, summed.
struct LocalBoundary {
  std::uint32_t a = 0, b = 0;
  std::int64_t length = 0;
  std::int64_t crease_length = 0;  ///< the part along crease edges
};
/// The boundaries of the interior edges whose triangles have different labels, summed per pair (a < b).
std::vector<LocalBoundary> local_boundaries(std::span<const std::uint32_t> label, std::span<const InteriorEdge> edges);

struct TileComponents {
  std::vector<Component> components;
  std::vector<LocalBoundary> boundaries;
  std::uint64_t boundary_edges = 0, non_manifold_edges = 0, degenerate = 0, unbinned = 0;
};

/// The border sides of all tiles, and which pairs of them are one manifold edge.
struct BorderTable {
  std::vector<std::uint64_t> tile_begin;  ///< tiles + 1 offsets into `sides`
  std::vector<std::uint32_t> side_triangle;
  std::vector<std::uint32_t> side_label;  ///< the triangle's label in the latest phase (set per tile)
  struct Pair {
    std::uint64_t s0 = 0, s1 = 0;
    std::int64_t length = 0;
    bool crease = false;
    std::int64_t crease_length() const { return crease ? length : 0; }
  };
  std::vector<Pair> pairs;
  std::uint64_t boundary_edges = 0, non_manifold_edges = 0;
  TileId tile_of(std::uint64_t side) const;
  /// Sets side_label of tile `tile`'s sides from its triangles' labels (thread-safe for distinct tiles).
  void set_labels(TileId tile, std::span<const std::uint32_t> label_of_triangle);
};
/// Matches the sides of all tiles (given per tile in tile order) into the table, consuming them; a pair is a crease
/// by is_crease() on its sides' face normals.
BorderTable match_border(std::vector<std::vector<BorderSide>>& sides_per_tile, double crease_cos);

/// What every phase needs.
struct Context {
  TileStore& store;
  const LabelOptions& options;
  const NormalBins& bins;
  tbb::task_arena& arena;
  std::vector<std::vector<Vec3f>> ghost_normals;          ///< per tile, aligned with its ghosts
  std::vector<std::vector<std::uint32_t>> shared_owned;   ///< per tile, sorted owned vertices others hold
  BorderTable border;
  double crease_cos = 0;  ///< cos(options.crease_angle_deg)
  const GrainMasks* grains = nullptr;  ///< the grain masks (options.grain_masks), or none
  /// The grain of a face: 1 + the first grain mask that holds it, or 0.
  std::uint32_t grain_of(const Triangle& t) const;
  bool charts() const { return options.regions == RegionMode::Charts; }
  NormalSource normal_source() const { return charts() ? NormalSource::Geometric : NormalSource::Smoothed; }
  /// The projection rule in force: charts always use their cone's axis.
  ProjectionRule projection() const { return charts() ? ProjectionRule::Minimax : options.projection; }

  /// Runs body for every tile (cancellation asked and progress reported as phase `phase` once per tile).
  Status for_each_tile(std::string_view phase, const std::function<Status(TileId)>& body);
};

/// Phases "ghosts" and "shared": fills ctx.ghost_normals and ctx.shared_owned.
Status gather_ghost_normals(Context& ctx);

/// Phase "label": components of every tile (and DIR/tmp/label/*.comp, each triangle's component).
Result<std::vector<TileComponents>> label_tiles(Context& ctx);

/// A set of regions built from parts: per part its region, and per region its measures, bin and boundaries.
struct RegionTable {
  std::vector<std::uint32_t> bin;
  std::vector<std::uint32_t> grain;
  std::vector<std::uint32_t> part;  ///< canonical part id
  std::vector<Measures> measures;
  std::vector<std::vector<Vec3d>> cone_points;
  std::vector<ChartBorder> boundaries;  ///< unsummed
  std::size_t size() const { return bin.size(); }
};

/// The global bin components (ordered by smallest triangle key), then merged. comp_offset[t] is tile t's first
/// global component; region_of_comp maps a global component to its merged region.
struct MergedRegions {
  std::vector<std::uint64_t> comp_offset;
  std::vector<std::uint32_t> region_of_comp;
  RegionTable regions;
  std::uint64_t bin_components = 0;
  std::uint64_t parts = 0;
  std::uint64_t chart_merges_refused = 0;
};
/// Frees the tiles' component tables (their counts stay in comp_offset, their boundaries in the tiles).
MergedRegions merge_components(Context& ctx, std::vector<TileComponents>& tiles);

/// A region's projection frame.
struct Frame {
  Vec3d normal{0, 0, 1};
  PlaneAxes axes{};
  std::optional<double> cone_half_angle_rad;  ///< minimax: the smallest cone's (pieces of a split region: the region's)
};
/// Frames of the merged regions by the options' rule (phase "centre" for the paper's rule).
Result<std::vector<Frame>> region_frames(Context& ctx, const MergedRegions& merged);

/// The final regions: for each tile, its local labels' final region (the comp files' values, or the piece files'
/// when split), with each final region's frame, bin and part.
struct FinalRegions {
  const char* label_kind = "comp";                        ///< which DIR/tmp/label files hold the local labels
  std::vector<std::vector<std::uint32_t>> final_of_local; ///< per tile
  std::vector<Frame> frames;
  std::vector<std::uint32_t> bin;
  std::vector<std::uint32_t> grain;
  std::vector<std::uint32_t> part;
  std::uint64_t split_regions = 0;
  std::uint64_t merged_pieces = 0;
  /// Per tile, the boundaries between its local labels when they are the label phase's components (unsplit): the
  /// final regions' boundaries are then theirs, and the write phase needs no edges of its own.
  std::vector<std::vector<LocalBoundary>> local_boundaries;
};
/// Without max_extent_mm: the merged regions as they are, ordered by smallest triangle key. Takes the tiles'
/// component boundaries.
FinalRegions unsplit_regions(const MergedRegions& merged, std::vector<Frame> frames,
                             std::vector<TileComponents>& tiles);
/// With max_extent_mm: phases "extent" and "split". When no region needs splitting, only split_regions == 0 is set
/// (use unsplit_regions()).
Result<FinalRegions> split_regions(Context& ctx, const MergedRegions& merged, const std::vector<Frame>& frames);

/// Phase "write": streams into every tile, measures and neighbours of the final regions.
Result<std::vector<RegionRecord>> write_regions(Context& ctx, const FinalRegions& final_regions);

/// DIR/tiles/regions.json through io::AtomicFile. Errors: Io naming the path.
Status write_regions_record(const std::filesystem::path& work_dir, const RegionsRecord& record);

}  // namespace grain::streaming::regions_detail
