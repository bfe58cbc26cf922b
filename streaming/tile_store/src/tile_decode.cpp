// The tile decoder: strict on hostile bytes; every count is checked against the header and the bytes present before
// anything is allocated (docs/tile-format.md, "What a reader checks").
#include <algorithm>
#include <optional>
#include <string>

#include "grain/streaming/tile_codec.hpp"
#include "tile_format.hpp"

namespace grain::streaming {

using namespace tile_format;  // NOLINT: this file implements that layout

namespace {

struct Header {
  TileId id = 0;
  std::uint32_t owned = 0, ghosts = 0, triangles = 0, stream_count = 0, directory_bytes = 0;
  std::uint64_t payload_bytes = 0;
  Vec3f bounds_min, bounds_max;
  std::uint32_t directory_crc = 0;
};

struct Entry {
  std::string name;
  std::uint8_t domain = 0, type = 0;
  TileStreamFilter filter = TileStreamFilter::None;
  std::uint32_t count = 0;
  std::uint64_t raw_bytes = 0, compressed_bytes = 0, blob_offset = 0;
  std::uint32_t crc = 0;
};

// Formats the decoder's errors: "SOURCE: tile ID: [byte N: ]reason" once the header is trusted.
class Failure {
 public:
  explicit Failure(std::string_view source) : prefix_(source) {}
  void know_tile(TileId id) { prefix_ += ": tile " + std::to_string(id); }
  Error malformed(std::string_view reason) const { return error_in(ErrorCode::Malformed, prefix_, reason); }
  Error at_byte(std::uint64_t offset, std::string_view reason) const {
    return malformed_at_byte(prefix_, offset, reason);
  }
  Error unsupported(std::string_view reason) const { return error_in(ErrorCode::Unsupported, prefix_, reason); }

 private:
  std::string prefix_;
};

Result<Header> read_header(std::span<const std::byte> bytes, Failure& fail) {
  const std::size_t magic_present = std::min<std::size_t>(bytes.size(), 8);
  if (bytes.empty() || std::memcmp(bytes.data(), kMagic, magic_present) != 0) {
    return fail.at_byte(0, "not a grain tile file (it does not start with GRAINTIL)");
  }
  if (bytes.size() >= 12 && get_u32(bytes.data() + 8) != kTileFormatVersion) {
    return fail.unsupported("tile format version " + std::to_string(get_u32(bytes.data() + 8)) +
                            ", this grain reads version " + std::to_string(kTileFormatVersion));
  }
  if (bytes.size() < kHeaderBytes) {
    return fail.malformed("truncated: " + std::to_string(bytes.size()) + " bytes, the header alone is " +
                          std::to_string(kHeaderBytes));
  }
  const std::byte* p = bytes.data();
  if (get_u32(p + kHeaderCrcOffset) != crc_of(bytes.first(kHeaderCrcOffset))) {
    return fail.malformed("header: checksum mismatch (file corrupt)");
  }
  Header h;
  h.id = get_u32(p + 16);
  fail.know_tile(h.id);
  if (const std::uint32_t flags = get_u32(p + 12); flags != 0) {
    return fail.unsupported("flags " + std::to_string(flags) + " are not defined in format version 1");
  }
  h.owned = get_u32(p + 20);
  h.ghosts = get_u32(p + 24);
  h.triangles = get_u32(p + 28);
  h.stream_count = get_u32(p + 32);
  h.directory_bytes = get_u32(p + 36);
  h.payload_bytes = get_u64(p + 40);
  h.bounds_min = get_vec3(p + 48);
  h.bounds_max = get_vec3(p + 60);
  h.directory_crc = get_u32(p + 72);
  return h;
}

Status check_header_sizes(const Header& h, std::uint64_t total_bytes, const Failure& fail) {
  if (std::uint64_t{h.owned} + h.ghosts > kMaxTileElements || h.triangles > kMaxTileElements) {
    return fail.at_byte(20, "counts " + std::to_string(h.owned) + " owned, " + std::to_string(h.ghosts) + " ghosts, " +
                                std::to_string(h.triangles) + " triangles exceed the tile limit of " +
                                std::to_string(kMaxTileElements));
  }
  if (h.stream_count < kCoreStreams || h.stream_count > kCoreStreams + kMaxAttributeStreams) {
    return fail.at_byte(32, std::to_string(h.stream_count) + " streams (a tile has 4 to " +
                                std::to_string(kCoreStreams + kMaxAttributeStreams) + ")");
  }
  const std::uint64_t min_dir = std::uint64_t{h.stream_count} * (kEntryFixedBytes + 1);
  const std::uint64_t max_dir = std::uint64_t{h.stream_count} * (kEntryFixedBytes + kMaxNameBytes);
  if (h.directory_bytes < min_dir || h.directory_bytes > max_dir) {
    return fail.at_byte(36, "a directory of " + std::to_string(h.directory_bytes) + " bytes cannot hold " +
                                std::to_string(h.stream_count) + " streams");
  }
  const std::uint64_t before_payload = kHeaderBytes + std::uint64_t{h.directory_bytes};
  if (total_bytes < before_payload || total_bytes - before_payload < h.payload_bytes) {
    return fail.malformed("truncated: " + std::to_string(total_bytes) + " bytes, the header announces " +
                          (h.payload_bytes > UINT64_MAX - before_payload
                               ? std::string("more than 2^64")
                               : std::to_string(before_payload + h.payload_bytes)));
  }
  if (total_bytes - before_payload > h.payload_bytes) {
    return fail.malformed(std::to_string(total_bytes - before_payload - h.payload_bytes) +
                          " bytes after the last stream (the header announces " +
                          std::to_string(before_payload + h.payload_bytes) + ")");
  }
  return {};
}

// The element count a stream must have, or nullopt for a sparse stream (any count up to the owned vertices).
std::optional<std::uint32_t> expected_count(const Header& h, std::size_t index, std::uint8_t domain) {
  if (index < kCoreStreams) {
    static constexpr std::array<int, kCoreStreams> kWhich = {0, 1, 1, 2};
    const std::array<std::uint32_t, 3> counts = {h.owned, h.ghosts, h.triangles};
    return counts[static_cast<std::size_t>(kWhich[index])];
  }
  if (domain == static_cast<std::uint8_t>(AttributeDomain::Vertex)) return h.owned;
  if (domain == static_cast<std::uint8_t>(AttributeDomain::Triangle)) return h.triangles;
  return std::nullopt;
}

// Checks one parsed entry against the header and the core layout; the reason, or nullopt.
std::optional<std::string> entry_violation(const Header& h, std::size_t index, const Entry& e,
                                           const std::string* previous_name) {
  if (index < kCoreStreams) {
    const CoreSpec& spec = kCoreSpecs[index];
    if (e.name != spec.name || e.domain != kDomainCore || e.type != spec.type) {
      return "expected core stream '" + std::string(spec.name) + "'";
    }
  } else {
    if (!is_valid_attribute_name(e.name)) return "stream name is not valid";
    if (previous_name != nullptr && !(*previous_name < e.name)) return "stream names are not in increasing order";
    if (e.domain < 1 || e.domain > 3) return "unknown domain " + std::to_string(e.domain);
    if (e.type < 1 || e.type > 5) return "unknown element type " + std::to_string(e.type);
    const bool sparse = e.domain == static_cast<std::uint8_t>(AttributeDomain::SparseVertex);
    if (sparse != (e.type == static_cast<std::uint8_t>(AttributeType::IndexedFloat32))) {
      return "element type " + std::to_string(e.type) + " does not fit domain " + std::to_string(e.domain);
    }
  }
  if (static_cast<std::uint8_t>(e.filter) > 2) return "unknown filter " + std::to_string(static_cast<int>(e.filter));
  const std::optional<std::uint32_t> expected = expected_count(h, index, e.domain);
  if (expected ? e.count != *expected : e.count > h.owned) {
    return std::to_string(e.count) + " elements, the header implies " +
           (expected ? std::to_string(*expected) : "at most " + std::to_string(h.owned));
  }
  if (e.raw_bytes != std::uint64_t{e.count} * type_words(e.type) * 4) {
    return std::to_string(e.raw_bytes) + " bytes do not hold " + std::to_string(e.count) + " elements";
  }
  if ((e.raw_bytes == 0) != (e.compressed_bytes == 0) ||
      (e.compressed_bytes != 0 && e.raw_bytes / kMaxZstdExpansion > e.compressed_bytes)) {
    return std::to_string(e.compressed_bytes) + " compressed bytes cannot hold " + std::to_string(e.raw_bytes);
  }
  return std::nullopt;
}

Result<std::vector<Entry>> read_directory(std::span<const std::byte> bytes, const Header& h, const Failure& fail) {
  const std::span<const std::byte> dir = bytes.subspan(kHeaderBytes, h.directory_bytes);
  if (crc_of(dir) != h.directory_crc) return fail.malformed("stream directory: checksum mismatch (file corrupt)");
  std::vector<Entry> entries(h.stream_count);
  std::size_t at = 0;
  std::uint64_t blob_offset = kHeaderBytes + std::uint64_t{h.directory_bytes};
  const std::uint64_t end = blob_offset + h.payload_bytes;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    Entry& e = entries[i];
    const std::uint64_t entry_offset = kHeaderBytes + at;
    const std::size_t name_bytes = at < dir.size() ? std::to_integer<std::size_t>(dir[at]) : 0;
    if (name_bytes == 0 || name_bytes > kMaxNameBytes || dir.size() - at < kEntryFixedBytes + name_bytes) {
      return fail.at_byte(entry_offset, "directory entry " + std::to_string(i) + ": does not fit the directory");
    }
    e.name.assign(reinterpret_cast<const char*>(dir.data() + at + 1), name_bytes);
    const std::byte* p = dir.data() + at + 1 + name_bytes;
    e.domain = std::to_integer<std::uint8_t>(p[0]);
    e.type = std::to_integer<std::uint8_t>(p[1]);
    e.filter = static_cast<TileStreamFilter>(std::to_integer<std::uint8_t>(p[2]));
    e.count = get_u32(p + 4);
    e.raw_bytes = get_u64(p + 8);
    e.compressed_bytes = get_u64(p + 16);
    e.crc = get_u32(p + 24);
    std::optional<std::string> why = entry_violation(h, i, e, i > kCoreStreams ? &entries[i - 1].name : nullptr);
    if (!why && std::to_integer<std::uint8_t>(p[3]) != 0) why = "reserved byte is not 0";
    if (!why && e.compressed_bytes > end - blob_offset) why = "its blob runs past the end of the payload";
    if (why) return fail.at_byte(entry_offset, "directory entry " + std::to_string(i) + " ('" + e.name + "'): " + *why);
    e.blob_offset = blob_offset;
    blob_offset += e.compressed_bytes;
    at += kEntryFixedBytes + name_bytes;
  }
  if (at != dir.size()) return fail.at_byte(kHeaderBytes + at, "unused bytes at the end of the stream directory");
  if (blob_offset != end) return fail.malformed("the streams do not fill the payload the header announces");
  return entries;
}

// Decompresses entry `e` into `out` (exactly e.raw_bytes, already allocated), undoing its filter.
Status decompress_stream(ZSTD_DCtx* dctx, std::span<const std::byte> file, const Entry& e, std::span<std::byte> out,
                         Scratch& scratch, const Failure& fail) {
  const auto stream_error = [&](const std::string& why) { return fail.malformed("stream '" + e.name + "': " + why); };
  if (e.raw_bytes == 0) return {};
  const std::span<const std::byte> blob = file.subspan(e.blob_offset, e.compressed_bytes);
  if (crc_of(blob) != e.crc) return stream_error("checksum mismatch (file corrupt)");
  const unsigned long long content = ZSTD_getFrameContentSize(blob.data(), blob.size());
  if (content != e.raw_bytes) {
    return stream_error("zstd frame does not announce the stream's " + std::to_string(e.raw_bytes) + " bytes");
  }
  const std::size_t frame = ZSTD_findFrameCompressedSize(blob.data(), blob.size());
  if (ZSTD_isError(frame) || frame != blob.size()) return stream_error("blob is not exactly one zstd frame");
  std::byte* target = e.filter == TileStreamFilter::None ? out.data() : scratch.get(out.size());
  const std::size_t n = ZSTD_decompressDCtx(dctx, target, out.size(), blob.data(), blob.size());
  if (ZSTD_isError(n)) return stream_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != out.size()) {
    return stream_error("decompressed to " + std::to_string(n) + " bytes, expected " + std::to_string(out.size()));
  }
  if (e.filter != TileStreamFilter::None) undo_filter(e.filter, type_words(e.type), {target, n}, out.data());
  le_to_native_in_place(out);
  return {};
}

template <class T>
Status decode_into(ZSTD_DCtx* dctx, std::span<const std::byte> file, const Entry& e, std::vector<T>& values,
                   Scratch& scratch, const Failure& fail) {
  values.resize(e.count);  // e.count * sizeof(T) == e.raw_bytes, checked in read_directory
  return decompress_stream(dctx, file, e, std::as_writable_bytes(std::span<T>(values)), scratch, fail);
}

AttributeData empty_data_of_type(std::uint8_t type) {
  switch (type) {
    case 1: return std::vector<float>();
    case 2: return std::vector<std::int32_t>();
    case 3: return std::vector<std::uint32_t>();
    case 4: return std::vector<Vec3f>();
    default: return std::vector<IndexedFloat>();
  }
}

}  // namespace

namespace tile_format {

std::vector<StoredBlob> stored_blobs(std::span<const std::byte> bytes) {
  Failure fail("");
  Result<Header> header = read_header(bytes, fail);
  if (!header.ok() || !check_header_sizes(header.value(), bytes.size(), fail).ok()) return {};
  Result<std::vector<Entry>> entries = read_directory(bytes, header.value(), fail);
  if (!entries.ok()) return {};
  std::vector<StoredBlob> out;
  out.reserve(entries.value().size());
  std::size_t name_at = kHeaderBytes;  // the names, in the file's own bytes
  for (const Entry& e : entries.value()) {
    const std::string_view name(reinterpret_cast<const char*>(bytes.data() + name_at + 1), e.name.size());
    out.push_back({name, e.domain, e.type, e.filter, e.count, e.raw_bytes,
                   bytes.subspan(e.blob_offset, e.compressed_bytes), e.crc});
    name_at += kEntryFixedBytes + e.name.size();
  }
  return out;
}

bool blob_holds(const StoredBlob& stored, std::span<const std::byte> filtered, ZSTD_DCtx* dctx, Scratch& scratch) {
  if (stored.raw_bytes != filtered.size() || filtered.empty() || crc_of(stored.blob) != stored.crc) return false;
  if (ZSTD_getFrameContentSize(stored.blob.data(), stored.blob.size()) != stored.raw_bytes) return false;
  std::byte* out = scratch.get(filtered.size());
  const std::size_t n = ZSTD_decompressDCtx(dctx, out, filtered.size(), stored.blob.data(), stored.blob.size());
  return !ZSTD_isError(n) && n == filtered.size() && std::memcmp(out, filtered.data(), n) == 0;
}

}  // namespace tile_format

Result<Tile> decode_tile(std::span<const std::byte> bytes, std::string_view source_name) {
  Failure fail(source_name);
  Result<Header> header = read_header(bytes, fail);
  if (!header.ok()) return header.error();
  const Header& h = header.value();
  GRAIN_TRY(check_header_sizes(h, bytes.size(), fail));
  Result<std::vector<Entry>> entries = read_directory(bytes, h, fail);
  if (!entries.ok()) return entries.error();

  thread_local const std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  if (!dctx) return Error{ErrorCode::TooLarge, std::string(source_name) + ": cannot allocate a zstd context"};
  thread_local Scratch scratch;  // reused, like the context: fresh memory per tile costs page faults
  scratch.trim(kKeepScratchBytes);
  Tile tile;
  tile.id = h.id;
  tile.bounds_min = h.bounds_min;
  tile.bounds_max = h.bounds_max;
  const std::vector<Entry>& e = entries.value();
  GRAIN_TRY(decode_into(dctx.get(), bytes, e[0], tile.owned_positions, scratch, fail));
  GRAIN_TRY(decode_into(dctx.get(), bytes, e[1], tile.ghosts, scratch, fail));
  GRAIN_TRY(decode_into(dctx.get(), bytes, e[2], tile.ghost_positions, scratch, fail));
  GRAIN_TRY(decode_into(dctx.get(), bytes, e[3], tile.triangles, scratch, fail));
  for (std::size_t i = kCoreStreams; i < e.size(); ++i) {
    AttributeStream stream{e[i].name, static_cast<AttributeDomain>(e[i].domain), empty_data_of_type(e[i].type)};
    GRAIN_TRY(std::visit([&](auto& v) { return decode_into(dctx.get(), bytes, e[i], v, scratch, fail); }, stream.data));
    tile.attributes.set(std::move(stream));
  }
  if (auto why = find_tile_violation(tile)) return fail.malformed(*why);
  return tile;
}

}  // namespace grain::streaming
