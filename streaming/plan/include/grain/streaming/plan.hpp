// The plan stage (Miura 2011 §4.2-4.3, DESIGN.md §2.4): regions textured one after another, each placed in the
// texture to match what is already textured over an overlap band, cut along a seam and blended; the result is the
// plan (per region its texture offset) and sparse height overrides in the band vertices' tiles, so the height of any
// vertex is a pure function of the plan (plan_height()).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/height_map.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

/// The vertex streams the stage writes into every tile: the region whose texture a vertex takes (Int32, owned
/// vertices) and the height overrides of the band vertices (sparse Float32 over owned vertices).
inline constexpr std::string_view kPlanRegionStream = "plan_region";
inline constexpr std::string_view kHeightOverrideStream = "height_override";
/// With several grains: per height override, the grain of the region whose seam set it (sparse Float32 holding the
/// grain's number, the same vertices as height_override), so apply knows the vertices of a cross-fade between grains.
inline constexpr std::string_view kOverrideGrainStream = "override_grain";
inline constexpr std::string_view kPlanStage = "plan";
inline constexpr std::uint64_t kMinPlanMemoryBytes = std::uint64_t{64} << 20;

/// How the overlap band's loops are built (§4.3.1-4.3.2).
enum class BandMode {
  Paper,  ///< the paper's loops: smooth the boundary line, expand to the outer triangles, repeat (falls back to
          ///< rings for a region where the construction breaks down; counted)
  Rings,  ///< graph-distance rings from the region: never fails
};
/// How the seam through the band is found (§4.3.4).
enum class SeamMode {
  GraphCut,  ///< minimum s-t cut on the band graph (Kwatra et al. 2003), closed and open seams alike
  Paper,     ///< the paper's loop tracing (needs band Paper; a region where it finds no circuit uses the cut)
  None,      ///< a hard cut at the region's border, no blending: the baseline
};
std::string_view band_mode_name(BandMode mode);
std::string_view seam_mode_name(SeamMode mode);
/// Errors: InvalidArgument naming `band` / `seam` and the accepted names.
Result<BandMode> parse_band_mode(std::string_view name);
Result<SeamMode> parse_seam_mode(std::string_view name);

/// The tileable texture the plan samples with wrap-around (so regions of any size fit): by default the user's sample
/// made tileable by 2D image quilting (quilt_image, `grain synth --tileable`), a square of side
/// min(kMaxTiledSidePx, 2 × the sample's longer side) rounded down to a multiple of kTiledGranulePx, or the largest
/// such square (down to the sample's own side) that fits the plan's share of the budget (see plan_quilting).
/// kTiledGranulePx = 2^6 keeps six halvings of the placement pyramid exact on the torus (PlacementOptions::wrap).
inline constexpr std::int32_t kMaxTiledSidePx = 4096;
inline constexpr std::int32_t kTiledGranulePx = 64;
/// Resident bytes per pixel of the tiled texture in the plan (and 3 times this is what they cost in integers):
/// the texture (4), its placement pyramid (4/3), the densest placement template (two doubles a pixel, 16) and its
/// coarse levels (16/3): 80/3 B a pixel.
inline constexpr std::uint64_t kTiledBytesPerPixelTimes3 = 80;

/// The paper's loops of the overlap band (n) and of the blend (m).
inline constexpr std::int32_t kPaperLoops = 21;
inline constexpr std::int32_t kPaperBlendLoops = 3;
/// A range of widths on the texture, pixels.
struct TexturePixelRange {
  double least = 0, most = 0;
};
/// Automatic loops (with_band_loops()): the paper's counts, with the band kept between 21 and 42 texture pixels wide
/// and the blend between 3 and 6 (the paper's counts span the upper ends at the default edge of two pixels and the
/// lower ends at one pixel an edge).
inline constexpr TexturePixelRange kAutoBandWidthPx{21, 42};
inline constexpr TexturePixelRange kAutoBlendWidthPx{3, 6};

/// A grain beside the main one, as the plan is asked for it: grain k (k >= 1) textures the faces of the label's
/// grain_masks[k - 1] (LabelOptions) with this texture.
struct GrainTexture {
  std::filesystem::path texture;  ///< any height map io::read_height_map reads
  double pixel_size_mm = 0;       ///< > 0, or 0: the file's own (as PlanOptions::pixel_size_mm)
  double depth_mm = 0;            ///< > 0, or 0: the texture is a metrology scan (X3P), its measured depth
};

struct PlanOptions {
  std::filesystem::path work_dir;  ///< a folder whose normals stage has finished
  std::filesystem::path texture;   ///< any height map io::read_height_map reads
  /// The texture's pixel pitch on the part, before grain_scale: > 0, or 0 for the one the file stores (an X3P
  /// scan's spacing, or the pitch grain writes into its EXR and PNG files).
  double pixel_size_mm = 0;
  /// The texture turned by this angle (degrees, |angle| <= 360) in every region's plane, from the region's u axis
  /// (the global in-plane rule, plane_axes()) towards its v: the grain's direction on the part.
  double grain_angle_deg = 0;
  /// > 0: the texture's size on the part, as a factor: its pixels are pixel_size_mm × grain_scale apart.
  double grain_scale = 1;
  /// The label stage the plan runs on (run, or kept when done with the same parameters). Regions need not fit the
  /// texture (it is sampled with wrap-around), so max_extent_mm stays as given (default: none).
  LabelOptions label;
  /// Several grains: grain k + 1 takes grains[k], on the faces of label.grain_masks[k] (as many of each); the main
  /// texture above is grain 0's (texture_tiles is said of it alone: the others are always made tileable). The heights of two grains are compared and blended as the relief they make, in mm
  /// (depth × (h − height_base)), so a seam between grains is placed and blended like any other.
  std::vector<GrainTexture> grains;
  double depth_mm = 0;     ///< with grains: grain 0's depth, mm > 0 (apply must use the same)
  double height_base = 0;  ///< with grains: the height that stays on the surface (apply's base, 1 − it inverted)
  /// With grains: no seam crosses a grain border; a region's band leaves out the vertices of other grains, so the
  /// border is a hard line (a styling line).
  bool grain_lines = false;
  /// The texture tiles as it is (the user says so): plan on it directly instead of on a tileable texture quilted
  /// from it. Its wrap lines show as seams where it does not tile; the plan still works.
  bool texture_tiles = false;
  /// n: loops of the overlap band (paper: 21); 0: the paper's 21, or fewer or more where 21 loops at the mesh's
  /// typical edge (plan_typical_edge_mm()) would span more or less than kAutoBandWidthPx texture pixels.
  std::int32_t loops = 0;
  /// m: loops blended each side of the seam, and loops kept out of the seam (paper: 3); -1: the paper's 3 kept within
  /// kAutoBlendWidthPx the same way, at most (n - 1) / 2.
  std::int32_t blend_loops = -1;
  BandMode band = BandMode::Rings;
  SeamMode seam = SeamMode::GraphCut;
  double tolerance = 0.1;         ///< placement: offsets within (1 + tolerance) × best qualify
  std::uint64_t seed = 1;
  /// Band vertices whose geometric normal is further than this from the region's projection normal are left out
  /// of the band (the region's texture would be smeared there); degrees in (0, 90].
  double crease_angle_deg = 30;
  /// How many regions ahead, in the texturing order, the bands phase looks for regions it can plan side by side
  /// (>= 1; 1: one at a time). Only the speed depends on it, never the plan.
  std::uint32_t wave_window = 64;
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  /// Called after each phase ("index", "seeds", "bands", "write"; not the label stage's, see label) with its seconds.
  std::function<void(std::string_view phase, double seconds)> on_phase_done;
  /// Asked once per tile and once per region of phase "bands"; true stops the stage with ErrorCode::Cancelled.
  std::function<bool()> is_cancelled;
  /// Progress of the same phases: "index", "seeds" and "write" in "tiles", "bands" in "regions" (progress.hpp).
  /// The label stage underneath reports through label.on_progress.
  ProgressCallback on_progress;
};

/// Grain k's texture as the plan took it (k >= 1; PlanParameters holds grain 0's in its own fields).
struct PlanGrain {
  std::string texture_path;
  std::uint64_t texture_hash = 0;
  std::int32_t texture_width = 0, texture_height = 0;
  std::int32_t tiled_width = 0, tiled_height = 0;
  double pixel_size_mm = 0;  ///< scaled by grain_scale, as PlanParameters'
  double depth_mm = 0;
  friend bool operator==(const PlanGrain&, const PlanGrain&) = default;
};

/// What decides the plan besides the labels; a finished plan with the same ones and the same labels is kept.
struct PlanParameters {
  std::string texture_path;
  std::uint64_t texture_hash = 0;  ///< of the user's sample: its decoded values and size (plan_texture_hash())
  std::int32_t texture_width = 0, texture_height = 0;
  bool texture_tiles = false;
  /// The tiled texture's size (the sample's own with texture_tiles; else from the size rule, see kMaxTiledSidePx).
  std::int32_t tiled_width = 0, tiled_height = 0;
  double pixel_size_mm = 0;  ///< the pitch on the part: PlanOptions' pixel_size_mm × grain_scale
  double grain_angle_deg = 0;
  double grain_scale = 1;
  std::int32_t loops = 21, blend_loops = 3;
  BandMode band = BandMode::Rings;
  SeamMode seam = SeamMode::GraphCut;
  double tolerance = 0.1;
  std::uint64_t seed = 1;
  double crease_angle_deg = 30;
  std::vector<PlanGrain> grains;  ///< grains 1.. (PlanOptions::grains)
  double depth_mm = 0, height_base = 0;  ///< with grains (PlanOptions)
  bool grain_lines = false;
  friend bool operator==(const PlanParameters&, const PlanParameters&) = default;
};

/// Grain k's texture: k = 0 the main one (PlanParameters' own fields, depth_mm), else grains[k - 1].
PlanGrain plan_grain(const PlanParameters& parameters, std::uint32_t k);
/// Grain k's pixel size on the part (plan_grain(p, k).pixel_size_mm, without copying).
inline double grain_pixel_size_mm(const PlanParameters& p, std::uint32_t k) {
  return k == 0 ? p.pixel_size_mm : p.grains[k - 1].pixel_size_mm;
}
/// The number of grains: 1 + grains.size().
inline std::uint32_t grain_count(const PlanParameters& p) { return static_cast<std::uint32_t>(p.grains.size() + 1); }

/// One region of the plan.
struct PlannedRegion {
  std::uint32_t id = 0;
  std::int32_t bin = -1;
  std::uint32_t part = 0;
  double area_mm2 = 0;
  std::uint64_t triangles = 0;
  Vec3d normal{0, 0, 1}, u{1, 0, 0}, v{0, 1, 0};
  std::array<double, 2> origin_mm{0, 0};  ///< projection box low corner (regions.json)
  std::array<double, 2> extent_mm{0, 0};  ///< projection box size
  /// Texture pixel coordinates of a point p: ((p·u − origin_u) / pixel + offset_x, (p·v − origin_v) / pixel +
  /// offset_y), sampled bilinearly (pixel centres at i + 0.5, see HeightMap) with wrap-around on the tiled texture;
  /// offsets are whole pixels in [0, tiled width) × [0, tiled height).
  std::array<double, 2> offset_px{0, 0};
  std::uint32_t grain = 0;  ///< regions.json's: the grain whose texture it takes
  std::uint32_t order = 0;  ///< 0-based position in the texturing order
  bool initial = false;     ///< textured by plain projection (first of its part, §4.2)
  std::optional<double> elongation_bound_percent, elongation_bound2_percent, elongation_max_percent,
      elongation_mean_percent;
  std::optional<double> cone_angle_deg;  ///< regions.json's: the half angle of its normals' smallest cone
  double border_length_mm = 0, crease_border_length_mm = 0;  ///< regions.json's
  // Band, placement and seam figures (nullopt for initial regions and regions without a band).
  std::uint64_t band_vertices = 0;     ///< band nodes in the textured set
  std::uint64_t excluded_vertices = 0; ///< of those, left out for their normal (further than the crease angle)
  std::uint64_t placement_candidates = 0;
  std::optional<double> placement_rms;    ///< RMS over the band of new − old at the chosen offset
  std::optional<double> seam_rms_before;  ///< RMS over the band of new − old height (the textures' disagreement)
  std::optional<double> seam_rms_after;   ///< RMS height jump across the final seam edges after blending
  std::uint64_t seam_edges = 0;
  std::uint64_t overrides = 0;  ///< band vertices this region gave a height override (later ones may change it)
  bool band_fallback = false;   ///< band Paper broke down here; rings were used
  bool seam_fallback = false;   ///< seam Paper found no circuit here; the graph cut was used
  /// Not an initial region, yet no band could be built: every band vertex was left out (its normal too far from
  /// the region's) or none was found; placed at random like an initial region, its border is a hard seam.
  bool no_band = false;
  /// Rings the band reached, at most the loops asked; fewer where the textured set beside the region is narrower
  /// than the band (narrow neighbours, or the mesh's border), so the cut has less room. 0 for initial regions.
  std::uint32_t band_rings = 0;
  std::uint32_t tiles_touched = 0;  ///< distinct tiles this region's band read
};

struct PlanTotals {
  std::uint64_t regions = 0, parts = 0, initial_regions = 0;
  std::vector<double> grain_area_mm2;  ///< per grain, the area of its regions
  std::uint64_t overrides = 0;  ///< vertices with a height override (a vertex in several bands counts once)
  std::uint64_t band_fallbacks = 0, seam_fallbacks = 0;
  std::uint64_t regions_without_band = 0;  ///< PlannedRegion::no_band
  double area_without_band_mm2 = 0;
  std::uint64_t regions_with_narrow_band = 0;  ///< with a band of fewer rings than the loops asked (band_rings)
  double area_with_narrow_band_mm2 = 0;
  std::optional<double> seam_rms_before, seam_rms_after;  ///< over every region's band / seam edges together
  /// With grains: the RMS relief jump (mm) across the seam edges after blending whose old side is of the region's
  /// own grain (within) and of another grain (across), and how many.
  std::optional<double> seam_rms_within_grain_mm, seam_rms_across_grains_mm;
  std::uint64_t seam_edges_within_grain = 0, seam_edges_across_grains = 0;
  std::uint64_t tiles_paged = 0;   ///< tile loads by the band gathering (re-loads after eviction counted)
  std::uint64_t max_regions_in_flight = 0;  ///< the most regions planned at once (bands phase; depends on timing)
  double typical_edge_mm = 0;  ///< plan_typical_edge_mm() of the labels: what automatic loops were counted in
  std::uint64_t peak_rss_bytes = 0;
  double seconds = 0;
};

/// The tiled texture the plan was made on, stored as DIR/tiles/plan_texture.f32 (plan_texture_path()).
struct TiledTexture {
  std::uint64_t hash = 0;  ///< plan_texture_hash() of it
  bool quilted = false;    ///< made tileable by quilting (false: the sample as it is, texture_tiles)
  double seconds = 0;      ///< making it (quilting) and storing it
};

struct PlanRecord {
  PlanParameters parameters;
  TiledTexture tiled;
  std::vector<TiledTexture> grain_tiled;  ///< grains 1..: their tiled textures
  LabelParameters label;
  std::string bins;  ///< the label stage's bin spec, as text
  PlanTotals totals;
  std::vector<std::pair<std::string, double>> phase_seconds;
  std::vector<PlannedRegion> regions;  ///< regions[i].id == i
};

struct PlanReport {
  bool already_done = false;
  PlanRecord record;
};

/// Reads DIR/tiles/plan.json strictly. Errors: Io, Malformed naming the key, Unsupported (another version).
Result<PlanRecord> read_plan(const std::filesystem::path& work_dir);

/// A 64-bit hash of a height map's size and sample bits: the plan's record of which texture it was made with.
std::uint64_t plan_texture_hash(const HeightMap& texture);

/// DIR/tiles/plan_texture.f32: the tiled texture the plan samples, which apply reads (so apply and merge never
/// quilt again, and do not need the user's file). Format: the 8 bytes "GRAINTEX", uint32 version 1, uint32 width,
/// uint32 height, uint32 0, float64 pixel size (mm), uint64 plan_texture_hash, then width × height little-endian
/// float32 samples, row 0 (top) first. Written atomically.
/// Grain k >= 1's is DIR/tiles/plan_texture_K.f32.
std::filesystem::path plan_texture_path(const std::filesystem::path& work_dir, std::uint32_t grain = 0);
/// Reads grain `grain`'s tiled texture, checking its length before allocating, and its header and hash against
/// `plan`. Memory: 4 B a pixel. Errors: Io, Malformed (naming the file: another size, pixel size or hash than the
/// plan's).
Result<HeightMap> read_plan_texture(const std::filesystem::path& work_dir, const PlanRecord& plan,
                                    std::uint32_t grain = 0);

/// The repetition period of grain 0's tiled texture in mm along the regions' u and v: its size × the pixel size.
std::array<double, 2> plan_texture_period_mm(const PlanParameters& parameters);
/// Grain k's.
std::array<double, 2> plan_texture_period_mm(const PlanGrain& grain);

/// The height of a point of region `region` without an override: its projected texture, wrapped around (the
/// texture tiles, so a region of any size reads it; `texture` is the tiled texture, read_plan_texture()).
double region_texture_height(const PlannedRegion& region, const HeightMap& texture, double pixel_size_mm,
                             Vec3f position);
/// The height of a vertex: its override when it has one, else its region's projected texture. `region` is the
/// vertex's plan_region stream value. This is the whole height function apply and the tests use.
double plan_height(const PlanRecord& plan, const HeightMap& texture, std::uint32_t region,
                   std::optional<float> override_value, Vec3f position);
/// The same with several grains: textures[k] is grain k's tiled texture; the height is in the units of the
/// region's grain (apply scales it by that grain's depth).
double plan_height(const PlanRecord& plan, std::span<const HeightMap> textures, std::uint32_t region,
                   std::optional<float> override_value, Vec3f position);

/// The texturing order (§4.2): per connected part, in ascending part id, an initial region (the largest of the
/// polar cap's bin, else the largest; ties lower id), then fronts: the unprocessed regions of that part sharing
/// boundary with the textured set, by the length shared (longest first; ties: larger area, then lower id), each
/// taken unless it borders a region taken earlier in the same front, and then the whole front is textured (the
/// paper takes one region at a time; a front's regions do not touch, so they can be planned side by side). A region
/// sharing nothing with it starts again as an initial region. Returns the region ids in order; initial[id] tells the
/// starts.
struct RegionOrder {
  std::vector<std::uint32_t> sequence;
  std::vector<std::uint8_t> initial;  ///< per region id
};
RegionOrder plan_region_order(const std::vector<RegionRecord>& regions);

/// The mesh's typical edge length: that of an equilateral mesh with the labels' area per triangle (0 for none).
double plan_typical_edge_mm(const RegionsRecord& labels);

/// `options` with automatic loops (0) and blend loops (-1) counted at plan_typical_edge_mm(labels).
PlanOptions with_band_loops(PlanOptions options, const RegionsRecord& labels);

/// Plans the texturing of options.work_dir (running or reusing the label stage first) and writes the streams,
/// DIR/tiles/plan_texture.f32 (the tiled texture, quilted once per run from the sample unless texture_tiles) and
/// DIR/tiles/plan.json, then marks the stage done. Every region is placed on the torus of the tiled texture
/// (PlacementOptions::wrap), whatever its size. Deterministic: the same plan, texture and overrides, byte for byte,
/// at any thread count and tile size. Memory: the sample, then the tiled texture with its pyramid and the largest
/// template (kTiledBytesPerPixelTimes3 / 3 B a pixel; with the quilting's own 9 B an output pixel and 54 B a sample
/// pixel, within half the budget), the tiles a band touches (as tile views under half the budget less the vertex
/// tables), 8 B per vertex of the part (each vertex's region and override), and the band being planned.
/// Errors: InvalidArgument (options), TooLarge (even a tiled texture of the sample's size does not fit half of
/// `memory_budget_bytes`; a sample larger than quilting takes without texture_tiles), those of the label stage,
/// the store, the texture reader and the quilting (naming the file), Cancelled.
Result<PlanReport> plan_quilting(const PlanOptions& options);

}  // namespace grain::streaming
