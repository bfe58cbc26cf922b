// The tile encoder: each stream filtered (the filter chosen by trial) and compressed with zstd, then the directory and
// the header with their checksums (docs/tile-format.md).
#include <algorithm>
#include <string>

#include "grain/streaming/tile_codec.hpp"
#include "tile_format.hpp"

namespace grain::streaming {

using namespace tile_format;  // NOLINT: this file implements that layout

namespace {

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

// The filters automatic choice tries, on the first kFilterSampleBytes of each stream. Whether neighbouring elements
// are close (DeltaShuffle wins) depends on the tile's vertex and triangle order, which only the data tells: on the
// benchmark tile in scan order DeltaShuffle gives 1.2 bytes a triangle and Shuffle 2.0, in scrambled order Shuffle
// gives 8.9 and DeltaShuffle 10.0 (docs/tile-format.md).
constexpr std::array<TileStreamFilter, 3> kFilterCandidates = {TileStreamFilter::None, TileStreamFilter::Shuffle,
                                                               TileStreamFilter::DeltaShuffle};
constexpr std::size_t kFilterSampleBytes = std::size_t{64} << 10;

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

  // Whether `stored`'s blob holds exactly the stream `le` (its words through the blob's filter).
  bool holds(const StoredBlob& stored, std::span<const std::byte> le, std::uint32_t stride) {
    if (!dctx_) return false;
    std::span<const std::byte> filtered = le;
    if (stored.filter != TileStreamFilter::None) {
      std::byte* out = filtered_.get(le.size());
      apply_filter(stored.filter, stride, le, out);
      filtered = {out, le.size()};
    }
    return blob_holds(stored, filtered, dctx_.get(), held_);
  }

  // Room for all of a tile's compressed streams.
  std::byte* blobs(std::size_t n) { return blobs_.get(n); }

  void trim() {
    le_.trim(kKeepScratchBytes);
    filtered_.trim(kKeepScratchBytes);
    blobs_.trim(kKeepScratchBytes);
    held_.trim(kKeepScratchBytes);
  }

 private:
  std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx_{ZSTD_createCCtx()};
  std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx_{ZSTD_createDCtx()};
  Scratch le_, filtered_, trial_, blobs_, held_;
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

// The earlier blob of stream `s` when it holds the same values: same name, domain, type and count, and a filter the
// options allow (any, with automatic filters).
const StoredBlob* same_stored(std::span<const StoredBlob> stored, const StreamToWrite& s, const TileCodecOptions& o) {
  for (const StoredBlob& b : stored) {
    if (b.name != s.name) continue;
    const bool fits = b.domain == s.domain && b.type == s.type && b.count == s.count &&
                      b.raw_bytes == s.native.size() && (o.automatic_filters || b.filter == o.filter);
    return fits ? &b : nullptr;
  }
  return nullptr;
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

// Whether stream `s` holds the same bytes as the stream of that name in `decoded`.
bool same_as_decoded(const std::vector<StreamToWrite>& decoded, const StreamToWrite& s) {
  for (const StreamToWrite& d : decoded) {
    if (d.name != s.name) continue;
    return d.domain == s.domain && d.type == s.type && d.count == s.count && d.native.size() == s.native.size() &&
           std::memcmp(d.native.data(), s.native.data(), s.native.size()) == 0;
  }
  return false;
}

}  // namespace

Result<std::vector<std::byte>> encode_tile(const Tile& tile, const TileCodecOptions& options,
                                           std::span<const std::byte> previous, const Tile* previous_decoded) {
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
  const std::vector<StoredBlob> stored = previous.empty() ? std::vector<StoredBlob>() : stored_blobs(previous);
  const std::vector<StreamToWrite> decoded =
      previous_decoded != nullptr && !stored.empty() ? streams_of(*previous_decoded) : std::vector<StreamToWrite>();
  std::size_t cursor = 0;
  for (StreamToWrite& s : streams) {
    if (s.native.empty()) continue;  // an empty stream has no blob (compressed size 0)
    const auto failed = [&](const Error& e) {
      return Error{e.code, "tile " + std::to_string(tile.id) + ": stream '" + std::string(s.name) + "': " + e.message};
    };
    const std::span<const std::byte> le = compressor.little_endian(s.native);
    const StoredBlob* kept = same_stored(stored, s, options);
    if (kept && (decoded.empty() ? compressor.holds(*kept, le, type_words(s.type)) : same_as_decoded(decoded, s))) {
      std::memcpy(blobs + cursor, kept->blob.data(), kept->blob.size());  // unchanged: the very blob
      s.filter = kept->filter;
      s.compressed_bytes = kept->blob.size();
      s.crc = kept->crc;
      cursor += kept->blob.size();
      continue;
    }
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

}  // namespace grain::streaming
