// Test mesh writers for STL (binary, ASCII), PLY (ascii, binary LE/BE) and OBJ, and whole-mesh reading.
#include "support/mesh_files.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <tuple>

namespace grain::test {

namespace {

std::string number(float value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", static_cast<double>(value));
  return text;
}

std::string point(Vec3f p) { return number(p.x) + " " + number(p.y) + " " + number(p.z); }

template <class T>
void append(std::string& out, T value, bool big_endian) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (big_endian == (std::endian::native == std::endian::little)) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  out.append(bytes, sizeof(T));
}

std::string stl_binary(std::span<const Triangle> triangles) {
  std::string out = "test mesh";
  out.resize(80, ' ');
  append(out, static_cast<std::uint32_t>(triangles.size()), false);
  for (const Triangle& t : triangles) {
    const Vec3d n = triangle_normal(t);
    for (int i = 0; i < 3; ++i) append(out, static_cast<float>(n[i]), false);
    for (const Vec3f& v : t.v) {
      for (int i = 0; i < 3; ++i) append(out, v[i], false);
    }
    append(out, std::uint16_t{0}, false);
  }
  return out;
}

std::string stl_ascii(std::span<const Triangle> triangles) {
  std::string out = "solid test\n";
  for (const Triangle& t : triangles) {
    const Vec3d n = triangle_normal(t);
    out += "  facet normal " + point(vec_cast<float>(n)) + "\n    outer loop\n";
    for (const Vec3f& v : t.v) out += "      vertex " + point(v) + "\n";
    out += "    endloop\n  endfacet\n";
  }
  return out + "endsolid test\n";
}

std::string ply_header(const IndexedMesh& mesh, std::string_view format) {
  return "ply\nformat " + std::string(format) + " 1.0\ncomment test mesh\nelement vertex " +
         std::to_string(mesh.vertices.size()) + "\nproperty float x\nproperty float y\nproperty float z\n" +
         "element face " + std::to_string(mesh.faces.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string ply_ascii(const IndexedMesh& mesh) {
  std::string out = ply_header(mesh, "ascii");
  for (const Vec3f& v : mesh.vertices) out += point(v) + "\n";
  for (const auto& f : mesh.faces) {
    out += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + "\n";
  }
  return out;
}

std::string ply_binary(const IndexedMesh& mesh, bool big_endian) {
  std::string out = ply_header(mesh, big_endian ? "binary_big_endian" : "binary_little_endian");
  for (const Vec3f& v : mesh.vertices) {
    for (int i = 0; i < 3; ++i) append(out, v[i], big_endian);
  }
  for (const auto& f : mesh.faces) {
    append(out, std::uint8_t{3}, big_endian);
    for (const std::uint32_t index : f) append(out, static_cast<std::int32_t>(index), big_endian);
  }
  return out;
}

std::string obj(const IndexedMesh& mesh) {
  std::string out = "# test mesh\n";
  for (const Vec3f& v : mesh.vertices) out += "v " + point(v) + "\n";
  for (const auto& f : mesh.faces) {
    out += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " + std::to_string(f[2] + 1) + "\n";
  }
  return out;
}

Result<std::vector<Triangle>> drain(Result<std::unique_ptr<io::MeshReader>> opened) {
  if (!opened.ok()) return opened.error();
  io::MeshReader& reader = *opened.value();
  std::vector<Triangle> all;
  std::vector<Triangle> chunk(1000);
  for (;;) {
    auto n = reader.read(chunk);
    if (!n.ok()) return n.error();
    if (n.value() == 0) return all;
    all.insert(all.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(n.value()));
  }
}

}  // namespace

IndexedMesh index_triangles(std::span<const Triangle> triangles) {
  IndexedMesh mesh;
  std::map<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>, std::uint32_t> ids;
  for (const Triangle& t : triangles) {
    std::array<std::uint32_t, 3> face{};
    for (std::size_t c = 0; c < 3; ++c) {
      const Vec3f v = t.v[c];
      const auto key = std::make_tuple(std::bit_cast<std::uint32_t>(v.x), std::bit_cast<std::uint32_t>(v.y),
                                       std::bit_cast<std::uint32_t>(v.z));
      auto [it, inserted] = ids.emplace(key, static_cast<std::uint32_t>(mesh.vertices.size()));
      if (inserted) mesh.vertices.push_back(v);
      face[c] = it->second;
    }
    mesh.faces.push_back(face);
  }
  return mesh;
}

std::vector<Triangle> triangles_of(const IndexedMesh& mesh) {
  std::vector<Triangle> out;
  out.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) out.push_back({{mesh.vertices[f[0]], mesh.vertices[f[1]], mesh.vertices[f[2]]}});
  return out;
}

std::string encode_mesh(const IndexedMesh& mesh, io::MeshFormat format) {
  switch (format) {
    case io::MeshFormat::StlBinary: return stl_binary(triangles_of(mesh));
    case io::MeshFormat::StlAscii: return stl_ascii(triangles_of(mesh));
    case io::MeshFormat::PlyAscii: return ply_ascii(mesh);
    case io::MeshFormat::PlyBinaryLittleEndian: return ply_binary(mesh, false);
    case io::MeshFormat::PlyBinaryBigEndian: return ply_binary(mesh, true);
    case io::MeshFormat::Obj: return obj(mesh);
    case io::MeshFormat::BodyList: break;  // a list names files; it holds no mesh
  }
  return {};
}

std::string encode_triangles(std::span<const Triangle> triangles, io::MeshFormat format) {
  if (format == io::MeshFormat::StlBinary) return stl_binary(triangles);
  if (format == io::MeshFormat::StlAscii) return stl_ascii(triangles);
  return encode_mesh(index_triangles(triangles), format);
}

void write_bytes(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  ASSERT_TRUE(out.good()) << "cannot write test file " << path;
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_mesh(const std::filesystem::path& path, std::span<const Triangle> triangles, io::MeshFormat format) {
  write_bytes(path, encode_triangles(triangles, format));
}

Result<std::vector<Triangle>> read_all_triangles(const std::filesystem::path& path,
                                                 const io::MeshReadOptions& options) {
  return drain(io::open_mesh_reader(path, options));
}

Result<std::vector<Triangle>> read_all_triangles(std::string_view bytes, const std::string& name,
                                                 const io::MeshReadOptions& options) {
  return drain(io::open_mesh_reader(byte_span(bytes), name, options));
}

std::span<const std::byte> byte_span(std::string_view bytes) {
  return std::as_bytes(std::span<const char>(bytes.data(), bytes.size()));
}

std::vector<Triangle> box_triangles(Vec3f lo, Vec3f hi) {
  const Vec3f c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                      {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  static constexpr int kQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                       {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  std::vector<Triangle> out;
  for (const auto& q : kQuads) {
    out.push_back({{c[q[0]], c[q[1]], c[q[2]]}});
    out.push_back({{c[q[0]], c[q[2]], c[q[3]]}});
  }
  return out;
}

std::vector<Triangle> grid_triangles(int nx, int ny, float pitch) {
  auto at = [pitch](int i, int j) {
    const float x = static_cast<float>(i) * pitch;
    const float y = static_cast<float>(j) * pitch;
    return Vec3f{x, y, 0.01f * std::sin(x) * std::cos(y)};
  };
  std::vector<Triangle> out;
  out.reserve(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * 2);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      out.push_back({{at(i, j), at(i + 1, j), at(i + 1, j + 1)}});
      out.push_back({{at(i, j), at(i + 1, j + 1), at(i, j + 1)}});
    }
  }
  return out;
}

}  // namespace grain::test
