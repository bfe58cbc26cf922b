// The on-disk encoding of a Tile (format version 1, docs/tile-format.md): a checksummed header, a stream directory,
// then every stream compressed separately with zstd.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string_view>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// The format version this grain writes and the only one it reads.
inline constexpr std::uint32_t kTileFormatVersion = 1;
/// Most attribute streams a tile file may hold (besides its four core streams).
inline constexpr std::uint32_t kMaxAttributeStreams = 64;

/// Reversible transform of a stream's 4-byte words applied before zstd (docs/tile-format.md, "Filters").
enum class TileStreamFilter : std::uint8_t {
  None = 0,          ///< the little-endian bytes as they are
  Shuffle = 1,       ///< byte planes: all first bytes of the words, then all second bytes, ...
  DeltaShuffle = 2,  ///< each word minus the same component of the previous element (mod 2^32), then Shuffle
};

struct TileCodecOptions {
  /// zstd compression level, 1 (fastest, the default: work folders are short-lived) .. 19 (ZSTD_maxCLevel()).
  int zstd_level = 1;
  /// Pick for each stream the filter that compresses its first 64 KiB best (a trial compression of each; about 20 %
  /// of the encoding time). When false, `filter` is used for every stream. Either way the result is deterministic.
  bool automatic_filters = true;
  TileStreamFilter filter = TileStreamFilter::None;
};

/// Encodes a valid tile. The bytes depend only on the tile, the options and the zstd library version (one-shot,
/// single-threaded compression), so encoding the same tile twice gives the same bytes.
/// Errors: InvalidArgument when validate(tile) fails, a level is out of range or there are more than
/// kMaxAttributeStreams attribute streams (the tile is never written half
/// valid); Internal when zstd fails. Memory: the output, plus what each calling thread keeps for its next call (fresh
/// memory per tile cost more in page faults than zstd took to compress): a zstd context of about 1.3 MB and scratch
/// of about the largest stream plus the compressed tile, freed after a call when larger than 32 MiB. Thread-safe.
///
/// `previous`, when given, is an earlier encoding of the tile (its file, say) made with the same options: a stream
/// whose blob there decompresses to exactly its values (same name, domain, type and count; checked, CRC and all)
/// keeps that blob instead of being compressed again, which is what a stage that adds a stream to a tile costs
/// otherwise for every stream it did not touch. With the same zstd version the bytes are those of a fresh encoding;
/// bytes that are not a valid tile file are ignored. `previous_decoded`, when given, is what `previous` decodes to (the
/// store's cached copy of the file): a stream whose values equal its stream there keeps its blob on that comparison
/// alone, without the blob being decompressed to check it.
Result<std::vector<std::byte>> encode_tile(const Tile& tile, const TileCodecOptions& options = {},
                                           std::span<const std::byte> previous = {},
                                           const Tile* previous_decoded = nullptr);

/// Decodes a tile encoded by encode_tile. Safe on hostile bytes: every count and size is checked in 64-bit arithmetic
/// against the header, the bytes present and kMaxTileElements before anything is allocated, every stream's checksum
/// and decompressed size are checked, and the decoded tile must pass validate().
/// Errors (message "SOURCE_NAME: tile ID: what", the id once the header checksum held): Malformed for a wrong magic,
/// a truncated or over-long input, a checksum mismatch (naming the header, the directory or the stream), a size or
/// count that does not add up, an invalid tile; Unsupported for another format version or unknown flags.
/// Memory: the decoded tile, plus per calling thread a zstd context of about 0.1 MB and scratch of one stream's
/// decompressed bytes, kept for the next call (freed when larger than 32 MiB). Thread-safe.
Result<Tile> decode_tile(std::span<const std::byte> bytes, std::string_view source_name);

/// Encodes `tile` and writes it to `path` through io::AtomicFile (nothing appears at `path` unless all of it was
/// written). With `reuse_existing`, the file already at `path` (if any) is `previous` for encode_tile, and
/// `previous_decoded` (if given) what that file decodes to.
/// Errors: those of encode_tile, Io naming the path.
Status write_tile_file(const std::filesystem::path& path, const Tile& tile, const TileCodecOptions& options = {},
                       bool reuse_existing = false, const Tile* previous_decoded = nullptr);

/// Reads the whole tile file at `path` and decodes it; messages name the path. Errors: Io (missing, unreadable, not a
/// regular file, shrank while read), those of decode_tile. Memory: the file's bytes plus what decode_tile needs.
Result<Tile> read_tile_file(const std::filesystem::path& path);

}  // namespace grain::streaming
