// The one way grain writes an output file: to a temporary beside it, every write checked, fsynced, renamed into place.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "grain/core/status.hpp"

namespace grain::io {

/// Writes `path` atomically. Bytes go to a temporary file in the same folder; commit() flushes, fsyncs, renames it
/// to `path` and fsyncs the folder. If commit() is not reached (an error, an exception, a destructor), the temporary
/// is removed and nothing stands at `path` that was not there before. Errors name the path and the cause.
/// Not thread-safe. Buffers up to 1 MiB in memory. On Linux the disk writes of a large file start while it is still
/// being written (every 16 MiB), so that commit()'s fsync waits only for the last of them.
class AtomicFile {
 public:
  static Result<AtomicFile> create(const std::filesystem::path& path);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile& operator=(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();

  /// Appends bytes at the end of what was written so far.
  Status write(std::span<const std::byte> bytes);
  Status write(std::string_view text);
  /// Overwrites bytes already written (for counts patched at the end); offset + size must not exceed size().
  Status write_at(std::uint64_t offset, std::span<const std::byte> bytes);
  /// Bytes written so far.
  std::uint64_t size() const { return size_; }
  /// Makes the file visible at its path. After commit() the object is closed.
  Status commit();
  /// Removes the temporary without publishing it (also done by the destructor).
  void abandon();

  const std::filesystem::path& path() const { return path_; }

 private:
  AtomicFile(std::filesystem::path path, std::filesystem::path temp_path, int fd);
  Status flush_buffer();
  void start_writeback();

  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  int fd_ = -1;
  std::string buffer_;
  std::uint64_t size_ = 0;
  std::uint64_t flushed_ = 0;
  std::uint64_t writeback_started_ = 0;  ///< bytes before this offset are on their way to the disk
};

}  // namespace grain::io
