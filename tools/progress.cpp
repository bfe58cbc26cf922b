// ProgressDisplay: the stage's progress reports as a bar on a terminal or as whole lines in a log.
#include "progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace grain::tools {

namespace {

constexpr double kBytesPerMegabyte = 1e6;

bool is_bytes(std::string_view unit) { return unit == "bytes"; }

std::string formatted(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// "181 tiles", "45.6 MB".
std::string count_text(std::uint64_t count, std::string_view unit) {
  if (is_bytes(unit)) return formatted("%.1f MB", static_cast<double>(count) / kBytesPerMegabyte);
  std::string text = std::to_string(count);
  return text.append(" ").append(unit);
}

// "45/181 tiles", "12.3/45.6 MB".
std::string fraction_text(const streaming::StageProgress& progress) {
  if (!is_bytes(progress.unit)) {
    std::string text = std::to_string(progress.done);
    return text.append("/").append(count_text(progress.total, progress.unit));
  }
  return formatted("%.1f/", static_cast<double>(progress.done) / kBytesPerMegabyte)
      .append(count_text(progress.total, progress.unit));
}

// "12.3 tiles/s", "45.6 MB/s"; empty before the first unit is done.
std::string rate_text(const streaming::StageProgress& progress, double seconds) {
  if (progress.done == 0 || !(seconds > 0)) return {};
  const double per_second = static_cast<double>(progress.done) / seconds;
  if (is_bytes(progress.unit)) return formatted("%.1f MB/s", per_second / kBytesPerMegabyte);
  return formatted("%.1f ", per_second).append(progress.unit).append("/s");
}

// "0:11 left" at the phase's rate so far (only after rate_text() gave a rate).
std::string left_text(const streaming::StageProgress& progress, double seconds) {
  const double per_second = static_cast<double>(progress.done) / seconds;
  return clock_time(static_cast<double>(progress.total - progress.done) / per_second).append(" left");
}

}  // namespace

ProgressMode progress_mode(bool quiet) {
  if (quiet) return ProgressMode::Quiet;
  return ::isatty(STDERR_FILENO) ? ProgressMode::Bar : ProgressMode::Log;
}

std::string clock_time(double seconds) {
  const double bounded = seconds > 0 ? std::min(seconds, 1e9) : 0.0;  // NaN and negative as 0
  const auto total = static_cast<long long>(std::llround(bounded));
  char text[32];
  if (total >= 3600) {
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(text, sizeof text, "%lld:%02lld", total / 60, total % 60);
  }
  return text;
}

ProgressDisplay::ProgressDisplay(std::string stage, ProgressMode mode, ProgressDisplayOptions options)
    : stage_(std::move(stage)), mode_(mode), options_(std::move(options)) {}

ProgressDisplay::~ProgressDisplay() { close(); }

streaming::ProgressCallback ProgressDisplay::callback() {
  if (mode_ == ProgressMode::Quiet) return {};
  return [this](const streaming::StageProgress& progress) { report(progress); };
}

std::function<void(std::string_view, double)> ProgressDisplay::phase_done_callback() {
  if (mode_ == ProgressMode::Quiet) return {};
  return [this](std::string_view phase, double seconds) {
    const std::lock_guard lock(mutex_);
    if (std::find(shown_phases_.begin(), shown_phases_.end(), phase) != shown_phases_.end()) return;
    std::string line = stage_ + ": ";
    line.append(phase).append(formatted(": done in %.2f s", seconds));
    end_open_line();
    write_line(line);
  };
}

void ProgressDisplay::report(const streaming::StageProgress& progress) {
  if (mode_ == ProgressMode::Quiet) return;
  const std::lock_guard lock(mutex_);
  const Clock::time_point now = options_.now();
  if (!phase_open_ || progress.phase != phase_) {
    start_phase(progress, now);
    // progress.hpp promises done == 0 first; a first report that is already the end still closes the phase.
    if (progress.total > 0 && progress.done >= progress.total) end_phase(progress, now);
    return;
  }
  if (progress.done >= progress.total) {
    end_phase(progress, now);
  } else {
    update_phase(progress, now);
  }
}

void ProgressDisplay::note(std::string_view text) {
  if (mode_ == ProgressMode::Quiet) return;
  const std::lock_guard lock(mutex_);
  end_open_line();
  std::string line = stage_ + ": ";
  write_line(line.append(text));
}

void ProgressDisplay::close() {
  const std::lock_guard lock(mutex_);
  end_open_line();
}

void ProgressDisplay::start_phase(const streaming::StageProgress& progress, Clock::time_point now) {
  end_open_line();
  phase_.assign(progress.phase);
  phase_open_ = true;
  phase_start_ = now;
  last_draw_ = now;
  if (mode_ == ProgressMode::Bar) {
    draw_bar(progress, now, false);
    return;
  }
  std::string line = stage_ + ": ";
  write_line(line.append(phase_).append(": ").append(count_text(progress.total, progress.unit)).append(" to do"));
}

void ProgressDisplay::update_phase(const streaming::StageProgress& progress, Clock::time_point now) {
  const double interval = mode_ == ProgressMode::Bar ? options_.bar_interval_seconds : options_.log_interval_seconds;
  if (seconds_between(last_draw_, now) < interval) return;
  last_draw_ = now;
  if (mode_ == ProgressMode::Bar) {
    draw_bar(progress, now, false);
    return;
  }
  const double seconds = seconds_between(phase_start_, now);
  const double percent = 100.0 * static_cast<double>(progress.done) / static_cast<double>(progress.total);
  std::string line = stage_ + ": ";
  line.append(phase_).append(": ").append(fraction_text(progress)).append(formatted(" (%.0f %%)", percent));
  if (const std::string rate = rate_text(progress, seconds); !rate.empty()) {
    line.append(", ").append(rate).append(", ").append(left_text(progress, seconds));
  }
  write_line(line);
}

void ProgressDisplay::end_phase(const streaming::StageProgress& progress, Clock::time_point now) {
  const double seconds = seconds_between(phase_start_, now);
  shown_phases_.push_back(phase_);
  phase_open_ = false;
  if (mode_ == ProgressMode::Bar) {
    draw_bar(progress, now, true);
    return;
  }
  std::string line = stage_ + ": ";
  line.append(phase_).append(": ").append(count_text(progress.total, progress.unit));
  line.append(formatted(" done in %.2f s", seconds));
  if (const std::string rate = rate_text(progress, seconds); !rate.empty()) line.append(" (").append(rate).append(")");
  write_line(line);
}

// "normals  smooth 3   [#####...............]  45/181 tiles  12.3 tiles/s  0:11 left", redrawn over the last one.
void ProgressDisplay::draw_bar(const streaming::StageProgress& progress, Clock::time_point now, bool final) {
  const double seconds = seconds_between(phase_start_, now);
  const double fraction =
      progress.total == 0 ? 1.0 : static_cast<double>(progress.done) / static_cast<double>(progress.total);
  const int width = std::max(options_.bar_width, 1);
  const int filled = std::clamp(static_cast<int>(fraction * width), 0, width);
  char head[64];
  std::snprintf(head, sizeof head, "%-8s %-10s ", stage_.c_str(), phase_.c_str());
  std::string line = head;
  line.append("[").append(static_cast<std::size_t>(filled), '#').append(static_cast<std::size_t>(width - filled), '.');
  line.append("]  ").append(fraction_text(progress));
  if (final) {
    line.append(formatted("  %.2f s", seconds));
  } else if (const std::string rate = rate_text(progress, seconds); !rate.empty()) {
    line.append("  ").append(rate).append("  ").append(left_text(progress, seconds));
  }
  std::string shown = "\r" + line;
  if (line.size() < bar_length_) shown.append(bar_length_ - line.size(), ' ');  // cover a longer previous line
  if (final) {
    shown.push_back('\n');
    bar_length_ = 0;
  } else {
    bar_length_ = line.size();
  }
  std::fputs(shown.c_str(), options_.sink);
  std::fflush(options_.sink);
}

void ProgressDisplay::write_line(const std::string& line) {
  std::fputs(line.c_str(), options_.sink);
  std::fputc('\n', options_.sink);
  std::fflush(options_.sink);
}

void ProgressDisplay::end_open_line() {
  if (bar_length_ == 0) return;
  std::fputc('\n', options_.sink);
  std::fflush(options_.sink);
  bar_length_ = 0;
}

}  // namespace grain::tools
