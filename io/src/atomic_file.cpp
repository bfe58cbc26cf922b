// AtomicFile: temporary file beside the target, checked writes, fsync, rename, folder fsync.
#include "grain/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace grain::io {

namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;
constexpr std::uint64_t kWritebackBytes = std::uint64_t{16} << 20;

Status write_all(int fd, const char* data, std::size_t size, std::uint64_t offset, const std::filesystem::path& path) {
  while (size > 0) {
    const ssize_t n = ::pwrite(fd, data, size, static_cast<off_t>(offset));
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "cannot write", errno);
    }
    if (n == 0) return io_error(path, "cannot write", ENOSPC);
    data += n;
    size -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
  return {};
}

Status fsync_folder(const std::filesystem::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return io_error(folder, "cannot open folder to sync it", errno);
  const int rc = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  // Some file systems (tmpfs on old kernels) refuse fsync on folders; the rename has happened all the same.
  if (rc != 0 && saved != EINVAL && saved != EROFS) return io_error(folder, "cannot sync folder", saved);
  return {};
}

}  // namespace

Result<AtomicFile> AtomicFile::create(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return error_in(ErrorCode::Io, path.string(), "is a directory, not a file that can be written");
  }
  const std::filesystem::path folder = path.parent_path();
  std::string temp_name = ".";
  temp_name += path.filename().string();
  temp_name += ".tmp.XXXXXX";
  const std::string pattern = (folder / temp_name).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkostemp(name.data(), O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot create a temporary file beside the output", errno);
  // mkostemp creates 0600; outputs are ordinary files, readable as the umask allows.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  (void)::fchmod(fd, 0666 & ~mask);
  return AtomicFile(path, std::filesystem::path(name.data()), fd);
}

AtomicFile::AtomicFile(std::filesystem::path path, std::filesystem::path temp_path, int fd)
    : path_(std::move(path)), temp_path_(std::move(temp_path)), fd_(fd) {
  buffer_.reserve(kBufferBytes);
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      fd_(std::exchange(other.fd_, -1)),
      buffer_(std::move(other.buffer_)),
      size_(other.size_),
      flushed_(other.flushed_),
      writeback_started_(other.writeback_started_) {}

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    abandon();
    path_ = std::move(other.path_);
    temp_path_ = std::move(other.temp_path_);
    fd_ = std::exchange(other.fd_, -1);
    buffer_ = std::move(other.buffer_);
    size_ = other.size_;
    flushed_ = other.flushed_;
    writeback_started_ = other.writeback_started_;
  }
  return *this;
}

AtomicFile::~AtomicFile() { abandon(); }

Status AtomicFile::flush_buffer() {
  if (buffer_.empty()) return {};
  Status status = write_all(fd_, buffer_.data(), buffer_.size(), flushed_, path_);
  flushed_ += buffer_.size();
  buffer_.clear();
  if (status.ok()) start_writeback();
  return status;
}

void AtomicFile::start_writeback() {
#ifdef __linux__
  if (flushed_ - writeback_started_ < kWritebackBytes) return;
  // Asynchronous: the kernel queues the range for writing and returns. A failure here is not an error of the file
  // (the fsync in commit() reports those); the writes then simply all wait for commit().
  (void)::sync_file_range(fd_, static_cast<off_t>(writeback_started_), static_cast<off_t>(flushed_ - writeback_started_),
                          SYNC_FILE_RANGE_WRITE);
  writeback_started_ = flushed_;
#endif
}

Status AtomicFile::write(std::span<const std::byte> bytes) {
  if (fd_ < 0) return error_in(ErrorCode::Internal, path_.string(), "write after the file was closed");
  if (buffer_.size() + bytes.size() > kBufferBytes) {
    GRAIN_TRY(flush_buffer());
    if (bytes.size() >= kBufferBytes) {
      GRAIN_TRY(write_all(fd_, reinterpret_cast<const char*>(bytes.data()), bytes.size(), flushed_, path_));
      flushed_ += bytes.size();
      size_ += bytes.size();
      start_writeback();
      return {};
    }
  }
  buffer_.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  size_ += bytes.size();
  return {};
}

Status AtomicFile::write(std::string_view text) { return write(std::as_bytes(std::span(text.data(), text.size()))); }

Status AtomicFile::write_at(std::uint64_t offset, std::span<const std::byte> bytes) {
  if (fd_ < 0) return error_in(ErrorCode::Internal, path_.string(), "write after the file was closed");
  if (offset + bytes.size() > size_) {
    return error_in(ErrorCode::Internal, path_.string(), "overwrite past the end of the written bytes");
  }
  GRAIN_TRY(flush_buffer());
  return write_all(fd_, reinterpret_cast<const char*>(bytes.data()), bytes.size(), offset, path_);
}

Status AtomicFile::commit() {
  if (fd_ < 0) return error_in(ErrorCode::Internal, path_.string(), "commit after the file was closed");
  Status status = flush_buffer();
  if (status.ok() && ::fsync(fd_) != 0) status = io_error(path_, "cannot sync", errno);
  if (status.ok() && ::close(std::exchange(fd_, -1)) != 0) status = io_error(path_, "cannot close", errno);
  if (status.ok() && ::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    status = io_error(path_, "cannot rename the finished temporary file into place", errno);
  }
  if (!status.ok()) {
    abandon();
    return status;
  }
  temp_path_.clear();
  return fsync_folder(path_.parent_path());
}

void AtomicFile::abandon() {
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  if (!temp_path_.empty()) {
    ::unlink(temp_path_.c_str());
    temp_path_.clear();
  }
  buffer_.clear();
}

}  // namespace grain::io
