// Progress of a stage's phases, reported to the caller (a progress bar, a log): what every stage's options take.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

namespace grain::streaming {

/// Where one phase of a stage stands. The views are valid only during the call.
struct StageProgress {
  std::string_view phase;   ///< "spill", "smooth 3", "bands", ...: unique within a run of the stage
  std::uint64_t done = 0;   ///< units finished, 0 .. total
  std::uint64_t total = 0;  ///< units of the phase, known when it starts
  std::string_view unit;    ///< "tiles", "regions" or "bytes"
};

/// The callback of IngestOptions, NormalsOptions, LabelOptions and PlanOptions (empty: no reports).
///
/// Contract, per phase: the first call has done == 0 (the phase starts); the calls after it have strictly larger
/// done; the last call, made when the phase has finished, has done == total (so a phase of total 0 gets two calls
/// of 0 of 0). A phase that fails or is cancelled gets no last call. Phases follow each other: a phase's last call
/// comes before the next phase's first. Calls come from the stage's worker threads but never two at once for one
/// stage, so the callback needs no lock of its own for the stage's calls; it must be thread-safe if shared with
/// other threads. It is called at most once per unit (once per tile), so it should return quickly, and it must not
/// throw. Progress changes nothing the stage writes.
using ProgressCallback = std::function<void(const StageProgress&)>;

}  // namespace grain::streaming
