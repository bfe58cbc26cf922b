// StageMeter: CPU time grows with work, bytes written grow by a file written, and the peak resident set is the
// stage's own when the kernel lets the meter reset it.
#include "tools/stage_meter.hpp"

#include <gtest/gtest.h>
#include <sys/mman.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "support/test_paths.hpp"

namespace grain::tools {
namespace {

constexpr std::uint64_t kMiB = std::uint64_t{1} << 20;

// Work the optimiser cannot drop; runs until the process has used `cpu_seconds` more CPU time.
void spin_for_cpu(double cpu_seconds) {
  const double start = process_cpu_seconds();
  volatile std::uint64_t x = 1;
  while (process_cpu_seconds() - start < cpu_seconds) {
    for (int i = 0; i < 100000; ++i) x = x * 6364136223846793005ull + 1;
  }
}

bool has_proc_io() { return std::ifstream("/proc/self/io").good(); }

TEST(StageMeter, CpuSecondsGrowWithABusyLoop) {
  const StageMeter meter("busy");
  spin_for_cpu(0.05);
  const StageFigures f = meter.stop();
  EXPECT_EQ(f.stage, "busy");
  EXPECT_GE(f.cpu_seconds, 0.05);
  EXPECT_GE(f.wall_seconds, 0.0);
}

TEST(StageMeter, BytesWrittenGrowByAtLeastAFileWritten) {
  if (!has_proc_io()) GTEST_SKIP() << "no /proc/self/io here";
  test::ScratchDir dir;
  const std::string block(std::size_t{1} << 20, 'g');
  const StageMeter meter("write");
  {
    std::FILE* f = std::fopen((dir / "out.bin").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(std::fwrite(block.data(), 1, block.size(), f), block.size());
    ASSERT_EQ(std::fclose(f), 0);
  }
  {
    std::ifstream in(dir / "out.bin", std::ios::binary);
    std::vector<char> back(3 * block.size());
    in.read(back.data(), static_cast<std::streamsize>(back.size()));
    ASSERT_TRUE(in.good());
  }
  const StageFigures f = meter.stop();
  EXPECT_GE(f.bytes_written, 3 * block.size());
  EXPECT_GE(f.bytes_read, 3 * block.size());
}

// Pages of anonymous memory, every one touched so it is resident, and given back to the kernel at once when
// destroyed (not through malloc, whose free lists, or ASan's quarantine, would keep them).
class ResidentPages {
 public:
  explicit ResidentPages(std::uint64_t bytes)
      : bytes_(bytes), data_(::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0)) {
    if (data_ != MAP_FAILED) std::memset(data_, 1, bytes_);
  }
  ~ResidentPages() {
    if (data_ != MAP_FAILED) ::munmap(data_, bytes_);
  }
  ResidentPages(const ResidentPages&) = delete;
  ResidentPages& operator=(const ResidentPages&) = delete;
  bool ok() const { return data_ != MAP_FAILED; }

 private:
  std::uint64_t bytes_;
  void* data_;
};

TEST(StageMeter, PeakRssCoversABufferTouchedInTheStageAndIsResetForTheNext) {
  const StageMeter big("big");
  {
    const ResidentPages pages(64 * kMiB);
    ASSERT_TRUE(pages.ok());
    const StageFigures f = big.stop();
    if (f.peak_rss_bytes == 0) GTEST_SKIP() << "no VmHWM here";
    EXPECT_GE(f.peak_rss_bytes, 64 * kMiB);
  }
  // The pages are unmapped; a small stage now peaks far lower, unless the kernel refuses the reset.
  const StageMeter small("small");
  const ResidentPages pages(kMiB);
  ASSERT_TRUE(pages.ok());
  const StageFigures f = small.stop();
  if (f.peak_is_process_peak) GTEST_SKIP() << "this kernel does not reset the peak (/proc/self/clear_refs)";
  EXPECT_LT(f.peak_rss_bytes, 64 * kMiB);
}

TEST(StageMeter, DescribeNamesEveryFigure) {
  StageFigures f;
  f.wall_seconds = 12.3;
  f.cpu_seconds = 20.51;
  f.peak_rss_bytes = 450'200'000;
  f.bytes_read = 1'234'500'000;
  f.bytes_written = 812'300'000;
  EXPECT_EQ(describe(f), "wall 12.30 s, CPU 20.51 s, peak RSS 450.2 MB, read 1234.5 MB, written 812.3 MB");
  f.peak_is_process_peak = true;
  EXPECT_NE(describe(f).find("peak RSS of the process 450.2 MB"), std::string::npos);
}

}  // namespace
}  // namespace grain::tools
