// The same mesh through binary STL, ASCII STL, the three PLY encodings and OBJ gives identical triangles, and each
// reader's bytes_consumed() walks from the header to the end of the file.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "grain/io/mesh_reader.hpp"
#include "mesh_test_util.hpp"

namespace grain::io {
namespace {

// Coordinates with awkward decimal expansions, tiny and large magnitudes, negative zero.
std::vector<Triangle> awkward_mesh() {
  std::vector<Triangle> mesh = test::grid_triangles(9, 7, 0.1f);
  mesh.push_back({{Vec3f{1e-7f, -0.0f, 3.4e10f}, Vec3f{0.1f, 0.2f, 0.3f}, Vec3f{-123456.789f, 1.0f / 3.0f, 2.5e-30f}}});
  mesh.push_back({{Vec3f{std::nextafter(1.0f, 2.0f), 16777217.0f, -7.0f}, Vec3f{0.1f, 0.2f, 0.3f},
                   Vec3f{1e-7f, -0.0f, 3.4e10f}}});
  return mesh;
}

bool same_bits(const std::vector<Triangle>& a, const std::vector<Triangle>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) {
        if (std::bit_cast<std::uint32_t>(a[i].v[c][k]) != std::bit_cast<std::uint32_t>(b[i].v[c][k])) return false;
      }
    }
  }
  return true;
}

// Every format the readers take, with a file name of its extension.
struct FormatCase {
  MeshFormat format;
  const char* name;
};
constexpr FormatCase kFormatCases[] = {{MeshFormat::StlBinary, "m.stl"}, {MeshFormat::StlAscii, "m.stl"},
                                       {MeshFormat::PlyAscii, "m.ply"},  {MeshFormat::PlyBinaryLittleEndian, "m.ply"},
                                       {MeshFormat::PlyBinaryBigEndian, "m.ply"}, {MeshFormat::Obj, "m.obj"}};

TEST(MeshFormatsAgree, EveryFormatGivesTheSameFloatBits) {
  const auto mesh = awkward_mesh();
  for (const auto& c : kFormatCases) {
    const std::string bytes = test::encode_triangles(mesh, c.format);
    auto reader = open_mesh_reader(test::byte_span(bytes), c.name);
    ASSERT_TRUE(reader.ok()) << reader.error().message;
    EXPECT_EQ(reader.value()->format(), c.format);
    EXPECT_TRUE(same_bits(read_ok(bytes, c.name), mesh)) << mesh_format_name(c.format);
  }
}

TEST(MeshFormatsAgree, TextCoordinatesRoundTripRandomFloatsExactly) {
  // Random finite floats of every magnitude, printed with 9 digits (OBJ) and shortest round-trip digits (PLY).
  std::vector<Vec3f> points;
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  while (points.size() < 30000) {
    Vec3f p;
    for (int k = 0; k < 3; ++k) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      float f = std::bit_cast<float>(static_cast<std::uint32_t>(state >> 32));
      if (!std::isfinite(f)) f = 1.5f;
      p[k] = f;
    }
    points.push_back(p);
  }
  std::string obj;
  std::string ply = "ply\nformat ascii 1.0\nelement vertex " + std::to_string(points.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(points.size() / 3) + "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3f& p : points) {
    char line[128];
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", double(p.x), double(p.y), double(p.z));
    obj += line;
    for (int k = 0; k < 3; ++k) {
      char text[32];
      ply.append(text, std::to_chars(text, text + sizeof text, p[k]).ptr);
      ply += k < 2 ? ' ' : '\n';
    }
  }
  std::vector<Triangle> expected;
  for (std::size_t i = 0; i + 2 < points.size(); i += 3) {
    obj += "f " + std::to_string(i + 1) + " " + std::to_string(i + 2) + " " + std::to_string(i + 3) + "\n";
    ply += "3 " + std::to_string(i) + " " + std::to_string(i + 1) + " " + std::to_string(i + 2) + "\n";
    expected.push_back({{points[i], points[i + 1], points[i + 2]}});
  }
  EXPECT_TRUE(same_bits(read_ok(obj, "r.obj"), expected));
  EXPECT_TRUE(same_bits(read_ok(ply, "r.ply"), expected));
}

// Scaling happens in double on the value the file holds: a float for binary files, the printed decimal for text
// files (not the same number). Each family agrees exactly; across families they differ by at most one float ulp.
TEST(MeshFormatsAgree, InchScalingAgreesWithinEachFamilyOfFormats) {
  const auto mesh = awkward_mesh();
  MeshReadOptions inches;
  inches.unit = LengthUnit::Inch;
  const auto binary = read_ok(test::encode_triangles(mesh, MeshFormat::StlBinary), "m.stl", inches);
  EXPECT_TRUE(same_bits(read_ok(test::encode_triangles(mesh, MeshFormat::PlyBinaryBigEndian), "m.ply", inches), binary));
  EXPECT_TRUE(same_bits(read_ok(test::encode_triangles(mesh, MeshFormat::PlyBinaryLittleEndian), "m.ply", inches), binary));
  const auto text = read_ok(test::encode_triangles(mesh, MeshFormat::StlAscii), "m.stl", inches);
  EXPECT_TRUE(same_bits(read_ok(test::encode_triangles(mesh, MeshFormat::Obj), "m.obj", inches), text));
  EXPECT_TRUE(same_bits(read_ok(test::encode_triangles(mesh, MeshFormat::PlyAscii), "m.ply", inches), text));
  ASSERT_EQ(text.size(), binary.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      for (int k = 0; k < 3; ++k) {
        const float a = text[i].v[c][k];
        const float b = binary[i].v[c][k];
        EXPECT_TRUE(a == b || std::nextafter(a, b) == b) << a << " vs " << b;
      }
    }
  }
}

TEST(MeshFormatsAgree, BytesConsumedGrowsWithEveryChunkToTheEndOfTheFile) {
  const auto mesh = test::grid_triangles(40, 40, 0.1f);  // 3200 triangles
  for (const auto& c : kFormatCases) {
    const std::string bytes = test::encode_triangles(mesh, c.format);
    auto reader = open_mesh_reader(test::byte_span(bytes), c.name);
    ASSERT_TRUE(reader.ok()) << reader.error().message;
    std::vector<Triangle> chunk(100);
    std::uint64_t previous = reader.value()->bytes_consumed();
    int grew = 0;
    for (;;) {
      auto n = reader.value()->read(chunk);
      ASSERT_TRUE(n.ok()) << n.error().message;
      const std::uint64_t now = reader.value()->bytes_consumed();
      EXPECT_GE(now, previous) << mesh_format_name(c.format);
      EXPECT_LE(now, bytes.size()) << mesh_format_name(c.format);
      grew += now > previous ? 1 : 0;
      previous = now;
      if (n.value() == 0) break;
    }
    EXPECT_EQ(previous, bytes.size()) << mesh_format_name(c.format);
    EXPECT_GE(grew, 10) << mesh_format_name(c.format) << ": progress in steps of a chunk, not all at the end";
  }
}

}  // namespace
}  // namespace grain::io
