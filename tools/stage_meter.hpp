// What a stage cost the machine: wall and CPU time, its own peak resident memory, and the bytes it read and wrote,
// for the stage commands' summaries (and a job's report).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace grain::tools {

/// The figures of one stage, from StageMeter.
struct StageFigures {
  std::string stage;
  double wall_seconds = 0;  ///< steady clock
  double cpu_seconds = 0;   ///< user + system time of the whole process (every thread)
  /// The largest resident set while the stage ran (VmHWM after the kernel's peak was reset at the start); the
  /// peak of the process since it began when the reset failed (then peak_is_process_peak). 0 where unavailable.
  std::uint64_t peak_rss_bytes = 0;
  std::uint64_t bytes_read = 0;     ///< rchar of /proc/self/io: bytes read by read() and the like, cache hits too
  std::uint64_t bytes_written = 0;  ///< wchar: bytes handed to write() and the like; 0 where unavailable
  bool peak_is_process_peak = false;
};

/// Measures one stage of this process: made before it, stop() after it.
/// Linux: the peak is reset by writing "5" to /proc/self/clear_refs (Linux 4.0 and later reset VmHWM to the
/// current resident set), read from VmHWM of /proc/self/status; the bytes from /proc/self/io. Elsewhere, or where
/// those files are missing or refused, the figures they give are 0 (or the process peak) and nothing fails.
/// Not for two stages at once in one process: the peak and the counters are the process's.
class StageMeter {
 public:
  explicit StageMeter(std::string stage);

  /// The figures from the construction until now (may be called more than once).
  StageFigures stop() const;

 private:
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
  double cpu_start_ = 0;
  std::uint64_t read_start_ = 0, written_start_ = 0;
  bool peak_reset_ = false;
};

/// CPU seconds (user + system) the process has used so far.
double process_cpu_seconds();
/// VmHWM of /proc/self/status in bytes (0 where unavailable).
std::uint64_t process_peak_rss_bytes();
/// Resets the process's peak resident set to its current one; false where the kernel does not allow it.
bool reset_peak_rss();

/// "wall 12.30 s, CPU 20.51 s, peak RSS 450.2 MB, read 1234.5 MB, written 812.3 MB" ("peak RSS of the process" when
/// peak_is_process_peak).
std::string describe(const StageFigures& figures);

}  // namespace grain::tools
