// PLY header parsing and the checks that make the body safe to read (counts against the bytes present).
#include "ply_header.hpp"

#include <array>
#include <optional>
#include <string_view>
#include <utility>

#include "mesh_reader_impl.hpp"

namespace grain::io::detail {

namespace {

struct TypeName {
  std::string_view name;
  PlyType type;
};

constexpr std::array<TypeName, 16> kTypeNames = {{
    {"char", PlyType::Int8},     {"int8", PlyType::Int8},      {"uchar", PlyType::UInt8},
    {"uint8", PlyType::UInt8},   {"short", PlyType::Int16},    {"int16", PlyType::Int16},
    {"ushort", PlyType::UInt16}, {"uint16", PlyType::UInt16},  {"int", PlyType::Int32},
    {"int32", PlyType::Int32},   {"uint", PlyType::UInt32},    {"uint32", PlyType::UInt32},
    {"float", PlyType::Float32}, {"float32", PlyType::Float32}, {"double", PlyType::Float64},
    {"float64", PlyType::Float64},
}};

bool parse_type(std::string_view token, PlyType& type) {
  for (const TypeName& entry : kTypeNames) {
    if (token == entry.name) {
      type = entry.type;
      return true;
    }
  }
  return false;
}

// Reads one header line statement by statement; keeps the state between lines.
class HeaderParser {
 public:
  HeaderParser(TextScanner& scanner, const std::string& name) : scanner_(scanner), name_(name) {}

  Result<PlyHeader> parse() {
    scanner_.skip_line();  // "ply", checked by the caller
    for (;;) {
      const std::string_view keyword = scanner_.next_token_on_line();
      if (scanner_.failed()) return scanner_.status().error();
      if (keyword.empty()) {
        if (scanner_.at_end()) return fail("the header has no 'end_header' line");
        continue;  // a blank line
      }
      if (keyword == "end_header") return finish();
      GRAIN_TRY(statement(keyword));
    }
  }

 private:
  Error fail(const std::string& reason) const { return malformed_at_line(name_, scanner_.line(), reason); }

  Status statement(std::string_view keyword) {
    if (keyword == "comment" || keyword == "obj_info") {
      scanner_.skip_line();
      return {};
    }
    if (keyword == "format") return format_line();
    if (keyword == "element") return element_line();
    if (keyword == "property") return property_line();
    return fail("unknown PLY header statement " + shown_token(keyword));
  }

  Status end_of_line() {
    const std::string_view extra = scanner_.next_token_on_line();
    if (!extra.empty()) return fail("unexpected " + shown_token(extra) + " at the end of the header line");
    scanner_.skip_line();
    return {};
  }

  Status format_line() {
    if (has_format_) return fail("a second 'format' line");
    const std::string_view encoding = scanner_.next_token_on_line();
    if (encoding == "ascii") {
      header_.encoding = PlyEncoding::Ascii;
    } else if (encoding == "binary_little_endian") {
      header_.encoding = PlyEncoding::BinaryLittleEndian;
    } else if (encoding == "binary_big_endian") {
      header_.encoding = PlyEncoding::BinaryBigEndian;
    } else {
      return fail("unknown PLY format " + shown_token(encoding) +
                  " (expected ascii, binary_little_endian or binary_big_endian)");
    }
    const std::string_view version = scanner_.next_token_on_line();
    if (version != "1.0" && version != "1") return fail("unsupported PLY version " + shown_token(version));
    has_format_ = true;
    return end_of_line();
  }

  Status element_line() {
    if (!has_format_) return fail("'element' before the 'format' line");
    PlyElement element;
    element.line = scanner_.line();
    element.name = std::string(scanner_.next_token_on_line());
    if (element.name.empty()) return fail("'element' without a name");
    const std::string_view count = scanner_.next_token_on_line();
    std::int64_t value = 0;
    if (!parse_integer(count, value) || value < 0) {
      return fail("element " + shown_token(element.name) + " has an invalid count " + shown_token(count));
    }
    element.count = static_cast<std::uint64_t>(value);
    for (const PlyElement& other : header_.elements) {
      if (other.name == element.name) return fail("a second element named " + shown_token(element.name));
    }
    header_.elements.push_back(std::move(element));
    return end_of_line();
  }

  Status property_line() {
    if (header_.elements.empty()) return fail("'property' before any 'element'");
    PlyProperty property;
    std::string_view type = scanner_.next_token_on_line();
    if (type == "list") {
      property.is_list = true;
      const std::string_view count_type = scanner_.next_token_on_line();
      if (!parse_type(count_type, property.count_type) || !is_integer(property.count_type)) {
        return fail("list count type " + shown_token(count_type) + " is not an integer type");
      }
      type = scanner_.next_token_on_line();
    }
    if (!parse_type(type, property.type)) return fail("unknown property type " + shown_token(type));
    property.name = std::string(scanner_.next_token_on_line());
    if (property.name.empty()) return fail("'property' without a name");
    header_.elements.back().properties.push_back(std::move(property));
    return end_of_line();
  }

  Result<PlyHeader> finish() {
    if (!has_format_) return fail("the header has no 'format' line");
    const std::string_view extra = scanner_.next_token_on_line();
    if (!extra.empty()) return fail("unexpected " + shown_token(extra) + " after 'end_header'");
    scanner_.skip_line();
    return std::move(header_);
  }

  TextScanner& scanner_;
  const std::string& name_;
  PlyHeader header_;
  bool has_format_ = false;
};

std::uint64_t min_ascii_bytes(const PlyElement& element) {
  // Every value is at least one character and one separator (space or newline).
  return 2 * static_cast<std::uint64_t>(element.properties.size());
}

Status check_counts(const PlyHeader& header, const std::string& name, std::uint64_t body_bytes) {
  std::uint64_t needed = 0;
  for (const PlyElement& element : header.elements) {
    const std::uint64_t per_record =
        header.encoding == PlyEncoding::Ascii ? min_ascii_bytes(element) : element.min_binary_bytes();
    if (per_record == 0 || element.count == 0) continue;
    // An ASCII file may lack its final newline: one byte of slack.
    const std::uint64_t available = body_bytes + (header.encoding == PlyEncoding::Ascii ? 1 : 0);
    if (element.count > available / per_record || needed + element.count * per_record > available) {
      return malformed_at_line(name, element.line,
                               "element " + shown_token(element.name) + " declares " + std::to_string(element.count) +
                                   " records of at least " + std::to_string(per_record) + " bytes, but only " +
                                   std::to_string(body_bytes) + " bytes follow the header");
    }
    needed += element.count * per_record;
  }
  return {};
}

Status find_xyz(const PlyElement& vertex, const std::string& name, PlyLayout& layout) {
  static constexpr std::string_view kAxes[3] = {"x", "y", "z"};
  for (std::size_t axis = 0; axis < 3; ++axis) {
    bool found = false;
    for (std::size_t i = 0; i < vertex.properties.size() && !found; ++i) {
      if (vertex.properties[i].name != kAxes[axis]) continue;
      if (vertex.properties[i].is_list) {
        return malformed_at_line(name, vertex.line, "vertex property '" + std::string(kAxes[axis]) + "' is a list");
      }
      layout.xyz[axis] = i;
      found = true;
    }
    if (!found) {
      return malformed_at_line(name, vertex.line,
                               "the vertex element has no '" + std::string(kAxes[axis]) + "' property");
    }
  }
  return {};
}

Result<std::size_t> find_index_list(const PlyElement& element, const std::string& name) {
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    const PlyProperty& p = element.properties[i];
    if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
    if (!p.is_list || !is_integer(p.type)) {
      return malformed_at_line(name, element.line,
                               "property " + shown_token(p.name) + " of element " + shown_token(element.name) +
                                   " must be a list of integers");
    }
    return i;
  }
  return malformed_at_line(name, element.line,
                           "element " + shown_token(element.name) + " has no 'vertex_indices' list");
}

// The face's group properties (PlyLayout::group_properties): a scalar `group`, else scalar `red`, `green`, `blue`.
std::vector<std::size_t> find_group_properties(const PlyElement& element) {
  const auto scalar = [&](std::string_view wanted) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < element.properties.size(); ++i) {
      if (element.properties[i].name == wanted && !element.properties[i].is_list) return i;
    }
    return std::nullopt;
  };
  if (const auto group = scalar("group")) return {*group};
  const auto r = scalar("red"), g = scalar("green"), b = scalar("blue");
  if (r && g && b) return {*r, *g, *b};
  return {};
}

}  // namespace

std::size_t ply_type_bytes(PlyType type) {
  switch (type) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
  }
  return 0;
}

bool is_integer(PlyType type) { return type != PlyType::Float32 && type != PlyType::Float64; }

std::uint64_t PlyElement::min_binary_bytes() const {
  std::uint64_t bytes = 0;
  for (const PlyProperty& p : properties) bytes += ply_type_bytes(p.is_list ? p.count_type : p.type);
  return bytes;
}

bool PlyElement::is_fixed_size() const {
  for (const PlyProperty& p : properties) {
    if (p.is_list) return false;
  }
  return true;
}

Result<PlyHeader> parse_ply_header(TextScanner& scanner, const std::string& source_name) {
  return HeaderParser(scanner, source_name).parse();
}

Result<PlyLayout> plan_ply_layout(const PlyHeader& header, const std::string& name, std::uint64_t body_bytes) {
  PlyLayout layout;
  layout.roles.assign(header.elements.size(), PlyRole::Skipped);
  layout.index_property.assign(header.elements.size(), 0);
  layout.group_properties.assign(header.elements.size(), {});
  bool has_vertex = false;
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    if (element.name == "vertex") {
      GRAIN_TRY(find_xyz(element, name, layout));
      layout.roles[e] = PlyRole::Vertex;
      layout.vertex_element = e;
      layout.vertex_count = element.count;
      has_vertex = true;
    } else if (element.name == "face" || element.name == "tristrips") {
      if (!has_vertex) {
        return malformed_at_line(name, element.line,
                                 "element " + shown_token(element.name) + " comes before any vertex element");
      }
      auto index = find_index_list(element, name);
      if (!index.ok()) return index.error();
      layout.index_property[e] = index.value();
      layout.roles[e] = element.name == "face" ? PlyRole::Face : PlyRole::Tristrips;
      if (element.name == "face") layout.group_properties[e] = find_group_properties(element);
    }
  }
  GRAIN_TRY(check_counts(header, name, body_bytes));
  return layout;
}

}  // namespace grain::io::detail
