// `grain gen` and `grain inspect` end to end: generated parts are what they claim, inspect agrees with OpenMesh.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <string>

#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

using OpenMeshTriMesh = OpenMesh::TriMesh_ArrayKernelT<>;

nlohmann::json inspect_json(const std::filesystem::path& file, const std::string& extra = "") {
  const auto out = run_grain_stdout("inspect --json " + extra + " '" + file.string() + "'");
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return nlohmann::json::parse(out.output, nullptr, /*allow_exceptions=*/false);
}

std::filesystem::path gen_part(const ScratchDir& dir, const std::string& shape, double edge) {
  const auto path = dir / (shape + ".stl");
  const auto out = run_grain("gen part --shape " + shape + " --edge " + std::to_string(edge) + " -o '" +
                             path.string() + "'");
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return path;
}

struct OpenMeshCounts {
  std::size_t faces = 0;
  std::size_t vertices = 0;
};

OpenMeshCounts read_with_openmesh(const std::filesystem::path& file) {
  OpenMeshTriMesh mesh;
  OpenMesh::IO::Options options;
  EXPECT_TRUE(OpenMesh::IO::read_mesh(mesh, file.string(), options)) << file;
  return {mesh.n_faces(), mesh.n_vertices()};
}

TEST(GenPart, BoxIsAClosedManifoldSphere) {
  ScratchDir dir;
  const auto j = inspect_json(gen_part(dir, "box", 2.0));
  EXPECT_EQ(j["boundary_edges"], 0);
  EXPECT_EQ(j["nonmanifold_edges"], 0);
  EXPECT_EQ(j["orientation_inconsistent_edges"], 0);
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["euler_characteristic"], 2);
  EXPECT_EQ(j["degenerate_triangles"], 0);
}

TEST(GenPart, OctantIsOneDiscOnTheSphere) {
  ScratchDir dir;
  const auto j = inspect_json(gen_part(dir, "octant", 1.0));
  EXPECT_EQ(j["boundary_loops"], 1);
  EXPECT_EQ(j["nonmanifold_edges"], 0);
  EXPECT_EQ(j["euler_characteristic"], 1);
  EXPECT_NEAR(j["bbox_max"][2].get<double>(), 25.0, 1e-4);
  EXPECT_LE(j["edge_length_max_mm"].get<double>(), 1.5);
}

TEST(GenPart, PanelIsOneDiscOpenAtTheBottom) {
  ScratchDir dir;
  const auto j = inspect_json(gen_part(dir, "panel", 2.0));
  EXPECT_EQ(j["boundary_loops"], 1);
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["nonmanifold_edges"], 0);
  EXPECT_EQ(j["euler_characteristic"], 1);
  EXPECT_NEAR(j["bbox_min"][2].get<double>(), 0.0, 1e-6);
  EXPECT_GT(j["bbox_max"][0].get<double>() - j["bbox_min"][0].get<double>(), 140.0);
}

TEST(GenPart, MissingOutputFolderFailsWithIoErrorAndWritesNothing) {
  ScratchDir dir;
  const auto out = run_grain("gen part --shape box --edge 2 -o '" + (dir / "missing" / "box.stl").string() + "'");
  EXPECT_EQ(out.exit_code, 4) << out.output;
  EXPECT_NE(out.output.find("box.stl"), std::string::npos) << out.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "missing"));
}

TEST(GenPart, EdgeOutOfRangeIsAUsageError) {
  ScratchDir dir;
  const auto out = run_grain("gen part --shape box --edge -1 -o '" + (dir / "box.stl").string() + "'");
  EXPECT_NE(out.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(dir / "box.stl"));
}

TEST(GenTexture, LeatherPngAndExrSpanZeroToOne) {
  ScratchDir dir;
  for (const std::string name : {"leather.png", "leather.exr"}) {
    const auto path = dir / name;
    const auto out = run_grain("gen texture --kind leather --size 96 --pitch 0.05 --seed 3 -o '" + path.string() + "'");
    ASSERT_EQ(out.exit_code, 0) << out.output;
    const auto j = inspect_json(path);
    EXPECT_EQ(j["width"], 96);
    EXPECT_EQ(j["height"], 96);
    EXPECT_EQ(j["min"].get<double>(), 0.0);
    EXPECT_EQ(j["max"].get<double>(), 1.0);
    EXPECT_GT(j["mean"].get<double>(), 0.05);
    EXPECT_NEAR(j["pixel_pitch_mm"].get<double>(), 0.05, 1e-9);
  }
}

TEST(GenTexture, SameSeedGivesSameBytes) {
  ScratchDir dir;
  for (const std::string name : {"a.exr", "b.exr"}) {
    ASSERT_EQ(run_grain("gen texture --kind cells --size 64 --seed 9 -o '" + (dir / name).string() + "'").exit_code, 0);
  }
  std::ifstream a(dir / "a.exr", std::ios::binary), b(dir / "b.exr", std::ios::binary);
  const std::string bytes_a{std::istreambuf_iterator<char>(a), {}}, bytes_b{std::istreambuf_iterator<char>(b), {}};
  EXPECT_FALSE(bytes_a.empty());
  EXPECT_EQ(bytes_a, bytes_b);
}

// OpenMesh welds STL corners by exact position as we do, and takes OBJ/PLY vertices as indexed.
void expect_openmesh_agrees(const std::filesystem::path& file, const std::string& extra = "") {
  const auto j = inspect_json(file, extra);
  const OpenMeshCounts om = read_with_openmesh(file);
  EXPECT_EQ(j["triangles"].get<std::size_t>(), om.faces) << file;
  EXPECT_EQ(j["vertices"].get<std::size_t>(), om.vertices) << file;
}

TEST(Inspect, AgreesWithOpenMeshOnGeneratedParts) {
  ScratchDir dir;
  for (const std::string shape : {"octant", "panel", "box"}) expect_openmesh_agrees(gen_part(dir, shape, 2.0));
}

TEST(Inspect, AgreesWithOpenMeshOnSharedMeshes) {
  if (!shared_data_dir()) GTEST_SKIP() << "../shared/data is absent";
  for (const std::string name : {"meshes/counter_mm.stl", "meshes/bwb_ascii.stl", "meshes/featuretype_inch.stl",
                                 "meshes/fandisk.obj", "meshes/cube_ascii_leading_space_crlf.stl",
                                 "meshes/cube_binary_solid_header.stl"}) {
    const auto file = shared_data_file(name);
    ASSERT_TRUE(file) << name;
    expect_openmesh_agrees(*file);
  }
}

TEST(Inspect, InchesAreScaledToMillimetres) {
  const auto file = shared_data_file("meshes/featuretype_inch.stl");
  if (!file) GTEST_SKIP() << "../shared/data is absent";
  const auto in_mm = inspect_json(*file);
  const auto in_inch = inspect_json(*file, "--units in");
  EXPECT_NEAR(in_inch["bbox_max"][0].get<double>(), 25.4 * in_mm["bbox_max"][0].get<double>(), 1e-3);
}

TEST(Inspect, TruncatedStlIsBadInputNamingFileAndByte) {
  ScratchDir dir;
  const auto part = gen_part(dir, "box", 4.0);
  std::filesystem::resize_file(part, std::filesystem::file_size(part) - 20);
  const auto out = run_grain("inspect '" + part.string() + "'");
  EXPECT_EQ(out.exit_code, 3) << out.output;
  EXPECT_NE(out.output.find(part.string() + ": byte "), std::string::npos) << out.output;
}

TEST(Inspect, MissingFileIsAnIoError) {
  ScratchDir dir;
  const auto out = run_grain("inspect '" + (dir / "nothing.stl").string() + "'");
  EXPECT_EQ(out.exit_code, 4) << out.output;
  EXPECT_NE(out.output.find("nothing.stl"), std::string::npos) << out.output;
}

}  // namespace
}  // namespace grain::test

namespace grain::test {
namespace {

// The readers refill a fixed buffer of a few MiB; a part of ~12 MB crosses many refills and the end of the file.
TEST(Inspect, ReadsFilesLargerThanTheReadBuffer) {
  ScratchDir dir;
  const auto part = gen_part(dir, "panel", 0.45);
  ASSERT_GT(std::filesystem::file_size(part), std::uintmax_t{9} << 20);
  const auto j = inspect_json(part);
  EXPECT_EQ(j["triangles"].get<std::uint64_t>() * 50 + 84, std::filesystem::file_size(part));
  EXPECT_EQ(j["boundary_loops"], 1);
}

}  // namespace
}  // namespace grain::test
