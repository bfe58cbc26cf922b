// The in-memory tile of the tile store: flat arrays of owned vertices, ghost vertices, triangles and named attribute
// streams (DESIGN.md §2.1). No OpenMesh here; stages that need half-edges build them from these arrays.
#pragma once

#include <array>
#include <compare>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain::streaming {

/// Index of a tile in its store (the k-d partition's leaf number).
using TileId = std::uint32_t;

/// Largest number of vertices (owned + ghosts) or triangles a tile may have. Local vertex refs are uint32, and the
/// decoder refuses counts above this before allocating (2^26 triangles is 256 times the target tile size).
inline constexpr std::uint32_t kMaxTileElements = std::uint32_t{1} << 26;

/// A vertex's stable id in the whole mesh: (owner tile << 32) | index among the owner's owned vertices. It is derived
/// from where the vertex lives, so two tiles that share a vertex agree on its id without talking to each other.
struct GlobalVertexId {
  std::uint64_t value = 0;

  constexpr TileId tile() const { return static_cast<TileId>(value >> 32); }
  constexpr std::uint32_t local() const { return static_cast<std::uint32_t>(value & 0xffffffffu); }
  friend constexpr auto operator<=>(GlobalVertexId, GlobalVertexId) = default;
};

/// The id of owned vertex `local` of tile `tile`.
constexpr GlobalVertexId make_global_id(TileId tile, std::uint32_t local) {
  return {(std::uint64_t{tile} << 32) | local};
}

/// A vertex that a tile's triangles use but another tile owns: the owner and the vertex's index among its owned ones.
struct GhostVertex {
  TileId owner = 0;
  std::uint32_t owner_local = 0;

  constexpr GlobalVertexId global_id() const { return make_global_id(owner, owner_local); }
  friend constexpr auto operator<=>(const GhostVertex&, const GhostVertex&) = default;
};

/// One element of a sparse per-vertex stream (height overrides): an owned vertex's local index and its value.
struct IndexedFloat {
  std::uint32_t index = 0;
  float value = 0.0f;
  friend constexpr bool operator==(const IndexedFloat&, const IndexedFloat&) = default;
};

/// Element type of an attribute stream. Every element is made of 4-byte little-endian words on disk.
enum class AttributeType : std::uint8_t {
  Float32 = 1,
  Int32 = 2,
  UInt32 = 3,
  Vec3f = 4,
  IndexedFloat32 = 5,  ///< an IndexedFloat; only in SparseVertex streams
};

/// What an attribute stream's elements belong to.
enum class AttributeDomain : std::uint8_t {
  Vertex = 1,        ///< one element per OWNED vertex, in local order (ghost values are read from their owners)
  Triangle = 2,      ///< one element per triangle, in triangle order
  SparseVertex = 3,  ///< any number of IndexedFloat, indices of owned vertices, strictly increasing
};

/// Bytes of one element of `type`.
constexpr std::uint32_t attribute_element_bytes(AttributeType type) {
  switch (type) {
    case AttributeType::Float32:
    case AttributeType::Int32:
    case AttributeType::UInt32: return 4;
    case AttributeType::Vec3f: return 12;
    case AttributeType::IndexedFloat32: return 8;
  }
  return 0;
}

/// Short lowercase name of a type or a domain, for messages and reports ("vec3f", "triangle").
std::string_view attribute_type_name(AttributeType type);
std::string_view attribute_domain_name(AttributeDomain domain);

/// The values of a stream; the alternative held decides the AttributeType (same order as the enum, from 1).
using AttributeData = std::variant<std::vector<float>, std::vector<std::int32_t>, std::vector<std::uint32_t>,
                                   std::vector<Vec3f>, std::vector<IndexedFloat>>;

/// The C++ types an attribute stream can hold.
template <class T>
concept AttributeValue = std::is_same_v<T, float> || std::is_same_v<T, std::int32_t> ||
                         std::is_same_v<T, std::uint32_t> || std::is_same_v<T, Vec3f> ||
                         std::is_same_v<T, IndexedFloat>;

/// A named, typed array of per-vertex or per-triangle values: "normal", "smoothed_normal", "region", "height_override".
struct AttributeStream {
  std::string name;  ///< 1..64 bytes of [a-z0-9_.], unique in its tile
  AttributeDomain domain = AttributeDomain::Vertex;
  AttributeData data;

  AttributeType type() const { return static_cast<AttributeType>(data.index() + 1); }
  std::size_t size() const;
  /// The values when the stream holds T, else nullopt.
  template <AttributeValue T>
  std::optional<std::span<const T>> values() const {
    if (const auto* v = std::get_if<std::vector<T>>(&data)) return std::span<const T>(*v);
    return std::nullopt;
  }
  /// Heap bytes held (vector and name capacities).
  std::uint64_t heap_bytes() const;
};

/// The attribute streams of a tile, kept sorted by name (so encoding is deterministic) with unique names.
class AttributeSet {
 public:
  /// Adds `stream`, or replaces the stream of the same name.
  void set(AttributeStream stream);
  /// The stream named `name`, or nullptr.
  const AttributeStream* find(std::string_view name) const;
  /// Removes the stream named `name`; false when there was none.
  bool erase(std::string_view name);
  /// All streams, sorted by name.
  std::span<const AttributeStream> streams() const { return streams_; }
  std::size_t size() const { return streams_.size(); }
  bool empty() const { return streams_.empty(); }
  std::uint64_t heap_bytes() const;
  /// Bitwise equality of names, domains, types and values.
  friend bool operator==(const AttributeSet&, const AttributeSet&);

 private:
  std::vector<AttributeStream> streams_;
};

/// One tile: the vertices it owns, the ghosts its triangles reference, its triangles and its attribute streams.
///
/// Local vertex refs (in `triangles`): r < owned_count() is owned vertex r, whose global id is (id, r);
/// r >= owned_count() is ghost r - owned_count(). ghost_positions[g] is a bitwise copy of the owner's position of
/// ghosts[g], so a tile computes on its own triangles without paging its neighbours. Vertex attributes cover the owned
/// vertices only; a ghost's values are the owner's. Plain data: not thread-safe to mutate, safe to read concurrently.
struct Tile {
  TileId id = 0;
  Vec3f bounds_min;  ///< the tile's box in the partition, mm (vertices it owns lie in it)
  Vec3f bounds_max;
  std::vector<Vec3f> owned_positions;
  std::vector<GhostVertex> ghosts;
  std::vector<Vec3f> ghost_positions;  ///< same length as ghosts
  std::vector<std::array<std::uint32_t, 3>> triangles;
  AttributeSet attributes;

  std::uint32_t owned_count() const { return static_cast<std::uint32_t>(owned_positions.size()); }
  std::uint32_t ghost_count() const { return static_cast<std::uint32_t>(ghosts.size()); }
  std::uint32_t vertex_count() const { return owned_count() + ghost_count(); }
  std::uint32_t triangle_count() const { return static_cast<std::uint32_t>(triangles.size()); }
  bool is_ghost(std::uint32_t ref) const { return ref >= owned_count(); }

  /// Position of local vertex `ref` (owned or ghost); ref < vertex_count().
  Vec3f position(std::uint32_t ref) const {
    GRAIN_ASSERT(ref < vertex_count());
    return ref < owned_count() ? owned_positions[ref] : ghost_positions[ref - owned_count()];
  }
  /// Triangle k's corners, in its own order.
  Triangle triangle(std::uint32_t k) const {
    const auto& c = triangles[k];
    return {{position(c[0]), position(c[1]), position(c[2])}};
  }
  /// Global id of local vertex `ref` (owned or ghost); ref < vertex_count().
  GlobalVertexId global_id(std::uint32_t ref) const {
    GRAIN_ASSERT(ref < vertex_count());
    return ref < owned_count() ? make_global_id(id, ref) : ghosts[ref - owned_count()].global_id();
  }

  /// Adds or replaces a per-owned-vertex stream (values.size() should be owned_count(); validate() checks).
  template <AttributeValue T>
  void set_vertex_attribute(std::string name, std::vector<T> values) {
    attributes.set({std::move(name), AttributeDomain::Vertex, AttributeData(std::move(values))});
  }
  /// Adds or replaces a per-triangle stream (values.size() should be triangle_count()).
  template <AttributeValue T>
  void set_triangle_attribute(std::string name, std::vector<T> values) {
    attributes.set({std::move(name), AttributeDomain::Triangle, AttributeData(std::move(values))});
  }
  /// Adds or replaces a sparse per-owned-vertex stream (indices strictly increasing, < owned_count()).
  void set_sparse_vertex_attribute(std::string name, std::vector<IndexedFloat> values) {
    attributes.set({std::move(name), AttributeDomain::SparseVertex, AttributeData(std::move(values))});
  }
  /// The stream `name` when it exists in `domain`, else nullptr.
  const AttributeStream* find_attribute(std::string_view name, AttributeDomain domain) const {
    const AttributeStream* s = attributes.find(name);
    return s != nullptr && s->domain == domain ? s : nullptr;
  }
  /// The values of the per-vertex stream `name` when it exists and holds T, else nullopt.
  template <AttributeValue T>
  std::optional<std::span<const T>> vertex_attribute(std::string_view name) const {
    const AttributeStream* s = find_attribute(name, AttributeDomain::Vertex);
    return s != nullptr ? s->values<T>() : std::nullopt;
  }
  /// The values of the per-triangle stream `name` when it exists and holds T, else nullopt.
  template <AttributeValue T>
  std::optional<std::span<const T>> triangle_attribute(std::string_view name) const {
    const AttributeStream* s = find_attribute(name, AttributeDomain::Triangle);
    return s != nullptr ? s->values<T>() : std::nullopt;
  }
  /// The elements of the sparse stream `name`, else nullopt.
  std::optional<std::span<const IndexedFloat>> sparse_vertex_attribute(std::string_view name) const {
    const AttributeStream* s = find_attribute(name, AttributeDomain::SparseVertex);
    return s != nullptr ? s->values<IndexedFloat>() : std::nullopt;
  }

  /// Bytes this tile holds in memory: the object plus the capacities of all its vectors and strings. This is what
  /// the tile cache charges against its budget.
  std::uint64_t memory_bytes() const;

  /// Bitwise equality of every field and stream (so -0 != +0 and a NaN equals the same NaN): what a round trip keeps.
  friend bool operator==(const Tile&, const Tile&);
};

/// True when `name` is a valid attribute stream name: 1..64 bytes of [a-z0-9_.], and not a core stream's name
/// ("positions", "ghosts", "ghost_positions", "triangles").
bool is_valid_attribute_name(std::string_view name);

/// Checks a tile's invariants; the first violation as an InvalidArgument error "tile ID: what". Checks: counts within
/// kMaxTileElements; ghost_positions as long as ghosts; no ghost owned by the tile itself, no ghost twice; finite
/// bounds with min <= max; finite positions; every triangle ref < vertex_count(); attribute names valid; vertex and
/// triangle streams as long as their domain; sparse streams of IndexedFloat with strictly increasing indices below
/// owned_count(); IndexedFloat only in sparse streams. O(n log n) in the ghost count, O(n) otherwise.
Status validate(const Tile& tile);

/// The same checks as validate(), returning only the reason ("triangle 5 corner 2 refers to vertex 900, ..."),
/// or nullopt for a valid tile. For decoders that wrap the reason in their own message.
std::optional<std::string> find_tile_violation(const Tile& tile);

}  // namespace grain::streaming
