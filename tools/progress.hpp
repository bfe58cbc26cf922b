// How a stage command shows its progress on stderr: a bar redrawn in place on a terminal, whole lines in a log
// (a cluster job's output file), or nothing (--quiet).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "grain/streaming/progress.hpp"

namespace grain::tools {

enum class ProgressMode {
  Bar,    ///< one line per phase, redrawn with '\r' at most every bar_interval_seconds; its final state stays
  Log,    ///< whole lines: a phase's start, one every log_interval_seconds, its end with its seconds
  Quiet,  ///< nothing
};

/// Bar when stderr is a terminal, else Log; Quiet when `quiet`.
ProgressMode progress_mode(bool quiet);

struct ProgressDisplayOptions {
  std::FILE* sink = stderr;  ///< where the lines go (not closed)
  /// The clock phases are timed by (tests give a fake one).
  std::function<std::chrono::steady_clock::time_point()> now = [] { return std::chrono::steady_clock::now(); };
  double bar_interval_seconds = 0.1;
  double log_interval_seconds = 5.0;
  int bar_width = 20;  ///< characters between the brackets
};

/// Draws the progress of one stage (streaming/progress.hpp's reports) in a ProgressMode.
///
/// Lines, for stage "normals" (Log):
///   normals: smooth 3: 181 tiles to do
///   normals: smooth 3: 45/181 tiles (25 %), 12.3 tiles/s, 0:11 left
///   normals: smooth 3: 181 tiles done in 14.71 s (12.3 tiles/s)
/// Bar: "normals  smooth 3   [#####...............]  45/181 tiles  12.3 tiles/s  0:11 left", redrawn in place,
/// left as "... 181/181 tiles  14.71 s" and a newline at the phase's end. Units "bytes" are shown in MB.
/// Thread-safe: every call holds one lock while it formats and writes, so lines from two threads never mix.
class ProgressDisplay {
 public:
  ProgressDisplay(std::string stage, ProgressMode mode, ProgressDisplayOptions options = {});
  /// Ends a bar line left open (a phase that failed), so that what follows starts on a line of its own.
  ~ProgressDisplay();
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;

  /// The callback for a stage's options.on_progress; empty when Quiet (the stage then skips reporting). It refers to
  /// this display, which must outlive the stage's run.
  streaming::ProgressCallback callback();
  /// The callback for a stage's on_phase_done: prints "STAGE: PHASE: done in S s" for a phase the progress reports did
  /// not show (one without a per-tile loop, such as ingest's "partition"); nothing for the others. Empty when Quiet.
  std::function<void(std::string_view phase, double seconds)> phase_done_callback();

  /// Handles one report (what callback() calls).
  void report(const streaming::StageProgress& progress);
  /// Prints "STAGE: TEXT" as a whole line (after ending an open bar line); nothing when Quiet.
  void note(std::string_view text);
  /// Ends an open bar line (call before printing an error on the same stream); idempotent.
  void close();

 private:
  using Clock = std::chrono::steady_clock;

  void start_phase(const streaming::StageProgress& progress, Clock::time_point now);
  void update_phase(const streaming::StageProgress& progress, Clock::time_point now);
  void end_phase(const streaming::StageProgress& progress, Clock::time_point now);
  void draw_bar(const streaming::StageProgress& progress, Clock::time_point now, bool final);
  void write_line(const std::string& line);
  void end_open_line();

  std::string stage_;
  ProgressMode mode_;
  ProgressDisplayOptions options_;
  std::mutex mutex_;
  std::string phase_;  ///< the open phase; empty when none
  bool phase_open_ = false;
  std::vector<std::string> shown_phases_;  ///< phases whose end was shown (for phase_done_callback)
  Clock::time_point phase_start_{}, last_draw_{};
  std::size_t bar_length_ = 0;  ///< characters of the bar line on screen; 0: no open line
};

/// "0:07", "12:34", "1:02:03" for a number of seconds (rounded; negative as 0).
std::string clock_time(double seconds);

}  // namespace grain::tools
