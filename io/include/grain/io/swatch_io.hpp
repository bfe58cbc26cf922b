// Swatches of mesh quilting on disk: any mesh file read as elements (its connected components), and the binary PLY
// that `grain gen swatch` and `grain quilt-elements` write.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"
#include "grain/io/mesh_reader.hpp"

namespace grain::io {

struct SwatchReadOptions {
  LengthUnit unit = LengthUnit::Millimetre;
  std::uint64_t max_triangles = std::uint64_t{1} << 24;  ///< refuse (TooLarge) a larger swatch
};

/// The header comment that records a swatch's base rectangle: `comment grain swatch base X0 Y0 X1 Y1` (mm).
inline constexpr std::string_view kSwatchBaseComment = "grain swatch base";

/// Whether `path` is a PLY whose header records a swatch base (what `grain inspect` takes as a swatch), also when that
/// comment is malformed (read_swatch() then says why). Reads only the header; false for any file it cannot read.
bool records_swatch_base(const std::filesystem::path& path);

/// Reads a swatch from any mesh file open_mesh_reader() takes: corners welded where bitwise equal, each connected
/// component one element (in the order of its first triangle), its vertices numbered in the order its triangles
/// first use them, so write_swatch() then read_swatch() gives back the same triangles and positions, bit for bit,
/// up to that numbering. The base rectangle is the one a PLY header records (kSwatchBaseComment), else the
/// bounding rectangle of the elements' projection. Memory: the mesh, about 60 B per triangle.
/// Errors: those of the reader (naming the file); Malformed when the base comment is not four finite numbers with
/// X0 < X1, Y0 < Y1 and nothing after them ("FILE: line N: ..."; checked before the mesh is read); InvalidArgument
/// when the file has no triangles; TooLarge beyond max_triangles.
Result<Swatch> read_swatch(const std::filesystem::path& path, const SwatchReadOptions& options = {});

/// The same over a file's bytes in memory (tests, fuzzing): open_mesh_reader(bytes, name) reads the mesh, and the
/// base comment is looked for in the same bytes (the header in the first 64 KiB). `name` is used in messages and
/// its extension guides format detection. Nothing is kept after the call returns; memory as for the path version.
/// Safe on hostile bytes: any input ends in a Swatch or one of the errors above, never a crash, and nothing is
/// allocated from an unchecked count (the mesh grows only with triangles present, at most max_triangles).
Result<Swatch> read_swatch(std::span<const std::byte> bytes, std::string name, const SwatchReadOptions& options = {});

/// Writes elements as a binary PLY: vertices, faces with an int `element` property (the element's index), the base
/// rectangle in the header (kSwatchBaseComment) and `comments` after it. Nothing stands at the path unless the
/// whole file was written. Errors: those of PlyWriter.
Status write_swatch(const std::filesystem::path& path, const Swatch& swatch, const std::vector<std::string>& comments = {});

/// Writes elements anywhere in space (e.g. embedded over a part) as a binary PLY like write_swatch's, without a base.
Status write_elements(const std::filesystem::path& path, std::span<const SwatchElement> elements,
                      const std::vector<std::string>& comments = {});

/// Reads any mesh file open_mesh_reader() takes and welds it exactly (the base surface of mesh quilting, held in
/// memory: about 40 B per triangle). Errors: those of the reader; InvalidArgument without triangles; TooLarge beyond
/// options.max_triangles.
Result<WeldedMesh> read_welded_mesh(const std::filesystem::path& path, const SwatchReadOptions& options = {});

}  // namespace grain::io
