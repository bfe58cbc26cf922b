// Tile files: encode then publish through io::AtomicFile; read a whole file then decode.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>

#include "grain/io/atomic_file.hpp"
#include "grain/streaming/tile_codec.hpp"

namespace grain::streaming {

namespace {

// Closes a file descriptor on every path out of read_whole_file.
class FdCloser {
 public:
  explicit FdCloser(int fd) : fd_(fd) {}
  ~FdCloser() { ::close(fd_); }
  FdCloser(const FdCloser&) = delete;
  FdCloser& operator=(const FdCloser&) = delete;

 private:
  int fd_;
};

Result<std::vector<std::byte>> read_whole_file(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open tile file", errno);
  const FdCloser closer(fd);
  struct stat info {};
  if (::fstat(fd, &info) != 0) return io_error(path, "cannot stat tile file", errno);
  if (!S_ISREG(info.st_mode)) return error_in(ErrorCode::Io, path.string(), "is not a regular file");
  // The size the file had when opened is the number of bytes present; allocating it is what reading it costs.
  std::vector<std::byte> bytes(static_cast<std::size_t>(info.st_size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "cannot read tile file", errno);
    }
    if (n == 0) return error_in(ErrorCode::Io, path.string(), "file shrank while it was being read");
    done += static_cast<std::size_t>(n);
  }
  return bytes;
}

}  // namespace

Status write_tile_file(const std::filesystem::path& path, const Tile& tile, const TileCodecOptions& options) {
  Result<std::vector<std::byte>> bytes = encode_tile(tile, options);
  if (!bytes.ok()) return Error{bytes.error().code, path.string() + ": " + bytes.error().message};
  Result<io::AtomicFile> file = io::AtomicFile::create(path);
  if (!file.ok()) return file.error();
  GRAIN_TRY(file.value().write(bytes.value()));
  return file.value().commit();
}

Result<Tile> read_tile_file(const std::filesystem::path& path) {
  Result<std::vector<std::byte>> bytes = read_whole_file(path);
  if (!bytes.ok()) return bytes.error();
  return decode_tile(bytes.value(), path.string());
}

}  // namespace grain::streaming
