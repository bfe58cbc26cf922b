// The work folder's file names and the plain POSIX I/O of ingest's temporaries (bucket and vertex-list files in
// DIR/tmp, never an output), every call checked and every error naming the file.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>

#include "ingest_internal.hpp"

namespace grain::streaming::detail {

namespace {

Status write_all(int fd, std::span<const std::byte> bytes, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "cannot write temporary file", errno);
    }
    done += static_cast<std::size_t>(n);
  }
  return {};
}

Status write_with_flags(const std::filesystem::path& path, std::span<const std::byte> bytes, int flags) {
  const int fd = ::open(path.c_str(), flags | O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(path, "cannot open temporary file", errno);
  Status status = write_all(fd, bytes, path);
  if (::close(fd) != 0 && status.ok()) status = io_error(path, "cannot close temporary file", errno);
  return status;
}

}  // namespace

std::filesystem::path tmp_dir(const std::filesystem::path& work_dir) { return work_dir / "tmp"; }

std::filesystem::path bucket_path(const std::filesystem::path& work_dir, TileId id, const char* kind) {
  return tmp_dir(work_dir) / (streaming::tile_number(id) + "." + kind);
}

Status append_file(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  return write_with_flags(path, bytes, O_APPEND);
}

Status write_whole_file(const std::filesystem::path& path, std::span<const std::byte> bytes) {
  return write_with_flags(path, bytes, O_TRUNC);
}

Status read_whole_file(const std::filesystem::path& path, std::span<std::byte> out) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    // A bucket that never received a record was never created: that is an empty bucket.
    if (errno == ENOENT && out.empty()) return {};
    return io_error(path, "cannot open temporary file", errno);
  }
  Status status;
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    status = io_error(path, "cannot stat temporary file", errno);
  } else if (static_cast<std::uint64_t>(info.st_size) != out.size()) {
    status = error_in(ErrorCode::Io, path.string(),
                      "temporary file has " + std::to_string(info.st_size) + " bytes, expected " +
                          std::to_string(out.size()) + " (changed by another process?)");
  }
  std::size_t done = 0;
  while (status.ok() && done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      status = io_error(path, "cannot read temporary file", errno);
    } else if (n == 0) {
      status = error_in(ErrorCode::Io, path.string(), "temporary file shrank while read");
    } else {
      done += static_cast<std::size_t>(n);
    }
  }
  ::close(fd);
  return status;
}

}  // namespace grain::streaming::detail
