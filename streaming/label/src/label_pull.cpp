// `--eject auto`: the pull direction search over the tiles (label.hpp's search_pull_direction()).
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <chrono>

#include "grain/core/pull_direction.hpp"
#include "label_internal.hpp"

namespace grain::streaming {

namespace {

constexpr int kRasterCells = 512;

// One pass over the tiles calling face(triangle, accumulator) for every triangle, one accumulator per thread made
// by `make`; returns the accumulators for the caller to merge (every merge here is order-free).
template <class Accumulator, class Make, class Face>
Result<std::vector<Accumulator>> pass(TileStore& store, tbb::task_arena& arena, const std::function<bool()>& cancelled,
                                      const ProgressCallback& on_progress, std::string_view phase, Make make,
                                      Face face) {
  tbb::enumerable_thread_specific<Accumulator> local(make);
  const auto body = [&](TileId id) -> Status {
    if (cancelled && cancelled()) {
      return error_in(ErrorCode::Cancelled, store.work_dir().string(), "label stage cancelled");
    }
    auto tile = store.tile(id);
    GRAIN_TRY(tile);
    const Tile& t = *tile.value();
    Accumulator& into = local.local();
    for (const auto& corners : t.triangles) {
      face(Triangle{{t.position(corners[0]), t.position(corners[1]), t.position(corners[2])}}, into);
    }
    return {};
  };
  GRAIN_TRY(detail::for_each_tile(arena, store.tile_count(), body, on_progress, phase));
  return std::vector<Accumulator>(local.begin(), local.end());
}

PullScore score_of(const PullCensus& census, bool axis) {
  const PullCost cost = census.cost();
  return {.direction = census.direction,
          .axis = axis,
          .reduced_mm2 = cost.reduced_mm2,
          .undercut_mm2 = cost.undercut_mm2,
          .facing_mm2 = cost.facing_mm2,
          .score = cost.score(area_mm2(census.total))};
}

bool is_axis(Vec3d d) { return (d.x == 0 ? 1 : 0) + (d.y == 0 ? 1 : 0) + (d.z == 0 ? 1 : 0) == 2; }

}  // namespace

Result<PullSearchRecord> search_pull_direction(TileStore& store, double required_draft_deg, tbb::task_arena& arena,
                                               const std::function<bool()>& is_cancelled,
                                               const ProgressCallback& on_progress) {
  const auto start = std::chrono::steady_clock::now();
  auto histograms = pass<NormalAreaHistogram>(
      store, arena, is_cancelled, on_progress, "pull", [] { return NormalAreaHistogram(); },
      [](const Triangle& t, NormalAreaHistogram& h) { h.add(triangle_normal(t), triangle_area(t)); });
  GRAIN_TRY(histograms);
  NormalAreaHistogram histogram;
  for (const NormalAreaHistogram& h : histograms.value()) histogram.merge(h);
  histograms.value().clear();
  const std::vector<Vec3d> candidates = pull_candidates(histogram, required_draft_deg);

  const Box3f box = store.manifest().bbox;
  std::vector<PullRaster> empty;
  for (const Vec3d d : candidates) {
    empty.emplace_back(d, vec_cast<double>(box.min), vec_cast<double>(box.max), kRasterCells);
  }
  auto rasters = pass<std::vector<PullRaster>>(
      store, arena, is_cancelled, on_progress, "undercut", [&] { return empty; },
      [](const Triangle& t, std::vector<PullRaster>& r) {
        for (PullRaster& raster : r) raster.add(t);
      });
  GRAIN_TRY(rasters);
  std::vector<PullRaster> raster = std::move(empty);
  for (const std::vector<PullRaster>& r : rasters.value()) {
    for (std::size_t k = 0; k < raster.size(); ++k) raster[k].merge(r[k]);
  }
  rasters.value().clear();

  std::vector<PullCensus> none;
  for (const Vec3d d : candidates) none.push_back({.direction = d});
  auto censuses = pass<std::vector<PullCensus>>(
      store, arena, is_cancelled, on_progress, "draft", [&] { return none; },
      [&](const Triangle& t, std::vector<PullCensus>& c) {
        for (std::size_t k = 0; k < c.size(); ++k) c[k].add(t, raster[k], required_draft_deg);
      });
  GRAIN_TRY(censuses);
  std::vector<PullCensus> census = std::move(none);
  for (const std::vector<PullCensus>& c : censuses.value()) {
    for (std::size_t k = 0; k < census.size(); ++k) census[k].merge(c[k]);
  }

  PullSearchRecord out;
  out.required_draft_deg = required_draft_deg;
  out.raster_cells = kRasterCells;
  std::vector<std::pair<PullScore, std::size_t>> ranked;  // each score with its census
  for (std::size_t k = 0; k < census.size(); ++k) {
    ranked.emplace_back(score_of(census[k], is_axis(census[k].direction)), k);
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first.score < b.first.score; });
  for (const auto& r : ranked) out.scored.push_back(r.first);
  const PullCensus& best = census[ranked.front().second];
  out.area_mm2 = area_mm2(best.total);
  for (const AreaUnits a : best.classes) out.class_area_mm2.push_back(area_mm2(a));
  out.seconds = detail::seconds_since(start);
  return out;
}

}  // namespace grain::streaming
