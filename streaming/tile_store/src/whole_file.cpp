// Whole-file POSIX I/O (whole_file.hpp): open, one loop of write or read retried on EINTR, close.
#include "grain/streaming/whole_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace grain::streaming::detail {

namespace {

// Closes a file descriptor on every path out of a function.
class FdCloser {
 public:
  explicit FdCloser(int fd) : fd_(fd) {}
  ~FdCloser() { ::close(fd_); }
  FdCloser(const FdCloser&) = delete;
  FdCloser& operator=(const FdCloser&) = delete;

 private:
  int fd_;
};

Status write_with_flags(const std::filesystem::path& path, std::span<const std::byte> bytes, int flags) {
  const int fd = ::open(path.c_str(), flags | O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(path, "cannot open file for writing", errno);
  Status status;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      status = io_error(path, "cannot write file", errno);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && status.ok()) status = io_error(path, "cannot close file", errno);
  return status;
}

}  // namespace

Status write_whole_file(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  return write_with_flags(path, bytes, O_TRUNC);
}

Status append_to_file(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  return write_with_flags(path, bytes, O_APPEND);
}

Status read_whole_file_into(const std::filesystem::path& path,
                            const std::function<std::span<std::byte>(std::uint64_t)>& size_for) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open file", errno);
  const FdCloser closer(fd);
  struct stat info {};
  if (::fstat(fd, &info) != 0) return io_error(path, "cannot stat file", errno);
  if (!S_ISREG(info.st_mode)) return error_in(ErrorCode::Io, path.string(), "is not a regular file");
  // The size the file had when opened is the number of bytes present; allocating it is what reading it costs.
  const std::span<std::byte> out = size_for(static_cast<std::uint64_t>(info.st_size));
  if (out.size() != static_cast<std::uint64_t>(info.st_size)) {
    return error_in(ErrorCode::Io, path.string(),
                    "has " + std::to_string(info.st_size) + " bytes, expected " + std::to_string(out.size()) +
                        " (changed by another process?)");
  }
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "cannot read file", errno);
    }
    if (n == 0) return error_in(ErrorCode::Io, path.string(), "file shrank while it was being read");
    done += static_cast<std::size_t>(n);
  }
  return {};
}

Status read_exact_file(const std::filesystem::path& path, std::span<std::byte> out) {
  return read_whole_file_into(path, [out](std::uint64_t) { return out; });
}

Result<std::vector<std::byte>> read_whole_file(const std::filesystem::path& path) {
  std::vector<std::byte> bytes;
  GRAIN_TRY(read_whole_file_into(path, [&](std::uint64_t size) {
    bytes.resize(static_cast<std::size_t>(size));
    return std::span<std::byte>(bytes);
  }));
  return bytes;
}

}  // namespace grain::streaming::detail
