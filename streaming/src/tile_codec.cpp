// Tile format version 1 (docs/tile-format.md): header, stream directory and zstd blobs; a strict decoder that checks
// every count against the bytes present before it allocates.
#include "grain/streaming/tile_codec.hpp"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <memory>
#include <string>

namespace grain::streaming {

namespace {

// --- layout (docs/tile-format.md) ---------------------------------------------------------------------------------

constexpr char kMagic[8] = {'G', 'R', 'A', 'I', 'N', 'T', 'I', 'L'};
constexpr std::size_t kHeaderBytes = 80;
constexpr std::size_t kHeaderCrcOffset = 76;
constexpr std::size_t kEntryFixedBytes = 29;  // name length byte + 28 bytes of fields after the name
constexpr std::size_t kMaxNameBytes = 64;
constexpr std::uint32_t kCoreStreams = 4;
// A zstd block (3-byte header and at least one byte) yields at most 128 KiB, so no valid frame expands more than this.
constexpr std::uint64_t kMaxZstdExpansion = 32768;

// Element type codes of the directory: the AttributeType values, plus the two types only core streams use.
constexpr std::uint8_t kTypeUInt32x3 = 6;   // a triangle's three local refs
constexpr std::uint8_t kTypeGhostRef = 7;   // owner tile, owner-local index
constexpr std::uint8_t kDomainCore = 0;

static_assert(sizeof(Vec3f) == 12 && sizeof(GhostVertex) == 8 && sizeof(IndexedFloat) == 8 &&
              sizeof(std::array<std::uint32_t, 3>) == 12);

std::uint32_t type_words(std::uint8_t type) {
  switch (type) {
    case 1: case 2: case 3: return 1;
    case 4: case kTypeUInt32x3: return 3;
    case 5: case kTypeGhostRef: return 2;
    default: return 0;
  }
}

struct CoreSpec {
  std::string_view name;
  std::uint8_t type;
};
constexpr std::array<CoreSpec, kCoreStreams> kCoreSpecs = {{{"positions", 4},
                                                            {"ghosts", kTypeGhostRef},
                                                            {"ghost_positions", 4},
                                                            {"triangles", kTypeUInt32x3}}};

// --- little-endian scalars ----------------------------------------------------------------------------------------

void put_u32(std::byte* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
void put_u64(std::byte* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
std::uint32_t get_u32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{std::to_integer<std::uint8_t>(p[i])} << (8 * i);
  return v;
}
std::uint64_t get_u64(const std::byte* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{std::to_integer<std::uint8_t>(p[i])} << (8 * i);
  return v;
}
void put_vec3(std::byte* p, Vec3f v) {
  put_u32(p, std::bit_cast<std::uint32_t>(v.x));
  put_u32(p + 4, std::bit_cast<std::uint32_t>(v.y));
  put_u32(p + 8, std::bit_cast<std::uint32_t>(v.z));
}
Vec3f get_vec3(const std::byte* p) {
  return {std::bit_cast<float>(get_u32(p)), std::bit_cast<float>(get_u32(p + 4)), std::bit_cast<float>(get_u32(p + 8))};
}

std::uint32_t crc_of(std::span<const std::byte> bytes) {
  return static_cast<std::uint32_t>(
      crc32_z(crc32_z(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
}

// --- word arrays and filters --------------------------------------------------------------------------------------
// Every element is made of 4-byte words, so one conversion serves all types. On a little-endian host the in-memory
// words already are the file's bytes.

void native_to_le(std::span<const std::byte> native, std::byte* out) {
  if constexpr (std::endian::native == std::endian::little) {
    if (!native.empty()) std::memcpy(out, native.data(), native.size());
  } else {
    for (std::size_t i = 0; i + 4 <= native.size(); i += 4) {
      std::uint32_t w;
      std::memcpy(&w, native.data() + i, 4);
      put_u32(out + i, w);
    }
  }
}

void le_to_native_in_place(std::span<std::byte> bytes) {
  if constexpr (std::endian::native != std::endian::little) {
    for (std::size_t i = 0; i + 4 <= bytes.size(); i += 4) {
      const std::uint32_t w = get_u32(bytes.data() + i);
      std::memcpy(bytes.data() + i, &w, 4);
    }
  }
}

// Word access for the filters' hot loops: one load or store on a little-endian host.
std::uint32_t load_le32(const std::byte* p) {
  if constexpr (std::endian::native == std::endian::little) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  } else {
    return get_u32(p);
  }
}
void store_le32(std::byte* p, std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &v, 4);
  } else {
    put_u32(p, v);
  }
}

// Forward filter: `le` (little-endian words, elements of `stride` words) to `out` (same size).
void apply_filter(TileStreamFilter filter, std::uint32_t stride, std::span<const std::byte> le, std::byte* out) {
  const std::size_t words = le.size() / 4;
  const std::size_t lag = filter == TileStreamFilter::DeltaShuffle ? stride : words;  // lag >= words: no delta
  std::byte* planes[4] = {out, out + words, out + 2 * words, out + 3 * words};
  for (std::size_t i = 0; i < words; ++i) {
    std::uint32_t w = load_le32(le.data() + 4 * i);
    if (i >= lag) w -= load_le32(le.data() + 4 * (i - lag));  // mod 2^32, exactly reversible
    planes[0][i] = static_cast<std::byte>(w & 0xffu);
    planes[1][i] = static_cast<std::byte>((w >> 8) & 0xffu);
    planes[2][i] = static_cast<std::byte>((w >> 16) & 0xffu);
    planes[3][i] = static_cast<std::byte>(w >> 24);
  }
}

// Inverse of apply_filter: `filtered` to little-endian words in `le` (same size).
void undo_filter(TileStreamFilter filter, std::uint32_t stride, std::span<const std::byte> filtered, std::byte* le) {
  const std::size_t words = filtered.size() / 4;
  const std::size_t lag = filter == TileStreamFilter::DeltaShuffle ? stride : words;
  const std::byte* planes[4] = {filtered.data(), filtered.data() + words, filtered.data() + 2 * words,
                                filtered.data() + 3 * words};
  for (std::size_t i = 0; i < words; ++i) {
    std::uint32_t w = std::to_integer<std::uint32_t>(planes[0][i]) | std::to_integer<std::uint32_t>(planes[1][i]) << 8 |
                      std::to_integer<std::uint32_t>(planes[2][i]) << 16 |
                      std::to_integer<std::uint32_t>(planes[3][i]) << 24;
    if (i >= lag) w += load_le32(le + 4 * (i - lag));
    store_le32(le + 4 * i, w);
  }
}

template <class T>
std::span<const std::byte> bytes_of(const std::vector<T>& v) {
  return std::as_bytes(std::span<const T>(v));
}

// --- encoding -----------------------------------------------------------------------------------------------------

struct StreamToWrite {
  std::string_view name;
  std::uint8_t domain;
  std::uint8_t type;
  std::uint32_t count;
  std::span<const std::byte> native;
  TileStreamFilter filter = TileStreamFilter::None;
  std::uint64_t compressed_bytes = 0;
  std::uint32_t crc = 0;
};

std::vector<StreamToWrite> streams_of(const Tile& tile) {
  std::vector<StreamToWrite> streams;
  streams.reserve(kCoreStreams + tile.attributes.size());
  const auto core = [&](std::size_t i, std::uint32_t count, std::span<const std::byte> bytes) {
    streams.push_back({kCoreSpecs[i].name, kDomainCore, kCoreSpecs[i].type, count, bytes});
  };
  core(0, tile.owned_count(), bytes_of(tile.owned_positions));
  core(1, tile.ghost_count(), bytes_of(tile.ghosts));
  core(2, tile.ghost_count(), bytes_of(tile.ghost_positions));
  core(3, tile.triangle_count(), bytes_of(tile.triangles));
  for (const AttributeStream& s : tile.attributes.streams()) {
    const auto bytes = std::visit([](const auto& v) { return bytes_of(v); }, s.data);
    streams.push_back({s.name, static_cast<std::uint8_t>(s.domain), static_cast<std::uint8_t>(s.type()),
                       static_cast<std::uint32_t>(s.size()), bytes});
  }
  return streams;
}

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
};

// A reusable buffer that is not zero-filled: every byte used is written first. Zero-filling (std::vector) the
// megabytes of scratch an encode needs cost as much as zstd itself.
class Scratch {
 public:
  std::byte* get(std::size_t n) {
    if (n > capacity_) {
      data_.reset(new std::byte[n]);
      capacity_ = n;
    }
    return data_.get();
  }
  // Frees the buffer when it grew beyond `keep_bytes` (one unusually large tile must not pin its memory).
  void trim(std::size_t keep_bytes) {
    if (capacity_ > keep_bytes) {
      data_.reset();
      capacity_ = 0;
    }
  }

 private:
  std::unique_ptr<std::byte[]> data_;
  std::size_t capacity_ = 0;
};

// The filters automatic choice tries, on the first kFilterSampleBytes of each stream. Whether neighbouring elements
// are close (DeltaShuffle wins) depends on the tile's vertex and triangle order, which only the data tells: on the
// benchmark tile in scan order DeltaShuffle gives 1.2 bytes a triangle and Shuffle 2.0, in scrambled order Shuffle
// gives 8.9 and DeltaShuffle 10.0 (docs/tile-format.md).
constexpr std::array<TileStreamFilter, 3> kFilterCandidates = {TileStreamFilter::None, TileStreamFilter::Shuffle,
                                                               TileStreamFilter::DeltaShuffle};
constexpr std::size_t kFilterSampleBytes = std::size_t{64} << 10;
// Scratch a thread keeps between encodes: enough for tiles of the target size (2^17-2^18 triangles).
constexpr std::size_t kKeepScratchBytes = std::size_t{32} << 20;

// Compresses streams, keeping its zstd context and buffers for the thread's next tile: fresh memory on every call
// spent more time in page faults than zstd spent compressing.
class StreamCompressor {
 public:
  bool ok() const { return cctx_ != nullptr; }

  // The stream's little-endian words: its own memory on a little-endian host.
  std::span<const std::byte> little_endian(std::span<const std::byte> native) {
    if constexpr (std::endian::native == std::endian::little) {
      return native;
    } else {
      std::byte* le = le_.get(native.size());
      native_to_le(native, le);
      return {le, native.size()};
    }
  }

  // Writes zstd(filter(le)) to `out` (at least ZSTD_compressBound(le.size()) bytes); returns its size.
  Result<std::size_t> compress(std::span<const std::byte> le, TileStreamFilter filter, std::uint32_t stride,
                               int level, std::byte* out) {
    std::span<const std::byte> source = le;
    if (filter != TileStreamFilter::None) {
      std::byte* filtered = filtered_.get(le.size());
      apply_filter(filter, stride, le, filtered);
      source = {filtered, le.size()};
    }
    const std::size_t n =
        ZSTD_compressCCtx(cctx_.get(), out, ZSTD_compressBound(source.size()), source.data(), source.size(), level);
    if (ZSTD_isError(n)) return Error{ErrorCode::Internal, std::string("zstd: ") + ZSTD_getErrorName(n)};
    return n;
  }

  // The candidate filter that compresses the start of the stream best (the first of equals).
  Result<TileStreamFilter> best_filter(std::span<const std::byte> le, std::uint32_t stride, int level) {
    const std::size_t element = std::size_t{stride} * 4;
    const std::span<const std::byte> sample = le.first(std::min(le.size(), kFilterSampleBytes / element * element));
    std::byte* out = trial_.get(ZSTD_compressBound(sample.size()));
    TileStreamFilter best = kFilterCandidates[0];
    std::size_t best_size = SIZE_MAX;
    for (const TileStreamFilter f : kFilterCandidates) {
      Result<std::size_t> n = compress(sample, f, stride, level, out);
      if (!n.ok()) return n.error();
      if (n.value() < best_size) {
        best = f;
        best_size = n.value();
      }
    }
    return best;
  }

  // Room for all of a tile's compressed streams.
  std::byte* blobs(std::size_t n) { return blobs_.get(n); }

  void trim() {
    le_.trim(kKeepScratchBytes);
    filtered_.trim(kKeepScratchBytes);
    blobs_.trim(kKeepScratchBytes);
  }

 private:
  std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx_{ZSTD_createCCtx()};
  Scratch le_, filtered_, trial_, blobs_;
};

std::size_t directory_bytes_of(const std::vector<StreamToWrite>& streams) {
  std::size_t bytes = 0;
  for (const StreamToWrite& s : streams) bytes += kEntryFixedBytes + s.name.size();
  return bytes;
}

void write_directory(const std::vector<StreamToWrite>& streams, std::byte* p) {
  for (const StreamToWrite& s : streams) {
    *p++ = static_cast<std::byte>(s.name.size());
    std::memcpy(p, s.name.data(), s.name.size());
    p += s.name.size();
    p[0] = static_cast<std::byte>(s.domain);
    p[1] = static_cast<std::byte>(s.type);
    p[2] = static_cast<std::byte>(s.filter);
    p[3] = std::byte{0};
    put_u32(p + 4, s.count);
    put_u64(p + 8, s.native.size());
    put_u64(p + 16, s.compressed_bytes);
    put_u32(p + 24, s.crc);
    p += 28;
  }
}

void write_header(const Tile& tile, std::uint32_t stream_count, std::uint32_t directory_bytes,
                  std::uint64_t payload_bytes, std::uint32_t directory_crc, std::byte* p) {
  std::memcpy(p, kMagic, 8);
  put_u32(p + 8, kTileFormatVersion);
  put_u32(p + 12, 0);  // flags: none defined in version 1
  put_u32(p + 16, tile.id);
  put_u32(p + 20, tile.owned_count());
  put_u32(p + 24, tile.ghost_count());
  put_u32(p + 28, tile.triangle_count());
  put_u32(p + 32, stream_count);
  put_u32(p + 36, directory_bytes);
  put_u64(p + 40, payload_bytes);
  put_vec3(p + 48, tile.bounds_min);
  put_vec3(p + 60, tile.bounds_max);
  put_u32(p + 72, directory_crc);
  put_u32(p + kHeaderCrcOffset, crc_of({p, kHeaderCrcOffset}));
}

}  // namespace

Result<std::vector<std::byte>> encode_tile(const Tile& tile, const TileCodecOptions& options) {
  GRAIN_TRY(validate(tile));
  if (options.zstd_level < ZSTD_minCLevel() || options.zstd_level > ZSTD_maxCLevel()) {
    return Error{ErrorCode::InvalidArgument, "tile " + std::to_string(tile.id) + ": zstd level " +
                                                 std::to_string(options.zstd_level) + " is out of range"};
  }
  if (tile.attributes.size() > kMaxAttributeStreams) {
    return Error{ErrorCode::InvalidArgument, "tile " + std::to_string(tile.id) + ": more than " +
                                                 std::to_string(kMaxAttributeStreams) + " attribute streams"};
  }
  std::vector<StreamToWrite> streams = streams_of(tile);
  const std::size_t directory_bytes = directory_bytes_of(streams);
  thread_local StreamCompressor compressor;
  if (!compressor.ok()) {
    return Error{ErrorCode::TooLarge, "tile " + std::to_string(tile.id) + ": cannot allocate a zstd context"};
  }
  std::size_t capacity = 0;
  for (const StreamToWrite& s : streams) capacity += s.native.empty() ? 0 : ZSTD_compressBound(s.native.size());
  std::byte* const blobs = compressor.blobs(capacity);
  std::size_t cursor = 0;
  for (StreamToWrite& s : streams) {
    if (s.native.empty()) continue;  // an empty stream has no blob (compressed size 0)
    const auto failed = [&](const Error& e) {
      return Error{e.code, "tile " + std::to_string(tile.id) + ": stream '" + std::string(s.name) + "': " + e.message};
    };
    const std::span<const std::byte> le = compressor.little_endian(s.native);
    s.filter = options.filter;
    if (options.automatic_filters) {
      Result<TileStreamFilter> best = compressor.best_filter(le, type_words(s.type), options.zstd_level);
      if (!best.ok()) return failed(best.error());
      s.filter = best.value();
    }
    Result<std::size_t> n = compressor.compress(le, s.filter, type_words(s.type), options.zstd_level, blobs + cursor);
    if (!n.ok()) return failed(n.error());
    s.compressed_bytes = n.value();
    s.crc = crc_of({blobs + cursor, n.value()});
    cursor += n.value();
  }
  std::vector<std::byte> out;
  out.reserve(kHeaderBytes + directory_bytes + cursor);
  out.resize(kHeaderBytes + directory_bytes);
  out.insert(out.end(), blobs, blobs + cursor);
  compressor.trim();
  write_directory(streams, out.data() + kHeaderBytes);
  const std::uint32_t directory_crc = crc_of({out.data() + kHeaderBytes, directory_bytes});
  write_header(tile, static_cast<std::uint32_t>(streams.size()), static_cast<std::uint32_t>(directory_bytes), cursor,
               directory_crc, out.data());
  return out;
}

// --- decoding -----------------------------------------------------------------------------------------------------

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
  const auto stream_error = [&](std::string_view why) { return fail.malformed("stream '" + e.name + "': " + std::string(why)); };
  if (e.raw_bytes == 0) return {};
  const std::span<const std::byte> blob = file.subspan(e.blob_offset, e.compressed_bytes);
  if (crc_of(blob) != e.crc) return stream_error("checksum mismatch (file corrupt)");
  const unsigned long long content = ZSTD_getFrameContentSize(blob.data(), blob.size());
  if (content != e.raw_bytes) return stream_error("zstd frame does not announce the stream's " + std::to_string(e.raw_bytes) + " bytes");
  const std::size_t frame = ZSTD_findFrameCompressedSize(blob.data(), blob.size());
  if (ZSTD_isError(frame) || frame != blob.size()) return stream_error("blob is not exactly one zstd frame");
  std::byte* target = e.filter == TileStreamFilter::None ? out.data() : scratch.get(out.size());
  const std::size_t n = ZSTD_decompressDCtx(dctx, target, out.size(), blob.data(), blob.size());
  if (ZSTD_isError(n)) return stream_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != out.size()) return stream_error("decompressed to " + std::to_string(n) + " bytes, expected " + std::to_string(out.size()));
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
