// The normals stage's temporaries in DIR/tmp/normals: names, and the ring and value files (native byte order:
// written and read by the same run; a killed run's are removed, never read).
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "grain/streaming/whole_file.hpp"
#include "normals_internal.hpp"

namespace grain::streaming::normals_detail {

namespace {

std::string number(TileId id) {
  char name[16];
  std::snprintf(name, sizeof name, "%06u", static_cast<unsigned>(id));
  return name;
}

constexpr const char* kBufferDirs[] = {"p0", "a", "b"};

// Ring file: three u32 (owned, foreign, entries), the foreign refs, owned + 1 offsets, the entries.
constexpr std::uint64_t kRingHeaderBytes = 12;

template <class T>
void append_pod(std::vector<std::byte>& out, std::span<const T> values) {
  static_assert(std::is_trivially_copyable_v<T>);
  const std::size_t at = out.size();
  out.resize(at + values.size_bytes());
  if (!values.empty()) std::memcpy(out.data() + at, values.data(), values.size_bytes());
}

template <class T>
void copy_pod(std::span<const std::byte> bytes, std::uint64_t offset, std::vector<T>& out) {
  if (!out.empty()) std::memcpy(out.data(), bytes.data() + offset, out.size() * sizeof(T));
}

}  // namespace

Buffer buffer_of_pass(std::uint32_t pass) {
  if (pass == 0) return Buffer::Area;
  return pass % 2 == 1 ? Buffer::A : Buffer::B;
}

std::filesystem::path normals_tmp_dir(const std::filesystem::path& work_dir) { return work_dir / "tmp" / "normals"; }

std::filesystem::path spill_path(const std::filesystem::path& work_dir, TileId owner, TileId from) {
  return normals_tmp_dir(work_dir) / "spill" / (number(owner) + ".from." + number(from));
}

std::filesystem::path ring_path(const std::filesystem::path& work_dir, TileId tile) {
  return normals_tmp_dir(work_dir) / "ring" / (number(tile) + ".ring");
}

std::filesystem::path values_path(const std::filesystem::path& work_dir, Buffer buffer, TileId tile) {
  return normals_tmp_dir(work_dir) / kBufferDirs[static_cast<int>(buffer)] / (number(tile) + ".nrm");
}

Status make_fresh_tmp_dirs(const std::filesystem::path& work_dir) {
  const std::filesystem::path root = normals_tmp_dir(work_dir);
  std::error_code ec;
  std::filesystem::remove_all(root, ec);
  if (ec) return io_error(root, "cannot remove the temporaries of an earlier normals run", ec.value());
  for (const char* sub : {"spill", "ring", "p0", "a", "b"}) {
    std::filesystem::create_directories(root / sub, ec);
    if (ec) return io_error(root / sub, "cannot create folder", ec.value());
  }
  return {};
}

Status write_ring(const std::filesystem::path& path, const TileRing& r) {
  const std::uint32_t header[3] = {r.ring.owned_count(), static_cast<std::uint32_t>(r.foreign.size()),
                                   static_cast<std::uint32_t>(r.ring.neighbours.size())};
  std::vector<std::byte> bytes;
  bytes.reserve(kRingHeaderBytes + r.foreign.size() * sizeof(GhostVertex) +
                (r.ring.offsets.size() + r.ring.neighbours.size()) * 4);
  append_pod(bytes, std::span<const std::uint32_t>(header));
  append_pod(bytes, std::span<const GhostVertex>(r.foreign));
  append_pod(bytes, std::span<const std::uint32_t>(r.ring.offsets));
  append_pod(bytes, std::span<const std::uint32_t>(r.ring.neighbours));
  return detail::write_whole_file(path, bytes);
}

Result<TileRing> read_ring(const std::filesystem::path& path, std::uint32_t owned_count) {
  auto bytes = detail::read_whole_file(path);
  GRAIN_TRY(bytes);
  const std::vector<std::byte>& b = bytes.value();
  const auto bad = [&](const std::string& why) {
    return error_in(ErrorCode::Malformed, path.string(), why + " (temporary changed by another process?)");
  };
  if (b.size() < kRingHeaderBytes) return bad("shorter than its header");
  std::uint32_t header[3];
  std::memcpy(header, b.data(), kRingHeaderBytes);
  const std::uint64_t owned = header[0], foreign = header[1], entries = header[2];
  if (owned != owned_count) return bad("holds " + std::to_string(owned) + " vertices, the tile owns " +
                                       std::to_string(owned_count));
  const std::uint64_t expected = kRingHeaderBytes + foreign * sizeof(GhostVertex) + (owned + 1 + entries) * 4;
  if (b.size() != expected) return bad("has " + std::to_string(b.size()) + " bytes, expected " + std::to_string(expected));
  TileRing r;
  r.foreign.resize(foreign);
  r.ring.offsets.resize(owned + 1);
  r.ring.neighbours.resize(entries);
  std::uint64_t at = kRingHeaderBytes;
  copy_pod(b, at, r.foreign);
  at += foreign * sizeof(GhostVertex);
  copy_pod(b, at, r.ring.offsets);
  at += (owned + 1) * 4;
  copy_pod(b, at, r.ring.neighbours);
  if (r.ring.offsets.front() != 0 || r.ring.offsets.back() != entries) return bad("offsets do not span the entries");
  for (std::size_t v = 0; v < owned; ++v) {
    if (r.ring.offsets[v] > r.ring.offsets[v + 1]) return bad("offsets decrease at vertex " + std::to_string(v));
  }
  for (const std::uint32_t n : r.ring.neighbours) {
    if (n >= owned + foreign) return bad("an entry lies outside the value table");
  }
  return r;
}

Status write_values(const std::filesystem::path& path, std::span<const Vec3f> values) {
  return detail::write_whole_file(path, std::as_bytes(values));
}

Result<std::vector<Vec3f>> read_values(const std::filesystem::path& path, std::uint32_t count) {
  std::vector<Vec3f> values(count);
  GRAIN_TRY(detail::read_exact_file(path, std::as_writable_bytes(std::span<Vec3f>(values))));
  return values;
}

}  // namespace grain::streaming::normals_detail
