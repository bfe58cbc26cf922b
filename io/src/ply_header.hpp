// The PLY header: encoding, elements and their properties, and the layout the reader needs (where x/y/z and the
// vertex index lists are). Private to grain::io.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "grain/core/status.hpp"
#include "text_scanner.hpp"

namespace grain::io::detail {

enum class PlyType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

/// Size of one value in the binary encodings.
std::size_t ply_type_bytes(PlyType type);
bool is_integer(PlyType type);

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;  ///< the value type (of the items, for a list)
  bool is_list = false;
  PlyType count_type = PlyType::UInt8;  ///< lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  std::uint64_t line = 0;  ///< header line of the `element` statement

  /// Smallest size of one binary record (every list empty).
  std::uint64_t min_binary_bytes() const;
  /// True when no property is a list, so every binary record has min_binary_bytes().
  bool is_fixed_size() const;
};

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
};

/// Parses from the "ply" line to the newline after end_header. Errors name the header line.
Result<PlyHeader> parse_ply_header(TextScanner& scanner, const std::string& source_name);

/// What each element is to the reader.
enum class PlyRole { Skipped, Vertex, Face, Tristrips };

/// The parts of a header the reader uses, checked: vertex x/y/z present and scalar, index lists of integers,
/// vertex element before the faces, and the declared counts possible within the bytes after the header.
struct PlyLayout {
  std::vector<PlyRole> roles;  ///< one per element
  std::size_t vertex_element = 0;
  std::size_t xyz[3] = {0, 0, 0};  ///< property indices of x, y, z in the vertex element
  std::vector<std::size_t> index_property;  ///< per element: index of vertex_indices (faces and strips only)
  /// Per element (faces only): the scalar properties that name a face's group: `group`, else `red`, `green` and
  /// `blue` (a face colour); empty when it has neither.
  std::vector<std::vector<std::size_t>> group_properties;
  /// Whether any element has group properties: then every face and strip triangle is given a group.
  bool grouped() const {
    for (const auto& g : group_properties) {
      if (!g.empty()) return true;
    }
    return false;
  }
  std::uint64_t vertex_count = 0;
};

Result<PlyLayout> plan_ply_layout(const PlyHeader& header, const std::string& source_name,
                                  std::uint64_t body_bytes);

}  // namespace grain::io::detail
