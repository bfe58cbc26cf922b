// Binary STL writer: golden bytes, round trip through the reader, atomic publication, the uint32 limit.
#include "grain/io/stl_writer.hpp"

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

TEST(StlWriter, WritesGoldenBytes) {
  test::ScratchDir dir;
  const Triangle t{{Vec3f{0, 0, 0}, Vec3f{2, 0, 0}, Vec3f{0, 2, 0}}};
  auto writer = StlWriter::create(dir / "one.stl");
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(std::span(&t, 1)).ok());
  ASSERT_TRUE(writer.value().finish().ok());

  std::string expected = "grain binary STL";
  expected.resize(80, ' ');
  put(expected, std::uint32_t{1});
  for (float f : {0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 2.0f, 0.0f, 0.0f, 0.0f, 2.0f, 0.0f}) put(expected, f);
  put(expected, std::uint16_t{0});
  EXPECT_EQ(test::read_bytes(dir / "one.stl"), expected);
}

TEST(StlWriter, RoundtripsThroughTheReader) {
  test::ScratchDir dir;
  const auto grid = test::grid_triangles(50, 40);
  auto writer = StlWriter::create(dir / "grid.stl");
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(std::span(grid).first(1000)).ok());
  ASSERT_TRUE(writer.value().write(std::span(grid).subspan(1000)).ok());
  EXPECT_EQ(writer.value().triangles_written(), grid.size());
  ASSERT_TRUE(writer.value().finish().ok());
  auto back = test::read_all_triangles(dir / "grid.stl");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back.value(), grid);
}

TEST(StlWriter, RoundtripsEmptyMesh) {
  test::ScratchDir dir;
  auto writer = StlWriter::create(dir / "empty.stl");
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().finish().ok());
  EXPECT_EQ(test::read_bytes(dir / "empty.stl").size(), 84u);
  auto back = test::read_all_triangles(dir / "empty.stl");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back.value().empty());
}

TEST(StlWriter, DegenerateTriangleGetsZeroNormal) {
  test::ScratchDir dir;
  const Triangle t{{Vec3f{1, 1, 1}, Vec3f{1, 1, 1}, Vec3f{2, 2, 2}}};
  auto writer = StlWriter::create(dir / "d.stl");
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(std::span(&t, 1)).ok());
  ASSERT_TRUE(writer.value().finish().ok());
  EXPECT_EQ(test::read_bytes(dir / "d.stl").substr(84, 12), std::string(12, '\0'));
}

TEST(StlWriter, DestructionWithoutFinishLeavesNothing) {
  test::ScratchDir dir;
  {
    auto writer = StlWriter::create(dir / "gone.stl");
    ASSERT_TRUE(writer.ok());
    const auto grid = test::grid_triangles(10, 10);
    ASSERT_TRUE(writer.value().write(grid).ok());
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(StlWriter, RefusesMoreThanTheUint32Count) {
  test::ScratchDir dir;
  auto writer = StlWriter::create(dir / "big.stl");
  ASSERT_TRUE(writer.ok());
  // A span that claims 2^32 triangles; the writer must refuse it before touching any of them.
  const std::span<const Triangle> huge(static_cast<const Triangle*>(nullptr), StlWriter::kMaxTriangles + 1);
  Status status = writer.value().write(huge);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code, ErrorCode::TooLarge);
  EXPECT_FALSE(writer.value().finish().ok()) << "the failure must be sticky";
  EXPECT_FALSE(std::filesystem::exists(dir / "big.stl"));
}

TEST(StlWriter, CreateInMissingFolderIsAnIoError) {
  test::ScratchDir dir;
  auto writer = StlWriter::create(dir / "no" / "such" / "x.stl");
  ASSERT_FALSE(writer.ok());
  EXPECT_EQ(writer.error().code, ErrorCode::Io);
}

}  // namespace
}  // namespace grain::io
