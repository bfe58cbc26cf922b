// Tile and attribute-set bookkeeping, memory accounting, bitwise equality and the invariant checks of validate().
#include "grain/streaming/tile.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace grain::streaming {

namespace {

constexpr std::size_t kMaxAttributeNameBytes = 64;
constexpr std::array<std::string_view, 4> kCoreStreamNames = {"positions", "ghosts", "ghost_positions", "triangles"};

template <class T>
std::uint64_t capacity_bytes(const std::vector<T>& v) {
  return static_cast<std::uint64_t>(v.capacity()) * sizeof(T);
}

// Bitwise, not operator==: a round trip must keep -0.0 and NaN payloads, and equal bits are what determinism means.
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  static_assert(std::is_trivially_copyable_v<T>);
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_bits(Vec3f a, Vec3f b) { return std::memcmp(&a, &b, sizeof(Vec3f)) == 0; }

bool is_finite(Vec3f p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

std::string describe(Vec3f p) {
  std::string text = "(";  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "(" + std::string
  text += std::to_string(p.x);
  text += ", ";
  text += std::to_string(p.y);
  text += ", ";
  text += std::to_string(p.z);
  text += ")";
  return text;
}

std::optional<std::string> check_counts_and_ghosts(const Tile& tile) {
  const std::uint64_t vertices = std::uint64_t{tile.owned_positions.size()} + tile.ghosts.size();
  if (vertices > kMaxTileElements) {
    return std::to_string(vertices) + " vertices, more than a tile may have (" + std::to_string(kMaxTileElements) + ")";
  }
  if (tile.triangles.size() > kMaxTileElements) {
    return std::to_string(tile.triangles.size()) + " triangles, more than a tile may have (" +
           std::to_string(kMaxTileElements) + ")";
  }
  if (tile.ghost_positions.size() != tile.ghosts.size()) {
    return std::to_string(tile.ghosts.size()) + " ghosts but " + std::to_string(tile.ghost_positions.size()) +
           " ghost positions";
  }
  for (std::size_t g = 0; g < tile.ghosts.size(); ++g) {
    if (tile.ghosts[g].owner == tile.id) return "ghost " + std::to_string(g) + " is owned by the tile itself";
  }
  std::vector<GhostVertex> sorted = tile.ghosts;
  std::sort(sorted.begin(), sorted.end());
  const auto twice = std::adjacent_find(sorted.begin(), sorted.end());
  if (twice != sorted.end()) {
    return "ghost vertex (tile " + std::to_string(twice->owner) + ", vertex " + std::to_string(twice->owner_local) +
           ") appears twice";
  }
  return std::nullopt;
}

std::optional<std::string> check_geometry(const Tile& tile) {
  if (!is_finite(tile.bounds_min) || !is_finite(tile.bounds_max) || tile.bounds_min.x > tile.bounds_max.x ||
      tile.bounds_min.y > tile.bounds_max.y || tile.bounds_min.z > tile.bounds_max.z) {
    return "bounds " + describe(tile.bounds_min) + " - " + describe(tile.bounds_max) + " are not a finite box";
  }
  for (std::size_t i = 0; i < tile.owned_positions.size(); ++i) {
    if (!is_finite(tile.owned_positions[i])) return "owned vertex " + std::to_string(i) + " is not finite";
  }
  for (std::size_t g = 0; g < tile.ghost_positions.size(); ++g) {
    if (!is_finite(tile.ghost_positions[g])) return "ghost vertex " + std::to_string(g) + " is not finite";
  }
  const std::uint32_t vertices = tile.vertex_count();
  for (std::size_t t = 0; t < tile.triangles.size(); ++t) {
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t ref = tile.triangles[t][static_cast<std::size_t>(c)];
      if (ref >= vertices) {
        return "triangle " + std::to_string(t) + " corner " + std::to_string(c) + " refers to vertex " +
               std::to_string(ref) + ", the tile has " + std::to_string(vertices) + " (" +
               std::to_string(tile.owned_count()) + " owned + " + std::to_string(tile.ghost_count()) + " ghosts)";
      }
    }
  }
  return std::nullopt;
}

std::optional<std::string> check_sparse(const AttributeStream& s, std::uint32_t owned) {
  const auto values = s.values<IndexedFloat>();
  if (!values) return "a sparse stream must hold indexed float32, not " + std::string(attribute_type_name(s.type()));
  for (std::size_t i = 0; i < values->size(); ++i) {
    const std::uint32_t index = (*values)[i].index;
    if (index >= owned) {
      return "element " + std::to_string(i) + " refers to vertex " + std::to_string(index) + ", the tile owns " +
             std::to_string(owned);
    }
    if (i > 0 && index <= (*values)[i - 1].index) {
      return "element " + std::to_string(i) + ": indices are not strictly increasing";
    }
  }
  return std::nullopt;
}

std::optional<std::string> check_stream(const Tile& tile, const AttributeStream& s) {
  if (!is_valid_attribute_name(s.name)) return "not a valid stream name (1..64 bytes of a-z 0-9 _ .)";
  if (s.domain == AttributeDomain::SparseVertex) return check_sparse(s, tile.owned_count());
  if (s.type() == AttributeType::IndexedFloat32) return "indexed float32 elements belong in a sparse stream";
  std::size_t expected = 0;
  if (s.domain == AttributeDomain::Vertex) {
    expected = tile.owned_positions.size();
  } else if (s.domain == AttributeDomain::Triangle) {
    expected = tile.triangles.size();
  } else {
    return "unknown domain " + std::to_string(static_cast<int>(s.domain));
  }
  if (s.size() != expected) {
    return std::string(attribute_domain_name(s.domain)) + " stream has " + std::to_string(s.size()) +
           " elements, expected " + std::to_string(expected);
  }
  return std::nullopt;
}

}  // namespace

std::string_view attribute_type_name(AttributeType type) {
  switch (type) {
    case AttributeType::Float32: return "float32";
    case AttributeType::Int32: return "int32";
    case AttributeType::UInt32: return "uint32";
    case AttributeType::Vec3f: return "vec3f";
    case AttributeType::IndexedFloat32: return "indexed float32";
  }
  return "unknown";
}

std::string_view attribute_domain_name(AttributeDomain domain) {
  switch (domain) {
    case AttributeDomain::Vertex: return "vertex";
    case AttributeDomain::Triangle: return "triangle";
    case AttributeDomain::SparseVertex: return "sparse vertex";
  }
  return "unknown";
}

std::size_t AttributeStream::size() const {
  return std::visit([](const auto& v) { return v.size(); }, data);
}

std::uint64_t AttributeStream::heap_bytes() const {
  const std::uint64_t name_heap = name.capacity() > 15 ? name.capacity() + 1 : 0;  // beyond the small-string buffer
  return name_heap + std::visit([](const auto& v) { return capacity_bytes(v); }, data);
}

void AttributeSet::set(AttributeStream stream) {
  const auto at = std::lower_bound(streams_.begin(), streams_.end(), stream.name,
                                   [](const AttributeStream& s, const std::string& n) { return s.name < n; });
  if (at != streams_.end() && at->name == stream.name) {
    *at = std::move(stream);
  } else {
    streams_.insert(at, std::move(stream));
  }
}

const AttributeStream* AttributeSet::find(std::string_view name) const {
  const auto at = std::lower_bound(streams_.begin(), streams_.end(), name,
                                   [](const AttributeStream& s, std::string_view n) { return s.name < n; });
  return at != streams_.end() && at->name == name ? &*at : nullptr;
}

bool AttributeSet::erase(std::string_view name) {
  const AttributeStream* s = find(name);
  if (s == nullptr) return false;
  streams_.erase(streams_.begin() + (s - streams_.data()));
  return true;
}

std::uint64_t AttributeSet::heap_bytes() const {
  std::uint64_t bytes = capacity_bytes(streams_);
  for (const AttributeStream& s : streams_) bytes += s.heap_bytes();
  return bytes;
}

bool operator==(const AttributeSet& a, const AttributeSet& b) {
  if (a.streams_.size() != b.streams_.size()) return false;
  for (std::size_t i = 0; i < a.streams_.size(); ++i) {
    const AttributeStream& x = a.streams_[i];
    const AttributeStream& y = b.streams_[i];
    if (x.name != y.name || x.domain != y.domain || x.data.index() != y.data.index()) return false;
    const bool same = std::visit(
        [&y](const auto& xv) { return same_bits(xv, std::get<std::decay_t<decltype(xv)>>(y.data)); }, x.data);
    if (!same) return false;
  }
  return true;
}

std::uint64_t Tile::memory_bytes() const {
  return sizeof(Tile) + capacity_bytes(owned_positions) + capacity_bytes(ghosts) + capacity_bytes(ghost_positions) +
         capacity_bytes(triangles) + attributes.heap_bytes();
}

bool operator==(const Tile& a, const Tile& b) {
  return a.id == b.id && same_bits(a.bounds_min, b.bounds_min) && same_bits(a.bounds_max, b.bounds_max) &&
         same_bits(a.owned_positions, b.owned_positions) && same_bits(a.ghosts, b.ghosts) &&
         same_bits(a.ghost_positions, b.ghost_positions) && same_bits(a.triangles, b.triangles) &&
         a.attributes == b.attributes;
}

bool is_valid_attribute_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxAttributeNameBytes) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.';
    if (!ok) return false;
  }
  return std::find(kCoreStreamNames.begin(), kCoreStreamNames.end(), name) == kCoreStreamNames.end();
}

std::optional<std::string> find_tile_violation(const Tile& tile) {
  if (auto why = check_counts_and_ghosts(tile)) return why;
  if (auto why = check_geometry(tile)) return why;
  for (const AttributeStream& s : tile.attributes.streams()) {
    if (auto why = check_stream(tile, s)) return "stream '" + s.name + "': " + *why;
  }
  return std::nullopt;
}

Status validate(const Tile& tile) {
  if (auto why = find_tile_violation(tile)) {
    return Error{ErrorCode::InvalidArgument, "tile " + std::to_string(tile.id) + ": " + *why};
  }
  return {};
}

}  // namespace grain::streaming
