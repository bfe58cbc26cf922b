// Small, simple writers of every mesh format the readers accept (independent of grain's own writers), and a
// helper that reads a whole mesh through grain::io. For tests only.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/io/mesh_reader.hpp"

namespace grain::test {

/// A mesh as shared vertices and triangles of 0-based indices.
struct IndexedMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> faces;
};

/// Shares corners with identical coordinates (same float bits); keeps the triangle order and corner order.
IndexedMesh index_triangles(std::span<const Triangle> triangles);
/// The triangles of an indexed mesh.
std::vector<Triangle> triangles_of(const IndexedMesh& mesh);

/// The bytes of a file in the given format. Text formats print floats with 9 significant digits (exact for float).
/// STL formats write the triangles of the mesh; PLY and OBJ write it indexed.
std::string encode_mesh(const IndexedMesh& mesh, io::MeshFormat format);
std::string encode_triangles(std::span<const Triangle> triangles, io::MeshFormat format);

/// Writes bytes to a file (test fixtures; not through AtomicFile). Fails the current test on error.
void write_bytes(const std::filesystem::path& path, std::string_view bytes);
/// Reads a whole file; empty when it cannot be read.
std::string read_bytes(const std::filesystem::path& path);
/// write_bytes(path, encode_triangles(triangles, format)).
void write_mesh(const std::filesystem::path& path, std::span<const Triangle> triangles, io::MeshFormat format);

/// Every triangle of a mesh file (or of bytes in memory named `name`), read in chunks of 1000.
Result<std::vector<Triangle>> read_all_triangles(const std::filesystem::path& path,
                                                 const io::MeshReadOptions& options = {});
Result<std::vector<Triangle>> read_all_triangles(std::string_view bytes, const std::string& name,
                                                 const io::MeshReadOptions& options = {});

/// The view of a string as bytes.
std::span<const std::byte> byte_span(std::string_view bytes);

/// A closed axis-aligned box from `low` to `high`: 12 triangles, outward winding.
std::vector<Triangle> box_triangles(Vec3f low, Vec3f high);
/// A flat nx × ny grid of squares of side `pitch` in z = 0 with small height ripples, 2 triangles per square.
std::vector<Triangle> grid_triangles(int nx, int ny, float pitch = 0.5f);

}  // namespace grain::test
