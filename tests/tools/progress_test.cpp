// ProgressDisplay into a memory stream with a fake clock: the lines of a log per phase, the bar redrawn in place
// and rate-limited, nothing when quiet, whole lines from many threads.
#include "tools/progress.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace grain::tools {
namespace {

using streaming::StageProgress;

// A FILE* writing into memory (POSIX open_memstream).
class MemorySink {
 public:
  MemorySink() : file_(::open_memstream(&data_, &size_)) {}
  ~MemorySink() {
    std::fclose(file_);
    std::free(data_);
  }
  MemorySink(const MemorySink&) = delete;
  MemorySink& operator=(const MemorySink&) = delete;
  std::FILE* file() const { return file_; }
  std::string text() {
    std::fflush(file_);
    return std::string(data_, size_);
  }

 private:
  char* data_ = nullptr;
  std::size_t size_ = 0;
  std::FILE* file_;
};

// A clock the test moves by hand.
struct FakeClock {
  std::chrono::steady_clock::time_point now{};
  void at(double seconds) {
    now = std::chrono::steady_clock::time_point{} +
          std::chrono::round<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
  }
};

ProgressDisplayOptions options_for(MemorySink& sink, FakeClock& clock) {
  ProgressDisplayOptions o;
  o.sink = sink.file();
  o.now = [&clock] { return clock.now; };
  return o;
}

// What a bar line shows last: after its last '\r', without the spaces that covered a longer line.
std::string last_drawn(const std::string& line) {
  std::string shown = line.substr(line.rfind('\r') + 1);
  shown.erase(shown.find_last_not_of(' ') + 1);
  return shown;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  for (std::size_t begin = 0; begin < text.size();) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    out.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  return out;
}

TEST(ProgressDisplay, LogGivesAStartALineEveryIntervalAndAnEndPerPhase) {
  MemorySink sink;
  FakeClock clock;
  ProgressDisplay display("normals", ProgressMode::Log, options_for(sink, clock));
  const streaming::ProgressCallback report = display.callback();
  ASSERT_TRUE(report);
  clock.at(0);
  report({"smooth 1", 0, 4, "tiles"});
  clock.at(1);
  report({"smooth 1", 1, 4, "tiles"});  // within 5 s of the start: no line
  clock.at(6);
  report({"smooth 1", 3, 4, "tiles"});
  clock.at(7);
  report({"smooth 1", 3, 4, "tiles"});  // within 5 s of the last line
  clock.at(8);
  report({"smooth 1", 4, 4, "tiles"});
  report({"scan", 0, 3'000'000, "bytes"});
  clock.at(10);
  report({"scan", 3'000'000, 3'000'000, "bytes"});
  const std::string text = sink.text();
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_EQ(lines_of(text), (std::vector<std::string>{
                                "normals: smooth 1: 4 tiles to do",
                                "normals: smooth 1: 3/4 tiles (75 %), 0.5 tiles/s, 0:02 left",
                                "normals: smooth 1: 4 tiles done in 8.00 s (0.5 tiles/s)",
                                "normals: scan: 3.0 MB to do",
                                "normals: scan: 3.0 MB done in 2.00 s (1.5 MB/s)",
                            }));
}

TEST(ProgressDisplay, APhaseOfNothingStartsAndEndsAndPhaseTimesShowOnlyForPhasesNotShown) {
  MemorySink sink;
  FakeClock clock;
  ProgressDisplay display("ingest", ProgressMode::Log, options_for(sink, clock));
  const auto report = display.callback();
  const auto phase_done = display.phase_done_callback();
  ASSERT_TRUE(phase_done);
  report({"weld", 0, 0, "tiles"});
  report({"weld", 0, 0, "tiles"});
  phase_done("weld", 0.5);       // shown by its progress already
  phase_done("partition", 1.25);  // reports no progress
  display.note("wall 1.00 s");
  EXPECT_EQ(lines_of(sink.text()), (std::vector<std::string>{
                                       "ingest: weld: 0 tiles to do",
                                       "ingest: weld: 0 tiles done in 0.00 s",
                                       "ingest: partition: done in 1.25 s",
                                       "ingest: wall 1.00 s",
                                   }));
}

TEST(ProgressDisplay, QuietPrintsNothingAndGivesNoCallbacks) {
  MemorySink sink;
  FakeClock clock;
  ProgressDisplay display("plan", ProgressMode::Quiet, options_for(sink, clock));
  EXPECT_FALSE(display.callback());
  EXPECT_FALSE(display.phase_done_callback());
  display.report({"bands", 0, 3, "regions"});
  display.report({"bands", 3, 3, "regions"});
  display.note("figures");
  display.close();
  EXPECT_EQ(sink.text(), "");
}

TEST(ProgressDisplay, BarRedrawsInPlaceAtMostEveryIntervalAndLeavesOneLinePerPhase) {
  MemorySink sink;
  FakeClock clock;
  ProgressDisplayOptions o = options_for(sink, clock);
  o.bar_width = 10;
  ProgressDisplay display("plan", ProgressMode::Bar, o);
  clock.at(0);
  display.report({"bands", 0, 10, "regions"});
  for (int i = 1; i < 10; ++i) {
    clock.at(0.06 * i);  // 0.06 s apart: every other one is at least 0.1 s after the last drawn
    display.report({"bands", static_cast<std::uint64_t>(i), 10, "regions"});
  }
  clock.at(1);
  display.report({"bands", 10, 10, "regions"});
  clock.at(1.5);
  display.report({"write", 0, 4, "tiles"});
  display.report({"write", 1, 4, "tiles"});  // no time has passed: not drawn
  display.close();                            // a phase that failed: its line is ended
  const std::string text = sink.text();
  const std::vector<std::string> lines = lines_of(text);
  ASSERT_EQ(lines.size(), 2u) << text;
  EXPECT_EQ(last_drawn(lines[0]), "plan     bands      [##########]  10/10 regions  1.00 s");
  EXPECT_EQ(last_drawn(lines[1]), "plan     write      [..........]  0/4 tiles");
  // The start, the draws at 0.12, 0.24, 0.36 and 0.48 s, the end.
  EXPECT_EQ(std::count(lines[0].begin(), lines[0].end(), '\r'), 6) << lines[0];
  EXPECT_NE(lines[0].find("[########..]  8/10 regions  16.7 regions/s  0:00 left"), std::string::npos) << lines[0];
}

TEST(ProgressDisplay, LinesFromManyThreadsNeverMix) {
  MemorySink sink;
  FakeClock clock;
  ProgressDisplay display("label", ProgressMode::Log, options_for(sink, clock));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&display, t] {
      for (int i = 0; i < 200; ++i) display.note("a note from thread " + std::to_string(t));
    });
  }
  for (std::thread& t : threads) t.join();
  const std::vector<std::string> lines = lines_of(sink.text());
  ASSERT_EQ(lines.size(), 800u);
  for (const std::string& line : lines) {
    ASSERT_EQ(line.rfind("label: a note from thread ", 0), 0u) << line;
    ASSERT_EQ(line.size(), std::string("label: a note from thread 0").size()) << line;
  }
}

TEST(ProgressDisplay, ClockTimeHasMinutesAndSecondsAndHoursWhenLong) {
  EXPECT_EQ(clock_time(0), "0:00");
  EXPECT_EQ(clock_time(7.4), "0:07");
  EXPECT_EQ(clock_time(754), "12:34");
  EXPECT_EQ(clock_time(3723), "1:02:03");
  EXPECT_EQ(clock_time(-5), "0:00");
}

}  // namespace
}  // namespace grain::tools
