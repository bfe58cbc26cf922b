// What the stages (ingest, normals, ...) share: timing, the process's peak memory, progress reports, and the
// parallel loop over tiles.
#pragma once

#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <mutex>
#include <string>
#include <string_view>

#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/tile.hpp"
#include "grain/streaming/tile_store.hpp"

namespace grain::streaming::detail {

/// Seconds of wall time since `start`.
double seconds_since(std::chrono::steady_clock::time_point start);

/// VmHWM of /proc/self/status: the peak resident set of the process so far (0 where unavailable).
std::uint64_t peak_rss_bytes();

/// The value among `values` whose name_of() is `name`. Errors: InvalidArgument naming `option` and listing the
/// accepted names ("'x' is not one of paper, rings").
template <class Enum, class NameOf>
Result<Enum> parse_named(std::string_view name, const char* option, std::initializer_list<Enum> values, NameOf name_of) {
  std::string accepted;
  for (const Enum v : values) {
    if (name == name_of(v)) return v;
    accepted.append(accepted.empty() ? "" : ", ").append(name_of(v));
  }
  // Built by appending: GCC 12 warns falsely about operator+ chains of strings here.
  std::string message(1, '\'');
  message.append(name).append("' is not one of ").append(accepted);
  return error_in(ErrorCode::InvalidArgument, option, message);
}

/// How many tiles a stage may work on at once: as many as the threads allow and `budget_bytes` holds at
/// `bytes_per_triangle` of scratch for the largest tile of `store` (at least one).
int tiles_in_flight(const TileStore& store, std::uint64_t budget_bytes, std::uint64_t bytes_per_triangle);

/// One phase's reports to a stage's on_progress (progress.hpp's contract): the constructor reports done == 0,
/// advance() adds finished units, finish() reports done == total. With an empty callback every call is a no-op.
/// advance() is thread-safe: an atomic add, and a call of the callback under a lock only when the count passed
/// the last one reported (so reports are strictly increasing and never concurrent).
class PhaseProgress {
 public:
  PhaseProgress(const ProgressCallback& callback, std::string_view phase, std::uint64_t total, std::string_view unit);
  PhaseProgress(const PhaseProgress&) = delete;
  PhaseProgress& operator=(const PhaseProgress&) = delete;

  /// `units` more are finished. Counts reaching total are not reported here but by finish().
  void advance(std::uint64_t units = 1);
  /// At least `done` units are finished (for counts read from elsewhere, such as a reader's position); a smaller
  /// value than before is ignored.
  void advance_to(std::uint64_t done);
  /// The phase has finished: reports done == total, once (later calls do nothing).
  void finish();

 private:
  void report(std::uint64_t done);

  ProgressCallback callback_;  // a copy: the phase may outlive a temporary it was given
  std::string phase_;
  std::string unit_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  std::mutex mutex_;
  std::uint64_t reported_ = 0;  // guarded by mutex_
  bool finished_ = false;       // guarded by mutex_
};

/// Runs body(i) for every i in [0, count) inside `arena` (which bounds how many run at once). Stops starting after
/// the first failure and returns the error of the lowest failing i, so the message does not depend on scheduling.
Status for_each_index(tbb::task_arena& arena, std::uint32_t count, const std::function<Status(std::uint32_t)>& body);

/// for_each_index() over the tile ids [0, tiles). With a callback, reports phase `phase` in "tiles" (one advance
/// per finished tile; the end only when every tile succeeded).
Status for_each_tile(tbb::task_arena& arena, std::uint32_t tiles, const std::function<Status(TileId)>& body,
                     const ProgressCallback& on_progress = {}, std::string_view phase = {});

}  // namespace grain::streaming::detail
