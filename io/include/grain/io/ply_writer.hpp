// Indexed binary little-endian PLY writer with optional named per-vertex and per-face properties.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/io/atomic_file.hpp"

namespace grain::io {

/// Types an extra PLY property can have.
enum class PlyValueType { Float32, Int32 };

/// One extra property: its name in the header and its type.
struct PlyPropertySpec {
  std::string name;
  PlyValueType type = PlyValueType::Float32;
};

/// A value of an extra property; its alternative must match the declared type.
using PlyValue = std::variant<float, std::int32_t>;

struct PlyWriteOptions {
  std::uint64_t vertex_count = 0;  ///< vertices that will be written, exactly
  std::uint64_t face_count = 0;    ///< triangles that will be written, exactly
  /// After x y z (float, mm), in this order; e.g. {"height", Float32}, or nx ny nz for normals.
  std::vector<PlyPropertySpec> vertex_properties;
  /// After vertex_indices, in this order; e.g. {"region", Int32}.
  std::vector<PlyPropertySpec> face_properties;
  /// Header comment lines (no newlines), after "comment made by grain".
  std::vector<std::string> comments;
};

/// Writes `format binary_little_endian 1.0` with `element vertex N` (float x y z + extras) and `element face M`
/// (`list uchar int vertex_indices`, or `uint` when N exceeds 2^31-1, + extras). All vertices come first, then all
/// faces. finish() checks that exactly the declared counts were written; only then does the file appear at the
/// path (AtomicFile). Errors are sticky. Memory: a fixed ~1 MB encode buffer. Not thread-safe.
class PlyWriter {
 public:
  /// Errors: InvalidArgument (empty, duplicate, x/y/z or whitespace-containing property names; a comment with a
  /// newline), TooLarge (vertex_count > 2^32), Io.
  static Result<PlyWriter> create(const std::filesystem::path& path, PlyWriteOptions options);

  PlyWriter(PlyWriter&&) noexcept = default;
  PlyWriter& operator=(PlyWriter&&) noexcept = default;

  /// Appends one vertex. `values` holds one value per declared vertex property, of the declared type.
  /// Errors: InvalidArgument (wrong number or type of values, more vertices than declared), Io.
  Status write_vertex(Vec3f position, std::span<const PlyValue> values = {});
  /// Appends one triangle of 0-based vertex indices, after all vertices. Errors: InvalidArgument (an index not
  /// below vertex_count, vertices still missing, more faces than declared, wrong values), Io.
  Status write_face(std::array<std::uint32_t, 3> indices, std::span<const PlyValue> values = {});
  /// Checks the counts, flushes and publishes the file. Errors: InvalidArgument (counts short), Io.
  Status finish();

  std::uint64_t vertices_written() const { return vertices_; }
  std::uint64_t faces_written() const { return faces_; }
  const std::filesystem::path& path() const { return file_.path(); }

 private:
  PlyWriter(AtomicFile file, PlyWriteOptions options);
  Status put_values(std::span<const PlyValue> values, const std::vector<PlyPropertySpec>& specs, const char* what);
  void put_bytes(const void* data, std::size_t size);
  Status flush();
  Status fail(ErrorCode code, const std::string& reason);

  AtomicFile file_;
  PlyWriteOptions options_;
  std::vector<std::byte> buffer_;
  std::uint64_t vertices_ = 0;
  std::uint64_t faces_ = 0;
  Status status_;
  bool finished_ = false;
};

}  // namespace grain::io
