// The input file's content hash: four independent multiply-rotate lanes over 8-byte words, so the CPU overlaps them
// and hashing runs near memory speed. A change detector for resuming ingest, not a cryptographic hash.
#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <vector>

#include "grain/streaming/manifest.hpp"

#include "grain/io/mesh_reader.hpp"

namespace grain::streaming {

namespace {

constexpr std::uint64_t kPrime1 = 0x9E3779B185EBCA87ull;
constexpr std::uint64_t kPrime2 = 0xC2B2AE3D27D4EB4Full;
constexpr std::size_t kStripeBytes = 32;
constexpr std::size_t kBlockBytes = std::size_t{4} << 20;  // a multiple of kStripeBytes

std::uint64_t load_le64(const std::byte* p) {
  std::uint64_t v = 0;
  std::memcpy(&v, p, 8);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
  return v;
}

std::uint64_t mix64(std::uint64_t h) {
  h ^= h >> 33;
  h *= kPrime2;
  h ^= h >> 29;
  h *= kPrime1;
  h ^= h >> 32;
  return h;
}

class ContentHasher {
 public:
  // Whole stripes only; the caller keeps the rest for finish().
  void add_stripes(const std::byte* data, std::size_t stripes) {
    for (std::size_t s = 0; s < stripes; ++s, data += kStripeBytes) {
      for (int lane = 0; lane < 4; ++lane) {
        lanes_[lane] = std::rotl(lanes_[lane] + load_le64(data + 8 * lane) * kPrime2, 31) * kPrime1;
      }
    }
    total_ += stripes * kStripeBytes;
  }

  std::uint64_t finish(const std::byte* tail, std::size_t size) const {
    std::uint64_t h = std::rotl(lanes_[0], 1) + std::rotl(lanes_[1], 7) + std::rotl(lanes_[2], 12) +
                      std::rotl(lanes_[3], 18);
    h = mix64(h ^ (total_ + size));
    std::size_t i = 0;
    for (; i + 8 <= size; i += 8) h = std::rotl(h ^ (load_le64(tail + i) * kPrime2), 27) * kPrime1;
    std::array<std::byte, 8> last{};
    std::memcpy(last.data(), tail + i, size - i);
    h = std::rotl(h ^ (load_le64(last.data()) * kPrime2 + (size - i)), 27) * kPrime1;
    return mix64(h);
  }

 private:
  std::array<std::uint64_t, 4> lanes_{kPrime1 + kPrime2, kPrime2, 0, 0 - kPrime1};
  std::uint64_t total_ = 0;
};

// Reads up to buffer.size() bytes, fewer only at the end of the file.
Result<std::size_t> read_block(int fd, std::vector<std::byte>& buffer, const std::filesystem::path& path) {
  std::size_t done = 0;
  while (done < buffer.size()) {
    const ssize_t n = ::read(fd, buffer.data() + done, buffer.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return io_error(path, "cannot read input for its content hash", errno);
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  return done;
}

}  // namespace

std::uint64_t hash_bytes(std::span<const std::byte> bytes) {
  ContentHasher hasher;
  const std::size_t stripes = bytes.size() / kStripeBytes;
  hasher.add_stripes(bytes.data(), stripes);
  return hasher.finish(bytes.data() + stripes * kStripeBytes, bytes.size() - stripes * kStripeBytes);
}

Result<std::uint64_t> hash_file_contents(const std::filesystem::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return io_error(path, "cannot open input for its content hash", errno);
  ContentHasher hasher;
  std::vector<std::byte> buffer(kBlockBytes);
  Result<std::uint64_t> result = std::uint64_t{0};
  while (true) {
    Result<std::size_t> n = read_block(fd, buffer, path);
    if (!n.ok()) {
      result = n.error();
      break;
    }
    if (n.value() == buffer.size()) {
      hasher.add_stripes(buffer.data(), buffer.size() / kStripeBytes);
      continue;
    }
    const std::size_t stripes = n.value() / kStripeBytes;
    hasher.add_stripes(buffer.data(), stripes);
    result = hasher.finish(buffer.data() + stripes * kStripeBytes, n.value() - stripes * kStripeBytes);
    break;
  }
  ::close(fd);
  return result;
}

Result<std::uint64_t> hash_input_contents(const std::filesystem::path& input) {
  if (!io::is_body_list(input)) return hash_file_contents(input);
  auto files = io::mesh_input_files(input);
  GRAIN_TRY(files);
  std::uint64_t mixed = 0x9e3779b97f4a7c15ull;
  for (const std::filesystem::path& f : files.value()) {
    auto h = hash_file_contents(f);
    GRAIN_TRY(h);
    mixed = (mixed ^ h.value()) * 0x100000001b3ull;
    mixed ^= mixed >> 29;
  }
  return mixed;
}

Result<std::uint64_t> input_size_bytes(const std::filesystem::path& input) {
  auto files = io::mesh_input_files(input);
  GRAIN_TRY(files);
  std::uint64_t bytes = 0;
  for (const std::filesystem::path& f : files.value()) {
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(f, ec);
    if (ec) return io_error(f, "cannot read the input's size", ec.value());
    bytes += size;
  }
  return bytes;
}

}  // namespace grain::streaming
