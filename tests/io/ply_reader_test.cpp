// PLY: the three encodings, property types, polygons, triangle strips, skipped elements, and strict failures.
#include <cstring>

#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

const Vec3f kP[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};

std::string ascii_header(const std::string& elements) { return "ply\nformat ascii 1.0\n" + elements + "end_header\n"; }

const std::string kQuadVertices = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n";
const std::string kVertexBody = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n";

template <class T>
void put(std::string& out, T value, bool big_endian = false) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  out.append(bytes, sizeof(T));
}

TEST(PlyReader, FanTriangulatesPolygonsAndCountsThem) {
  const std::string text =
      ascii_header(kQuadVertices + "element face 1\nproperty list uchar int vertex_indices\n") + kVertexBody + "4 0 1 2 3\n";
  auto reader = open_mesh_reader(test::byte_span(text), "quad.ply");
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value()->format(), MeshFormat::PlyAscii);
  std::vector<Triangle> out(10);
  auto n = reader.value()->read(out);
  ASSERT_TRUE(n.ok()) << n.error().message;
  ASSERT_EQ(n.value(), 2u);
  EXPECT_EQ(out[0], (Triangle{{kP[0], kP[1], kP[2]}}));
  EXPECT_EQ(out[1], (Triangle{{kP[0], kP[2], kP[3]}}));
  EXPECT_EQ(reader.value()->stats().polygons_triangulated, 1u);
  EXPECT_EQ(reader.value()->stats().vertices, 4u);
}

TEST(PlyReader, ResumesInsideALargePolygonAcrossReads) {
  std::string header = "element vertex 10\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list uchar int vertex_indices\nproperty int flags\n";
  std::string body;
  for (int i = 0; i < 10; ++i) {
    body += std::to_string(i);
    body += ' ';
    body += std::to_string(i * i);
    body += " 0\n";
  }
  body += "10 0 1 2 3 4 5 6 7 8 9 77\n";
  const std::string text = ascii_header(header) + body;
  auto reader = open_mesh_reader(test::byte_span(text), "big.ply");
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::vector<Triangle> one(1);
  std::size_t total = 0;
  for (;;) {
    auto n = reader.value()->read(one);
    ASSERT_TRUE(n.ok()) << n.error().message;
    if (n.value() == 0) break;
    EXPECT_EQ(one[0].v[2].x, static_cast<float>(total + 2));
    ++total;
  }
  EXPECT_EQ(total, 8u);
}

// Reads every triangle with `chunk` triangles a read, and each one's group name.
std::vector<std::string> groups_of(const std::string& bytes, std::size_t chunk, std::size_t& triangles) {
  auto reader = open_mesh_reader(test::byte_span(bytes), "groups.ply");
  EXPECT_TRUE(reader.ok()) << reader.error().message;
  std::vector<Triangle> out(chunk);
  std::vector<std::string> names;
  triangles = 0;
  for (;;) {
    auto n = reader.value()->read(out);
    EXPECT_TRUE(n.ok()) << n.error().message;
    if (!n.ok() || n.value() == 0) break;
    const std::size_t groups = reader.value()->last_groups().size();
    EXPECT_TRUE(groups == n.value() || groups == 0) << groups;  // none: a file without groups
    for (const std::uint32_t g : reader.value()->last_groups()) names.push_back(reader.value()->group_names().at(g));
    triangles += n.value();
  }
  return names;
}

// A face's group is its `group` property (before or after the index list, whatever the chunk size), else its colour
// as #rrggbb; a PLY without either has no groups.
TEST(PlyReader, EachFaceIsInTheGroupOfItsGroupPropertyOrColour) {
  const std::string faces = "element face 3\nproperty int group\nproperty list uchar int vertex_indices\n";
  const std::string text = ascii_header(kQuadVertices + faces) + kVertexBody + "7 4 0 1 2 3\n-2 3 0 1 2\n7 3 0 2 3\n";
  for (const std::size_t chunk : {1u, 2u, 64u}) {
    std::size_t n = 0;
    EXPECT_EQ(groups_of(text, chunk, n), (std::vector<std::string>{"7", "7", "-2", "7"})) << chunk;
    EXPECT_EQ(n, 4u);
  }
  // Colours after the list, as floats in [0, 1] in binary and as bytes in ASCII.
  std::string binary = "ply\nformat binary_little_endian 1.0\n" + kQuadVertices +
                       "element face 2\nproperty list uchar int vertex_indices\nproperty float red\n"
                       "property float green\nproperty float blue\nend_header\n";
  for (const Vec3f& p : kP) put(binary, p.x), put(binary, p.y), put(binary, p.z);
  put<std::uint8_t>(binary, 4);
  for (const int v : {0, 1, 2, 3}) put<std::int32_t>(binary, v);
  put(binary, 1.0f), put(binary, 0.5f), put(binary, 0.0f);
  put<std::uint8_t>(binary, 3);
  for (const int v : {0, 2, 3}) put<std::int32_t>(binary, v);
  put(binary, 0.0f), put(binary, 0.0f), put(binary, 1.0f);
  std::size_t n = 0;
  EXPECT_EQ(groups_of(binary, 1, n), (std::vector<std::string>{"#ff8000", "#ff8000", "#0000ff"}));
  for (std::size_t length = 0; length < binary.size(); ++length) {  // every cut short is refused, naming the file
    auto cut = test::read_all_triangles(binary.substr(0, length), "cut.ply");
    ASSERT_FALSE(cut.ok()) << length;
    EXPECT_EQ(cut.error().message.rfind("cut.ply: ", 0), 0u) << cut.error().message;
  }
  const std::string bytes_colour =
      ascii_header(kQuadVertices + "element face 1\nproperty list uchar int vertex_indices\nproperty uchar red\n"
                   "property uchar green\nproperty uchar blue\n") + kVertexBody + "3 0 1 2 10 20 255\n";
  EXPECT_EQ(groups_of(bytes_colour, 4, n), (std::vector<std::string>{"#0a14ff"}));
  const std::string plain =
      ascii_header(kQuadVertices + "element face 1\nproperty list uchar int vertex_indices\n") + kVertexBody + "3 0 1 2\n";
  EXPECT_TRUE(groups_of(plain, 4, n).empty());
  EXPECT_EQ(n, 1u);
}

TEST(PlyReader, ReadsTristripsWithRestartsAndAlternateWinding) {
  const std::string text =
      ascii_header(kQuadVertices + "element tristrips 1\nproperty list int int vertex_indices\n") + kVertexBody +
      "7 0 1 3 2 -1 0 1\n";
  const auto t = read_ok(text, "strip.ply");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0], (Triangle{{kP[0], kP[1], kP[3]}}));
  EXPECT_EQ(t[1], (Triangle{{kP[3], kP[1], kP[2]}}));
}

TEST(PlyReader, SkipsUnknownElementsPropertiesAndComments) {
  const std::string header =
      "comment made somewhere\nobj_info scanner 3\nelement camera 1\nproperty float view\nproperty list uchar float k\n"
      "element vertex 3\nproperty uchar red\nproperty double z\nproperty list ushort short junk\nproperty double x\n"
      "property float y\nelement face 1\nproperty int before\nproperty list uint uint vertex_index\n"
      "property list uchar float texcoord\nelement edge 2\nproperty int a\nproperty int b\n";
  const std::string body = "1.5 2 0.5 0.25\n7 3 2 1 1 1 0\n8 0 0 0 1\n9 0 0 0 1\n5 3 0 1 2 2 0.5 0.5\n0 1\n1 2\n";
  const auto t = read_ok(ascii_header(header) + body, "mixed.ply");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0], (Triangle{{Vec3f{1, 0, 3}, Vec3f{0, 1, 0}, Vec3f{0, 1, 0}}}));
}

TEST(PlyReader, ReadsBinaryBigEndianDoublesWithShortIndexLists) {
  std::string bytes = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
                      "property double z\nproperty list uchar uchar extra\nelement face 1\n"
                      "property list ushort short vertex_indices\nend_header\n";
  for (int v = 0; v < 3; ++v) {
    put(bytes, static_cast<double>(v), true);
    put(bytes, 0.5 * v, true);
    put(bytes, -1.0, true);
    put(bytes, std::uint8_t{2}, true);
    put(bytes, std::uint16_t{0xABCD}, true);
  }
  put(bytes, std::uint16_t{3}, true);
  for (int i = 0; i < 3; ++i) put(bytes, static_cast<std::int16_t>(i), true);
  const auto t = read_ok(bytes, "be.ply");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0], (Triangle{{Vec3f{0, 0, -1}, Vec3f{1, 0.5f, -1}, Vec3f{2, 1, -1}}}));
}

TEST(PlyReader, ReadsZeroFaces) {
  EXPECT_TRUE(read_ok(ascii_header(kQuadVertices + "element face 0\nproperty list uchar int vertex_indices\n") + kVertexBody,
                      "nofaces.ply")
                  .empty());
}

TEST(PlyReader, RejectsMissingEndHeader) {
  expect_failure("ply\nformat ascii 1.0\n" + kQuadVertices + kVertexBody, "nohead.ply",
                 {"nohead.ply: line ", "unknown PLY header statement '0'"});
  expect_failure("ply\nformat ascii 1.0\n" + kQuadVertices, "nohead.ply", {"nohead.ply: line 7: ", "no 'end_header'"});
}

TEST(PlyReader, RejectsCountsLargerThanTheBody) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n";
  bytes.append(120, '\0');
  expect_failure(bytes, "big.ply", {"big.ply: line 3: ", "declares 1000000000000 records of at least 12 bytes",
                                    "only 120 bytes"});
}

TEST(PlyReader, RejectsTruncatedBinaryBody) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::size_t header = bytes.size();
  for (int i = 0; i < 9; ++i) put(bytes, 0.5f * static_cast<float>(i));
  put(bytes, std::uint8_t{3});
  put(bytes, std::int32_t{0});
  put(bytes, std::int32_t{1});
  expect_failure(bytes, "cut.ply",
                 {"cut.ply: byte " + std::to_string(header + 36 + 9) + ": ", "ends inside face 0"});
}

TEST(PlyReader, RejectsNegativeListCount) {
  const std::string text =
      ascii_header(kQuadVertices + "element face 1\nproperty list char int vertex_indices\n") + kVertexBody + "-3 0 1 2\n";
  expect_failure(text, "neg.ply", {"neg.ply: line 14: ", "negative vertex count"});
}

TEST(PlyReader, RejectsIndexOutOfRange) {
  const std::string text =
      ascii_header(kQuadVertices + "element face 1\nproperty list uchar int vertex_indices\n") + kVertexBody + "3 0 1 4\n";
  expect_failure(text, "range.ply", {"range.ply: line 14: ", "vertex index 4 out of range", "4 vertices"});
}

TEST(PlyReader, RejectsFaceWithTwoIndices) {
  const std::string text =
      ascii_header(kQuadVertices + "element face 1\nproperty list uchar int vertex_indices\n") + kVertexBody + "2 0 1\n";
  expect_failure(text, "two.ply", {"two.ply: line 14: ", "face 0 has 2 vertex indices"});
}

TEST(PlyReader, RejectsUnknownFormatLine) {
  expect_failure("ply\nformat binary_middle_endian 1.0\nend_header\n", "fmt.ply",
                 {"fmt.ply: line 2: ", "unknown PLY format 'binary_middle_endian'"});
}

TEST(PlyReader, RejectsMissingCoordinate) {
  expect_failure(ascii_header("element vertex 1\nproperty float x\nproperty float y\n") + "0 0\n", "noz.ply",
                 {"noz.ply: line 3: ", "no 'z' property"});
}

TEST(PlyReader, RejectsExtraValuesOnARecordLine) {
  expect_failure(ascii_header(kQuadVertices) + "0 0 0 9\n1 0 0\n1 1 0\n0 1 0\n", "extra.ply",
                 {"extra.ply: line 8: ", "more values on the line"});
}

TEST(PlyReader, RejectsTrailingBytesAfterBinaryBody) {
  std::string bytes = "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n";
  for (int i = 0; i < 3; ++i) put(bytes, 1.0f);
  bytes += "junk";
  expect_failure(bytes, "tail.ply", {"tail.ply: byte ", "4 bytes after the last element"});
}

TEST(PlyReader, RejectsNonfiniteVertexUnlessDropping) {
  const std::string text = ascii_header(kQuadVertices + "element face 2\nproperty list uchar int vertex_indices\n") +
                           "0 0 0\n1 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n3 0 1 3\n";
  expect_failure(text, "inf.ply", {"inf.ply: line 12: ", "vertex 2 has a non-finite coordinate"});
  expect_one_kept_one_nonfinite_dropped(text, "inf.ply");
}

TEST(PlyReader, RejectsFileWithoutPlyMagic) {
  expect_failure("format ascii 1.0\n", "x.ply", {"x.ply: byte 0: ", "does not begin with 'ply'"});
}

}  // namespace
}  // namespace grain::io
