// OBJ: vertices, the four face-corner forms, relative indices, polygons, continuations, skipped statements, errors.
#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

const std::string kSquare = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
const Vec3f kP[4] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};

TEST(ObjReader, ReadsAllCornerForms) {
  const std::string text = kSquare + "vt 0 0\nvn 0 0 1\nf 1 2 3\nf 1/1 2/1 3/1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1\n";
  const auto t = read_ok(text, "forms.obj");
  ASSERT_EQ(t.size(), 4u);
  for (const Triangle& tri : t) EXPECT_EQ(tri, (Triangle{{kP[0], kP[1], kP[2]}}));
}

// A face is in the group of the last g or usemtl line before it ("" before any); a polygon's triangles share it.
TEST(ObjReader, EachFaceIsInTheLastNamedGroup) {
  const std::string text = kSquare + "f 1 2 3\ng a-surface  part\nf 1 2 3 4\nusemtl red # a colour\nf 1 2 3\ng a-surface part\nf 1 3 4\n";
  auto reader = open_mesh_reader(test::byte_span(text), "groups.obj");
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> out(16);
  auto n = reader.value()->read(out);
  ASSERT_TRUE(n.ok()) << n.error().message;
  ASSERT_EQ(n.value(), 5u);
  const std::span<const std::uint32_t> g = reader.value()->last_groups();
  EXPECT_EQ(std::vector<std::uint32_t>(g.begin(), g.end()), (std::vector<std::uint32_t>{0, 1, 1, 2, 1}));
  EXPECT_EQ(reader.value()->group_names(), (std::vector<std::string>{"", "a-surface part", "red"}));
}

TEST(ObjReader, ResolvesNegativeIndicesAgainstVerticesSoFar) {
  const auto t = read_ok(kSquare + "f -4 -3 -2\nv 5 5 5\nf -1 -2 -3\n", "rel.obj");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0], (Triangle{{kP[0], kP[1], kP[2]}}));
  EXPECT_EQ(t[1], (Triangle{{Vec3f{5, 5, 5}, kP[3], kP[2]}}));
}

TEST(ObjReader, FanTriangulatesPolygonsAndCountsThem) {
  const std::string text = kSquare + "f 1 2 3 4\n";  // the bytes must outlive the reader
  auto reader = open_mesh_reader(test::byte_span(text), "quad.obj");
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> out(10);
  auto n = reader.value()->read(out);
  ASSERT_TRUE(n.ok()) << n.error().message;
  ASSERT_EQ(n.value(), 2u);
  EXPECT_EQ(out[1], (Triangle{{kP[0], kP[2], kP[3]}}));
  EXPECT_EQ(reader.value()->stats().polygons_triangulated, 1u);
  EXPECT_EQ(reader.value()->stats().vertices, 4u);
}

TEST(ObjReader, JoinsBackslashContinuationsAndSkipsOtherStatements) {
  const std::string text = "# comment\nmtllib a.mtl\no part\ng group\ns 1\nusemtl red\nv 0 0 0 1\nv 1 0 0\\\r\n\n"
                           "v 1 1 0 0.5 0.5 0.5\nl 1 2\np 1\nf 1 \\\n 2 \\\n 3 # trailing comment\nf 1 2 3\n";
  const auto t = read_ok(text, "misc.obj");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0], (Triangle{{kP[0], kP[1], kP[2]}}));
}

TEST(ObjReader, RejectsIndexZero) {
  expect_failure(kSquare + "f 0 1 2\n", "zero.obj", {"zero.obj: line 5: ", "index 0"});
}

TEST(ObjReader, RejectsForwardReference) {
  expect_failure(kSquare + "f 1 2 5\nv 2 2 2\n", "fwd.obj", {"fwd.obj: line 5: ", "vertex 5 but 4 vertices", "precede"});
}

TEST(ObjReader, RejectsNegativeIndexBeforeTheFirstVertex) {
  expect_failure(kSquare + "f -1 -2 -5\n", "neg.obj", {"neg.obj: line 5: ", "vertex -5 but 4 vertices"});
}

TEST(ObjReader, RejectsFaceWithTwoVertices) {
  expect_failure(kSquare + "f 1 2\n", "two.obj", {"two.obj: line 5: ", "a face with 2 vertices"});
}

TEST(ObjReader, RejectsMalformedNumbers) {
  expect_failure("v 0 0 0\nv 1 0.0.0 0\n", "num.obj", {"num.obj: line 2: ", "malformed vertex coordinate '0.0.0'"});
  expect_failure("v 0 0\n", "few.obj", {"few.obj: line 1: ", "fewer than 3 coordinates"});
  expect_failure(kSquare + "f 1 2x 3\n", "corner.obj", {"corner.obj: line 5: ", "malformed face corner '2x'"});
  expect_failure(kSquare + "f 1 2/1/1/1 3\n", "corner.obj", {"corner.obj: line 5: ", "'2/1/1/1'"});
}

TEST(ObjReader, RejectsUnknownStatementsAndFreeFormGeometry) {
  expect_failure(kSquare + "bogus 1 2\n", "bad.obj", {"bad.obj: line 5: ", "unknown OBJ statement 'bogus'"});
  expect_failure(kSquare + "surf 0 1 0 1 1 2 3\n", "ff.obj", {"ff.obj: line 5: ", "free-form"}, ErrorCode::Unsupported);
}

TEST(ObjReader, RejectsNonfiniteVertexUnlessDropping) {
  const std::string text = kSquare + "v nan 0 0\nf 1 2 3\nf 1 2 5\n";
  expect_failure(text, "nan.obj", {"nan.obj: line 5: ", "not finite"});
  expect_one_kept_one_nonfinite_dropped(text, "nan.obj");
}

TEST(ObjReader, ReadsEmptyFileWithOnlyComments) { EXPECT_TRUE(read_ok("# nothing\n\n", "empty.obj").empty()); }

}  // namespace
}  // namespace grain::io
