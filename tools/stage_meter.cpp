// StageMeter: getrusage for CPU time, /proc/self/clear_refs and status for the stage's peak, /proc/self/io for bytes.
#include "stage_meter.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>
#include <utility>

namespace grain::tools {

namespace {

struct IoCounters {
  std::uint64_t read = 0, written = 0;
};

// The number after `key` on the line of `path` that starts with it ("VmHWM:   1932 kB" gives 1932); 0 when absent.
std::uint64_t proc_value(const char* path, std::string_view key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const std::size_t digits = line.find_first_not_of(" \t", key.size());
    std::uint64_t value = 0;
    if (digits != std::string::npos) std::from_chars(line.data() + digits, line.data() + line.size(), value);
    return value;
  }
  return 0;
}

IoCounters io_counters() {
  return {proc_value("/proc/self/io", "rchar:"), proc_value("/proc/self/io", "wchar:")};
}

double seconds_of(const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; }

std::uint64_t delta(std::uint64_t now, std::uint64_t start) { return now >= start ? now - start : 0; }

}  // namespace

double process_cpu_seconds() {
  rusage usage{};
  if (::getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return seconds_of(usage.ru_utime) + seconds_of(usage.ru_stime);
}

std::uint64_t process_peak_rss_bytes() { return proc_value("/proc/self/status", "VmHWM:") * 1024; }

bool reset_peak_rss() {
  std::FILE* f = std::fopen("/proc/self/clear_refs", "w");
  if (f == nullptr) return false;
  const bool written = std::fputs("5", f) >= 0;
  return std::fclose(f) == 0 && written;  // the kernel answers the write at the flush in fclose
}

StageMeter::StageMeter(std::string stage) : stage_(std::move(stage)) {
  peak_reset_ = reset_peak_rss();
  const IoCounters io = io_counters();
  read_start_ = io.read;
  written_start_ = io.written;
  cpu_start_ = process_cpu_seconds();
  start_ = std::chrono::steady_clock::now();
}

StageFigures StageMeter::stop() const {
  StageFigures f;
  f.stage = stage_;
  f.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  f.cpu_seconds = std::max(process_cpu_seconds() - cpu_start_, 0.0);
  f.peak_rss_bytes = process_peak_rss_bytes();
  f.peak_is_process_peak = !peak_reset_;
  const IoCounters io = io_counters();
  f.bytes_read = delta(io.read, read_start_);
  f.bytes_written = delta(io.written, written_start_);
  return f;
}

std::string describe(const StageFigures& f) {
  char text[256];
  std::snprintf(text, sizeof text, "wall %.2f s, CPU %.2f s, peak RSS %s%.1f MB, read %.1f MB, written %.1f MB",
                f.wall_seconds, f.cpu_seconds, f.peak_is_process_peak ? "of the process " : "",
                static_cast<double>(f.peak_rss_bytes) / 1e6, static_cast<double>(f.bytes_read) / 1e6,
                static_cast<double>(f.bytes_written) / 1e6);
  return text;
}

}  // namespace grain::tools
