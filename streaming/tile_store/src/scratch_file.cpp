// Whole-file POSIX I/O of a stage's temporaries in DIR/tmp: every call checked, errors naming the file.
#include "grain/streaming/scratch_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace grain::streaming::detail {

Status write_scratch_file(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(path, "cannot create temporary file", errno);
  Status status;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      status = io_error(path, "cannot write temporary file", errno);
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && status.ok()) status = io_error(path, "cannot close temporary file", errno);
  return status;
}

Status read_scratch_file_into(const std::filesystem::path& path, 
                              const std::function<std::span<std::byte>(std::uint64_t)>& size_for) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open temporary file", errno);
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    const int error = errno;
    ::close(fd);
    return io_error(path, "cannot stat temporary file", error);
  }
  const std::span<std::byte> out = size_for(static_cast<std::uint64_t>(info.st_size));
  if (out.size() != static_cast<std::uint64_t>(info.st_size)) {
    ::close(fd);
    return error_in(ErrorCode::Malformed, path.string(),
                    "has " + std::to_string(info.st_size) + " bytes, expected " + std::to_string(out.size()) +
                        " (temporary changed by another process?)");
  }
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : 0;
      ::close(fd);
      if (n == 0) return error_in(ErrorCode::Io, path.string(), "temporary file shrank while read");
      return io_error(path, "cannot read temporary file", error);
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return {};
}

Result<std::vector<std::byte>> read_scratch_file(const std::filesystem::path& path) {
  std::vector<std::byte> bytes;
  GRAIN_TRY(read_scratch_file_into(path, [&](std::uint64_t size) {
    bytes.resize(size);
    return std::span<std::byte>(bytes);
  }));
  return bytes;
}

}  // namespace grain::streaming::detail
