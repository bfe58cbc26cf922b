// compute_normals: options, resuming, the phases in order over all tiles (spill, area, K smoothing passes, write),
// the record and the manifest's stage.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <system_error>
#include <utility>

#include "normals_internal.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming {

namespace {

using namespace normals_detail;
using Clock = std::chrono::steady_clock;

using detail::peak_rss_bytes;
using detail::seconds_since;

Status check_options(const NormalsOptions& o) {
  if (o.work_dir.empty()) return error_in(ErrorCode::InvalidArgument, "`work_dir`", "is required");
  if (o.smoothing_passes > kMaxSmoothingPasses) {
    return error_in(ErrorCode::InvalidArgument, "`smoothing_passes`",
                    "must be at most " + std::to_string(kMaxSmoothingPasses));
  }
  if (o.memory_budget_bytes < kMinNormalsMemoryBytes) {
    return error_in(ErrorCode::InvalidArgument, "`memory_budget_bytes`",
                    "must be at least 64 MiB for the normals stage");
  }
  return {};
}

// Runs body(id) for every tile with at most `concurrency` at once; the error of the lowest failing tile id, so the
// message does not depend on scheduling. Cancellation is asked and progress reported once per tile.
class TileRunner {
 public:
  TileRunner(std::uint32_t tiles, int concurrency, const NormalsOptions& options)
      : tiles_(tiles), arena_(concurrency), options_(options) {}

  Status run(std::string_view phase, const std::function<Status(TileId)>& body) {
    return detail::for_each_tile(
        arena_, tiles_,
        [&](TileId id) -> Status {
          if (is_cancelled()) {
            return error_in(ErrorCode::Cancelled, options_.work_dir.string(), "normals stage cancelled");
          }
          return body(id);
        },
        options_.on_progress, phase);
  }

 private:
  bool is_cancelled() const { return options_.is_cancelled && options_.is_cancelled(); }

  std::uint32_t tiles_;
  tbb::task_arena arena_;
  const NormalsOptions& options_;
};


// The stage is done when the manifest says so and the record beside the tiles says the same number of passes.
std::optional<NormalsRecord> finished_record(const TileStore& store, std::uint32_t passes) {
  if (!store.manifest().is_stage_done(std::string(kNormalsStage))) return std::nullopt;
  auto record = read_normals_record(store.work_dir());
  if (!record.ok() || record.value().smoothing_passes != passes) return std::nullopt;
  return std::move(record).value();
}

class Phases {
 public:
  Phases(const NormalsOptions& options, NormalsRecord& record) : options_(options), record_(record) {}
  Status run(const std::string& name, TileRunner& runner, const std::function<Status(TileId)>& body) {
    const auto start = Clock::now();
    GRAIN_TRY(runner.run(name, body));
    const double seconds = seconds_since(start);
    record_.phase_seconds.emplace_back(name, seconds);
    if (options_.on_phase_done) options_.on_phase_done(name, seconds);
    return {};
  }

 private:
  const NormalsOptions& options_;
  NormalsRecord& record_;
};

// Stores the area-weighted and the final smoothed normals into tile `id` (a new file, atomically).
Status write_streams(TileStore& store, TileId id, Buffer smoothed) {
  auto loaded = store.tile(id);
  GRAIN_TRY(loaded);
  Tile tile = *loaded.value();
  loaded.value().reset();
  auto normal = read_values(values_path(store.work_dir(), Buffer::Area, id), tile.owned_count());
  GRAIN_TRY(normal);
  auto smooth = read_values(values_path(store.work_dir(), smoothed, id), tile.owned_count());
  GRAIN_TRY(smooth);
  tile.set_vertex_attribute(std::string(kNormalStream), std::move(normal).value());
  tile.set_vertex_attribute(std::string(kSmoothedNormalStream), std::move(smooth).value());
  return store.write_tile(std::move(tile));
}

Status remove_temporaries(const std::filesystem::path& work_dir) {
  std::error_code ec;
  std::filesystem::remove_all(normals_tmp_dir(work_dir), ec);
  if (ec) return io_error(normals_tmp_dir(work_dir), "cannot remove the normals stage's temporaries", ec.value());
  std::filesystem::remove(normals_tmp_dir(work_dir).parent_path(), ec);  // only when empty; other stages may use it
  return {};
}

Result<NormalsReport> run_stage(TileStore& store, const NormalsOptions& o, Clock::time_point start) {
  const std::uint32_t tiles = store.tile_count();
  TileRunner runner(tiles, detail::tiles_in_flight(store, o.memory_budget_bytes / 2, kAreaScratchBytesPerTriangle), o);
  NormalsReport report;
  NormalsRecord& record = report.record;
  record.smoothing_passes = o.smoothing_passes;
  Phases phases(o, record);
  std::vector<TileCounts> counts(tiles);

  std::vector<std::vector<TileId>> owners_of(tiles);
  const auto spill = [&](TileId id) -> Status {
    auto owners = spill_tile(store, id);
    GRAIN_TRY(owners);
    owners_of[id] = std::move(owners).value();
    return {};
  };
  GRAIN_TRY(phases.run("spill", runner, spill));
  // Invert "tile U sent records to T" into T's senders, ascending.
  std::vector<std::vector<TileId>> senders(tiles);
  for (TileId u = 0; u < tiles; ++u) {
    for (const TileId t : owners_of[u]) senders[t].push_back(u);
  }
  owners_of = {};
  GRAIN_TRY(phases.run("area", runner, [&](TileId id) { return area_tile(store, id, senders[id], counts[id]); }));
  senders = {};
  std::error_code ec;
  std::filesystem::remove_all(normals_tmp_dir(store.work_dir()) / "spill", ec);  // disk space; failure is harmless

  for (std::uint32_t pass = 1; pass <= o.smoothing_passes; ++pass) {
    ValueCache previous(store, buffer_of_pass(pass - 1), o.memory_budget_bytes / 4);
    const Buffer next = buffer_of_pass(pass);
    GRAIN_TRY(phases.run("smooth " + std::to_string(pass), runner,
                         [&](TileId id) { return smooth_tile(store, id, previous, next); }));
  }
  const Buffer smoothed = buffer_of_pass(o.smoothing_passes);
  GRAIN_TRY(phases.run("write", runner, [&](TileId id) { return write_streams(store, id, smoothed); }));

  record.counts.triangles = store.manifest().counts.triangles;
  record.counts.vertices = store.manifest().counts.vertices;
  for (const TileCounts& c : counts) {
    record.counts.degenerate_triangles += c.degenerate_triangles;
    record.counts.isolated_vertices += c.isolated_vertices;
    record.counts.cancelled_vertices += c.cancelled_vertices;
  }
  record.seconds = seconds_since(start);
  record.peak_rss_bytes = peak_rss_bytes();
  GRAIN_TRY(write_normals_record(store.work_dir(), record));
  GRAIN_TRY(store.mark_stage_done(std::string(kNormalsStage),
                                  {.done = true, .seconds = record.seconds, .peak_rss_bytes = record.peak_rss_bytes}));
  GRAIN_TRY(remove_temporaries(store.work_dir()));
  return report;
}

}  // namespace

Result<NormalsReport> compute_normals(const NormalsOptions& options) {
  const auto start = Clock::now();
  GRAIN_TRY(check_options(options));
  auto store = TileStore::open(options.work_dir, options.memory_budget_bytes / 4);
  GRAIN_TRY(store);
  if (auto done = finished_record(store.value(), options.smoothing_passes)) {
    return NormalsReport{.already_done = true, .record = std::move(*done)};
  }
  // From here until the new record is written, the folder must not look as if it had these normals.
  std::error_code ec;
  std::filesystem::remove(normals_record_path(options.work_dir), ec);
  if (ec) return io_error(normals_record_path(options.work_dir), "cannot remove the old normals record", ec.value());
  GRAIN_TRY(make_fresh_tmp_dirs(options.work_dir));
  auto report = run_stage(store.value(), options, start);
  // A stopped or failed stage starts over next time: its temporaries are of no use, and may hold the disk's room.
  if (!report.ok()) (void)remove_temporaries(options.work_dir);
  return report;
}

}  // namespace grain::streaming
