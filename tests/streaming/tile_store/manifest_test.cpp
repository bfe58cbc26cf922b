// The work folder manifest: round trip, strict reading with messages naming the file, and the content hash.
#include "grain/streaming/manifest.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;

WorkManifest sample_manifest() {
  WorkManifest m;
  m.input = {"/data/part.stl", 123456, 0xfedcba9876543210ull};
  m.parameters = {.edge_length_mm = 0.05, .units = "in", .weld_tolerance_mm = 0.001, .tile_triangles = 4096,
                  .drop_nonfinite = true};
  m.bbox = {{-1.5f, -0.1f, 0.0f}, {2.25f, 3.0f, 1e-7f}};
  std::vector<Vec3f> samples{{0, 0, 0}, {1, 1, 0}, {2, 0.3f, 0}, {-1, 2, 0}};
  auto partition = KdPartition::build(samples, {{-1.6f, -0.2f, -0.1f}, {2.3f, 3.1f, 0.1f}}, 3);
  EXPECT_TRUE(partition.ok());
  m.partition = partition.value();
  for (TileId id = 0; id < 3; ++id) {
    m.tiles.push_back({id, m.partition.leaf_box(id), 10 + id, 6 + id, id, 1000 + id});
  }
  m.counts = {.input_triangles = 40, .triangles = 33, .vertices = 21, .merged_corners = 78, .collapsed_dropped = 5,
              .nonfinite_dropped = 2};
  m.stages["ingest"] = {true, 12.5, 1 << 20};
  m.stages["normals"] = {true, 0.25, 7};
  return m;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& path, const std::string& text) { test::write_bytes(path, text); }

// Writes the sample manifest, applies `edit` to its text, and returns the read error message.
Error read_error_after(const std::function<void(std::string&)>& edit, ErrorCode expected_code) {
  ScratchDir dir;
  EXPECT_TRUE(write_manifest(dir.path(), sample_manifest()).ok());
  std::string text = read_text(manifest_path(dir.path()));
  edit(text);
  write_text(manifest_path(dir.path()), text);
  auto read = read_manifest(dir.path());
  EXPECT_FALSE(read.ok());
  if (read.ok()) return {};
  EXPECT_EQ(read.error().code, expected_code) << read.error().message;
  EXPECT_NE(read.error().message.find(manifest_path(dir.path()).string()), std::string::npos) << read.error().message;
  return read.error();
}

void replace_once(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

TEST(Manifest, RoundTripsEveryField) {
  ScratchDir dir;
  const WorkManifest m = sample_manifest();
  ASSERT_TRUE(write_manifest(dir.path(), m).ok());
  auto read = read_manifest(dir.path());
  ASSERT_TRUE(read.ok()) << read.error().message;
  const WorkManifest& r = read.value();
  EXPECT_EQ(r.input, m.input);
  EXPECT_EQ(r.parameters, m.parameters);
  EXPECT_EQ(r.bbox, m.bbox);
  EXPECT_TRUE(r.partition == m.partition);
  EXPECT_EQ(r.tiles, m.tiles);
  EXPECT_EQ(r.counts, m.counts);
  EXPECT_EQ(r.stages, m.stages);
  EXPECT_TRUE(r.is_stage_done("normals"));
  EXPECT_FALSE(r.is_stage_done("label"));
}

TEST(Manifest, KeepsAMissingEdgeAsNull) {
  ScratchDir dir;
  WorkManifest m = sample_manifest();
  m.parameters.edge_length_mm.reset();
  ASSERT_TRUE(write_manifest(dir.path(), m).ok());
  EXPECT_NE(read_text(manifest_path(dir.path())).find("\"edge_mm\": null"), std::string::npos);
  auto read = read_manifest(dir.path());
  ASSERT_TRUE(read.ok());
  EXPECT_FALSE(read.value().parameters.edge_length_mm.has_value());
}

TEST(Manifest, RejectsEveryTruncation) {
  ScratchDir dir;
  ASSERT_TRUE(write_manifest(dir.path(), sample_manifest()).ok());
  const std::string text = read_text(manifest_path(dir.path()));
  for (std::size_t length = 0; length + 2 < text.size(); length += 7) {
    write_text(manifest_path(dir.path()), text.substr(0, length));
    auto read = read_manifest(dir.path());
    ASSERT_FALSE(read.ok()) << "length " << length;
    EXPECT_EQ(read.error().code, ErrorCode::Malformed);
    EXPECT_NE(read.error().message.find("manifest.json"), std::string::npos) << read.error().message;
  }
}

TEST(Manifest, RejectsCorruptJsonWithItsByteOffset) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"tiles\"", "\"tiles\" x"); },
                                   ErrorCode::Malformed);
  EXPECT_NE(e.message.find("byte"), std::string::npos) << e.message;
  EXPECT_NE(e.message.find("invalid JSON"), std::string::npos) << e.message;
}

TEST(Manifest, RejectsAnotherVersion) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"version\": 1", "\"version\": 7"); },
                                   ErrorCode::Unsupported);
  EXPECT_NE(e.message.find("version 7"), std::string::npos) << e.message;
}

TEST(Manifest, NamesAMissingKey) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"collapsed_dropped\"", "\"collapsed\""); },
                                   ErrorCode::Malformed);
  EXPECT_NE(e.message.find("missing key 'counts.collapsed_dropped'"), std::string::npos) << e.message;
}

TEST(Manifest, NamesAMissingTileKey) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"owned_vertices\"", "\"owned\""); },
                                   ErrorCode::Malformed);
  EXPECT_NE(e.message.find("missing key 'tiles[0].owned_vertices'"), std::string::npos) << e.message;
}

TEST(Manifest, RejectsAWrongType) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"size\": 123456", "\"size\": -4"); },
                                   ErrorCode::Malformed);
  EXPECT_NE(e.message.find("'input.size' must be an unsigned integer"), std::string::npos) << e.message;
}

TEST(Manifest, RejectsAFloatThatIsNotExact) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "2.25", "2.2500001"); }, ErrorCode::Malformed);
  EXPECT_NE(e.message.find("not exactly a finite float"), std::string::npos) << e.message;
}

TEST(Manifest, RejectsANumberOutOfRange) {  // JSON that parses but overflows a double (found by record_reader_fuzz)
  const Error e = read_error_after([](std::string& t) { replace_once(t, "2.25", "2.25e999"); }, ErrorCode::Malformed);
  EXPECT_NE(e.message.find("invalid JSON"), std::string::npos) << e.message;
}

TEST(Manifest, RejectsCountsThatDoNotAddUp) {
  const Error e = read_error_after([](std::string& t) { replace_once(t, "\"triangles\": 33", "\"triangles\": 34"); },
                                   ErrorCode::Malformed);
  EXPECT_NE(e.message.find("counts.triangles"), std::string::npos) << e.message;
}

TEST(Manifest, MissingFileIsAnIoErrorNamingIt) {
  ScratchDir dir;
  auto read = read_manifest(dir.path());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.error().code, ErrorCode::Io);
  EXPECT_NE(read.error().message.find("manifest.json"), std::string::npos);
}

TEST(ContentHash, FileHashEqualsByteHashAcrossBlockAndStripeBorders) {
  ScratchDir dir;
  for (const std::size_t size : {std::size_t{0}, std::size_t{7}, std::size_t{31}, std::size_t{32}, std::size_t{33},
                                 std::size_t{4} << 20, (std::size_t{4} << 20) + 5, (std::size_t{8} << 20) + 40}) {
    std::string bytes(size, '\0');
    for (std::size_t i = 0; i < size; ++i) bytes[i] = static_cast<char>((i * 2654435761u) >> 13);
    const auto path = dir / std::to_string(size);
    write_text(path, bytes);
    auto file_hash = hash_file_contents(path);
    ASSERT_TRUE(file_hash.ok());
    EXPECT_EQ(file_hash.value(), hash_bytes(test::byte_span(bytes))) << size;
  }
}

TEST(ContentHash, ChangesWithAnyByteAndWithLength) {
  std::string bytes(1000, 'a');
  const std::uint64_t base = hash_bytes(test::byte_span(bytes));
  for (std::size_t at : {std::size_t{0}, std::size_t{31}, std::size_t{500}, std::size_t{999}}) {
    std::string changed = bytes;
    changed[at] = 'b';
    EXPECT_NE(hash_bytes(test::byte_span(changed)), base) << at;
  }
  std::string longer = bytes;
  longer.push_back('\0');
  EXPECT_NE(hash_bytes(test::byte_span(longer)), base);
  EXPECT_NE(hash_bytes(test::byte_span(std::string(1, '\0'))), hash_bytes(test::byte_span(std::string())));
}

}  // namespace
}  // namespace grain::streaming
