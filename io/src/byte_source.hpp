// ByteSource: the bytes of a mesh file or of a memory buffer, seen through a sliding window, so each parser is
// written once for both. Private to grain::io.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "grain/core/status.hpp"

namespace grain::io {

/// Sequential access to a file or a memory buffer through a window of contiguous bytes.
/// window(min) returns the bytes from position() on: at least min(min, remaining()) of them, and possibly more;
/// advance(n) consumes n of them. A file is read with read() into one fixed buffer of kFileBufferBytes (the window
/// never exceeds it, so min must not either); memory is never copied. Not thread-safe.
class ByteSource {
 public:
  static constexpr std::size_t kFileBufferBytes = std::size_t{4} << 20;

  /// Opens a regular file. Errors (code Io, message naming the path): missing, unreadable, a directory, not a file.
  static Result<std::unique_ptr<ByteSource>> open_file(const std::filesystem::path& path);
  /// Wraps bytes that must outlive the source; `name` is used in messages.
  static std::unique_ptr<ByteSource> over_memory(std::span<const std::byte> bytes, std::string name);

  virtual ~ByteSource() = default;

  /// See the class comment. An I/O error or a file that shrank while being read is an error naming the source.
  virtual Result<std::span<const std::byte>> window(std::size_t min_bytes) = 0;
  /// Consumes n bytes of the current window (n <= window size).
  virtual void advance(std::size_t n) = 0;
  /// Largest window the source can give.
  virtual std::size_t max_window() const = 0;

  /// Total size in bytes, fixed when the source was opened.
  std::uint64_t size() const { return size_; }
  std::uint64_t position() const { return position_; }
  std::uint64_t remaining() const { return size_ - position_; }
  const std::string& name() const { return name_; }

 protected:
  ByteSource(std::string name, std::uint64_t size) : name_(std::move(name)), size_(size) {}
  std::string name_;
  std::uint64_t size_ = 0;
  std::uint64_t position_ = 0;
};

}  // namespace grain::io
