// Real meshes from ../shared/data/meshes: triangle counts, and agreement with OpenMesh's reader.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::io {
namespace {

struct RealFile {
  const char* name;
  std::uint64_t triangles;
  MeshFormat format;
};

constexpr RealFile kFiles[] = {
    {"counter_mm.stl", 83750, MeshFormat::StlBinary},
    {"bwb_ascii.stl", 4464, MeshFormat::StlAscii},
    {"featuretype_inch.stl", 3476, MeshFormat::StlBinary},
    {"fandisk.obj", 12946, MeshFormat::Obj},
    {"cube_binary_solid_header.stl", 12, MeshFormat::StlBinary},
    {"cube_ascii_leading_space_crlf.stl", 12, MeshFormat::StlAscii},
};

class RealMeshFile : public ::testing::TestWithParam<RealFile> {};

TEST_P(RealMeshFile, ReadsTheKnownTriangleCount) {
  const auto path = test::shared_data_file(std::string("meshes/") + GetParam().name);
  if (!path) GTEST_SKIP() << "shared data absent";
  auto reader = open_mesh_reader(*path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value()->format(), GetParam().format);
  std::vector<Triangle> chunk(4096);
  std::uint64_t total = 0;
  for (;;) {
    auto n = reader.value()->read(chunk);
    ASSERT_TRUE(n.ok()) << n.error().message;
    if (n.value() == 0) break;
    for (std::size_t i = 0; i < n.value(); ++i) ASSERT_TRUE(is_finite(chunk[i]));
    total += n.value();
  }
  EXPECT_EQ(total, GetParam().triangles);
  EXPECT_EQ(reader.value()->stats().triangles, GetParam().triangles);
}

TEST_P(RealMeshFile, AgreesWithOpenMeshOnTheTriangleCount) {
  const auto path = test::shared_data_file(std::string("meshes/") + GetParam().name);
  if (!path) GTEST_SKIP() << "shared data absent";
  OpenMesh::TriMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, path->string(), options));
  auto ours = test::read_all_triangles(*path);
  ASSERT_TRUE(ours.ok()) << ours.error().message;
  EXPECT_EQ(mesh.n_faces(), ours.value().size());
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealMeshFile, ::testing::ValuesIn(kFiles),
                         [](const ::testing::TestParamInfo<RealFile>& param_info) {
                           std::string name = param_info.param.name;
                           for (char& c : name) {
                             if (c == '.') c = '_';
                           }
                           return name;
                         });

TEST(RealMeshFiles, InchFileScalesBy25Point4) {
  const auto path = test::shared_data_file("meshes/featuretype_inch.stl");
  if (!path) GTEST_SKIP() << "shared data absent";
  MeshReadOptions inches;
  inches.unit = LengthUnit::Inch;
  auto raw = test::read_all_triangles(*path);
  auto scaled = test::read_all_triangles(*path, inches);
  ASSERT_TRUE(raw.ok() && scaled.ok());
  ASSERT_EQ(raw.value().size(), scaled.value().size());
  for (std::size_t i = 0; i < raw.value().size(); i += 97) {
    EXPECT_EQ(scaled.value()[i].v[1].y, static_cast<float>(static_cast<double>(raw.value()[i].v[1].y) * 25.4));
  }
}

}  // namespace
}  // namespace grain::io
