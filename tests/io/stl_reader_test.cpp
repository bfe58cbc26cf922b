// Binary STL reading and the binary/ASCII decision by the size invariant.
#include <cstring>
#include <limits>

#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

using test::box_triangles;
using test::encode_triangles;

std::string binary_box() { return encode_triangles(box_triangles({0, 0, 0}, {1, 2, 3}), MeshFormat::StlBinary); }

void set_float(std::string& bytes, std::size_t offset, float value) { std::memcpy(bytes.data() + offset, &value, 4); }
void set_count(std::string& bytes, std::uint32_t count) { std::memcpy(bytes.data() + 80, &count, 4); }

TEST(StlBinaryReader, ReadsTrianglesExactly) {
  const auto box = box_triangles({0, 0, 0}, {1, 2, 3});
  auto reader = open_mesh_reader(test::byte_span(binary_box()), "box.stl");
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(reader.value()->format(), MeshFormat::StlBinary);
  EXPECT_EQ(reader.value()->declared_triangles(), 12u);
  EXPECT_EQ(read_ok(binary_box(), "box.stl"), box);
}

TEST(StlBinaryReader, HandsOutChunksNoLargerThanTheSpan) {
  const std::string bytes = binary_box();
  auto reader = open_mesh_reader(test::byte_span(bytes), "box.stl");
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> chunk(5);
  std::vector<std::size_t> sizes;
  for (;;) {
    auto n = reader.value()->read(chunk);
    ASSERT_TRUE(n.ok());
    if (n.value() == 0) break;
    sizes.push_back(n.value());
  }
  EXPECT_EQ(sizes, (std::vector<std::size_t>{5, 5, 2}));
  EXPECT_EQ(reader.value()->stats().triangles, 12u);
}

TEST(StlBinaryReader, ReadsEmptyMeshOf84Bytes) {
  std::string bytes(80, 'x');
  bytes.append(4, '\0');
  EXPECT_TRUE(read_ok(bytes, "empty.stl").empty());
}

TEST(StlBinaryReader, BinaryWithSolidHeaderIsBinary) {
  std::string bytes = binary_box();
  std::memcpy(bytes.data(), "solid looks like ascii", 22);
  auto reader = open_mesh_reader(test::byte_span(bytes), "x.stl");
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ(reader.value()->format(), MeshFormat::StlBinary);
  EXPECT_EQ(read_ok(bytes, "x.stl").size(), 12u);
}

TEST(StlBinaryReader, RejectsTruncatedFacet) {
  const std::string bytes = binary_box().substr(0, 84 + 50 * 10 + 17);
  expect_failure(bytes, "cut.stl", {"cut.stl: byte 601: ", "declares 12 facets", "inside facet 10", "not begin with 'solid'"});
}

TEST(StlBinaryReader, RejectsCountThatOverflows32Bits) {
  std::string bytes = binary_box();
  set_count(bytes, 0xFFFFFFFFu);
  expect_failure(bytes, "huge.stl", {"huge.stl: byte 684: ", "4294967295 facets", "214748364834 bytes"});
}

TEST(StlBinaryReader, RejectsTrailingBytes) {
  expect_failure(binary_box() + "xx", "long.stl", {"long.stl: byte 684: ", "2 more bytes"});
}

TEST(StlBinaryReader, RejectsShortFileThatIsNotAscii) {
  expect_failure(std::string(50, '\x01'), "short.stl", {"short.stl: byte 50: ", "too short", "not begin with 'solid'"});
}

TEST(StlBinaryReader, RejectsEmptyFile) { expect_failure("", "empty.stl", {"empty.stl: byte 0: ", "empty"}); }

TEST(StlBinaryReader, RejectsRandomBytes) {
  std::string bytes(1000, '\0');
  std::uint32_t state = 12345;
  for (char& c : bytes) {
    state = state * 1664525u + 1013904223u;
    c = static_cast<char>(state >> 24);
  }
  expect_failure(bytes, "noise.stl", {"noise.stl: byte ", "neither a valid binary STL"});
}

TEST(StlBinaryReader, RejectsNanCoordinateNamingFacetAndByte) {
  std::string bytes = binary_box();
  set_float(bytes, 84 + 50 * 3 + 12 + 4 * 4, std::numeric_limits<float>::quiet_NaN());  // facet 3, corner 1, y
  expect_failure(bytes, "nan.stl", {"nan.stl: byte 262: ", "facet 3", "non-finite"});
}

TEST(StlBinaryReader, DropsNonfiniteTrianglesWhenAsked) {
  std::string bytes = binary_box();
  set_float(bytes, 84 + 50 * 3 + 12, std::numeric_limits<float>::infinity());
  set_float(bytes, 84 + 50 * 7 + 40, -std::numeric_limits<float>::infinity());
  MeshReadOptions options;
  options.drop_nonfinite = true;
  auto reader = open_mesh_reader(test::byte_span(bytes), "inf.stl", options);
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> out(100);
  auto n = reader.value()->read(out);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n.value(), 10u);
  EXPECT_EQ(reader.value()->stats().nonfinite_dropped, 2u);
  EXPECT_EQ(reader.value()->stats().triangles, 10u);
}

TEST(StlBinaryReader, ErrorIsSticky) {
  std::string bytes = binary_box();
  set_float(bytes, 84 + 12, std::numeric_limits<float>::quiet_NaN());
  auto reader = open_mesh_reader(test::byte_span(bytes), "nan.stl");
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> out(100);
  EXPECT_FALSE(reader.value()->read(out).ok());
  auto again = reader.value()->read(out);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("byte 96"), std::string::npos) << again.error().message;
}

TEST(StlBinaryReader, ScalesInchesToMillimetres) {
  MeshReadOptions options;
  options.unit = LengthUnit::Inch;
  const auto triangles = read_ok(binary_box(), "box.stl", options);
  ASSERT_EQ(triangles.size(), 12u);
  const auto box = box_triangles({0, 0, 0}, {1, 2, 3});
  for (std::size_t i = 0; i < box.size(); ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(triangles[i].v[c][a], static_cast<float>(static_cast<double>(box[i].v[c][a]) * 25.4));
      }
    }
  }
}

TEST(StlDetection, AsciiWhoseBytesLookLikeAHugeBinaryCountIsAscii) {
  std::string text = " solid x\r\n" + encode_triangles(box_triangles({0, 0, 0}, {1, 1, 1}), MeshFormat::StlAscii).substr(11);
  auto reader = open_mesh_reader(test::byte_span(text), "x.stl");
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value()->format(), MeshFormat::StlAscii);
  EXPECT_EQ(read_ok(text, "x.stl").size(), 12u);
}

TEST(StlDetection, UnknownExtensionAndUnknownBytesIsUnsupported) {
  expect_failure("hello world, not a mesh at all", "notes.txt", {"notes.txt: ", "unknown mesh format"},
                 ErrorCode::Unsupported);
}

}  // namespace
}  // namespace grain::io
