// Swatches on disk: elements as the connected components of a mesh file, the base rectangle in a PLY comment.
#include "grain/io/swatch_io.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>

#include "grain/core/mesh_welder.hpp"
#include "grain/io/ply_writer.hpp"

namespace grain::io {

namespace {

// A PLY header is text up to end_header; the comment is looked for in this many leading bytes at most.
constexpr std::size_t kMaxHeaderBytes = 1 << 16;

using BaseRectangle = std::array<double, 4>;  // X0 Y0 X1 Y1, mm

// The leading bytes of a file, where its header is (fewer when the file is shorter; none when it cannot be read:
// the mesh reader then reports why).
std::string header_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string text(kMaxHeaderBytes, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

std::string_view header_text(std::span<const std::byte> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), std::min(bytes.size(), kMaxHeaderBytes)};
}

// The magic the PLY reader takes (open_mesh_reader): "ply" in any case, then a newline.
bool begins_as_ply(std::string_view text) {
  if (text.size() < 4) return false;
  for (std::size_t i = 0; i < 3; ++i) {
    const char c = text[i];
    if ((c | 0x20) != "ply"[i]) return false;
  }
  return text.substr(3, 1) == "\n" || text.substr(3, 2) == "\r\n";
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Exactly four numbers separated by blanks (from_chars: locale-free, no silent range clamping), nothing after them.
std::optional<BaseRectangle> parse_four_numbers(std::string_view fields) {
  BaseRectangle values{};
  const char* at = fields.data();
  const char* const end = fields.data() + fields.size();
  for (double& value : values) {
    if (at == end || !is_blank(*at)) return std::nullopt;
    while (at != end && is_blank(*at)) ++at;
    if (at != end && *at == '+') ++at;
    const auto [next, error] = std::from_chars(at, end, value);
    if (error != std::errc{}) return std::nullopt;
    at = next;
  }
  while (at != end && is_blank(*at)) ++at;
  if (at != end) return std::nullopt;
  return values;
}

// Finite corners with X0 < X1 and Y0 < Y1 (false for NaN).
bool is_rectangle(const BaseRectangle& b) {
  return std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(b[2]) && std::isfinite(b[3]) && b[0] < b[2] &&
         b[1] < b[3];
}

// The base rectangle that a PLY header records (kSwatchBaseComment), if it records one. `text` is the file from its
// first byte, the header and possibly more; lines after end_header are not looked at. Lines are numbered from 1.
Result<std::optional<BaseRectangle>> recorded_base(std::string_view text, std::string_view source) {
  if (!begins_as_ply(text)) return std::optional<BaseRectangle>{};
  const std::string prefix = "comment " + std::string(kSwatchBaseComment);
  for (std::uint64_t number = 1; !text.empty(); ++number) {
    const std::size_t newline = text.find('\n');
    const std::string_view line = text.substr(0, newline);
    text = newline == std::string_view::npos ? std::string_view{} : text.substr(newline + 1);
    if (line.starts_with("end_header")) break;
    // "comment grain swatch baseline ..." is some other comment.
    if (!line.starts_with(prefix) || (line.size() > prefix.size() && !is_blank(line[prefix.size()]))) continue;
    const std::optional<BaseRectangle> base = parse_four_numbers(line.substr(prefix.size()));
    if (!base || !is_rectangle(*base)) {
      return malformed_at_line(source, number,
                               "the swatch base comment must give X0 Y0 X1 Y1 in mm with X0 < X1 and Y0 < Y1");
    }
    return std::optional(*base);
  }
  return std::optional<BaseRectangle>{};
}

Result<WeldedMesh> read_welded(MeshReader& reader, const SwatchReadOptions& options) {
  auto welder = MeshWelder::create();
  GRAIN_TRY(welder);
  std::vector<Triangle> chunk(1 << 14);
  while (true) {
    auto n = reader.read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    if (welder.value().triangle_count() + n.value() > options.max_triangles) {
      return error_in(ErrorCode::TooLarge, reader.source_name(),
                      "more than " + std::to_string(options.max_triangles) +
                          " triangles, the most a swatch or a quilted surface is read with");
    }
    GRAIN_TRY(welder.value().add(std::span(chunk).first(n.value())));
  }
  return welder.value().release();
}

// What both read_swatch() overloads do once the reader is open: the base comment of the header (checked first, so
// a bad comment is reported before the whole mesh is read), the welded mesh, its components.
Result<Swatch> read_swatch_from(Result<std::unique_ptr<MeshReader>> reader, std::string_view header,
                                const SwatchReadOptions& options) {
  GRAIN_TRY(reader);
  const std::string& name = reader.value()->source_name();
  auto base = recorded_base(header, name);
  GRAIN_TRY(base);
  auto mesh = read_welded(*reader.value(), options);
  GRAIN_TRY(mesh);
  if (mesh.value().triangles.empty()) return error_in(ErrorCode::InvalidArgument, name, "has no triangles");
  auto swatch = swatch_from_mesh(mesh.value());
  GRAIN_TRY(swatch);
  if (base.value()) {
    const BaseRectangle& b = *base.value();
    swatch.value().origin = {b[0], b[1]};
    swatch.value().size = {b[2] - b[0], b[3] - b[1]};
  }
  return swatch;
}

}  // namespace

bool records_swatch_base(const std::filesystem::path& path) {
  const std::string text = header_text(path);
  auto base = recorded_base(text, path.string());
  return !base.ok() || base.value().has_value();
}

Result<Swatch> read_swatch(const std::filesystem::path& path, const SwatchReadOptions& options) {
  auto reader = open_mesh_reader(path, {.unit = options.unit});
  if (!reader.ok()) return reader.error();
  // The reader has opened the file; the header is read a second time, as text, for the comment.
  const std::string header = header_text(path);
  return read_swatch_from(std::move(reader), header, options);
}

Result<Swatch> read_swatch(std::span<const std::byte> bytes, std::string name, const SwatchReadOptions& options) {
  return read_swatch_from(open_mesh_reader(bytes, std::move(name), {.unit = options.unit}), header_text(bytes),
                          options);
}

Result<WeldedMesh> read_welded_mesh(const std::filesystem::path& path, const SwatchReadOptions& options) {
  auto reader = open_mesh_reader(path, {.unit = options.unit});
  GRAIN_TRY(reader);
  auto mesh = read_welded(*reader.value(), options);
  GRAIN_TRY(mesh);
  if (mesh.value().triangles.empty()) return error_in(ErrorCode::InvalidArgument, path.string(), "has no triangles");
  return mesh;
}

Status write_elements(const std::filesystem::path& path, std::span<const SwatchElement> elements,
                      const std::vector<std::string>& comments) {
  std::uint64_t vertices = 0, faces = 0;
  for (const SwatchElement& e : elements) {
    vertices += e.positions.size();
    faces += e.triangles.size();
  }
  PlyWriteOptions ply{.vertex_count = vertices,
                      .face_count = faces,
                      .vertex_properties = {},
                      .face_properties = {{"element", PlyValueType::Int32}},
                      .comments = comments};
  auto writer = PlyWriter::create(path, std::move(ply));
  GRAIN_TRY(writer);
  for (const SwatchElement& e : elements) {
    for (Vec3f p : e.positions) GRAIN_TRY(writer.value().write_vertex(p));
  }
  std::uint32_t first = 0;
  for (std::size_t k = 0; k < elements.size(); ++k) {
    const SwatchElement& e = elements[k];
    const PlyValue id = static_cast<std::int32_t>(k);
    for (const TriangleIds& t : e.triangles) {
      GRAIN_TRY(writer.value().write_face({t[0] + first, t[1] + first, t[2] + first}, std::span(&id, 1)));
    }
    first += static_cast<std::uint32_t>(e.positions.size());
  }
  return writer.value().finish();
}

Status write_swatch(const std::filesystem::path& path, const Swatch& swatch, const std::vector<std::string>& comments) {
  std::ostringstream base;
  base.precision(17);
  base << kSwatchBaseComment << ' ' << swatch.origin.x << ' ' << swatch.origin.y << ' '
       << swatch.origin.x + swatch.size.x << ' ' << swatch.origin.y + swatch.size.y;
  std::vector<std::string> all{base.str()};
  all.insert(all.end(), comments.begin(), comments.end());
  return write_elements(path, swatch.elements, all);
}

}  // namespace grain::io
