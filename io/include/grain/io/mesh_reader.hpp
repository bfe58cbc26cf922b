// Pull-based mesh readers: STL (binary and ASCII), PLY (ascii, binary LE/BE) and OBJ, a chunk of triangles per call.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain::io {

enum class MeshFormat { StlBinary, StlAscii, PlyAscii, PlyBinaryLittleEndian, PlyBinaryBigEndian, Obj, BodyList };

/// "stl-binary", "stl-ascii", "ply-ascii", "ply-binary-le", "ply-binary-be", "obj", "bodies".
std::string_view mesh_format_name(MeshFormat format);

/// Length unit of the input file; coordinates are scaled to mm on read.
enum class LengthUnit { Millimetre, Inch, Metre };

/// Parses "mm", "in" or "m".
std::optional<LengthUnit> parse_length_unit(std::string_view text);
/// Millimetres per unit: 1, 25.4, 1000.
double millimetres_per(LengthUnit unit);

struct MeshReadOptions {
  LengthUnit unit = LengthUnit::Millimetre;
  /// false: a non-finite coordinate is an error; true: its triangle is dropped and counted.
  bool drop_nonfinite = false;
};

/// Counts a reader gathers while it reads; complete once read() has returned 0.
struct MeshReadStats {
  std::uint64_t triangles = 0;             ///< triangles handed out
  std::uint64_t nonfinite_dropped = 0;     ///< triangles dropped for NaN/Inf (drop_nonfinite only)
  std::uint64_t polygons_triangulated = 0; ///< faces with more than 3 corners, fan-triangulated
  std::uint64_t vertices = 0;              ///< vertex records in an indexed file (PLY, OBJ); 0 for STL
};

/// A streaming reader. Not thread-safe; one reader per thread.
/// Memory: STL readers use a fixed buffer; PLY and OBJ keep the vertex positions (12 B each) and a fixed buffer.
class MeshReader {
 public:
  virtual ~MeshReader() = default;

  /// Fills the front of `out` with the next triangles (positions in mm) and returns how many were written:
  /// at least 1 while triangles remain, 0 at the end of the input. An error is sticky: later calls return it again.
  virtual Result<std::size_t> read(std::span<Triangle> out) = 0;

  /// The face group of each triangle the last read() returned (an index into group_names()), or empty for a file
  /// without groups (binary STL, a PLY without face groups). OBJ: the name on the last `g` or `usemtl` line before
  /// the face (the names of a `g` line joined by a space); ASCII STL: the name of the `solid` holding the facet; PLY:
  /// the face's scalar `group` property in decimal ("3"), else its `red`, `green`, `blue` colour as "#rrggbb" (float
  /// components in [0, 1]), and "" for triangle strips. Faces before any name are in the group "".
  std::span<const std::uint32_t> last_groups() const { return last_groups_; }
  /// The groups named so far, in the order they first appeared.
  const std::vector<std::string>& group_names() const { return group_names_; }

  /// Triangles the file declares, where the format says so before the data (binary STL); nullopt otherwise.
  virtual std::optional<std::uint64_t> declared_triangles() const = 0;

  /// Bytes of the input parsed so far (the offset of the next unparsed byte, at most the input's size), for
  /// progress reports. Never decreases. Cheap (no I/O).
  virtual std::uint64_t bytes_consumed() const = 0;

  MeshFormat format() const { return format_; }
  const MeshReadStats& stats() const { return stats_; }
  /// The name used in messages (the path, or the name given for an in-memory buffer).
  const std::string& source_name() const { return source_name_; }

 protected:
  MeshReader(MeshFormat format, std::string source_name) : format_(format), source_name_(std::move(source_name)) {}
  /// The id of group `name`, added when new.
  std::uint32_t group_id(std::string_view name);
  MeshReadStats stats_;
  std::vector<std::uint32_t> last_groups_;
  std::vector<std::string> group_names_;

 private:
  MeshFormat format_;
  std::string source_name_;
  std::unordered_map<std::string, std::uint32_t> group_ids_;
};

/// Opens a mesh file, choosing the format from its bytes: "ply" magic for PLY; OBJ for .obj files; binary STL when
/// the size invariant 84 + 50·n == file size holds (n = uint32 at byte 80; never decided by a leading "solid");
/// else ASCII STL when the text begins with "solid" (after whitespace). A .stl file that is neither says why it is
/// not binary (declared count, the byte and facet where it ends) and that it is not ASCII.
///
/// What each reader accepts (anything else is an error, see below):
/// - ASCII STL: one or more `solid [name]` ... `endsolid [name]` blocks, keywords in any case, names of any bytes;
///   each facet exactly `facet normal n n n / outer loop / vertex x y z ×3 / endloop / endfacet`.
/// - PLY ascii/binary_little_endian/binary_big_endian 1.0: vertex x, y, z of any scalar type; `face` with a
///   `vertex_indices` (or `vertex_index`) list of integers, polygons fan-triangulated; `tristrips` with -1
///   restarts and alternate winding (triangles with a repeated corner are not emitted); a face's scalar `group`, or
///   `red`, `green` and `blue`, name its group (last_groups()); other elements and properties skipped. The vertex
///   element must precede faces and strips. ASCII records are one per line.
/// - OBJ: `v x y z [w]` (or `v x y z r g b`), `f` corners as v, v/t, v//n or v/t/n, negative indices relative to
///   the vertices read so far, polygons fan-triangulated, `\` line continuations; `g` and `usemtl` name the faces'
///   group (last_groups()); vn, vt, vp, o, s, mtllib, l, p, # and display attributes skipped. A face may only use
///   vertices defined before it: a forward reference is an error naming the line. Free-form geometry (curv, surf, ...) is Unsupported.
///
/// Errors never crash and never allocate from an unchecked count: Io (missing, unreadable, a directory; message
/// names the path), Malformed ("FILE: byte N: reason" for binary data, "FILE: line N: reason" for text; includes
/// empty files, truncation, counts beyond the bytes present, NaN/Inf coordinates unless drop_nonfinite, indices
/// out of range, faces with fewer than 3 corners), Unsupported (unknown format). Empty but valid files (an 84-byte
/// binary STL, `solid x endsolid x`, a PLY without faces) read as 0 triangles.
Result<std::unique_ptr<MeshReader>> open_mesh_reader(const std::filesystem::path& path,
                                                     const MeshReadOptions& options = {});

/// A body list (a `.bodies` file): a part given as separate mesh files, one named body each. Text, one body a line:
/// `NAME=PATH` (both trimmed of spaces; PATH relative to the list's folder unless absolute); blank lines and lines
/// starting with `#` are skipped; names are unique and not empty. open_mesh_reader() reads the bodies in turn as
/// one mesh (each in its own format, with the list's options; a body may not be a list), and every triangle's
/// group (last_groups()) is its body's name, so `group:NAME` masks select bodies. bytes_consumed() counts the
/// bodies' bytes.
struct MeshBody {
  std::string name;
  std::filesystem::path path;
};
inline constexpr std::uint64_t kMaxBodyListBytes = std::uint64_t{1} << 20;
/// Whether `path` names a body list (its extension is .bodies).
bool is_body_list(const std::filesystem::path& path);
/// Parses a body list's text; relative paths are taken from `folder`. Errors: Malformed naming `list_name` and the
/// line (no '=', an empty name or path, a name given twice, a NUL byte), or a list without bodies.
Result<std::vector<MeshBody>> parse_body_list(std::string_view text, const std::string& list_name,
                                              const std::filesystem::path& folder);
/// Reads and parses a body list file. Errors: Io naming the path, TooLarge (over kMaxBodyListBytes), those of
/// parse_body_list().
Result<std::vector<MeshBody>> read_body_list(const std::filesystem::path& path);
/// The files a mesh input is read from: the file itself, and for a body list each body's file after it (what a
/// content hash of the input must cover). Errors: those of read_body_list().
Result<std::vector<std::filesystem::path>> mesh_input_files(const std::filesystem::path& path);

/// The same over bytes in memory (tests, fuzzing; safe on hostile bytes); `name` is used in messages and its
/// extension guides detection. The bytes must outlive the reader. A file is read with read() into one 4 MiB buffer.
Result<std::unique_ptr<MeshReader>> open_mesh_reader(std::span<const std::byte> bytes, std::string name,
                                                     const MeshReadOptions& options = {});

}  // namespace grain::io
