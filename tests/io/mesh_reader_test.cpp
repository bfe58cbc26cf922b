// open_mesh_reader: paths that cannot be read, units, format names, and files read the same as memory.
#include "grain/io/mesh_reader.hpp"

#include <sys/stat.h>
#include <algorithm>
#include <cmath>
#include <unistd.h>

#include "mesh_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::io {
namespace {

TEST(MeshReader, NonexistentPathIsAnIoErrorNamingThePath) {
  test::ScratchDir dir;
  auto reader = open_mesh_reader(dir / "missing.stl");
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.error().code, ErrorCode::Io);
  EXPECT_NE(reader.error().message.find((dir / "missing.stl").string()), std::string::npos);
}

TEST(MeshReader, DirectoryIsAnIoErrorNamingThePath) {
  test::ScratchDir dir;
  auto reader = open_mesh_reader(dir.path());
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.error().code, ErrorCode::Io);
  EXPECT_NE(reader.error().message.find(dir.path().string() + ": is a directory"), std::string::npos)
      << reader.error().message;
}

// A body list reads its bodies in turn, each in its own format, every triangle in its body's group; a missing
// body names its file, a list inside a list is refused.
TEST(MeshReader, ABodyListReadsItsBodiesAsGroups) {
  test::ScratchDir dir;
  const auto box = test::box_triangles({0, 0, 0}, {1, 1, 1});
  const auto other = test::box_triangles({2, 0, 0}, {3, 1, 1});
  test::write_mesh(dir / "a.stl", box, MeshFormat::StlBinary);
  std::filesystem::create_directories(dir / "sub");
  test::write_mesh(dir / "sub" / "b.ply", other, MeshFormat::PlyAscii);
  test::write_bytes(dir / "part.bodies", "lid=a.stl\nbase = sub/b.ply\n");
  auto reader = open_mesh_reader(dir / "part.bodies");
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader.value()->format(), MeshFormat::BodyList);
  std::vector<Triangle> out(5), all;
  std::vector<std::string> groups;
  for (;;) {
    auto n = reader.value()->read(out);
    ASSERT_TRUE(n.ok()) << n.error().message;
    if (n.value() == 0) break;
    ASSERT_EQ(reader.value()->last_groups().size(), n.value());
    for (std::size_t k = 0; k < n.value(); ++k) {
      all.push_back(out[k]);
      groups.push_back(reader.value()->group_names().at(reader.value()->last_groups()[k]));
    }
  }
  ASSERT_EQ(all.size(), box.size() + other.size());
  EXPECT_TRUE(std::equal(box.begin(), box.end(), all.begin()));
  EXPECT_EQ(std::count(groups.begin(), groups.end(), "lid"), static_cast<long>(box.size()));
  EXPECT_EQ(groups.back(), "base");
  EXPECT_EQ(reader.value()->bytes_consumed(), std::filesystem::file_size(dir / "a.stl") +
                                                  std::filesystem::file_size(dir / "sub" / "b.ply"));
  auto files = mesh_input_files(dir / "part.bodies");
  ASSERT_TRUE(files.ok());
  EXPECT_EQ(files.value().size(), 3u);

  test::write_bytes(dir / "missing.bodies", "lid=a.stl\nbase=gone.stl\n");
  auto missing = open_mesh_reader(dir / "missing.bodies");
  ASSERT_TRUE(missing.ok());
  Result<std::size_t> n = std::size_t{1};
  while (n.ok() && n.value() > 0) n = missing.value()->read(out);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.error().message.find((dir / "gone.stl").string()), std::string::npos) << n.error().message;
  test::write_bytes(dir / "nested.bodies", "inner=part.bodies\n");
  auto nested = open_mesh_reader(dir / "nested.bodies");
  ASSERT_TRUE(nested.ok());
  auto refused = nested.value()->read(out);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("is itself a body list"), std::string::npos) << refused.error().message;
}

TEST(MeshReader, UnreadableFileIsAnIoError) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  test::ScratchDir dir;
  test::write_mesh(dir / "locked.stl", test::box_triangles({0, 0, 0}, {1, 1, 1}), MeshFormat::StlBinary);
  ASSERT_EQ(::chmod((dir / "locked.stl").c_str(), 0), 0);
  auto reader = open_mesh_reader(dir / "locked.stl");
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.error().code, ErrorCode::Io);
  EXPECT_NE(reader.error().message.find("locked.stl"), std::string::npos);
}

TEST(MeshReader, FileReadsTheSameAsMemoryForEveryFormat) {
  test::ScratchDir dir;
  const auto grid = test::grid_triangles(40, 30);
  for (MeshFormat format : {MeshFormat::StlBinary, MeshFormat::StlAscii, MeshFormat::PlyAscii,
                            MeshFormat::PlyBinaryLittleEndian, MeshFormat::PlyBinaryBigEndian, MeshFormat::Obj}) {
    const std::string name = format == MeshFormat::Obj ? "m.obj" : format >= MeshFormat::PlyAscii ? "m.ply" : "m.stl";
    const std::string bytes = test::encode_triangles(grid, format);
    test::write_bytes(dir / name, bytes);
    auto from_file = test::read_all_triangles(dir / name);
    ASSERT_TRUE(from_file.ok()) << from_file.error().message;
    EXPECT_EQ(from_file.value(), read_ok(bytes, name)) << mesh_format_name(format);
    EXPECT_EQ(from_file.value(), grid) << mesh_format_name(format);
  }
}

TEST(MeshReader, FilesLargerThanTheReadBufferReadTheSameAsMemory) {
  // Over 4 MiB in every format, so tokens, records and facets straddle the file reader's buffer refills: each
  // format's grid sized from a small one's bytes per triangle to about 5 MiB (no larger: the sanitizer build parses
  // every byte slowly).
  test::ScratchDir dir;
  for (MeshFormat format : {MeshFormat::StlBinary, MeshFormat::StlAscii, MeshFormat::PlyAscii,
                            MeshFormat::PlyBinaryLittleEndian, MeshFormat::PlyBinaryBigEndian, MeshFormat::Obj}) {
    const std::string name = format == MeshFormat::Obj ? "m.obj" : format >= MeshFormat::PlyAscii ? "m.ply" : "m.stl";
    const double per_triangle = static_cast<double>(test::encode_triangles(test::grid_triangles(50, 50, 0.37f), format).size()) / 5000.0;
    const int side = static_cast<int>(std::ceil(std::sqrt((5u << 20) / per_triangle / 2)));
    const auto grid = test::grid_triangles(side, side, 0.37f);
    const std::string bytes = test::encode_triangles(grid, format);
    ASSERT_GT(bytes.size(), std::size_t{4} << 20) << mesh_format_name(format);
    test::write_bytes(dir / name, bytes);
    auto from_file = test::read_all_triangles(dir / name);
    ASSERT_TRUE(from_file.ok()) << from_file.error().message;
    EXPECT_TRUE(from_file.value() == grid) << mesh_format_name(format);
  }
}

TEST(MeshReader, ParsesLengthUnits) {
  EXPECT_EQ(parse_length_unit("mm"), LengthUnit::Millimetre);
  EXPECT_EQ(parse_length_unit("in"), LengthUnit::Inch);
  EXPECT_EQ(parse_length_unit("m"), LengthUnit::Metre);
  EXPECT_FALSE(parse_length_unit("ft").has_value());
  EXPECT_EQ(millimetres_per(LengthUnit::Inch), 25.4);
  EXPECT_EQ(millimetres_per(LengthUnit::Metre), 1000.0);
  EXPECT_EQ(millimetres_per(LengthUnit::Millimetre), 1.0);
}

TEST(MeshReader, NamesFormats) {
  EXPECT_EQ(mesh_format_name(MeshFormat::StlBinary), "stl-binary");
  EXPECT_EQ(mesh_format_name(MeshFormat::PlyBinaryBigEndian), "ply-binary-be");
  EXPECT_EQ(mesh_format_name(MeshFormat::Obj), "obj");
}

TEST(MeshReader, InchesScaleBy25Point4InEveryFormat) {
  const auto box = test::box_triangles({0.1f, 0.2f, 0.3f}, {1.5f, 2.5f, 3.5f});
  MeshReadOptions inches;
  inches.unit = LengthUnit::Inch;
  for (MeshFormat format : {MeshFormat::StlBinary, MeshFormat::StlAscii, MeshFormat::PlyAscii,
                            MeshFormat::PlyBinaryLittleEndian, MeshFormat::Obj}) {
    const std::string name = format == MeshFormat::Obj ? "m.obj" : format >= MeshFormat::PlyAscii ? "m.ply" : "m.stl";
    const auto t = read_ok(test::encode_triangles(box, format), name, inches);
    ASSERT_EQ(t.size(), box.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      for (std::size_t c = 0; c < 3; ++c) {
        for (int a = 0; a < 3; ++a) {
          EXPECT_EQ(t[i].v[c][a], static_cast<float>(static_cast<double>(box[i].v[c][a]) * 25.4))
              << mesh_format_name(format);
        }
      }
    }
  }
}

}  // namespace
}  // namespace grain::io
