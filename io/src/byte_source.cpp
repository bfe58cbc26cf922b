// ByteSource over a file (read() into one fixed buffer) or over memory (no copy).
#include "byte_source.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

namespace grain::io {

namespace {

class MemorySource final : public ByteSource {
 public:
  MemorySource(std::span<const std::byte> bytes, std::string name)
      : ByteSource(std::move(name), bytes.size()), bytes_(bytes) {}

  Result<std::span<const std::byte>> window(std::size_t /*min_bytes*/) override {
    return bytes_.subspan(static_cast<std::size_t>(position_));
  }
  void advance(std::size_t n) override {
    GRAIN_ASSERT(n <= remaining());
    position_ += n;
  }
  std::size_t max_window() const override { return bytes_.size(); }

 private:
  std::span<const std::byte> bytes_;
};

class FileSource final : public ByteSource {
 public:
  FileSource(std::filesystem::path path, int fd, std::uint64_t size)
      : ByteSource(path.string(), size), path_(std::move(path)), fd_(fd), buffer_(kFileBufferBytes) {}
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;
  ~FileSource() override { ::close(fd_); }

  Result<std::span<const std::byte>> window(std::size_t min_bytes) override {
    GRAIN_ASSERT(min_bytes <= buffer_.size());
    const std::uint64_t wanted = std::min<std::uint64_t>(min_bytes, remaining());
    if (end_ - begin_ < wanted) GRAIN_TRY(refill());
    return std::span<const std::byte>(buffer_.data() + begin_, end_ - begin_);
  }
  void advance(std::size_t n) override {
    GRAIN_ASSERT(n <= end_ - begin_);
    begin_ += n;
    position_ += n;
  }
  std::size_t max_window() const override { return buffer_.size(); }

 private:
  // Moves the unconsumed tail to the front and fills the buffer (or reads to the end of the file).
  Status refill() {
    const std::size_t kept = end_ - begin_;
    std::memmove(buffer_.data(), buffer_.data() + begin_, kept);
    begin_ = 0;
    end_ = kept;
    // remaining() counts from the window start, so it already includes the kept bytes.
    const std::uint64_t target = std::min<std::uint64_t>(buffer_.size(), remaining());
    while (end_ < target) {
      const ssize_t n = ::read(fd_, buffer_.data() + end_, target - end_);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) return io_error(path_, "cannot read", errno);
      if (n == 0) {
        return error_in(ErrorCode::Io, name_,
                        "file ended at byte " + std::to_string(position_ + end_) + " of " + std::to_string(size_) +
                            " (was it changed while being read?)");
      }
      end_ += static_cast<std::size_t>(n);
    }
    return {};
  }

  std::filesystem::path path_;
  int fd_;
  std::vector<std::byte> buffer_;
  std::size_t begin_ = 0;  // window = buffer_[begin_, end_)
  std::size_t end_ = 0;
};

}  // namespace

Result<std::unique_ptr<ByteSource>> ByteSource::open_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open", errno);
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    const int saved = errno;
    ::close(fd);
    return io_error(path, "cannot stat", saved);
  }
  if (!S_ISREG(info.st_mode)) {
    ::close(fd);
    return error_in(ErrorCode::Io, path.string(),
                    S_ISDIR(info.st_mode) ? "is a directory, not a mesh file" : "is not a regular file");
  }
#ifdef POSIX_FADV_SEQUENTIAL
  (void)::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
  return std::unique_ptr<ByteSource>(new FileSource(path, fd, static_cast<std::uint64_t>(info.st_size)));
}

std::unique_ptr<ByteSource> ByteSource::over_memory(std::span<const std::byte> bytes, std::string name) {
  return std::make_unique<MemorySource>(bytes, std::move(name));
}

}  // namespace grain::io
