// Swatches on disk: elements as the connected components of a mesh file, the base rectangle in a PLY comment.
#include "grain/io/swatch_io.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include "grain/core/mesh_welder.hpp"
#include "grain/io/ply_writer.hpp"

namespace grain::io {

namespace {

constexpr std::size_t kMaxHeaderBytes = 1 << 16;

// The base rectangle a PLY header records, if it records one. Only the header's text is read.
Result<std::optional<std::array<double, 4>>> recorded_base(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string text(kMaxHeaderBytes, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.rfind("ply", 0) != 0) return std::optional<std::array<double, 4>>{};
  std::istringstream lines(text);
  std::string line;
  const std::string prefix = "comment " + std::string(kSwatchBaseComment);
  for (std::uint64_t number = 1; std::getline(lines, line); ++number) {
    if (line.rfind("end_header", 0) == 0) break;
    if (line.rfind(prefix, 0) != 0) continue;
    std::istringstream fields(line.substr(prefix.size()));
    std::array<double, 4> base{};
    std::string rest;
    const bool parsed = static_cast<bool>(fields >> base[0] >> base[1] >> base[2] >> base[3]) && !(fields >> rest);
    if (!parsed || !std::isfinite(base[0]) || !std::isfinite(base[1]) || !std::isfinite(base[2]) ||
        !std::isfinite(base[3]) || !(base[0] < base[2]) || !(base[1] < base[3])) {
      return malformed_at_line(path.string(), number,
                               "the swatch base comment must give X0 Y0 X1 Y1 in mm with X0 < X1 and Y0 < Y1");
    }
    return std::optional(base);
  }
  return std::optional<std::array<double, 4>>{};
}

Result<WeldedMesh> read_welded(const std::filesystem::path& path, const SwatchReadOptions& options) {
  auto reader = open_mesh_reader(path, {.unit = options.unit});
  GRAIN_TRY(reader);
  auto welder = MeshWelder::create();
  GRAIN_TRY(welder);
  std::vector<Triangle> chunk(1 << 14);
  while (true) {
    auto n = reader.value()->read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    if (welder.value().triangle_count() + n.value() > options.max_triangles) {
      return error_in(ErrorCode::TooLarge, path.string(),
                      "a swatch of more than " + std::to_string(options.max_triangles) + " triangles");
    }
    GRAIN_TRY(welder.value().add(std::span(chunk).first(n.value())));
  }
  return welder.value().release();
}

}  // namespace

bool records_swatch_base(const std::filesystem::path& path) {
  auto base = recorded_base(path);
  return !base.ok() || base.value().has_value();
}

Result<Swatch> read_swatch(const std::filesystem::path& path, const SwatchReadOptions& options) {
  auto mesh = read_welded(path, options);
  GRAIN_TRY(mesh);
  if (mesh.value().triangles.empty()) return error_in(ErrorCode::InvalidArgument, path.string(), "has no triangles");
  auto swatch = swatch_from_mesh(mesh.value());
  GRAIN_TRY(swatch);
  auto base = recorded_base(path);
  GRAIN_TRY(base);
  if (base.value()) {
    const std::array<double, 4>& b = *base.value();
    swatch.value().origin = {b[0], b[1]};
    swatch.value().size = {b[2] - b[0], b[3] - b[1]};
  }
  return swatch;
}

Status write_swatch(const std::filesystem::path& path, const Swatch& swatch, const std::vector<std::string>& comments) {
  std::uint64_t vertices = 0, faces = 0;
  for (const SwatchElement& e : swatch.elements) {
    vertices += e.positions.size();
    faces += e.triangles.size();
  }
  std::ostringstream base;
  base.precision(17);
  base << kSwatchBaseComment << ' ' << swatch.origin.x << ' ' << swatch.origin.y << ' '
       << swatch.origin.x + swatch.size.x << ' ' << swatch.origin.y + swatch.size.y;
  PlyWriteOptions ply{.vertex_count = vertices,
                      .face_count = faces,
                      .vertex_properties = {},
                      .face_properties = {{"element", PlyValueType::Int32}},
                      .comments = {base.str()}};
  ply.comments.insert(ply.comments.end(), comments.begin(), comments.end());
  auto writer = PlyWriter::create(path, std::move(ply));
  GRAIN_TRY(writer);
  for (const SwatchElement& e : swatch.elements) {
    for (Vec3f p : e.positions) GRAIN_TRY(writer.value().write_vertex(p));
  }
  std::uint32_t first = 0;
  for (std::size_t k = 0; k < swatch.elements.size(); ++k) {
    const SwatchElement& e = swatch.elements[k];
    const PlyValue id = static_cast<std::int32_t>(k);
    for (const TriangleIds& t : e.triangles) {
      GRAIN_TRY(writer.value().write_face({t[0] + first, t[1] + first, t[2] + first}, std::span(&id, 1)));
    }
    first += static_cast<std::uint32_t>(e.positions.size());
  }
  return writer.value().finish();
}

}  // namespace grain::io
