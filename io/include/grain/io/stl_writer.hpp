// Binary STL writer: streams triangles into an AtomicFile and publishes the file only when finish() succeeds.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/io/atomic_file.hpp"

namespace grain::io {

/// Writes a binary little-endian STL: an 80-byte header ("grain binary STL", space-padded, never starting with
/// "solid"), the uint32 triangle count (patched by finish()), then 50 bytes per triangle: the float normal of the
/// triangle by the right-hand rule (zero when degenerate), the three corners as given (mm), attribute 0.
/// Nothing appears at the path until finish() succeeds; destroying the writer first leaves nothing behind.
/// Errors are sticky: after one, every call returns it. Memory: a fixed ~1.6 MB encode buffer. Not thread-safe.
class StlWriter {
 public:
  /// The most triangles a binary STL can hold (its count is a uint32).
  static constexpr std::uint64_t kMaxTriangles = 0xFFFFFFFFu;

  /// Starts the file beside `path` (AtomicFile). Errors: Io (folder missing or not writable, path a directory).
  static Result<StlWriter> create(const std::filesystem::path& path);

  StlWriter(StlWriter&&) noexcept = default;
  StlWriter& operator=(StlWriter&&) noexcept = default;

  /// Appends triangles. Errors: Io (disk full, ...); TooLarge when the total would pass kMaxTriangles (nothing of
  /// this call is written then).
  Status write(std::span<const Triangle> triangles);
  /// Patches the count, flushes, fsyncs and renames the file into place. The writer is closed afterwards.
  Status finish();

  std::uint64_t triangles_written() const { return count_; }
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  explicit StlWriter(AtomicFile file);
  Status flush();

  AtomicFile file_;
  std::vector<std::byte> buffer_;
  std::size_t used_ = 0;
  std::uint64_t count_ = 0;
  Status status_;
  bool finished_ = false;
};

}  // namespace grain::io
