// Timing, peak memory, progress reports and the deterministic-error parallel loop over tiles used by every stage.
#include "grain/streaming/stage_support.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

namespace grain::streaming::detail {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::uint64_t peak_rss_bytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoull(line.substr(6)) * 1024;
  }
  return 0;
}

int tiles_in_flight(const TileStore& store, std::uint64_t budget_bytes, std::uint64_t bytes_per_triangle) {
  std::uint64_t largest = 1;
  for (const TileRecord& t : store.manifest().tiles) largest = std::max<std::uint64_t>(largest, t.triangles);
  const std::uint64_t affordable = budget_bytes / (bytes_per_triangle * largest);
  return static_cast<int>(std::clamp<std::uint64_t>(affordable, 1,
                                                    static_cast<std::uint64_t>(tbb::this_task_arena::max_concurrency())));
}

PhaseProgress::PhaseProgress(const ProgressCallback& callback, std::string_view phase, std::uint64_t total,
                             std::string_view unit)
    : callback_(callback), phase_(phase), unit_(unit), total_(total) {
  if (callback_) callback_(StageProgress{phase_, 0, total_, unit_});
}

void PhaseProgress::advance(std::uint64_t units) {
  if (!callback_) return;
  report(done_.fetch_add(units, std::memory_order_relaxed) + units);
}

void PhaseProgress::advance_to(std::uint64_t done) {
  if (!callback_) return;
  std::uint64_t seen = done_.load(std::memory_order_relaxed);
  while (seen < done && !done_.compare_exchange_weak(seen, done, std::memory_order_relaxed)) {
  }
  report(done);
}

void PhaseProgress::report(std::uint64_t done) {
  // Two workers may add in one order and get here in the other: the lock and the check keep reports increasing.
  const std::lock_guard lock(mutex_);
  if (finished_ || done <= reported_ || done >= total_) return;
  reported_ = done;
  callback_(StageProgress{phase_, done, total_, unit_});
}

void PhaseProgress::finish() {
  if (!callback_) return;
  const std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  callback_(StageProgress{phase_, total_, total_, unit_});
}

Status for_each_index(tbb::task_arena& arena, std::uint32_t count, const std::function<Status(std::uint32_t)>& body) {
  std::mutex mutex;
  std::optional<std::pair<std::uint32_t, Error>> first_error;
  std::atomic<bool> failed{false};
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::uint32_t>(0, count, 1),
        [&](const tbb::blocked_range<std::uint32_t>& range) {
          for (std::uint32_t i = range.begin(); i != range.end(); ++i) {
            if (failed.load(std::memory_order_relaxed)) return;
            Status status = body(i);
            if (!status.ok()) {
              const std::lock_guard lock(mutex);
              if (!first_error || i < first_error->first) first_error.emplace(i, status.error());
              failed = true;
            }
          }
        },
        tbb::simple_partitioner());
  });
  if (first_error) return first_error->second;
  return {};
}

Status for_each_tile(tbb::task_arena& arena, std::uint32_t tiles, const std::function<Status(TileId)>& body,
                     const ProgressCallback& on_progress, std::string_view phase) {
  PhaseProgress progress(on_progress, phase, tiles, "tiles");
  const Status all = for_each_index(arena, tiles, [&](std::uint32_t id) -> Status {
    GRAIN_TRY(body(id));
    progress.advance();
    return {};
  });
  GRAIN_TRY(all);
  progress.finish();
  return {};
}

}  // namespace grain::streaming::detail
