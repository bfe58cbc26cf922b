// Indexed binary PLY writer: golden bytes, extra properties, count checks, round trip through the reader.
#include "grain/io/ply_writer.hpp"

#include <cstring>

#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::io {
namespace {

template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

TEST(PlyWriter, WritesGoldenBytesWithExtraProperties) {
  test::ScratchDir dir;
  PlyWriteOptions options;
  options.vertex_count = 3;
  options.face_count = 1;
  options.vertex_properties = {{"height", PlyValueType::Float32}};
  options.face_properties = {{"region", PlyValueType::Int32}};
  auto writer = PlyWriter::create(dir / "t.ply", options);
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  for (int i = 0; i < 3; ++i) {
    const PlyValue height = 0.25f * static_cast<float>(i);
    ASSERT_TRUE(writer.value().write_vertex({static_cast<float>(i), 1, 2}, std::span(&height, 1)).ok());
  }
  const PlyValue region = std::int32_t{-7};
  ASSERT_TRUE(writer.value().write_face({0, 1, 2}, std::span(&region, 1)).ok());
  ASSERT_TRUE(writer.value().finish().ok());

  std::string expected =
      "ply\nformat binary_little_endian 1.0\ncomment made by grain\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nproperty float height\nelement face 1\n"
      "property list uchar int vertex_indices\nproperty int region\nend_header\n";
  for (int i = 0; i < 3; ++i) {
    for (float f : {static_cast<float>(i), 1.0f, 2.0f, 0.25f * static_cast<float>(i)}) put(expected, f);
  }
  put(expected, std::uint8_t{3});
  for (std::int32_t v : {0, 1, 2, -7}) put(expected, v);
  EXPECT_EQ(test::read_bytes(dir / "t.ply"), expected);
}

TEST(PlyWriter, RoundtripsThroughTheReader) {
  test::ScratchDir dir;
  const test::IndexedMesh mesh = test::index_triangles(test::grid_triangles(30, 20));
  PlyWriteOptions options;
  options.vertex_count = mesh.vertices.size();
  options.face_count = mesh.faces.size();
  options.vertex_properties = {{"nx", PlyValueType::Float32}, {"ny", PlyValueType::Float32}, {"nz", PlyValueType::Float32}};
  auto writer = PlyWriter::create(dir / "g.ply", options);
  ASSERT_TRUE(writer.ok());
  const PlyValue normal[3] = {0.0f, 0.0f, 1.0f};
  for (const Vec3f& v : mesh.vertices) ASSERT_TRUE(writer.value().write_vertex(v, normal).ok());
  for (const auto& f : mesh.faces) ASSERT_TRUE(writer.value().write_face(f).ok());
  ASSERT_TRUE(writer.value().finish().ok());
  auto back = test::read_all_triangles(dir / "g.ply");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back.value(), test::triangles_of(mesh));
}

TEST(PlyWriter, RoundtripsEmptyMesh) {
  test::ScratchDir dir;
  auto writer = PlyWriter::create(dir / "e.ply", {});
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().finish().ok());
  auto back = test::read_all_triangles(dir / "e.ply");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value().empty());
}

TEST(PlyWriter, FinishRefusesShortCountsAndPublishesNothing) {
  test::ScratchDir dir;
  PlyWriteOptions options;
  options.vertex_count = 3;
  options.face_count = 2;
  auto writer = PlyWriter::create(dir / "short.ply", options);
  ASSERT_TRUE(writer.ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.value().write_vertex({0, 0, static_cast<float>(i)}).ok());
  ASSERT_TRUE(writer.value().write_face({0, 1, 2}).ok());
  Status status = writer.value().finish();
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message.find("1 of 2 declared faces"), std::string::npos) << status.error().message;
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(PlyWriter, RejectsMisuse) {
  test::ScratchDir dir;
  PlyWriteOptions options;
  options.vertex_count = 2;
  options.face_count = 1;
  options.vertex_properties = {{"height", PlyValueType::Float32}};
  {
    auto writer = PlyWriter::create(dir / "a.ply", options);
    ASSERT_TRUE(writer.ok());
    const PlyValue wrong_type = std::int32_t{1};
    Status status = writer.value().write_vertex({0, 0, 0}, std::span(&wrong_type, 1));
    ASSERT_FALSE(status.ok());
    EXPECT_EQ(status.error().code, ErrorCode::InvalidArgument);
  }
  {
    auto writer = PlyWriter::create(dir / "b.ply", options);
    ASSERT_TRUE(writer.ok());
    const PlyValue h = 1.0f;
    ASSERT_TRUE(writer.value().write_vertex({0, 0, 0}, std::span(&h, 1)).ok());
    Status early = writer.value().write_face({0, 0, 0});
    ASSERT_FALSE(early.ok());
    EXPECT_NE(early.error().message.find("before all 2 declared vertices"), std::string::npos);
  }
  options.vertex_properties = {{"x", PlyValueType::Float32}};
  auto bad_name = PlyWriter::create(dir / "c.ply", options);
  ASSERT_FALSE(bad_name.ok());
  EXPECT_EQ(bad_name.error().code, ErrorCode::InvalidArgument);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(PlyWriter, RejectsIndexBeyondTheVertexCount) {
  test::ScratchDir dir;
  PlyWriteOptions options;
  options.vertex_count = 3;
  options.face_count = 1;
  auto writer = PlyWriter::create(dir / "i.ply", options);
  ASSERT_TRUE(writer.ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.value().write_vertex({0, 0, 0}).ok());
  Status status = writer.value().write_face({0, 1, 3});
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code, ErrorCode::InvalidArgument);
}

}  // namespace
}  // namespace grain::io
