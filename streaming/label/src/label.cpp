// label_regions: options, resuming, the phases in order (ghosts, shared, label, [centre], [extent, split], write),
// the region table and the manifest's stage.
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <system_error>

#include "grain/core/allocator.hpp"
#include "grain/streaming/mask_surfaces.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/work_folder.hpp"
#include "label_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

std::string_view projection_rule_name(ProjectionRule rule) {
  switch (rule) {
    case ProjectionRule::Paper: return "paper";
    case ProjectionRule::Mean: return "mean";
    case ProjectionRule::Minimax: return "minimax";
  }
  return "paper";
}

Result<ProjectionRule> parse_projection_rule(std::string_view name) {
  return detail::parse_named(name, "`projection`",
                             {ProjectionRule::Paper, ProjectionRule::Mean, ProjectionRule::Minimax},
                             projection_rule_name);
}

std::string_view region_mode_name(RegionMode mode) { return mode == RegionMode::Bins ? "bins" : "charts"; }

Result<RegionMode> parse_region_mode(std::string_view name) {
  return detail::parse_named(name, "`regions`", {RegionMode::Charts, RegionMode::Bins}, region_mode_name);
}

double chart_half_angle_rad(double max_elongation_percent) {
  return std::acos(1.0 / (1.0 + max_elongation_percent / 100.0));
}

BinSpec chart_atom_bins(double max_elongation_percent) {
  const double limit = chart_half_angle_rad(max_elongation_percent) / 3.0;
  // A healpix pixel's radius falls about as 1/NSIDE (58.6° at NSIDE 1): start just below the estimate.
  std::uint32_t nside = std::max(1u, static_cast<std::uint32_t>(std::floor(1.02 / limit)) - 1);
  for (;; ++nside) {
    BinSpec spec;
    spec.scheme = BinScheme::Healpix;
    spec.nside = nside;
    if (nside >= kMaxHealpixNside) return spec;
    auto bins = NormalBins::create(spec, Vec3d{0, 0, 1});
    // One base face of each of HEALPix's three rings (north 0-3, equator 4-7, south 8-11): the faces of a ring are
    // turns of one another by a quarter about the pole, so their pixels have the same radii.
    double largest = 0;
    const std::uint32_t per_face = nside * nside;
    for (const std::uint32_t face : {0u, 4u, 8u}) {
      for (std::uint32_t k = face * per_face; bins.ok() && k < (face + 1) * per_face; ++k) {
        largest = std::max(largest, bins.value().max_angle_rad(k));
      }
    }
    if (bins.ok() && largest <= limit) return spec;
  }
}

namespace {

using namespace regions_detail;
using Clock = std::chrono::steady_clock;

// Per triangle in flight: the decoded copy being rewritten, the half-edges, normals, labels and union-find.
constexpr std::uint64_t kScratchBytesPerTriangle = 200;

Status check_options(const LabelOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (!(o.min_region_area_mm2 >= 0) || !std::isfinite(o.min_region_area_mm2) || o.min_region_area_mm2 > 1e12) {
    return error_in(ErrorCode::InvalidArgument, "`min_region_area_mm2`",
                    "must be a finite area >= 0 mm² (at most 1e12)");
  }
  if (o.max_extent_mm && (!(*o.max_extent_mm > 0) || !std::isfinite(*o.max_extent_mm))) {
    return error_in(ErrorCode::InvalidArgument, "`max_extent_mm`", "must be a finite length > 0 mm");
  }
  if (!(o.max_elongation_percent > 0) || !(o.max_elongation_percent <= 50)) {
    return error_in(ErrorCode::InvalidArgument, "`max_elongation_percent`", "must be a percentage in (0, 50]");
  }
  if (!(o.grain_mask_tolerance_mm > 0) || !std::isfinite(o.grain_mask_tolerance_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`grain_mask_tolerance_mm`", "must be a finite length > 0 mm");
  }
  if (!(o.crease_angle_deg > 0) || !(o.crease_angle_deg < 180)) {
    return error_in(ErrorCode::InvalidArgument, "`crease_angle_deg`", "must be an angle in (0, 180) degrees");
  }
  if (o.eject_auto_draft_deg && !(*o.eject_auto_draft_deg >= 0 && *o.eject_auto_draft_deg < 90)) {
    return error_in(ErrorCode::InvalidArgument, "`eject_auto_draft_deg`", "must be an angle in [0, 90) degrees");
  }
  if (o.memory_budget_bytes < kMinLabelMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`", "must be at least 64 MiB for the label stage");
  }
  return {};
}


std::optional<RegionsRecord> finished_record(const TileStore& store, const LabelParameters& parameters) {
  if (!store.manifest().is_stage_done(std::string(kLabelStage))) return std::nullopt;
  auto record = read_regions(store.work_dir());
  if (!record.ok()) return std::nullopt;
  LabelParameters wanted = parameters;
  // A searched direction is whatever the search found; the rest must match.
  if (parameters.eject_auto_draft_deg) wanted.eject = record.value().parameters.eject;
  if (!(record.value().parameters == wanted)) return std::nullopt;
  return std::move(record).value();
}

Status remove_temporaries(const std::filesystem::path& work_dir) {
  std::error_code ec;
  std::filesystem::remove_all(label_tmp_dir(work_dir), ec);
  if (ec) return io_error(label_tmp_dir(work_dir), "cannot remove the label stage's temporaries", ec.value());
  std::filesystem::remove(label_tmp_dir(work_dir).parent_path(), ec);  // only when empty; other stages may use it
  return {};
}

Status make_fresh_tmp_dir(const std::filesystem::path& work_dir) {
  std::error_code ec;
  std::filesystem::remove_all(label_tmp_dir(work_dir), ec);
  if (ec) return io_error(label_tmp_dir(work_dir), "cannot remove the temporaries of an earlier label run", ec.value());
  std::filesystem::create_directories(label_tmp_dir(work_dir), ec);
  if (ec) return io_error(label_tmp_dir(work_dir), "cannot create folder", ec.value());
  return {};
}

class Phases {
 public:
  Phases(const LabelOptions& options, RegionsRecord& record) : options_(options), record_(record) {}
  void start() { start_ = Clock::now(); }
  void done(const std::string& name) {
    const double seconds = detail::seconds_since(start_);
    record_.phase_seconds.emplace_back(name, seconds);
    if (options_.on_phase_done) options_.on_phase_done(name, seconds);
    start_ = Clock::now();
  }

 private:
  const LabelOptions& options_;
  RegionsRecord& record_;
  Clock::time_point start_;
};

Result<LabelReport> run_stage(TileStore& store, const LabelOptions& o, const NormalBins& bins,
                              const LabelParameters& parameters, std::optional<PullSearchRecord> pull,
                              const GrainMasks* grains, Clock::time_point start) {
  tbb::task_arena arena(detail::tiles_in_flight(store, o.memory_budget_bytes / 2, kScratchBytesPerTriangle));
  Context ctx{store, o, bins, arena, {}, {}, {}, std::cos(o.crease_angle_deg * std::numbers::pi / 180.0), grains};
  LabelReport report;
  RegionsRecord& record = report.record;
  record.parameters = parameters;
  record.pull = std::move(pull);
  record.bin_count = bins.bin_count();
  Phases phases(o, record);
  if (record.pull) {
    record.phase_seconds.emplace_back("pull", record.pull->seconds);
    if (o.on_phase_done) o.on_phase_done("pull", record.pull->seconds);
  }

  phases.start();
  GRAIN_TRY(gather_ghost_normals(ctx));
  phases.done("ghosts");  // with "shared": the owners answering
  auto tiles = label_tiles(ctx);
  GRAIN_TRY(tiles);
  phases.done("label");
  store.drop_cached_tiles();  // the merge holds no tile: its tables get the cache's quarter
  release_freed_memory();
  MergedRegions merged = merge_components(ctx, tiles.value());
  auto frames = region_frames(ctx, merged);
  GRAIN_TRY(frames);
  phases.done("frames");
  std::optional<FinalRegions> final_regions;
  if (o.max_extent_mm) {
    auto split = split_regions(ctx, merged, frames.value());
    GRAIN_TRY(split);
    phases.done("split");
    if (split.value().split_regions > 0) final_regions = std::move(split).value();
  }
  if (!final_regions) final_regions = unsplit_regions(merged, std::move(frames).value(), tiles.value());
  auto regions = write_regions(ctx, *final_regions);
  GRAIN_TRY(regions);
  phases.done("write");

  LabelTotals& t = record.totals;
  t.triangles = store.manifest().counts.triangles;
  t.regions = regions.value().size();
  t.parts = merged.parts;
  t.bin_components = merged.bin_components;
  t.merged_regions = merged.bin_components - merged.regions.size() + final_regions->merged_pieces;
  t.split_regions = final_regions->split_regions;
  t.chart_merges_refused = merged.chart_merges_refused;
  t.boundary_edges = ctx.border.boundary_edges;
  t.non_manifold_edges = ctx.border.non_manifold_edges;
  for (const TileComponents& c : tiles.value()) {
    t.boundary_edges += c.boundary_edges;
    t.non_manifold_edges += c.non_manifold_edges;
    t.degenerate_triangles += c.degenerate;
    t.unbinned_triangles += c.unbinned;
  }
  record.regions = std::move(regions).value();
  for (const RegionRecord& r : record.regions) {  // every border has two sides
    t.border_length_mm += r.border_length_mm / 2;
    t.crease_border_length_mm += r.crease_border_length_mm / 2;
  }
  t.seconds = detail::seconds_since(start);
  t.peak_rss_bytes = detail::peak_rss_bytes();
  GRAIN_TRY(write_regions_record(store.work_dir(), record));
  GRAIN_TRY(store.mark_stage_done(std::string(kLabelStage),
                                  {.done = true, .seconds = t.seconds, .peak_rss_bytes = t.peak_rss_bytes}));
  GRAIN_TRY(remove_temporaries(store.work_dir()));
  return report;
}

}  // namespace

Result<LabelReport> label_regions(const LabelOptions& options) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(options));
  const bool charts = options.regions == RegionMode::Charts;
  const BinSpec spec = charts ? chart_atom_bins(options.max_elongation_percent) : options.bins;
  auto given = NormalBins::create(spec, options.eject);  // the options' errors before any work
  GRAIN_TRY(given);
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 4);
  GRAIN_TRY(store);
  if (!store.value().manifest().is_stage_done(std::string(kNormalsStage))) {
    return stage_missing_in(ErrorCode::InvalidArgument, options.work_dir.string(),
                            "the normals stage has not finished", kNormalsStage);
  }
  auto normals = read_normals_record(options.work_dir);
  GRAIN_TRY(normals);
  LabelParameters parameters;
  parameters.regions = options.regions;
  parameters.max_elongation_percent = options.max_elongation_percent;
  parameters.crease_angle_deg = options.crease_angle_deg;
  parameters.eject = given.value().frame().pole;
  parameters.eject_auto_draft_deg = options.eject_auto_draft_deg;
  parameters.projection = charts ? ProjectionRule::Minimax : options.projection;
  parameters.min_region_area_mm2 = options.min_region_area_mm2;
  parameters.max_extent_mm = options.max_extent_mm;
  parameters.smoothing_passes = normals.value().smoothing_passes;
  parameters.bins = given.value().spec();
  auto grain_specs = parse_masks(options.grain_masks, "--grain");
  GRAIN_TRY(grain_specs);
  auto grain_hashes = mask_surface_hashes(grain_specs.value(), store.value().manifest());
  GRAIN_TRY(grain_hashes);
  parameters.grain_masks = options.grain_masks;
  parameters.grain_mask_hashes = grain_hashes.value();
  parameters.grain_mask_tolerance_mm = options.grain_mask_tolerance_mm;
  if (auto done = finished_record(store.value(), parameters)) {
    return LabelReport{.already_done = true, .record = std::move(*done)};
  }
  // From here until the new table is written, the folder must not look as if it had these labels.
  std::error_code ec;
  std::filesystem::remove(regions_path(options.work_dir), ec);
  if (ec) return io_error(regions_path(options.work_dir), "cannot remove the old region table", ec.value());
  // A plan names regions by id: new labels make it meaningless.
  std::filesystem::remove(plan_path(options.work_dir), ec);
  if (ec) return io_error(plan_path(options.work_dir), "cannot remove the plan of the old regions", ec.value());
  std::optional<PullSearchRecord> pull;
  if (options.eject_auto_draft_deg) {
    tbb::task_arena arena(detail::tiles_in_flight(store.value(), options.memory_budget_bytes / 2, 64));
    auto found = search_pull_direction(store.value(), *options.eject_auto_draft_deg, arena, options.is_cancelled,
                                       options.on_progress);
    GRAIN_TRY(found);
    pull = std::move(found).value();
  }
  auto found_bins = pull ? NormalBins::create(spec, pull->scored.front().direction) : std::move(given);
  GRAIN_TRY(found_bins);
  const NormalBins& bins = found_bins.value();
  parameters.eject = bins.frame().pole;
  auto grain_surfaces =
      load_mask_surfaces(grain_specs.value(), store.value().manifest(), options.grain_mask_tolerance_mm);
  GRAIN_TRY(grain_surfaces);
  const GrainMasks grains(std::move(grain_specs).value(), {}, parameters.eject, std::move(grain_surfaces).value());
  GRAIN_TRY(make_fresh_tmp_dir(options.work_dir));
  auto report = run_stage(store.value(), options, bins, parameters, std::move(pull),
                          grains.mask_count() > 0 ? &grains : nullptr, start);
  // A stopped or failed stage starts over next time: its temporaries are of no use, and may hold the disk's room.
  if (!report.ok()) (void)remove_temporaries(options.work_dir);
  return report;
}

}  // namespace grain::streaming
