// Phases "spill" and "area" of the normals stage: the tile that holds a triangle tells the owners of its ghost
// corners about it, then each tile gathers every incident triangle of its owned vertices (its own and those sent to
// it) into area-weighted normals and 1-rings.
#include <algorithm>
#include <cstring>
#include <map>
#include <numeric>
#include <string>
#include <unordered_map>

#include "grain/streaming/whole_file.hpp"
#include "normals_internal.hpp"

namespace grain::streaming::normals_detail {

namespace {

// The global ref of a tile's local vertex `ref` (owned or ghost).
GhostVertex global_ref(const Tile& tile, std::uint32_t ref) {
  return tile.is_ghost(ref) ? tile.ghosts[ref - tile.owned_count()] : GhostVertex{tile.id, ref};
}

// One incident triangle of an owned vertex: its area vector (when not degenerate) and its other two corners as
// indices of the tile's value table.
struct Incidence {
  Vec3d area{};
  std::uint32_t other[2] = {0, 0};
  std::uint32_t has_area = 0;
};

// The value table of phase "area": the tile's owned vertices and ghosts (indices = local refs), then the vertices
// that only records sent to the tile name.
class VertexTable {
 public:
  explicit VertexTable(const Tile& tile) : tile_(tile) {
    positions_.reserve(tile.vertex_count());
    refs_.reserve(tile.vertex_count());
    for (std::uint32_t r = 0; r < tile.vertex_count(); ++r) {
      positions_.push_back(tile.position(r));
      refs_.push_back(global_ref(tile, r));
    }
    index_.reserve(tile.ghost_count() * 2);
    for (std::uint32_t g = 0; g < tile.ghost_count(); ++g) index_.emplace(tile.ghosts[g].global_id().value, tile.owned_count() + g);
  }

  // The index of vertex `ref` at `position`, added when new. nullopt when `ref` names a vertex the tile would own
  // but does not have (a record that does not fit the tile).
  std::optional<std::uint32_t> index(GhostVertex ref, Vec3f position) {
    if (ref.owner == tile_.id) {
      if (ref.owner_local >= tile_.owned_count()) return std::nullopt;
      return ref.owner_local;
    }
    const auto [it, added] = index_.emplace(ref.global_id().value, static_cast<std::uint32_t>(positions_.size()));
    if (added) {
      positions_.push_back(position);
      refs_.push_back(ref);
    }
    return it->second;
  }

  std::uint32_t size() const { return static_cast<std::uint32_t>(positions_.size()); }
  std::span<const Vec3f> positions() const { return positions_; }
  GhostVertex ref(std::uint32_t i) const { return refs_[i]; }

 private:
  const Tile& tile_;
  std::vector<Vec3f> positions_;
  std::vector<GhostVertex> refs_;
  std::unordered_map<std::uint64_t, std::uint32_t> index_;
};

Result<std::vector<SpillRecord>> read_spills(const std::filesystem::path& work_dir, TileId tile,
                                             std::span<const TileId> senders) {
  std::vector<SpillRecord> records;
  for (const TileId from : senders) {
    const std::filesystem::path path = spill_path(work_dir, tile, from);
    auto bytes = detail::read_whole_file(path);
    GRAIN_TRY(bytes);
    if (bytes.value().size() % sizeof(SpillRecord) != 0) {
      return error_in(ErrorCode::Malformed, path.string(), "is not a whole number of records (changed by another process?)");
    }
    const std::size_t at = records.size();
    records.resize(at + bytes.value().size() / sizeof(SpillRecord));
    std::memcpy(records.data() + at, bytes.value().data(), bytes.value().size());
  }
  return records;
}

// Every incident triangle of every owned vertex, grouped by vertex (offsets.size() == owned + 1).
struct Incidences {
  std::vector<std::uint32_t> offsets;
  std::vector<Incidence> items;
};

// Counts the tile's degenerate triangles (each triangle is in exactly one tile) into `degenerate_triangles`.
Result<Incidences> gather_incidences(const Tile& tile, std::span<const SpillRecord> spills, VertexTable& table,
                                     const std::filesystem::path& work_dir, std::uint64_t& degenerate_triangles) {
  const std::uint32_t owned = tile.owned_count();
  Incidences inc;
  inc.offsets.assign(owned + 1, 0);
  for (const auto& t : tile.triangles) {
    for (const std::uint32_t r : t) {
      if (r < owned) ++inc.offsets[r + 1];
    }
  }
  for (const SpillRecord& s : spills) {
    if (s.owner_local >= owned) {
      return error_in(ErrorCode::Malformed, normals_tmp_dir(work_dir).string(),
                      "a record sent to tile " + std::to_string(tile.id) + " names vertex " +
                          std::to_string(s.owner_local) + " of " + std::to_string(owned));
    }
    ++inc.offsets[s.owner_local + 1];
  }
  std::partial_sum(inc.offsets.begin(), inc.offsets.end(), inc.offsets.begin());
  inc.items.resize(inc.offsets.back());
  std::vector<std::uint32_t> cursor(inc.offsets.begin(), inc.offsets.end() - 1);

  for (const auto& t : tile.triangles) {
    const auto area = triangle_area_vector(tile.position(t[0]), tile.position(t[1]), tile.position(t[2]));
    if (!area) ++degenerate_triangles;
    for (int i = 0; i < 3; ++i) {
      if (t[i] >= owned) continue;
      inc.items[cursor[t[i]]++] = {area.value_or(Vec3d{}), {t[(i + 1) % 3], t[(i + 2) % 3]}, area ? 1u : 0u};
    }
  }
  for (const SpillRecord& s : spills) {
    const auto a = table.index(s.other[0], s.other_position[0]);
    const auto b = table.index(s.other[1], s.other_position[1]);
    if (!a || !b) {
      return error_in(ErrorCode::Malformed, normals_tmp_dir(work_dir).string(),
                      "a record sent to tile " + std::to_string(tile.id) + " names a vertex the tile does not own");
    }
    inc.items[cursor[s.owner_local]++] = {s.area, {*a, *b}, s.has_area};
  }
  return inc;
}

// Keeps only the value-table entries beyond the owned ones that some ring uses, sorted by (tile, local), and
// renumbers the ring's entries accordingly.
std::vector<GhostVertex> compact_foreign(NormalRing& ring, const VertexTable& table, std::uint32_t owned) {
  std::vector<std::uint32_t> used;
  for (const std::uint32_t n : ring.neighbours) {
    if (n >= owned) used.push_back(n);
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  std::sort(used.begin(), used.end(), [&](std::uint32_t a, std::uint32_t b) { return table.ref(a) < table.ref(b); });
  std::vector<std::uint32_t> renumber(table.size(), 0);
  std::vector<GhostVertex> foreign;
  foreign.reserve(used.size());
  for (const std::uint32_t i : used) {
    renumber[i] = owned + static_cast<std::uint32_t>(foreign.size());
    foreign.push_back(table.ref(i));
  }
  for (std::uint32_t& n : ring.neighbours) {
    if (n >= owned) n = renumber[n];
  }
  return foreign;
}

}  // namespace

Result<std::vector<TileId>> spill_tile(TileStore& store, TileId id) {
  auto loaded = store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  std::map<TileId, std::vector<SpillRecord>> by_owner;
  const std::uint32_t owned = tile.owned_count();
  for (const auto& t : tile.triangles) {
    if (t[0] < owned && t[1] < owned && t[2] < owned) continue;
    const std::array<Vec3f, 3> p{tile.position(t[0]), tile.position(t[1]), tile.position(t[2])};
    const auto area = triangle_area_vector(p[0], p[1], p[2]);
    for (int i = 0; i < 3; ++i) {
      if (!tile.is_ghost(t[i])) continue;
      const GhostVertex owner = tile.ghosts[t[i] - tile.owned_count()];
      SpillRecord s;
      s.owner_local = owner.owner_local;
      s.has_area = area ? 1 : 0;
      s.area = area.value_or(Vec3d{});
      for (int k = 0; k < 2; ++k) {
        const int j = (i + 1 + k) % 3;
        s.other[k] = global_ref(tile, t[j]);
        s.other_position[k] = p[j];
      }
      by_owner[owner.owner].push_back(s);
    }
  }
  std::vector<TileId> owners;
  for (const auto& [owner, records] : by_owner) {
    GRAIN_TRY(detail::write_whole_file(spill_path(store.work_dir(), owner, id), std::as_bytes(std::span(records))));
    owners.push_back(owner);
  }
  return owners;
}

Status area_tile(TileStore& store, TileId id, std::span<const TileId> senders, TileCounts& counts) {
  auto loaded = store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  const std::uint32_t owned = tile.owned_count();
  auto spills = read_spills(store.work_dir(), id, senders);
  GRAIN_TRY(spills);
  VertexTable table(tile);
  auto gathered = gather_incidences(tile, spills.value(), table, store.work_dir(), counts.degenerate_triangles);
  GRAIN_TRY(gathered);
  const Incidences& inc = gathered.value();
  std::vector<PositionKey> keys(table.size());
  for (std::uint32_t i = 0; i < table.size(); ++i) keys[i] = position_key(table.positions()[i]);

  std::vector<Vec3f> normals(owned);
  TileRing out;
  out.ring.offsets.assign(1, 0);
  out.ring.offsets.reserve(owned + 1);
  out.ring.neighbours.reserve(inc.items.size() * 2);
  std::vector<Vec3d> areas;
  std::vector<std::uint32_t> ring;
  for (std::uint32_t v = 0; v < owned; ++v) {
    areas.clear();
    ring.clear();
    for (std::uint32_t e = inc.offsets[v]; e < inc.offsets[v + 1]; ++e) {
      const Incidence& item = inc.items[e];
      if (item.has_area != 0) areas.push_back(item.area);
      ring.insert(ring.end(), {item.other[0], item.other[1]});
    }
    if (areas.empty()) {
      ++counts.isolated_vertices;
    } else {
      normals[v] = area_weighted_normal(areas);
      if (normals[v] == Vec3f{}) ++counts.cancelled_vertices;
    }
    // The 1-ring in ascending position key; distinct vertices have distinct positions after welding, so the
    // index only breaks ties between copies of one vertex, which unique() then drops.
    std::sort(ring.begin(), ring.end(), [&](std::uint32_t a, std::uint32_t b) {
      if (position_key_less(keys[a], keys[b])) return true;
      return !position_key_less(keys[b], keys[a]) && a < b;
    });
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
    for (const std::uint32_t n : ring) {
      if (n != v) out.ring.neighbours.push_back(n);
    }
    out.ring.offsets.push_back(static_cast<std::uint32_t>(out.ring.neighbours.size()));
  }
  out.foreign = compact_foreign(out.ring, table, owned);
  GRAIN_TRY(write_values(values_path(store.work_dir(), Buffer::Area, id), normals));
  return write_ring(ring_path(store.work_dir(), id), out);
}

}  // namespace grain::streaming::normals_detail
