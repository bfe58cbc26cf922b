// Private to grain::streaming: the byte layout of tile format version 1 (docs/tile-format.md) shared by the encoder
// and the decoder: offsets and codes, little-endian scalars, CRC32, the word filters and reusable scratch buffers.
#pragma once

#include <zlib.h>
#include <zstd.h>

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "grain/streaming/tile_codec.hpp"

namespace grain::streaming::tile_format {

// --- layout (docs/tile-format.md) ---------------------------------------------------------------------------------

inline constexpr char kMagic[8] = {'G', 'R', 'A', 'I', 'N', 'T', 'I', 'L'};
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

inline std::uint32_t type_words(std::uint8_t type) {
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

inline void put_u32(std::byte* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
inline void put_u64(std::byte* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
inline std::uint32_t get_u32(const std::byte* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{std::to_integer<std::uint8_t>(p[i])} << (8 * i);
  return v;
}
inline std::uint64_t get_u64(const std::byte* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{std::to_integer<std::uint8_t>(p[i])} << (8 * i);
  return v;
}
inline void put_vec3(std::byte* p, Vec3f v) {
  put_u32(p, std::bit_cast<std::uint32_t>(v.x));
  put_u32(p + 4, std::bit_cast<std::uint32_t>(v.y));
  put_u32(p + 8, std::bit_cast<std::uint32_t>(v.z));
}
inline Vec3f get_vec3(const std::byte* p) {
  return {std::bit_cast<float>(get_u32(p)), std::bit_cast<float>(get_u32(p + 4)), std::bit_cast<float>(get_u32(p + 8))};
}

inline std::uint32_t crc_of(std::span<const std::byte> bytes) {
  return static_cast<std::uint32_t>(
      crc32_z(crc32_z(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
}

// --- word arrays and filters --------------------------------------------------------------------------------------
// Every element is made of 4-byte words, so one conversion serves all types. On a little-endian host the in-memory
// words already are the file's bytes.

inline void native_to_le(std::span<const std::byte> native, std::byte* out) {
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

inline void le_to_native_in_place(std::span<std::byte> bytes) {
  if constexpr (std::endian::native != std::endian::little) {
    for (std::size_t i = 0; i + 4 <= bytes.size(); i += 4) {
      const std::uint32_t w = get_u32(bytes.data() + i);
      std::memcpy(bytes.data() + i, &w, 4);
    }
  }
}

// Word access for the filters' hot loops: one load or store on a little-endian host.
inline std::uint32_t load_le32(const std::byte* p) {
  if constexpr (std::endian::native == std::endian::little) {
    std::uint32_t v;
    std::memcpy(&v, p, 4);
    return v;
  } else {
    return get_u32(p);
  }
}
inline void store_le32(std::byte* p, std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(p, &v, 4);
  } else {
    put_u32(p, v);
  }
}

// Forward filter: `le` (little-endian words, elements of `stride` words) to `out` (same size).
inline void apply_filter(TileStreamFilter filter, std::uint32_t stride, std::span<const std::byte> le, std::byte* out) {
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
inline void undo_filter(TileStreamFilter filter, std::uint32_t stride, std::span<const std::byte> filtered,
                        std::byte* le) {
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
inline std::span<const std::byte> bytes_of(const std::vector<T>& v) {
  return std::as_bytes(std::span<const T>(v));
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

// Scratch a thread keeps between encodes: enough for tiles of the target size (2^17-2^18 triangles).
constexpr std::size_t kKeepScratchBytes = std::size_t{32} << 20;

// --- blobs of an earlier encoding (encode_tile's `previous`) -------------------------------------------------------

// A stream of an existing tile file, its blob not yet read.
struct StoredBlob {
  std::string_view name;  // into the file's bytes
  std::uint8_t domain = 0, type = 0;
  TileStreamFilter filter = TileStreamFilter::None;
  std::uint32_t count = 0;
  std::uint64_t raw_bytes = 0;
  std::span<const std::byte> blob;
  std::uint32_t crc = 0;
};

// The streams of tile file `bytes`, with its header and directory checked as decode_tile checks them; empty when they
// do not hold.
std::vector<StoredBlob> stored_blobs(std::span<const std::byte> bytes);

// Whether `stored`'s blob is intact (its CRC) and decompresses to exactly `filtered`; `scratch` holds the result.
bool blob_holds(const StoredBlob& stored, std::span<const std::byte> filtered, ZSTD_DCtx* dctx, Scratch& scratch);

}  // namespace grain::streaming::tile_format
