// open_mesh_reader: format detection from the bytes (PLY magic, the binary STL size invariant, "solid"), unit
// names, format names.
#include "grain/io/mesh_reader.hpp"

#include <algorithm>

#include "mesh_reader_impl.hpp"

namespace grain::io {

std::uint32_t MeshReader::group_id(std::string_view name) {
  const auto [it, added] = group_ids_.try_emplace(std::string(name), static_cast<std::uint32_t>(group_names_.size()));
  if (added) group_names_.emplace_back(name);
  return it->second;
}

namespace {

constexpr std::uint64_t kStlHeaderBytes = 84;
constexpr std::uint64_t kStlFacetBytes = 50;

std::string lowercase_extension(const std::string& name) {
  std::string ext = std::filesystem::path(name).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; });
  return ext;
}

bool starts_with_keyword(std::span<const std::byte> bytes, std::string_view keyword) {
  if (bytes.size() < keyword.size()) return false;
  for (std::size_t i = 0; i < keyword.size(); ++i) {
    char c = static_cast<char>(bytes[i]);
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != keyword[i]) return false;
  }
  return true;
}

bool is_ply_magic(std::span<const std::byte> head) {
  return starts_with_keyword(head, "ply\n") || starts_with_keyword(head, "ply\r\n");
}

bool is_text_space(std::byte b) {
  const char c = static_cast<char>(b);
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// True when the text (after leading whitespace) begins with the keyword "solid" followed by whitespace or the end.
bool begins_with_solid(std::span<const std::byte> head) {
  std::size_t i = 0;
  while (i < head.size() && is_text_space(head[i])) ++i;
  head = head.subspan(i);
  if (!starts_with_keyword(head, "solid")) return false;
  return head.size() == 5 || is_text_space(head[5]);
}

std::uint32_t stl_declared_count(std::span<const std::byte> head) {
  return detail::load_le<std::uint32_t>(head.data() + 80);
}

// Why a file of this size is not a binary STL, in the words of the byte where it goes wrong.
std::string why_not_binary_stl(std::uint64_t size, std::span<const std::byte> head, std::uint64_t& at_byte) {
  if (size < kStlHeaderBytes) {
    at_byte = size;
    return "too short for a binary STL (" + std::to_string(size) + " bytes, the header alone is 84)";
  }
  const std::uint64_t n = stl_declared_count(head);
  const std::uint64_t needed = kStlHeaderBytes + kStlFacetBytes * n;
  if (size < needed) {
    const std::uint64_t facet = (size - kStlHeaderBytes) / kStlFacetBytes;
    at_byte = size;
    return "binary STL header declares " + std::to_string(n) + " facets (" + std::to_string(needed) +
           " bytes) but the file ends at byte " + std::to_string(size) + ", inside facet " + std::to_string(facet) +
           " (facets counted from 0)";
  }
  at_byte = needed;
  return "binary STL header declares " + std::to_string(n) + " facets (" + std::to_string(needed) +
         " bytes) but the file has " + std::to_string(size - needed) + " more bytes after them";
}

Result<std::unique_ptr<MeshReader>> open_source(std::unique_ptr<ByteSource> source, const MeshReadOptions& options) {
  auto window = source->window(std::min<std::size_t>(256, source->max_window()));
  if (!window.ok()) return window.error();
  const std::span<const std::byte> head = window.value().first(std::min<std::size_t>(256, window.value().size()));
  const std::string ext = lowercase_extension(source->name());
  const std::uint64_t size = source->size();
  if (size == 0) return malformed_at_byte(source->name(), 0, "the file is empty, not a mesh");
  if (is_ply_magic(head)) return detail::make_ply_reader(std::move(source), options);
  if (ext == ".ply") return malformed_at_byte(source->name(), 0, "not a PLY file: it does not begin with 'ply'");
  if (ext == ".obj") return detail::make_obj_reader(std::move(source), options);
  if (size >= kStlHeaderBytes && kStlHeaderBytes + kStlFacetBytes * std::uint64_t{stl_declared_count(head)} == size) {
    return detail::make_stl_binary_reader(std::move(source), options);
  }
  std::uint64_t at_byte = 0;
  const std::string not_binary = why_not_binary_stl(size, head, at_byte);
  if (begins_with_solid(head)) return detail::make_stl_ascii_reader(std::move(source), options, not_binary);
  if (ext == ".stl") {
    return malformed_at_byte(source->name(), at_byte,
                             "neither a valid binary STL (" + not_binary +
                                 ") nor an ASCII STL (it does not begin with 'solid')");
  }
  return error_in(ErrorCode::Unsupported, source->name(),
                  "unknown mesh format: not PLY (no 'ply' magic), not binary STL (" + not_binary +
                      "), not ASCII STL (no 'solid'); OBJ files need the .obj extension");
}

}  // namespace

std::string_view mesh_format_name(MeshFormat format) {
  switch (format) {
    case MeshFormat::StlBinary: return "stl-binary";
    case MeshFormat::StlAscii: return "stl-ascii";
    case MeshFormat::PlyAscii: return "ply-ascii";
    case MeshFormat::PlyBinaryLittleEndian: return "ply-binary-le";
    case MeshFormat::PlyBinaryBigEndian: return "ply-binary-be";
    case MeshFormat::Obj: return "obj";
    case MeshFormat::BodyList: return "bodies";
  }
  return "unknown";
}

std::optional<LengthUnit> parse_length_unit(std::string_view text) {
  if (text == "mm") return LengthUnit::Millimetre;
  if (text == "in") return LengthUnit::Inch;
  if (text == "m") return LengthUnit::Metre;
  return std::nullopt;
}

double millimetres_per(LengthUnit unit) {
  switch (unit) {
    case LengthUnit::Millimetre: return 1.0;
    case LengthUnit::Inch: return 25.4;
    case LengthUnit::Metre: return 1000.0;
  }
  return 1.0;
}

Result<std::unique_ptr<MeshReader>> open_mesh_reader(const std::filesystem::path& path,
                                                     const MeshReadOptions& options) {
  if (is_body_list(path)) return detail::open_body_list_reader(path, options);
  auto source = ByteSource::open_file(path);
  if (!source.ok()) return source.error();
  return open_source(std::move(source.value()), options);
}

Result<std::unique_ptr<MeshReader>> open_mesh_reader(std::span<const std::byte> bytes, std::string name,
                                                     const MeshReadOptions& options) {
  return open_source(ByteSource::over_memory(bytes, std::move(name)), options);
}

}  // namespace grain::io
