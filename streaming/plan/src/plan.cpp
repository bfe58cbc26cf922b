// plan_quilting: options, the label stage underneath, resuming, the phases in order (index, seeds, bands, write),
// the plan record and the manifest's stage; and the height function every later stage uses.
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <system_error>
#include <map>
#include <mutex>
#include <optional>
#include <unordered_map>
#include <utility>

#include "grain/core/id_map.hpp"
#include "grain/io/height_map_io.hpp"
#include "plan_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

std::string_view band_mode_name(BandMode mode) { return mode == BandMode::Paper ? "paper" : "rings"; }

std::string_view seam_mode_name(SeamMode mode) {
  switch (mode) {
    case SeamMode::GraphCut: return "graphcut";
    case SeamMode::Paper: return "paper";
    case SeamMode::None: return "none";
  }
  return "graphcut";
}

Result<BandMode> parse_band_mode(std::string_view name) {
  return detail::parse_named(name, "`band`", {BandMode::Paper, BandMode::Rings}, band_mode_name);
}

Result<SeamMode> parse_seam_mode(std::string_view name) {
  return detail::parse_named(name, "`seam`", {SeamMode::GraphCut, SeamMode::Paper, SeamMode::None}, seam_mode_name);
}

std::uint64_t plan_texture_hash(const HeightMap& texture) {
  // splitmix64 steps over the size and the sample bits: order-dependent, fast, no collisions in practice.
  std::uint64_t h = 0x9e3779b97f4a7c15ull;
  const auto mix = [&h](std::uint64_t x) {
    h ^= x + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
    h ^= h >> 31;
  };
  mix(static_cast<std::uint64_t>(texture.width()));
  mix(static_cast<std::uint64_t>(texture.height()));
  for (const float value : texture.samples()) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &value, sizeof bits);
    mix(bits);
  }
  return h;
}

double region_texture_height(const PlannedRegion& region, const HeightMap& texture, double pixel_size_mm,
                             Vec3f position) {
  const Vec3d p = vec_cast<double>(position);
  const double x = (dot(p, region.u) - region.origin_mm[0]) / pixel_size_mm + region.offset_px[0];
  const double y = (dot(p, region.v) - region.origin_mm[1]) / pixel_size_mm + region.offset_px[1];
  return texture.sample_bilinear_px(x, y, Wrap::Repeat);
}

double plan_height(const PlanRecord& plan, const HeightMap& texture, std::uint32_t region,
                   std::optional<float> override_value, Vec3f position) {
  return plan_height(plan, std::span(&texture, 1), region, override_value, position);
}

double plan_height(const PlanRecord& plan, std::span<const HeightMap> textures, std::uint32_t region,
                   std::optional<float> override_value, Vec3f position) {
  if (override_value) return *override_value;
  GRAIN_ASSERT(region < plan.regions.size());
  const PlannedRegion& r = plan.regions[region];
  GRAIN_ASSERT(r.grain < textures.size());
  return region_texture_height(r, textures[r.grain], grain_pixel_size_mm(plan.parameters, r.grain), position);
}

PlanGrain plan_grain(const PlanParameters& p, std::uint32_t k) {
  if (k > 0) return p.grains[k - 1];
  return PlanGrain{p.texture_path, p.texture_hash, p.texture_width, p.texture_height, p.tiled_width, p.tiled_height,
                   p.pixel_size_mm, p.depth_mm};
}

constexpr std::int32_t kMaxLoops = 200;  // given loops of the band

double plan_typical_edge_mm(const RegionsRecord& labels) {
  double area = 0;
  std::uint64_t triangles = 0;
  for (const RegionRecord& r : labels.regions) {
    area += r.area_mm2;
    triangles += r.triangles;
  }
  if (triangles == 0 || !(area > 0)) return 0;
  return std::sqrt(4 * area / (std::sqrt(3.0) * static_cast<double>(triangles)));  // area = √3/4 × edge²
}

PlanOptions with_band_loops(PlanOptions options, const RegionsRecord& labels) {
  const double edge_px = plan_typical_edge_mm(labels) / options.pixel_size_mm;
  // The paper's count, moved into the band of widths [least_px, most_px] on the texture at the typical edge.
  const auto loops_for = [&](std::int32_t paper, TexturePixelRange width, std::int32_t least) {
    if (!(edge_px > 0)) return paper;
    const double loops = std::clamp(static_cast<double>(paper), width.least / edge_px, width.most / edge_px);
    return static_cast<std::int32_t>(
        std::clamp(std::round(loops), static_cast<double>(least), static_cast<double>(kMaxLoops)));
  };
  if (options.loops == 0) options.loops = loops_for(kPaperLoops, kAutoBandWidthPx, 3);
  if (options.blend_loops < 0) {
    options.blend_loops = std::min(loops_for(kPaperBlendLoops, kAutoBlendWidthPx, 1), (options.loops - 1) / 2);
  }
  return options;
}

namespace {

using namespace plan_detail;
using Clock = std::chrono::steady_clock;

// Per triangle in flight in the index and write phases: a decoded copy, the rewritten streams.
constexpr std::uint64_t kScratchBytesPerTriangle = 120;

// Both counts known (given, or automatic ones counted): the seam needs a loop between the two blends.
Status check_blend_loops(const PlanOptions& o) {
  if (o.loops == 0 || o.blend_loops < 0 || 2 * o.blend_loops + 1 <= o.loops) return {};
  return error_in(ErrorCode::InvalidArgument, "`blend_loops`",
                  "must leave a loop for the seam: 2 × blend loops + 1 <= loops (" + std::to_string(o.loops) + ")");
}

Status check_grains(const PlanOptions& o) {
  if (o.grains.size() != o.label.grain_masks.size()) {
    return error_in(ErrorCode::InvalidArgument, "`grains`", "must be as many as the label's `grain_masks`");
  }
  if (o.grains.empty()) return {};
  if (o.grains.size() > 255) return error_in(ErrorCode::InvalidArgument, "`grains`", "must be at most 255");
  if (!(o.depth_mm > 0) || !std::isfinite(o.depth_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`depth_mm`", "must be a finite depth > 0 mm with several grains");
  }
  if (!(o.height_base >= 0 && o.height_base <= 1)) {
    return error_in(ErrorCode::InvalidArgument, "`height_base`", "must be in [0, 1]");
  }
  for (const GrainTexture& g : o.grains) {
    if (g.texture.empty()) return error_in(ErrorCode::InvalidArgument, "`grains`", "a grain's texture is required");
    if (!(g.pixel_size_mm >= 0) || !std::isfinite(g.pixel_size_mm * o.grain_scale)) {
      return error_in(ErrorCode::InvalidArgument, g.texture.string(),
                      "its pixel size must be a finite length > 0 mm, or 0: the file's");
    }
    if (!(g.depth_mm >= 0) || !std::isfinite(g.depth_mm)) {
      return error_in(ErrorCode::InvalidArgument, g.texture.string(),
                      "its depth must be a finite depth > 0 mm, or 0: a scan's measured depth");
    }
  }
  return {};
}

Status check_options(const PlanOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (o.texture.empty()) return error_in(ErrorCode::InvalidArgument, "`texture`", "is required");
  if (!(o.pixel_size_mm >= 0) || !std::isfinite(o.pixel_size_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`pixel_size_mm`", "must be a finite length > 0 mm, or 0: the file's");
  }
  if (!(std::abs(o.grain_angle_deg) <= 360)) {
    return error_in(ErrorCode::InvalidArgument, "`grain_angle_deg`", "must be an angle in [-360, 360] degrees");
  }
  if (!(o.grain_scale > 0) || !std::isfinite(o.grain_scale) || !std::isfinite(o.pixel_size_mm * o.grain_scale)) {
    return error_in(ErrorCode::InvalidArgument, "`grain_scale`", "must be a finite factor > 0");
  }
  if (o.loops != 0 && (o.loops < 3 || o.loops > kMaxLoops)) {
    return error_in(ErrorCode::InvalidArgument, "`loops`", "must be in 3..200, or 0 for automatic");
  }
  if (o.blend_loops < -1) return error_in(ErrorCode::InvalidArgument, "`blend_loops`", "must be >= 0, or -1 for automatic");
  GRAIN_TRY(check_blend_loops(o));
  if (o.seam == SeamMode::Paper && o.band != BandMode::Paper) {
    return error_in(ErrorCode::InvalidArgument, "`seam`", "paper traces the paper's loops: use it with `band` paper");
  }
  if (!(o.tolerance >= 0) || std::isnan(o.tolerance)) {
    return error_in(ErrorCode::InvalidArgument, "`tolerance`", "must be >= 0");
  }
  if (o.wave_window < 1) return error_in(ErrorCode::InvalidArgument, "plan options", "the wave window must be at least 1");
  if (!(o.crease_angle_deg > 0 && o.crease_angle_deg <= 90)) {
    return error_in(ErrorCode::InvalidArgument, "`crease_angle_deg`", "must be in (0, 90] degrees");
  }
  if (o.memory_budget_bytes < kMinPlanMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`", "must be at least 64 MiB for the plan stage");
  }
  return check_grains(o);
}


// The region's frame turned by `angle_deg` about its normal, u towards v, with the box of its projection turned
// with it (the turned box's bounds: it holds every vertex, a little loosely).
void turn_frame(PlannedRegion& p, double angle_deg) {
  if (angle_deg == 0) return;
  const double c = std::cos(angle_deg * M_PI / 180.0), s = std::sin(angle_deg * M_PI / 180.0);
  const Vec3d u = p.u * c + p.v * s, v = p.v * c - p.u * s;
  std::array<double, 2> lo{INFINITY, INFINITY}, hi{-INFINITY, -INFINITY};
  for (int corner = 0; corner < 4; ++corner) {
    const double a = p.origin_mm[0] + (corner & 1 ? p.extent_mm[0] : 0.0);
    const double b = p.origin_mm[1] + (corner & 2 ? p.extent_mm[1] : 0.0);
    const std::array<double, 2> turned{a * c + b * s, b * c - a * s};
    for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], turned[k]), hi[k] = std::max(hi[k], turned[k]);
  }
  p.u = u, p.v = v;
  p.origin_mm = lo;
  p.extent_mm = {hi[0] - lo[0], hi[1] - lo[1]};
}

std::vector<PlannedRegion> planned_regions(const RegionsRecord& labels, const RegionOrder& order, double angle_deg) {
  std::vector<PlannedRegion> out(labels.regions.size());
  for (const RegionRecord& r : labels.regions) {
    PlannedRegion& p = out[r.id];
    p.id = r.id;
    p.bin = r.bin;
    p.part = r.part;
    p.area_mm2 = r.area_mm2;
    p.triangles = r.triangles;
    p.normal = r.normal;
    p.u = r.u;
    p.v = r.v;
    p.origin_mm = r.origin_mm;
    p.extent_mm = r.extent_mm;
    turn_frame(p, angle_deg);
    p.initial = order.initial[r.id] != 0;
    p.elongation_bound_percent = r.elongation_bound_percent;
    p.elongation_bound2_percent = r.elongation_bound2_percent;
    p.elongation_max_percent = r.elongation_max_percent;
    p.elongation_mean_percent = r.elongation_mean_percent;
    p.cone_angle_deg = r.cone_angle_deg;
    p.border_length_mm = r.border_length_mm;
    p.crease_border_length_mm = r.crease_border_length_mm;
    p.grain = r.grain;
  }
  for (std::uint32_t rank = 0; rank < order.sequence.size(); ++rank) out[order.sequence[rank]].order = rank;
  return out;
}

// The figures of the grains: each one's area, and the seams within and across grains (in mm of relief).
void grain_totals(const std::vector<PlannedRegion>& regions, const SeamSums& sums, std::size_t grains, PlanTotals& t) {
  if (grains < 2) return;
  t.grain_area_mm2.assign(grains, 0.0);
  for (const PlannedRegion& r : regions) t.grain_area_mm2[r.grain] += r.area_mm2;
  t.seam_edges_within_grain = sums.within_count;
  t.seam_edges_across_grains = sums.across_count;
  if (sums.within_count > 0) t.seam_rms_within_grain_mm = std::sqrt(sums.within_sq_mm / double(sums.within_count));
  if (sums.across_count > 0) t.seam_rms_across_grains_mm = std::sqrt(sums.across_sq_mm / double(sums.across_count));
}

class Phases {
 public:
  Phases(const PlanOptions& options, PlanRecord& record) : options_(options), record_(record) {}
  void done(const std::string& name) {
    const double seconds = detail::seconds_since(start_);
    record_.phase_seconds.emplace_back(name, seconds);
    if (options_.on_phase_done) options_.on_phase_done(name, seconds);
    start_ = Clock::now();
  }

 private:
  const PlanOptions& options_;
  PlanRecord& record_;
  Clock::time_point start_ = Clock::now();
};

// ---- The bands phase: each region as soon as the earlier ones it meets are planned ----
//
// The regions join a window of the next unplanned regions in the texturing order. A region conflicts with an
// earlier one of the window when planning either could change what the other reads or writes: their bands share a
// vertex, or one's band holds a vertex whose home is the other. A region is started as soon as every earlier region
// it conflicts with is planned, while the bands of the regions next to join are gathered (a band depends on the
// ranks only, never on heights) and join in rank order. Each region then sees exactly the heights and offsets the
// one-at-a-time order gives it, so the plan is the same at any thread count and window (docs/design.md §7, "Plan").

constexpr std::uint64_t kBandBytesPerVertex = 100;  // ids, positions, normals, rings, triangles, edges, claims

struct Pending {
  std::uint32_t rank = 0;
  Band band;
  std::vector<std::uint64_t> claims;  ///< the band vertices its planning reads or writes, but its own
  std::vector<std::uint32_t> homes;   ///< their home ranks, distinct
  std::uint32_t blockers = 0;         ///< earlier regions of the window it conflicts with
  std::vector<std::uint32_t> blocks;  ///< later regions of the window that conflict with it
  std::uint64_t bytes() const { return kBandBytesPerVertex * band.id.size(); }
};

// Whether planning reads or writes band vertex i: rings >= 1 (the region's own vertices, ring 0, are its homes; the
// corners of ring -1 are only walked), or every vertex with the paper's loops, which may give those corners a loop.
bool touches(const Context& ctx, const Band& band, std::size_t i) {
  return band.ring[i] >= 1 || (ctx.options.band == BandMode::Paper && band.ring[i] < 0);
}

// The region at `rank` with its band (none for an initial region, placed without one) and what the band claims.
Status gather_pending(Context& ctx, ViewCache& views, std::uint32_t rank, Pending& out) {
  out.rank = rank;
  if (ctx.regions[ctx.order.sequence[rank]].initial) return {};
  auto band = gather_band(ctx, views, rank);
  GRAIN_TRY(band);
  out.band = std::move(band).value();
  for (std::size_t k = 0; k < out.band.id.size(); ++k) {
    if (!touches(ctx, out.band, k)) continue;
    const GlobalVertexId g = out.band.id[k];
    const std::uint32_t home = ctx.vertices.rank_of(g);
    if (home == rank) continue;
    out.claims.push_back(g.value);  // band ids are distinct
    out.homes.push_back(home);
  }
  std::sort(out.homes.begin(), out.homes.end());
  out.homes.erase(std::unique(out.homes.begin(), out.homes.end()), out.homes.end());
  return {};
}

// The window: pending regions by rank and who waits for whom. Regions join in rank order.
class Window {
 public:
  bool empty() const { return pending_.empty(); }
  std::size_t size() const { return pending_.size(); }
  std::uint64_t band_bytes() const { return band_bytes_; }
  Pending& at(std::uint32_t rank) { return pending_.at(rank); }

  // Adds p (the next rank) and says whether it is ready: no earlier pending region conflicts with it.
  bool add(Pending p) {
    std::vector<std::uint32_t> earlier;
    for (const std::uint64_t g : p.claims) {
      // Only the latest claimant: it waits for the earlier ones, so waiting for it is waiting for them all.
      const auto [claimant, first] = last_claimant_.try_emplace(g, p.rank);
      if (!first) earlier.push_back(std::exchange(claimant, p.rank));
    }
    for (const std::uint32_t home : p.homes) {
      if (pending_.contains(home)) earlier.push_back(home);
      if (home > p.rank) readers_[home].push_back(p.rank);  // the paper's loops may reach later regions' corners
    }
    if (const auto it = readers_.find(p.rank); it != readers_.end()) {
      for (const std::uint32_t q : it->second) {
        if (pending_.contains(q)) earlier.push_back(q);
      }
      readers_.erase(it);
    }
    std::sort(earlier.begin(), earlier.end());
    earlier.erase(std::unique(earlier.begin(), earlier.end()), earlier.end());
    for (const std::uint32_t q : earlier) pending_.at(q).blocks.push_back(p.rank);
    p.blockers = static_cast<std::uint32_t>(earlier.size());
    band_bytes_ += p.bytes();
    const std::uint32_t rank = p.rank;
    pending_.emplace(rank, std::move(p));
    return earlier.empty();
  }

  // Drops a planned region and returns the regions it was the last to hold back, in rank order.
  std::vector<std::uint32_t> remove(std::uint32_t rank) {
    const auto it = pending_.find(rank);
    for (const std::uint64_t g : it->second.claims) {
      if (*last_claimant_.find(g) == rank) last_claimant_.erase(g);  // else a later claimant, waiting for this one, holds it
    }
    std::vector<std::uint32_t> released;
    for (const std::uint32_t later : it->second.blocks) {
      if (--pending_.at(later).blockers == 0) released.push_back(later);
    }
    band_bytes_ -= it->second.bytes();
    pending_.erase(it);
    return released;
  }

 private:
  std::map<std::uint32_t, Pending> pending_;
  IdMap last_claimant_;  // band vertex -> latest rank claiming it
  std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> readers_;    // later home rank -> ranks reading it
  std::uint64_t band_bytes_ = 0;
};

// The band walks' tile views, which read past the store's cache (emptied for them): 3/8 of the budget and the
// store's eighth, less the vertex tables, which grow with the part and not with the budget (21 M vertices take
// 170 MB), and at least an eighth.
std::uint64_t view_budget(const Context& ctx) {
  const std::uint64_t share = ctx.options.memory_budget_bytes / 2;
  const std::uint64_t tables = ctx.vertices.bytes();
  return std::max(ctx.options.memory_budget_bytes / 8, share > tables ? share - tables : 0);
}

// Runs the bands phase as tasks: band gathers, which join the window in rank order, and region plans, each started
// when it is ready. Every decision is taken under one lock; the gathers and plans themselves run outside it.
class BandScheduler {
 public:
  BandScheduler(Context& ctx, ViewCache& views, std::uint32_t threads)
      : ctx_(ctx), views_(views), threads_(threads), count_(static_cast<std::uint32_t>(ctx.order.sequence.size())),
        region_sums_(count_), progress_(ctx.options.on_progress, "bands", count_, "regions") {}

  Status run(tbb::task_arena& arena, PlanTotals& totals) {
    arena.execute([&] {
      {
        const std::lock_guard lock(mutex_);
        start_gathers_locked();
      }
      group_.wait();
    });
    if (error_) return error_->second;
    progress_.finish();
    totals.max_regions_in_flight = max_planning_;
    SeamSums sums;
    for (const SeamSums& r : region_sums_) {  // in rank order
      sums.before_sq += r.before_sq;
      sums.before_count += r.before_count;
      sums.after_sq += r.after_sq;
      sums.after_count += r.after_count;
      sums.within_sq_mm += r.within_sq_mm;
      sums.within_count += r.within_count;
      sums.across_sq_mm += r.across_sq_mm;
      sums.across_count += r.across_count;
    }
    grain_totals(ctx_.regions, sums, ctx_.grains.size(), totals);
    if (sums.before_count > 0) totals.seam_rms_before = std::sqrt(sums.before_sq / static_cast<double>(sums.before_count));
    if (sums.after_count > 0) totals.seam_rms_after = std::sqrt(sums.after_sq / static_cast<double>(sums.after_count));
    return {};
  }

 private:
  bool stopping_locked() {
    if (error_) return true;
    if (ctx_.options.is_cancelled && ctx_.options.is_cancelled()) {
      fail_locked(count_, Error{ErrorCode::Cancelled, "plan stage cancelled"});
      return true;
    }
    return false;
  }

  // Keeps the lowest rank's error, so a failing plan reports the same error at any thread count.
  void fail_locked(std::uint32_t rank, Error error) {
    if (!error_ || rank < error_->first) error_.emplace(rank, std::move(error));
  }

  // Starts band gathers while the window has room (wave_window regions, counting those gathered or being gathered),
  // its bands fit an eighth of the budget, and fewer gathers than threads are running.
  void start_gathers_locked() {
    const std::uint64_t limit = ctx_.options.memory_budget_bytes / 8;
    while (!stopping_locked() && next_gather_ < count_ && gathering_ < threads_ &&
           window_.size() + gathered_.size() + gathering_ < ctx_.options.wave_window &&
           (window_.empty() || window_.band_bytes() + gathered_bytes_ < limit)) {
      const std::uint32_t rank = next_gather_++;
      ++gathering_;
      group_.run([this, rank] { gather(rank); });
    }
  }

  void gather(std::uint32_t rank) {
    Pending p;
    const Status status = gather_pending(ctx_, views_, rank, p);
    const std::lock_guard lock(mutex_);
    --gathering_;
    if (!status.ok()) {
      fail_locked(rank, status.error());
      return;
    }
    gathered_bytes_ += p.bytes();
    gathered_.emplace(rank, std::move(p));
    for (auto it = gathered_.find(next_join_); it != gathered_.end(); it = gathered_.find(next_join_)) {
      gathered_bytes_ -= it->second.bytes();
      const bool ready = window_.add(std::move(it->second));
      gathered_.erase(it);
      if (ready) start_plan_locked(next_join_);
      ++next_join_;
    }
    start_gathers_locked();
  }

  void start_plan_locked(std::uint32_t rank) {
    if (stopping_locked()) return;
    group_.run([this, rank] { plan(rank); });
  }

  void plan(std::uint32_t rank) {
    {
      const std::lock_guard lock(mutex_);
      max_planning_ = std::max(max_planning_, ++planning_);
    }
    RegionOutcome outcome;
    Status status;
    // Isolated: a thread waiting for the region's own parallel loops takes no other region meanwhile, so at most one
    // region per thread is under way (their scratch memory is not budgeted) and a started region finishes soon.
    tbb::this_task_arena::isolate([&] { status = plan_region(ctx_, rank, window_band(rank), outcome); });
    // No region that reads these vertices runs before this one is removed from the window, and none runs now.
    if (status.ok()) {
      for (const auto& [g, h] : outcome.overrides) ctx_.vertices.set_override(g, h, outcome.grain);
    }
    const std::lock_guard lock(mutex_);
    --planning_;
    if (!status.ok()) {
      fail_locked(rank, status.error());
      return;
    }
    region_sums_[rank] = outcome.sums;
    progress_.advance();
    for (const std::uint32_t released : window_.remove(rank)) start_plan_locked(released);
    start_gathers_locked();
  }

  Band& window_band(std::uint32_t rank) {
    const std::lock_guard lock(mutex_);  // the window's map may be changing; the entry itself stays put
    return window_.at(rank).band;
  }

  Context& ctx_;
  ViewCache& views_;
  const std::uint32_t threads_;
  const std::uint32_t count_;
  tbb::task_group group_;
  std::mutex mutex_;
  Window window_;
  std::map<std::uint32_t, Pending> gathered_;  // gathered, waiting for an earlier rank to join first
  std::uint64_t gathered_bytes_ = 0;
  std::uint32_t next_gather_ = 0;
  std::uint32_t next_join_ = 0;
  std::uint32_t gathering_ = 0;
  std::uint32_t planning_ = 0;
  std::uint32_t max_planning_ = 0;
  std::optional<std::pair<std::uint32_t, Error>> error_;
  std::vector<SeamSums> region_sums_;  // by rank, summed in rank order at the end
  detail::PhaseProgress progress_;
};

Status plan_bands(Context& ctx, PlanTotals& totals) {
  ctx.store.drop_cached_tiles();
  ViewCache views(ctx.store, view_budget(ctx));
  tbb::task_arena arena;  // every thread: a region's memory is its band, bounded by the window
  const auto threads = static_cast<std::uint32_t>(std::max(1, arena.max_concurrency()));
  BandScheduler scheduler(ctx, views, threads);
  GRAIN_TRY(scheduler.run(arena, totals));
  totals.tiles_paged = views.loads();
  return {};
}

// One grain's sample, read, with the options it is tiled under: its texture, its pitch on the part, its share of
// the budget (the grains' tiled textures are resident together) and its own quilting seed.
struct GrainSample {
  PlanOptions options;
  HeightMap sample;
  TiledSize tiled;
  double depth_mm = 0;
};

Result<GrainSample> read_grain_sample(const PlanOptions& given, std::uint32_t k) {
  PlanOptions o = given;
  if (k > 0) {
    o.texture = given.grains[k - 1].texture;
    o.pixel_size_mm = given.grains[k - 1].pixel_size_mm;
    o.seed = given.seed + k;
    o.texture_tiles = false;  // said of --texture alone: another grain is always made tileable
  }
  o.memory_budget_bytes = given.memory_budget_bytes / (given.grains.size() + 1);
  auto loaded = io::read_height_map(o.texture);
  GRAIN_TRY(loaded);
  HeightMap& texture = loaded.value().map;
  // Everything after works at the pitch on the part: the band's loops, the texture's period, the heights.
  if (o.pixel_size_mm == 0) {
    if (!loaded.value().info.pitch_from_file || !(texture.pixel_pitch_mm() > 0)) {
      return error_in(ErrorCode::InvalidArgument, k == 0 ? "`pixel_size_mm`" : o.texture.string(),
                      k == 0 ? "is needed: " + o.texture.string() + " stores no pixel size"
                             : "stores no pixel size: give the grain's");
    }
    o.pixel_size_mm = texture.pixel_pitch_mm();
  }
  o.pixel_size_mm *= given.grain_scale;
  if (texture.width() < 3 || texture.height() < 3) {
    return error_in(ErrorCode::InvalidArgument, o.texture.string(), "is smaller than 3 x 3 pixels");
  }
  // The tiled texture's size is known before it is made: the plan's parameters, and the budget check, need it.
  auto tiled = choose_tiled_size(texture, o);
  GRAIN_TRY(tiled);
  double depth_mm = k == 0 ? given.depth_mm : given.grains[k - 1].depth_mm;
  if (k > 0 && depth_mm == 0) {  // the scan's measured depth
    if (!(loaded.value().info.depth_mm > 0)) {
      return error_in(ErrorCode::InvalidArgument, o.texture.string(),
                      "is not a metrology scan (X3P) with relief: give the grain's depth in mm");
    }
    depth_mm = loaded.value().info.depth_mm;
  }
  return GrainSample{std::move(o), std::move(texture), tiled.value(), depth_mm};
}

// Phase "texture": each grain's tiled texture, made once per run (quilted from the sample unless it tiles) and
// stored for apply, which must sample the very same one.
Result<HeightMap> tiled_texture(const TileStore& store, GrainSample grain, std::uint32_t k, TiledTexture& record) {
  const auto start = Clock::now();
  auto tiled = make_tiled_texture(std::move(grain.sample), grain.options, grain.tiled);
  GRAIN_TRY(tiled);
  GRAIN_ASSERT(tiled.value().width() == grain.tiled.width && tiled.value().height() == grain.tiled.height);
  record.hash = plan_texture_hash(tiled.value());
  record.quilted = !grain.options.texture_tiles;
  GRAIN_TRY(write_plan_texture(store.work_dir(), tiled.value(), grain.options.pixel_size_mm, record.hash, k));
  record.seconds = detail::seconds_since(start);
  return tiled;
}

Result<PlanReport> run_stage(TileStore& store, const PlanOptions& o, std::vector<GrainSample> samples,
                             PlanRecord record, const RegionsRecord& labels, Clock::time_point start) {
  Phases phases(o, record);
  std::vector<HeightMap> textures;
  std::vector<PlacementTexture> pyramids;
  std::vector<GrainView> grains;  // points into the two above, reserved so they do not move
  textures.reserve(samples.size());
  pyramids.reserve(samples.size());
  record.grain_tiled.resize(samples.size() - 1);
  for (std::uint32_t k = 0; k < samples.size(); ++k) {
    const double pixel_size_mm = samples[k].options.pixel_size_mm, depth_mm = samples[k].depth_mm;
    const std::string file = samples[k].options.texture.string();
    auto tiled = tiled_texture(store, std::move(samples[k]), k, k == 0 ? record.tiled : record.grain_tiled[k - 1]);
    GRAIN_TRY(tiled);
    textures.push_back(std::move(tiled).value());
    auto pyramid = PlacementTexture::create(textures.back());
    if (!pyramid.ok()) return error_in(pyramid.error().code, file, pyramid.error().message);
    pyramids.push_back(std::move(pyramid).value());
    grains.push_back({&textures.back(), &pyramids.back(), pixel_size_mm, samples.size() > 1 ? depth_mm : 1.0});
  }
  samples = {};
  phases.done("texture");
  tbb::task_arena arena(detail::tiles_in_flight(store, o.memory_budget_bytes / 4, kScratchBytesPerTriangle));
  RegionOrder order = plan_region_order(labels.regions);
  record.regions = planned_regions(labels, order, o.grain_angle_deg);
  std::vector<std::uint32_t> rank_of_region(labels.regions.size());
  for (std::uint32_t rank = 0; rank < order.sequence.size(); ++rank) rank_of_region[order.sequence[rank]] = rank;
  Context ctx{store, o, std::move(grains), record.regions, std::move(order), std::move(rank_of_region), arena, {}, {}};
  GRAIN_TRY(build_vertex_tables(ctx));
  phases.done("index");
  GRAIN_TRY(find_seed_tiles(ctx));
  phases.done("seeds");
  PlanTotals& t = record.totals;
  GRAIN_TRY(plan_bands(ctx, t));
  phases.done("bands");
  GRAIN_TRY(write_plan_tiles(ctx));
  phases.done("write");

  t.regions = record.regions.size();
  t.parts = labels.totals.parts;
  for (const PlannedRegion& r : record.regions) {
    t.initial_regions += r.initial;
    t.band_fallbacks += r.band_fallback;
    t.seam_fallbacks += r.seam_fallback;
    if (r.no_band) {
      ++t.regions_without_band;
      t.area_without_band_mm2 += r.area_mm2;
    }
    if (!r.initial && !r.no_band && r.band_rings < static_cast<std::uint32_t>(o.loops)) {
      ++t.regions_with_narrow_band;
      t.area_with_narrow_band_mm2 += r.area_mm2;
    }
  }
  for (const std::vector<float>& heights : ctx.vertices.override_height) {
    t.overrides += static_cast<std::uint64_t>(std::count_if(heights.begin(), heights.end(),
                                                            [](float h) { return !std::isnan(h); }));
  }
  t.seconds = detail::seconds_since(start);
  t.peak_rss_bytes = detail::peak_rss_bytes();
  GRAIN_TRY(write_plan_record(store.work_dir(), record));
  GRAIN_TRY(store.mark_stage_done(std::string(kPlanStage),
                                  {.done = true, .seconds = t.seconds, .peak_rss_bytes = t.peak_rss_bytes}));
  return PlanReport{.already_done = false, .record = std::move(record)};
}

PlanGrain plan_grain_of(const GrainSample& g) {
  return PlanGrain{std::filesystem::absolute(g.options.texture).lexically_normal().string(),
                   plan_texture_hash(g.sample), g.sample.width(), g.sample.height(), g.tiled.width, g.tiled.height,
                   g.options.pixel_size_mm /* the scaled pitch */, g.depth_mm};
}

PlanParameters plan_parameters(const PlanOptions& o, const std::vector<GrainSample>& samples) {
  PlanParameters p;
  const PlanGrain main = plan_grain_of(samples[0]);
  p.texture_path = main.texture_path;
  p.texture_hash = main.texture_hash;
  p.texture_width = main.texture_width;
  p.texture_height = main.texture_height;
  p.texture_tiles = o.texture_tiles;
  p.tiled_width = main.tiled_width;
  p.tiled_height = main.tiled_height;
  p.pixel_size_mm = main.pixel_size_mm;
  for (std::size_t k = 1; k < samples.size(); ++k) p.grains.push_back(plan_grain_of(samples[k]));
  if (!p.grains.empty()) {
    p.depth_mm = o.depth_mm;
    p.height_base = o.height_base;
    p.grain_lines = o.grain_lines;
  }
  p.grain_angle_deg = o.grain_angle_deg;
  p.grain_scale = o.grain_scale;
  p.loops = o.loops;
  p.blend_loops = o.blend_loops;
  p.band = o.band;
  p.seam = o.seam;
  p.tolerance = o.tolerance;
  p.seed = o.seed;
  p.crease_angle_deg = o.crease_angle_deg;
  return p;
}

// A finished plan with the same parameters on the labels just checked, and its tiled texture in place: nothing to
// do. The texture's path may differ (a moved file); its hash and size may not, nor texture_tiles or the tiled size.
std::optional<PlanRecord> finished_plan(const TileStore& store, const PlanParameters& parameters,
                                        const LabelParameters& label) {
  if (!store.manifest().is_stage_done(std::string(kPlanStage))) return std::nullopt;
  auto record = read_plan(store.work_dir());
  if (!record.ok()) return std::nullopt;
  PlanParameters stored = record.value().parameters;
  stored.texture_path = parameters.texture_path;
  for (std::size_t k = 0; k < stored.grains.size() && k < parameters.grains.size(); ++k) {
    stored.grains[k].texture_path = parameters.grains[k].texture_path;
  }
  if (!(stored == parameters) || !(record.value().label == label)) return std::nullopt;
  if (!has_plan_texture(store.work_dir(), parameters)) return std::nullopt;
  return std::move(record).value();
}

}  // namespace

Result<PlanReport> plan_quilting(const PlanOptions& given) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(given));
  std::vector<GrainSample> samples;
  for (std::uint32_t k = 0; k <= given.grains.size(); ++k) {
    auto sample = read_grain_sample(given, k);
    GRAIN_TRY(sample);
    samples.push_back(std::move(sample).value());
  }
  PlanOptions options = given;
  options.pixel_size_mm = samples[0].options.pixel_size_mm;
  LabelOptions label = options.label;
  label.work_dir = options.work_dir;
  label.memory_budget_bytes = options.memory_budget_bytes;
  auto labels = label_regions(label);
  GRAIN_TRY(labels);
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 8);
  GRAIN_TRY(store);
  const RegionsRecord& regions = labels.value().record;
  const PlanOptions resolved = with_band_loops(options, regions);
  GRAIN_TRY(check_blend_loops(resolved));
  const PlanParameters parameters = plan_parameters(resolved, samples);
  if (labels.value().already_done) {
    if (auto done = finished_plan(store.value(), parameters, regions.parameters)) {
      return PlanReport{.already_done = true, .record = std::move(*done)};
    }
  }
  std::error_code ec;
  std::filesystem::remove(plan_path(options.work_dir), ec);
  if (ec) return io_error(plan_path(options.work_dir), "cannot remove the old plan", ec.value());
  PlanRecord record;
  record.parameters = parameters;
  record.label = regions.parameters;
  record.bins = bin_spec_name(regions.parameters.bins);
  record.totals.typical_edge_mm = plan_typical_edge_mm(regions);
  return run_stage(store.value(), resolved, std::move(samples), std::move(record), regions, start);
}

}  // namespace grain::streaming
