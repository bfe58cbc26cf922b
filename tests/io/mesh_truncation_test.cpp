// Every prefix of a small valid file is either rejected with a message naming the file or, at the valid lengths
// only, read whole. Runs under ASan+UBSan in CI.
#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

const std::vector<Triangle> kMesh = test::box_triangles({0, 0, 0}, {1, 2, 3});

// Reads every prefix; returns the lengths that were accepted.
std::vector<std::size_t> accepted_prefixes(const std::string& bytes, const std::string& name) {
  std::vector<std::size_t> accepted;
  for (std::size_t length = 0; length <= bytes.size(); ++length) {
    const std::string prefix = bytes.substr(0, length);
    auto result = test::read_all_triangles(prefix, name);
    if (result.ok()) {
      accepted.push_back(length);
      continue;
    }
    EXPECT_EQ(result.error().message.rfind(name + ": ", 0), 0u) << result.error().message;
  }
  return accepted;
}

TEST(MeshTruncation, BinaryStlAcceptsOnlyWholeFacetCounts) {
  const std::string bytes = test::encode_triangles(kMesh, MeshFormat::StlBinary);
  EXPECT_EQ(accepted_prefixes(bytes, "t.stl"), std::vector<std::size_t>{bytes.size()});
}

TEST(MeshTruncation, AsciiStlAcceptsOnlyCompleteSolids) {
  const std::string bytes = test::encode_triangles(kMesh, MeshFormat::StlAscii);
  // "endsolid" alone ends the solid, so the name and newline after it are optional.
  const std::size_t end = bytes.rfind("endsolid") + 8;
  std::vector<std::size_t> expected;
  for (std::size_t n = end; n <= bytes.size(); ++n) expected.push_back(n);
  EXPECT_EQ(accepted_prefixes(bytes, "t.stl"), expected);
}

TEST(MeshTruncation, BinaryPlyAcceptsOnlyTheWholeFile) {
  for (MeshFormat format : {MeshFormat::PlyBinaryLittleEndian, MeshFormat::PlyBinaryBigEndian}) {
    const std::string bytes = test::encode_triangles(kMesh, format);
    EXPECT_EQ(accepted_prefixes(bytes, "t.ply"), std::vector<std::size_t>{bytes.size()}) << mesh_format_name(format);
  }
}

TEST(MeshTruncation, AsciiPlyAcceptsOnlyTheWholeLastRecord) {
  const std::string bytes = test::encode_triangles(kMesh, MeshFormat::PlyAscii);
  // The final newline is optional; the last index must be complete.
  EXPECT_EQ(accepted_prefixes(bytes, "t.ply"), (std::vector<std::size_t>{bytes.size() - 1, bytes.size()}));
}

TEST(MeshTruncation, ObjPrefixesNeverCrash) {
  // OBJ has no end marker: a prefix cut between statements is a valid smaller mesh. Each prefix must either fail
  // naming the file or give a prefix of the triangles.
  const std::string bytes = test::encode_triangles(kMesh, MeshFormat::Obj);
  for (std::size_t length = 0; length <= bytes.size(); ++length) {
    auto result = test::read_all_triangles(bytes.substr(0, length), "t.obj");
    if (!result.ok()) {
      EXPECT_EQ(result.error().message.rfind("t.obj: ", 0), 0u) << result.error().message;
      continue;
    }
    ASSERT_LE(result.value().size(), kMesh.size());
    EXPECT_TRUE(std::equal(result.value().begin(), result.value().end(), kMesh.begin()));
  }
}

}  // namespace
}  // namespace grain::io
