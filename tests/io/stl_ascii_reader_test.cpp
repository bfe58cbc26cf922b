// ASCII STL: grammar (solid/facet/outer loop/vertex/endloop/endfacet/endsolid), case, CRLF, names, strictness.
#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

const std::string kFacet =
    "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";
const Triangle kTriangle{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}};

TEST(StlAsciiReader, ReadsOneFacet) {
  EXPECT_EQ(read_ok("solid one\n" + kFacet + "endsolid one\n", "one.stl"), std::vector<Triangle>{kTriangle});
}

TEST(StlAsciiReader, AcceptsKeywordsInAnyCaseAndCrlf) {
  std::string text = "SOLID Part\r\nFacet Normal 0 0 1\r\nOUTER LOOP\r\nVertex 0 0 0\r\nVERTEX 1 0 0\r\n"
                     "vertex 0 1 0\r\nEndLoop\r\nENDFACET\r\nEndSolid Part\r\n";
  EXPECT_EQ(read_ok(text, "caps.stl"), std::vector<Triangle>{kTriangle});
}

TEST(StlAsciiReader, ReadsSeveralSolidsAndNamesWithAnyBytes) {
  const std::string text = "  \n\tsolid caf\xc3\xa9 \xff\xfe name\n" + kFacet + "endsolid\nsolid\n" + kFacet + kFacet +
                           "endsolid other name\n\n";
  EXPECT_EQ(read_ok(text, "multi.stl").size(), 3u);
}

// Each facet is in the group of its solid's name (trimmed); names are reported in the order they came.
TEST(StlAsciiReader, EachFacetIsInItsSolidsGroup) {
  const std::string text = "solid  top \n" + kFacet + kFacet + "endsolid top\nsolid\n" + kFacet + "endsolid\nsolid top\n" +
                           kFacet + "endsolid\n";
  auto reader = open_mesh_reader(test::byte_span(text), "groups.stl");
  ASSERT_TRUE(reader.ok());
  std::vector<Triangle> out(2);
  std::vector<std::uint32_t> groups;
  for (;;) {
    auto n = reader.value()->read(out);
    ASSERT_TRUE(n.ok()) << n.error().message;
    if (n.value() == 0) break;
    ASSERT_EQ(reader.value()->last_groups().size(), n.value());
    groups.insert(groups.end(), reader.value()->last_groups().begin(), reader.value()->last_groups().end());
  }
  EXPECT_EQ(groups, (std::vector<std::uint32_t>{0, 0, 1, 0}));
  EXPECT_EQ(reader.value()->group_names(), (std::vector<std::string>{"top", ""}));
}

TEST(StlAsciiReader, ReadsEmptySolid) { EXPECT_TRUE(read_ok("solid x\nendsolid x", "empty.stl").empty()); }

TEST(StlAsciiReader, ReadsShortAsciiFileUnder84Bytes) {
  EXPECT_TRUE(read_ok("solid a\nendsolid a\n", "tiny.stl").empty());
}

TEST(StlAsciiReader, ReadsExponentsAndSigns) {
  const std::string text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 1e-3 -2.5E+2 +3\nvertex 0 0 0\n"
                           "vertex 1 1 1\nendloop\nendfacet\nendsolid s\n";
  const auto t = read_ok(text, "exp.stl");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].v[0], (Vec3f{1e-3f, -250.0f, 3.0f}));
}

TEST(StlAsciiReader, RejectsMalformedNumber) {
  const std::string text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0x 0\n";
  expect_failure(text, "bad.stl", {"bad.stl: line 5: ", "expected a vertex coordinate", "'0x'"});
}

TEST(StlAsciiReader, RejectsFacetWithTwoVertices) {
  const std::string text =
      "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid s\n";
  expect_failure(text, "two.stl", {"two.stl: line 6: ", "facet 0 has 2 vertices"});
}

TEST(StlAsciiReader, RejectsFacetWithFourVertices) {
  const std::string text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                           "vertex 1 1 0\nendloop\nendfacet\nendsolid s\n";
  expect_failure(text, "four.stl", {"four.stl: line 7: ", "more than 3 vertices"});
}

TEST(StlAsciiReader, RejectsMissingEndfacet) {
  const std::string text = "solid s\n" + kFacet.substr(0, kFacet.size() - 9) + kFacet + "endsolid s\n";
  expect_failure(text, "noend.stl", {"noend.stl: line 8: ", "expected 'endfacet', found 'facet'"});
}

TEST(StlAsciiReader, RejectsMissingEndsolid) {
  expect_failure("solid s\n" + kFacet, "open.stl", {"open.stl: line 9: ", "'endsolid' is missing"});
}

TEST(StlAsciiReader, RejectsTrailingGarbage) {
  expect_failure("solid s\n" + kFacet + "endsolid s\ngarbage\n", "tail.stl",
                 {"tail.stl: line 10: ", "'garbage' after 'endsolid'"});
}

TEST(StlAsciiReader, RejectsNanVertexUnlessDropping) {
  const std::string text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 nan 0\nvertex 1 0 0\nvertex 0 1 0\n"
                           "endloop\nendfacet\n" + kFacet + "endsolid s\n";
  expect_failure(text, "nan.stl", {"nan.stl: line 4: ", "not finite"});
  expect_one_kept_one_nonfinite_dropped(text, "nan.stl");
}

TEST(StlAsciiReader, AcceptsNonfiniteNormal) {
  const std::string text = "solid s\nfacet normal nan nan nan\n" + kFacet.substr(19) + "endsolid s\n";
  EXPECT_EQ(read_ok(text, "n.stl").size(), 1u);
}

TEST(StlAsciiReader, FailureOfTruncatedBinaryWithSolidHeaderMentionsBinary) {
  std::string bytes = test::encode_triangles(test::box_triangles({0, 0, 0}, {1, 1, 1}), MeshFormat::StlBinary);
  bytes.replace(0, 6, "solid ");
  bytes.resize(300);
  expect_failure(bytes, "cut.stl", {"cut.stl: line ", "not a binary STL either", "inside facet 4"});
}

TEST(StlAsciiReader, ScalesMetresToMillimetresOnce) {
  MeshReadOptions options;
  options.unit = LengthUnit::Metre;
  const std::string text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0.1 0.2 0.3\nvertex 0 0 0\nvertex 1 1 1\n"
                           "endloop\nendfacet\nendsolid s\n";
  const auto t = read_ok(text, "m.stl", options);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].v[0], (Vec3f{static_cast<float>(0.1 * 1000.0), static_cast<float>(0.2 * 1000.0),
                              static_cast<float>(0.3 * 1000.0)}));
}

}  // namespace
}  // namespace grain::io
