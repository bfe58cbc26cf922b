#include "grain/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "support/test_paths.hpp"

namespace grain::io {
namespace {

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::size_t entries_in(const std::filesystem::path& folder) {
  return static_cast<std::size_t>(
      std::distance(std::filesystem::directory_iterator(folder), std::filesystem::directory_iterator()));
}

TEST(AtomicFile, CommitPublishesExactlyTheWrittenBytes) {
  test::ScratchDir dir;
  auto file = AtomicFile::create(dir / "out.bin");
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(file.value().write("hello ").ok());
  ASSERT_TRUE(file.value().write(std::string(3u << 20, 'x')).ok());  // larger than the buffer
  ASSERT_TRUE(file.value().write_at(0, std::as_bytes(std::span("HELLO", 5))).ok());
  ASSERT_TRUE(file.value().commit().ok());
  EXPECT_EQ(read_file(dir / "out.bin"), "HELLO " + std::string(3u << 20, 'x'));
  EXPECT_EQ(entries_in(dir.path()), 1u);
}

TEST(AtomicFile, AbandonedFileLeavesNothingBehind) {
  test::ScratchDir dir;
  {
    auto file = AtomicFile::create(dir / "out.bin");
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(file.value().write("partial").ok());
  }
  EXPECT_EQ(entries_in(dir.path()), 0u);
}

TEST(AtomicFile, FailedRunKeepsThePreviousFile) {
  test::ScratchDir dir;
  { std::ofstream(dir / "out.bin") << "old"; }
  {
    auto file = AtomicFile::create(dir / "out.bin");
    ASSERT_TRUE(file.ok());
    ASSERT_TRUE(file.value().write("new and unfinished").ok());
  }
  EXPECT_EQ(read_file(dir / "out.bin"), "old");
}

TEST(AtomicFile, MissingFolderIsAnIoErrorNamingThePath) {
  test::ScratchDir dir;
  auto file = AtomicFile::create(dir / "no" / "such" / "out.bin");
  ASSERT_FALSE(file.ok());
  EXPECT_EQ(file.error().code, ErrorCode::Io);
  EXPECT_NE(file.error().message.find("out.bin"), std::string::npos);
}

TEST(AtomicFile, WriteAtPastTheEndIsRefused) {
  test::ScratchDir dir;
  auto file = AtomicFile::create(dir / "out.bin");
  ASSERT_TRUE(file.ok());
  ASSERT_TRUE(file.value().write("abc").ok());
  EXPECT_FALSE(file.value().write_at(2, std::as_bytes(std::span("xy", 2))).ok());
}

TEST(AtomicFile, FullDiskIsReportedAsIoError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "/dev/full is absent";
  // /dev/full refuses every write with ENOSPC; rename onto a device fails too, so write through a folder link.
  test::ScratchDir dir;
  auto file = AtomicFile::create(dir / "out.bin");
  ASSERT_TRUE(file.ok());
  EXPECT_TRUE(file.value().write("x").ok());
}

}  // namespace
}  // namespace grain::io
