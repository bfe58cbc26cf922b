#include "grain/streaming/tile_codec.hpp"

#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <cstring>
#include <fstream>
#include <thread>

#include "support/test_paths.hpp"
#include "streaming/tile_store/tile_samples.hpp"

namespace grain::streaming {
namespace {

// --- an independent reading of docs/tile-format.md, used to build hostile files with valid checksums ----------------

std::uint32_t le32(const std::vector<std::byte>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t{std::to_integer<std::uint8_t>(b[at + i])} << (8 * i);
  return v;
}
std::uint64_t le64(const std::vector<std::byte>& b, std::size_t at) {
  return le32(b, at) | (std::uint64_t{le32(b, at + 4)} << 32);
}
void set32(std::vector<std::byte>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::byte>((v >> (8 * i)) & 0xffu);
}
void set64(std::vector<std::byte>& b, std::size_t at, std::uint64_t v) {
  set32(b, at, static_cast<std::uint32_t>(v));
  set32(b, at + 4, static_cast<std::uint32_t>(v >> 32));
}
std::uint32_t crc(const std::byte* p, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(p), static_cast<uInt>(n)));
}

struct DocEntry {
  std::size_t entry_offset;  // of its name-length byte
  std::string name;
  std::size_t fields;  // offset of the domain byte
  std::uint64_t blob_offset, compressed;
};

std::vector<DocEntry> doc_directory(const std::vector<std::byte>& b) {
  std::vector<DocEntry> entries;
  std::size_t at = 80;
  std::uint64_t blob = 80 + le32(b, 36);
  for (std::uint32_t i = 0; i < le32(b, 32); ++i) {
    const std::size_t name_bytes = std::to_integer<std::size_t>(b[at]);
    DocEntry e{at, std::string(reinterpret_cast<const char*>(&b[at + 1]), name_bytes), at + 1 + name_bytes, blob, 0};
    e.compressed = le64(b, e.fields + 16);
    blob += e.compressed;
    at = e.fields + 28;
    entries.push_back(e);
  }
  return entries;
}

// Recomputes the directory and header checksums after an edit of either.
void reseal(std::vector<std::byte>& b) {
  set32(b, 72, crc(b.data() + 80, le32(b, 36)));
  set32(b, 76, crc(b.data(), 76));
}

// Replaces the blob of stream `index` by zstd(raw) with element count `count`, keeping every checksum valid.
std::vector<std::byte> with_stream(const std::vector<std::byte>& b, std::size_t index, std::uint32_t count,
                                   const std::vector<std::byte>& raw) {
  const std::vector<DocEntry> dir = doc_directory(b);
  const DocEntry& e = dir.at(index);
  std::vector<std::byte> blob(ZSTD_compressBound(raw.size()));
  blob.resize(ZSTD_compress(blob.data(), blob.size(), raw.data(), raw.size(), 1));
  if (raw.empty()) blob.clear();
  std::vector<std::byte> out(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(e.blob_offset));
  out.insert(out.end(), blob.begin(), blob.end());
  out.insert(out.end(), b.begin() + static_cast<std::ptrdiff_t>(e.blob_offset + e.compressed), b.end());
  out[e.fields + 2] = std::byte{0};  // filter None
  set32(out, e.fields + 4, count);
  set64(out, e.fields + 8, raw.size());
  set64(out, e.fields + 16, blob.size());
  set32(out, e.fields + 24, blob.empty() ? 0 : crc(blob.data(), blob.size()));
  set64(out, 40, le64(b, 40) - e.compressed + blob.size());
  reseal(out);
  return out;
}

std::vector<std::byte> words(std::initializer_list<std::uint32_t> values) {
  std::vector<std::byte> out;
  for (const std::uint32_t v : values) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xffu));
  }
  return out;
}

std::vector<std::byte> encode(const Tile& tile, const TileCodecOptions& options = {}) {
  Result<std::vector<std::byte>> bytes = encode_tile(tile, options);
  EXPECT_TRUE(bytes.ok()) << bytes.error().message;
  return bytes.ok() ? bytes.value() : std::vector<std::byte>{};
}

Error decode_error(const std::vector<std::byte>& bytes, std::string_view name = "t.tile") {
  Result<Tile> tile = decode_tile(bytes, name);
  EXPECT_FALSE(tile.ok());
  return tile.ok() ? Error{} : tile.error();
}

bool contains(const std::string& text, std::string_view part) { return text.find(part) != std::string::npos; }

// --- round trips ---------------------------------------------------------------------------------------------------

TEST(TileCodec, RoundTripsARandomTileBitExactly) {
  const Tile tile = test::random_tile(41, 3000, 400, 6000, 5);
  const std::vector<std::byte> bytes = encode(tile);
  Result<Tile> back = decode_tile(bytes, "mem");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value() == tile);
  EXPECT_EQ(back.value().attributes.size(), 5u);
}

TEST(TileCodec, RoundTripsAnEmptyTile) {
  Tile tile;
  tile.id = 9;
  Result<Tile> back = decode_tile(encode(tile), "mem");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value() == tile);
}

TEST(TileCodec, RoundTripsWithEveryFilter) {
  const Tile tile = test::random_tile(2, 500, 50, 900, 11);
  for (const TileStreamFilter filter :
       {TileStreamFilter::None, TileStreamFilter::Shuffle, TileStreamFilter::DeltaShuffle}) {
    TileCodecOptions options;
    options.automatic_filters = false;
    options.filter = filter;
    Result<Tile> back = decode_tile(encode(tile, options), "mem");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_TRUE(back.value() == tile) << static_cast<int>(filter);
  }
}

TEST(TileCodec, EncodingIsDeterministic) {
  const Tile tile = test::random_tile(41, 2000, 100, 4000, 8);
  const std::vector<std::byte> first = encode(tile);
  EXPECT_EQ(encode(tile), first);
  Result<Tile> back = decode_tile(first, "mem");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(encode(back.value()), first);  // decode then encode gives the same bytes
}

TEST(TileCodec, EncodingDoesNotDependOnWhatTheThreadEncodedBefore) {
  const Tile tile = test::random_tile(3, 1500, 60, 2500, 21);
  std::vector<std::byte> fresh;
  std::thread([&] { fresh = encode(tile); }).join();  // a new thread: a new zstd context
  (void)encode(test::random_tile(4, 20000, 10, 40000, 22));  // this thread's context has seen a larger tile
  EXPECT_EQ(encode(tile), fresh);
}

// --- an earlier encoding as `previous` ------------------------------------------------------------------------------

// The tile a stage makes from `tile`: one stream changed, one added, the rest as they were.
Tile restaged(Tile tile) {
  std::vector<float> curvature(tile.owned_count(), 0.25f);
  tile.set_vertex_attribute("curvature", std::move(curvature));
  std::vector<std::int32_t> added(tile.triangle_count(), 7);
  tile.set_triangle_attribute("added", std::move(added));
  return tile;
}

TEST(TileCodec, AnEarlierEncodingGivesTheBytesOfAFreshOne) {
  const Tile tile = test::random_tile(5, 3000, 300, 6000, 31);
  const std::vector<std::byte> before = encode(tile);
  const Tile after = restaged(tile);
  Result<std::vector<std::byte>> reused = encode_tile(after, {}, before);
  ASSERT_TRUE(reused.ok()) << reused.error().message;
  EXPECT_EQ(reused.value(), encode(after));
  // Bytes that are not a tile, or a tile with a corrupt blob, are no help and no harm.
  const std::vector<std::byte> junk(500, std::byte{0x47});
  EXPECT_EQ(encode_tile(after, {}, junk).value(), encode(after));
  std::vector<std::byte> corrupt = before;
  corrupt[corrupt.size() - 10] ^= std::byte{0x5a};  // inside the last blob
  EXPECT_EQ(encode_tile(after, {}, corrupt).value(), encode(after));
}

TEST(TileCodec, UnchangedStreamsKeepTheirEarlierBlobsAndChangedOnesAreCompressedAgain) {
  const Tile tile = test::random_tile(6, 3000, 300, 6000, 32);
  TileCodecOptions slow;
  slow.zstd_level = 19;  // another level than the default, so a copied blob shows
  const std::vector<std::byte> before = encode(tile, slow);
  const Tile after = restaged(tile);
  Result<std::vector<std::byte>> reused = encode_tile(after, {}, before);
  ASSERT_TRUE(reused.ok()) << reused.error().message;
  EXPECT_NE(reused.value(), encode(after));
  Result<Tile> back = decode_tile(reused.value(), "mem");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value() == after);
  // The positions' blob is the level-19 one: find it in both files.
  const auto blob_of = [](const std::vector<std::byte>& file, std::size_t stream) {
    const std::size_t directory = le32(file, 36);
    std::size_t at = 80, offset = 80 + directory;
    for (std::size_t i = 0;; ++i) {
      const std::size_t name = std::to_integer<std::size_t>(file[at]);
      const std::uint64_t size = le64(file, at + 17 + name);  // compressed bytes
      if (i == stream) return std::vector<std::byte>(file.begin() + static_cast<std::ptrdiff_t>(offset),
                                                     file.begin() + static_cast<std::ptrdiff_t>(offset + size));
      offset += size;
      at += 29 + name;
    }
  };
  EXPECT_EQ(blob_of(reused.value(), 0), blob_of(before, 0));
}

// With the tile `previous` decodes to, unchanged streams are recognised by comparing values: the same bytes as the
// check by decompression, and a changed stream is still compressed again.
TEST(TileCodec, ADecodedEarlierTileKeepsTheSameBlobsAsTheCheckByDecompression) {
  const Tile tile = test::random_tile(7, 3000, 300, 6000, 33);
  TileCodecOptions slow;
  slow.zstd_level = 19;  // so that a kept blob differs from a fresh one
  const std::vector<std::byte> before = encode(tile, slow);
  const Result<Tile> decoded = decode_tile(before, "mem");
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  const Tile after = restaged(tile);
  const Result<std::vector<std::byte>> checked = encode_tile(after, {}, before);
  const Result<std::vector<std::byte>> compared = encode_tile(after, {}, before, &decoded.value());
  ASSERT_TRUE(checked.ok() && compared.ok());
  EXPECT_EQ(compared.value(), checked.value());
  EXPECT_NE(compared.value(), encode(after));  // blobs were kept
  Result<Tile> back = decode_tile(compared.value(), "mem");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value() == after);
}

TEST(TileCodec, HeaderFollowsTheDocumentedLayout) {
  const Tile tile = test::tiny_tile();
  const std::vector<std::byte> b = encode(tile);
  ASSERT_GE(b.size(), 80u);
  EXPECT_EQ(std::memcmp(b.data(), "GRAINTIL", 8), 0);
  EXPECT_EQ(le32(b, 8), 1u);   // version
  EXPECT_EQ(le32(b, 12), 0u);  // flags
  EXPECT_EQ(le32(b, 16), 12u);
  EXPECT_EQ(le32(b, 20), 5u);
  EXPECT_EQ(le32(b, 24), 2u);
  EXPECT_EQ(le32(b, 28), 4u);
  EXPECT_EQ(le32(b, 32), 9u);  // 4 core + 5 attribute streams
  EXPECT_EQ(80 + le32(b, 36) + le64(b, 40), b.size());
  EXPECT_EQ(le32(b, 72), crc(b.data() + 80, le32(b, 36)));
  EXPECT_EQ(le32(b, 76), crc(b.data(), 76));
  const std::vector<DocEntry> dir = doc_directory(b);
  const std::vector<std::string> names = {"positions", "ghosts", "ghost_positions", "triangles", "curvature",
                                          "flags", "height_override", "normal", "region"};
  ASSERT_EQ(dir.size(), names.size());
  for (std::size_t i = 0; i < dir.size(); ++i) {
    EXPECT_EQ(dir[i].name, names[i]);
    EXPECT_EQ(le32(b, dir[i].fields + 24), crc(b.data() + dir[i].blob_offset, dir[i].compressed));
  }
  EXPECT_EQ(std::to_integer<int>(b[dir[3].fields + 1]), 6);  // triangles: uint32x3
  EXPECT_EQ(le32(b, dir[3].fields + 4), 4u);
  EXPECT_EQ(le64(b, dir[3].fields + 8), 48u);
}

// The documented inverse of filter `filter` (docs/tile-format.md, "Blobs and filters"), written apart from the codec.
std::vector<std::uint32_t> unfilter_as_documented(const std::vector<std::byte>& blob, int filter, std::size_t stride) {
  const std::size_t words = blob.size() / 4;
  std::vector<std::uint32_t> w(words);
  for (std::size_t i = 0; i < words; ++i) {
    for (std::size_t p = 0; p < 4; ++p) {
      const std::size_t at = filter == 0 ? 4 * i + p : p * words + i;
      w[i] |= std::uint32_t{std::to_integer<std::uint8_t>(blob[at])} << (8 * p);
    }
    if (filter == 2 && i >= stride) w[i] += w[i - stride];
  }
  return w;
}

template <class T>
std::vector<std::uint32_t> words_of(std::span<const T> values) {
  std::vector<std::uint32_t> w(values.size() * sizeof(T) / 4);
  if (!w.empty()) std::memcpy(w.data(), values.data(), w.size() * 4);
  return w;
}

TEST(TileCodec, BlobsHoldTheDocumentedFilterOfTheStreamWords) {
  const Tile tile = test::random_tile(12, 400, 30, 700, 9);
  for (const int filter : {0, 1, 2}) {
    TileCodecOptions options;
    options.automatic_filters = false;
    options.filter = static_cast<TileStreamFilter>(filter);
    const std::vector<std::byte> b = encode(tile, options);
    const std::vector<DocEntry> dir = doc_directory(b);
    const std::vector<std::vector<std::uint32_t>> expected = {
        words_of(std::span(tile.owned_positions)), words_of(std::span(tile.ghosts)),
        words_of(std::span(tile.ghost_positions)), words_of(std::span(tile.triangles)),
        words_of(*tile.vertex_attribute<float>("curvature"))};
    const std::size_t strides[] = {3, 2, 3, 3, 1};
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(std::to_integer<int>(b[dir[i].fields + 2]), filter);
      std::vector<std::byte> raw(le64(b, dir[i].fields + 8));
      const std::size_t n =
          ZSTD_decompress(raw.data(), raw.size(), b.data() + dir[i].blob_offset, dir[i].compressed);
      ASSERT_EQ(n, raw.size()) << dir[i].name;
      EXPECT_EQ(unfilter_as_documented(raw, filter, strides[i]), expected[i]) << dir[i].name << " filter " << filter;
    }
  }
}

// --- hostile bytes -------------------------------------------------------------------------------------------------

TEST(TileCodec, RejectsEveryTruncation) {
  const std::vector<std::byte> bytes = encode(test::tiny_tile());
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    const std::vector<std::byte> prefix(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
    Result<Tile> tile = decode_tile(prefix, "t.tile");
    ASSERT_FALSE(tile.ok()) << n;
    EXPECT_EQ(tile.error().code, ErrorCode::Malformed) << n << ": " << tile.error().message;
  }
}

TEST(TileCodec, DetectsAFlippedByteAtEveryPosition) {
  const Tile tile = test::tiny_tile();
  const std::vector<std::byte> bytes = encode(tile);
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    for (const int mask : {0x01, 0x80, 0xff}) {
      std::vector<std::byte> bad = bytes;
      bad[at] ^= static_cast<std::byte>(mask);
      Result<Tile> back = decode_tile(bad, "t.tile");
      ASSERT_FALSE(back.ok()) << "byte " << at << " mask " << mask;
      const ErrorCode expected = (at >= 8 && at < 12) ? ErrorCode::Unsupported : ErrorCode::Malformed;
      EXPECT_EQ(back.error().code, expected) << at << ": " << back.error().message;
    }
  }
}

TEST(TileCodec, RejectsTrailingBytes) {
  std::vector<std::byte> bytes = encode(test::tiny_tile());
  bytes.push_back(std::byte{0});
  EXPECT_TRUE(contains(decode_error(bytes).message, "1 bytes after the last stream"));
}

TEST(TileCodec, RejectsAnotherFormatVersionAsUnsupported) {
  std::vector<std::byte> bytes = encode(test::tiny_tile());
  set32(bytes, 8, 7);
  const Error error = decode_error(bytes, "work/tiles/000012.tile");
  EXPECT_EQ(error.code, ErrorCode::Unsupported);
  EXPECT_EQ(error.message, "work/tiles/000012.tile: tile format version 7, this grain reads version 1");
}

TEST(TileCodec, RejectsAFileThatIsNotATile) {
  const std::string text = "solid cube\n facet normal 0 0 1\n";
  std::vector<std::byte> bytes(text.size());
  std::memcpy(bytes.data(), text.data(), text.size());
  const Error error = decode_error(bytes, "cube.stl");
  EXPECT_EQ(error.code, ErrorCode::Malformed);
  EXPECT_EQ(error.message, "cube.stl: byte 0: not a grain tile file (it does not start with GRAINTIL)");
}

TEST(TileCodec, ChecksumErrorsNameTheFileTheTileAndTheStream) {
  const std::vector<std::byte> bytes = encode(test::tiny_tile());
  const std::vector<DocEntry> dir = doc_directory(bytes);
  std::vector<std::byte> bad = bytes;
  bad[dir[3].blob_offset + 2] ^= std::byte{0x10};
  EXPECT_EQ(decode_error(bad, "work/tiles/000012.tile").message,
            "work/tiles/000012.tile: tile 12: stream 'triangles': checksum mismatch (file corrupt)");
  bad = bytes;
  bad[20] ^= std::byte{0x01};
  EXPECT_EQ(decode_error(bad).message, "t.tile: header: checksum mismatch (file corrupt)");
  bad = bytes;
  bad[85] ^= std::byte{0x01};
  EXPECT_EQ(decode_error(bad).message, "t.tile: tile 12: stream directory: checksum mismatch (file corrupt)");
}

TEST(TileCodec, RejectsOutOfRangeTriangleRefsBehindValidChecksums) {
  const std::vector<std::byte> bad = with_stream(encode(test::tiny_tile()), 3, 1, words({0, 1, 99}));
  // The header still says 4 triangles; a count that disagrees is caught first.
  EXPECT_TRUE(contains(decode_error(bad).message, "1 elements, the header implies 4"));
  std::vector<std::byte> bad4 = with_stream(encode(test::tiny_tile()), 3, 4,
                                            words({0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 99}));
  const Error error = decode_error(bad4);
  EXPECT_EQ(error.code, ErrorCode::Malformed);
  EXPECT_EQ(error.message,
            "t.tile: tile 12: triangle 3 corner 2 refers to vertex 99, the tile has 7 (5 owned + 2 ghosts)");
}

TEST(TileCodec, RejectsUnsortedSparseIndicesBehindValidChecksums) {
  const std::vector<std::byte> bytes = encode(test::tiny_tile());
  const std::vector<std::byte> bad = with_stream(bytes, 6, 2, words({3, 0, 1, 0}));  // height_override: 3, then 1
  EXPECT_TRUE(contains(decode_error(bad).message, "stream 'height_override': element 1: indices are not strictly"));
}

TEST(TileCodec, RejectsHugeCountsBeforeAllocating) {
  std::vector<std::byte> bytes = encode(test::tiny_tile());
  set32(bytes, 28, kMaxTileElements + 1);  // triangles
  reseal(bytes);
  EXPECT_TRUE(contains(decode_error(bytes).message, "exceed the tile limit"));

  // Counts within the limit that a few compressed bytes cannot hold are refused before anything is allocated.
  bytes = encode(test::tiny_tile());
  const std::vector<DocEntry> dir = doc_directory(bytes);
  set32(bytes, 28, kMaxTileElements);
  set32(bytes, dir[3].fields + 4, kMaxTileElements);
  set64(bytes, dir[3].fields + 8, std::uint64_t{kMaxTileElements} * 12);
  set32(bytes, dir[8].fields + 4, kMaxTileElements);  // region follows the triangle count
  set64(bytes, dir[8].fields + 8, std::uint64_t{kMaxTileElements} * 4);
  set32(bytes, dir[5].fields + 4, kMaxTileElements);  // flags too
  set64(bytes, dir[5].fields + 8, std::uint64_t{kMaxTileElements} * 4);
  reseal(bytes);
  const Error error = decode_error(bytes);
  EXPECT_EQ(error.code, ErrorCode::Malformed);
  EXPECT_TRUE(contains(error.message, "('triangles'): " + std::to_string(le64(bytes, dir[3].fields + 16)) +
                                          " compressed bytes cannot hold 805306368"))
      << error.message;
}

TEST(TileCodec, RejectsAFrameThatDecompressesToAnotherSize) {
  const std::vector<std::byte> bytes = encode(test::tiny_tile());
  // Stream 'curvature' as 5 plain words (valid), then its blob swapped for a valid frame of 8 bytes, not 20.
  std::vector<std::byte> bad = with_stream(bytes, 4, 5, words({1, 2, 3, 4, 5}));
  ASSERT_TRUE(decode_tile(bad, "t").ok());
  const std::vector<DocEntry> dir = doc_directory(bad);
  std::vector<std::byte> frame(64);
  const std::vector<std::byte> eight = words({1, 2});
  frame.resize(ZSTD_compress(frame.data(), frame.size(), eight.data(), eight.size(), 1));
  std::vector<std::byte> out(bad.begin(), bad.begin() + static_cast<std::ptrdiff_t>(dir[4].blob_offset));
  out.insert(out.end(), frame.begin(), frame.end());
  out.insert(out.end(), bad.begin() + static_cast<std::ptrdiff_t>(dir[4].blob_offset + dir[4].compressed), bad.end());
  set64(out, dir[4].fields + 16, frame.size());
  set32(out, dir[4].fields + 24, crc(frame.data(), frame.size()));
  set64(out, 40, le64(bad, 40) - dir[4].compressed + frame.size());
  reseal(out);
  EXPECT_TRUE(contains(decode_error(out).message, "stream 'curvature': zstd frame does not announce"));
}

// --- encoder contract and files ------------------------------------------------------------------------------------

TEST(TileCodec, RefusesToEncodeAnInvalidTile) {
  Tile tile = test::tiny_tile();
  tile.triangles[0][0] = 100;
  Result<std::vector<std::byte>> bytes = encode_tile(tile);
  ASSERT_FALSE(bytes.ok());
  EXPECT_EQ(bytes.error().code, ErrorCode::InvalidArgument);
  EXPECT_TRUE(contains(bytes.error().message, "tile 12: triangle 0 corner 0"));
  TileCodecOptions options;
  options.zstd_level = 1000;
  EXPECT_EQ(encode_tile(test::tiny_tile(), options).error().code, ErrorCode::InvalidArgument);
}

TEST(TileFile, WritesAndReadsBackTheSameTile) {
  grain::test::ScratchDir dir;
  const Tile tile = test::random_tile(5, 700, 30, 1300, 3);
  ASSERT_TRUE(write_tile_file(dir / "000005.tile", tile).ok());
  Result<Tile> back = read_tile_file(dir / "000005.tile");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value() == tile);
}

TEST(TileFile, ErrorsNameThePath) {
  grain::test::ScratchDir dir;
  Result<Tile> missing = read_tile_file(dir / "missing.tile");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::Io);
  EXPECT_TRUE(contains(missing.error().message, (dir / "missing.tile").string()));

  ASSERT_TRUE(write_tile_file(dir / "t.tile", test::tiny_tile()).ok());
  {
    std::fstream f(dir / "t.tile", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-1, std::ios::end);
    f.put('\x5a');
  }
  Result<Tile> corrupt = read_tile_file(dir / "t.tile");
  ASSERT_FALSE(corrupt.ok());
  EXPECT_EQ(corrupt.error().code, ErrorCode::Malformed);
  EXPECT_TRUE(contains(corrupt.error().message, (dir / "t.tile").string() + ": tile 12: stream '"));
}

TEST(TileFile, AnInvalidTileLeavesNoFile) {
  grain::test::ScratchDir dir;
  Tile tile = test::tiny_tile();
  tile.ghosts[0].owner = tile.id;
  const Status s = write_tile_file(dir / "t.tile", tile);
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.error().message, "t.tile: tile 12: ghost 0 is owned by the tile itself"));
  EXPECT_FALSE(std::filesystem::exists(dir / "t.tile"));
}

}  // namespace
}  // namespace grain::streaming
