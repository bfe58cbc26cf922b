// The crease field of the seam_excess measure: crease edges found per tile (edges on tile borders matched across
// tiles by their global vertex ids), then a bounded multi-source Dijkstra relaxed over the tiles to its fixed point.
#include "seam_edges.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <span>
#include <cmath>
#include <limits>
#include <numbers>
#include <queue>
#include <tuple>

#include "grain/io/atomic_file.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/stage_support.hpp"
#include "grain/streaming/whole_file.hpp"
#include "grain/streaming/work_folder.hpp"
#include "grain/streaming/tile_edges.hpp"

namespace grain::streaming::apply_detail {

namespace {

const double kCreaseCosine = std::cos(kSeamCreaseAngleDeg * std::numbers::pi / 180.0);
constexpr double kFar = std::numeric_limits<double>::infinity();

Vec3d unit_normal(const Tile& tile, std::uint32_t triangle) {
  const auto& r = tile.triangles[triangle];
  return triangle_normal(Triangle{{tile.position(r[0]), tile.position(r[1]), tile.position(r[2])}});
}

// Two unit normals (zero for a degenerate triangle, which makes no crease) more than the crease angle apart.
bool is_crease(Vec3d a, Vec3d b) {
  if (dot(a, a) == 0.0 || dot(b, b) == 0.0) return false;
  return dot(a, b) < kCreaseCosine;
}

// |p − q| in double: the same bits in either direction and in every tile (ghost positions are the owner's bits).
double edge_length_mm(Vec3f p, Vec3f q) {
  const double dx = double{p.x} - double{q.x}, dy = double{p.y} - double{q.y}, dz = double{p.z} - double{q.z};
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// An edge of a tile with other than two triangles there: matched with the other tiles' copies by its global ids.
struct OpenEdge {
  GlobalVertexId a, b;  // a < b
  TileId tile = 0;
  std::uint32_t lo = 0, hi = 0;  // local refs in `tile`
  std::uint32_t count = 0;       // the tile's triangles with the edge
  Vec3d normal;                  // of the one triangle when count is 1
};

// What the first pass learns of one tile.
struct TileCreases {
  std::vector<std::uint32_t> seeds;     // local refs on crease edges of two triangles of this tile
  std::vector<OpenEdge> open;
  std::vector<TileId> ghost_owners;     // sorted, unique
  std::uint64_t crease_edges = 0;       // of the edges with two triangles here
};

Status scan_tile(TileStore& store, TileId id, TileCreases& out) {
  auto loaded = store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  std::vector<Vec3d> normal(tile.triangle_count());  // each triangle's once, not once per edge
  for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) normal[t] = unit_normal(tile, t);
  for (const TileEdge& e : tile_edges(tile)) {
    if (e.count == 2) {
      if (is_crease(normal[e.first], normal[e.second])) {
        out.seeds.push_back(e.lo);
        out.seeds.push_back(e.hi);
        ++out.crease_edges;
      }
      continue;
    }
    GlobalVertexId a = tile.global_id(e.lo), b = tile.global_id(e.hi);
    std::uint32_t lo = e.lo, hi = e.hi;
    if (b < a) {
      std::swap(a, b);
      std::swap(lo, hi);
    }
    out.open.push_back({a, b, id, lo, hi, e.count, e.count == 1 ? normal[e.first] : Vec3d{}});
  }
  for (const GhostVertex& g : tile.ghosts) out.ghost_owners.push_back(g.owner);
  std::sort(out.ghost_owners.begin(), out.ghost_owners.end());
  out.ghost_owners.erase(std::unique(out.ghost_owners.begin(), out.ghost_owners.end()), out.ghost_owners.end());
  return {};
}

// The copies of every open edge brought together: who counts it, and whether it is a crease (two triangles from
// two tiles more than the angle apart, or three or more triangles); a crease's ends become seeds in every tile
// holding it.
void resolve_open_edges(std::vector<TileCreases>& tiles, CreaseField& field) {
  std::vector<OpenEdge> all;
  for (TileCreases& t : tiles) {
    all.insert(all.end(), t.open.begin(), t.open.end());
    t.open = {};
  }
  std::sort(all.begin(), all.end(), [](const OpenEdge& x, const OpenEdge& y) {
    return std::tie(x.a, x.b, x.tile) < std::tie(y.a, y.b, y.tile);
  });
  for (std::size_t i = 0; i < all.size();) {
    std::size_t end = i;
    std::uint32_t triangles = 0;
    while (end < all.size() && all[end].a == all[i].a && all[end].b == all[i].b) triangles += all[end++].count;
    field.shared.push_back({all[i].a, all[i].b, all[i].tile});
    const bool crease =
        triangles >= 3 || (triangles == 2 && end - i == 2 && is_crease(all[i].normal, all[i + 1].normal));
    if (crease) {
      ++field.crease_edges;
      for (std::size_t k = i; k < end; ++k) {
        tiles[all[k].tile].seeds.push_back(all[k].lo);
        tiles[all[k].tile].seeds.push_back(all[k].hi);
      }
    }
    i = end;
  }
}

double distance_of(const CreaseField::Distances& d, std::uint32_t local) {
  const auto it = std::lower_bound(d.begin(), d.end(), local,
                                   [](const std::pair<std::uint32_t, double>& e, std::uint32_t l) { return e.first < l; });
  return it != d.end() && it->first == local ? it->second : kFar;
}

struct GhostUpdate {
  TileId owner = 0;
  std::uint32_t local = 0;
  double distance = 0;
};

struct Relaxed {
  CreaseField::Distances owned;
  std::vector<GhostUpdate> updates;  // ghosts this tile's triangles brought closer than their owners knew
};

// Neighbours of every local vertex over the tile's triangle sides (CSR), with the sides' lengths. An edge of two
// triangles is listed twice: the shortest paths are the same, and no sort of the sides into edges is needed.
struct Adjacency {
  std::vector<std::uint32_t> start, neighbour;
  std::vector<double> length;
};

Adjacency adjacency(const Tile& tile) {
  Adjacency adj;
  adj.start.assign(tile.vertex_count() + 1, 0);
  const auto for_each_side = [&tile](auto&& visit) {
    for (const auto& tri : tile.triangles) {
      for (std::size_t i = 0; i < 3; ++i) {
        if (tri[i] != tri[(i + 1) % 3]) visit(tri[i], tri[(i + 1) % 3]);
      }
    }
  };
  for_each_side([&](std::uint32_t a, std::uint32_t b) {
    ++adj.start[a + 1];
    ++adj.start[b + 1];
  });
  for (std::size_t v = 0; v < tile.vertex_count(); ++v) adj.start[v + 1] += adj.start[v];
  adj.neighbour.resize(adj.start.back());
  adj.length.resize(adj.start.back());
  std::vector<std::uint32_t> fill(adj.start.begin(), adj.start.end() - 1);
  for_each_side([&](std::uint32_t a, std::uint32_t b) {
    const double length = edge_length_mm(tile.position(a), tile.position(b));
    adj.neighbour[fill[a]] = b;
    adj.length[fill[a]++] = length;
    adj.neighbour[fill[b]] = a;
    adj.length[fill[b]++] = length;
  });
  return adj;
}

// One tile's bounded Dijkstra from its seeds and the distances known so far (read only during a pass).
Status relax_tile(TileStore& store, TileId id, const std::vector<std::uint32_t>& seeds, const CreaseField& field,
                  Relaxed& out) {
  auto loaded = store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  const std::uint32_t owned = tile.owned_count();
  std::vector<double> d(tile.vertex_count(), kFar);
  for (const auto& [local, value] : field.distances[id]) d[local] = value;
  for (std::uint32_t g = 0; g < tile.ghost_count(); ++g) {
    d[owned + g] = distance_of(field.distances[tile.ghosts[g].owner], tile.ghosts[g].owner_local);
  }
  const std::vector<double> before_ghosts(d.begin() + owned, d.end());
  for (const std::uint32_t s : seeds) d[s] = 0.0;
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (std::uint32_t v = 0; v < d.size(); ++v) {
    if (d[v] <= kSeamCreaseDistanceMm) queue.push({d[v], v});
  }
  if (queue.empty()) return {};
  const Adjacency adj = adjacency(tile);
  while (!queue.empty()) {
    const auto [du, u] = queue.top();
    queue.pop();
    if (du > d[u]) continue;
    for (std::uint32_t k = adj.start[u]; k < adj.start[u + 1]; ++k) {
      const double candidate = du + adj.length[k];
      const std::uint32_t v = adj.neighbour[k];
      if (candidate <= kSeamCreaseDistanceMm && candidate < d[v]) {
        d[v] = candidate;
        queue.push({candidate, v});
      }
    }
  }
  for (std::uint32_t v = 0; v < owned; ++v) {
    if (d[v] <= kSeamCreaseDistanceMm) out.owned.emplace_back(v, d[v]);
  }
  for (std::uint32_t g = 0; g < tile.ghost_count(); ++g) {
    if (d[owned + g] < before_ghosts[g]) out.updates.push_back({tile.ghosts[g].owner, tile.ghosts[g].owner_local, d[owned + g]});
  }
  return {};
}

// `current` lowered by `updates` (sorted by local): the smaller distance of each vertex.
CreaseField::Distances lowered(const CreaseField::Distances& current, std::span<const GhostUpdate> updates) {
  CreaseField::Distances out;
  std::size_t i = 0, k = 0;
  while (i < current.size() || k < updates.size()) {
    if (k == updates.size() || (i < current.size() && current[i].first < updates[k].local)) {
      out.push_back(current[i++]);
      continue;
    }
    const std::uint32_t local = updates[k].local;
    double best = i < current.size() && current[i].first == local ? current[i++].second : kFar;
    for (; k < updates.size() && updates[k].local == local; ++k) best = std::min(best, updates[k].distance);
    out.emplace_back(local, best);
  }
  return out;
}

// Folds one pass's results into the field; returns the tiles to relax next: those whose owned distances others
// lowered, and those with a ghost owned by a tile whose distances changed.
std::vector<TileId> fold_pass(const std::vector<TileId>& ran, std::vector<Relaxed>& results,
                              const std::vector<TileCreases>& tiles, CreaseField& field) {
  const std::size_t count = field.distances.size();
  std::vector<std::uint8_t> changed(count, 0), lowered_by_others(count, 0);
  std::vector<GhostUpdate> updates;
  for (std::size_t i = 0; i < ran.size(); ++i) {
    if (results[i].owned != field.distances[ran[i]]) {
      field.distances[ran[i]] = std::move(results[i].owned);
      changed[ran[i]] = 1;
    }
    updates.insert(updates.end(), results[i].updates.begin(), results[i].updates.end());
  }
  std::sort(updates.begin(), updates.end(), [](const GhostUpdate& x, const GhostUpdate& y) {
    return std::tie(x.owner, x.local, x.distance) < std::tie(y.owner, y.local, y.distance);
  });
  for (std::size_t i = 0; i < updates.size();) {
    std::size_t end = i;
    while (end < updates.size() && updates[end].owner == updates[i].owner) ++end;
    const TileId owner = updates[i].owner;
    CreaseField::Distances next = lowered(field.distances[owner], std::span(updates).subspan(i, end - i));
    if (next != field.distances[owner]) {
      field.distances[owner] = std::move(next);
      changed[owner] = lowered_by_others[owner] = 1;
    }
    i = end;
  }
  std::vector<TileId> next;
  for (TileId id = 0; id < count; ++id) {
    const auto& owners = tiles[id].ghost_owners;
    const bool ghost_changed =
        std::any_of(owners.begin(), owners.end(), [&](TileId owner) { return changed[owner] != 0; });
    if (lowered_by_others[id] || ghost_changed) next.push_back(id);
  }
  return next;
}

Status cancelled_check(const CreaseFieldOptions& o) {
  if (o.is_cancelled && o.is_cancelled()) return Error{ErrorCode::Cancelled, "apply stage cancelled"};
  return {};
}

}  // namespace

std::vector<TileEdge> tile_edges(const Tile& tile) {
  std::vector<TileEdge> edges;
  for_each_tile_edge(tile, [&](std::uint32_t lo, std::uint32_t hi, std::span<const std::uint32_t> triangles) {
    const auto count = static_cast<std::uint32_t>(triangles.size());
    edges.push_back({lo, hi, count, triangles[0], triangles[count > 1 ? 1 : 0]});
  });
  return edges;
}

bool CreaseField::is_near(TileId tile, std::uint32_t local) const {
  return distance_of(distances[tile], local) <= kSeamCreaseDistanceMm;
}

bool CreaseField::is_near(const Tile& tile, std::uint32_t ref) const {
  if (ref < tile.owned_count()) return is_near(tile.id, ref);
  const GhostVertex& g = tile.ghosts[ref - tile.owned_count()];
  return is_near(g.owner, g.owner_local);
}

std::vector<std::uint8_t> CreaseField::near_flags(const Tile& tile) const {
  std::vector<std::uint8_t> near(tile.vertex_count(), 0);
  for (const auto& [local, distance] : distances[tile.id]) near[local] = distance <= kSeamCreaseDistanceMm ? 1 : 0;
  for (std::uint32_t g = 0; g < tile.ghost_count(); ++g) near[tile.owned_count() + g] = is_near(tile, tile.owned_count() + g) ? 1 : 0;
  return near;
}

bool CreaseField::counts(TileId tile, const TileEdge& edge, GlobalVertexId a, GlobalVertexId b) const {
  if (edge.count == 2) return true;
  if (b < a) std::swap(a, b);
  const auto it = std::lower_bound(shared.begin(), shared.end(), std::pair(a, b),
                                   [](const SharedEdge& e, const std::pair<GlobalVertexId, GlobalVertexId>& key) {
                                     return std::tie(e.a, e.b) < std::tie(key.first, key.second);
                                   });
  return it == shared.end() || it->a != a || it->b != b || it->counting_tile == tile;
}

Result<CreaseField> find_crease_field(TileStore& store, tbb::task_arena& arena, const CreaseFieldOptions& options) {
  const std::uint32_t count = store.tile_count();
  std::vector<TileCreases> tiles(count);
  const auto scan = [&](TileId id) -> Status {
    GRAIN_TRY(cancelled_check(options));
    return scan_tile(store, id, tiles[id]);
  };
  GRAIN_TRY(detail::for_each_tile(arena, count, scan, options.on_progress, "creases"));
  CreaseField field;
  field.distances.resize(count);
  for (const TileCreases& t : tiles) field.crease_edges += t.crease_edges;
  resolve_open_edges(tiles, field);
  std::vector<TileId> dirty;
  for (TileId id = 0; id < count; ++id) {
    auto& seeds = tiles[id].seeds;
    std::sort(seeds.begin(), seeds.end());
    seeds.erase(std::unique(seeds.begin(), seeds.end()), seeds.end());
    if (!seeds.empty()) dirty.push_back(id);
  }
  while (!dirty.empty()) {
    std::vector<Relaxed> results(dirty.size());
    const auto relax = [&](TileId i) -> Status {
      GRAIN_TRY(cancelled_check(options));
      return relax_tile(store, dirty[i], tiles[dirty[i]].seeds, field, results[i]);
    };
    GRAIN_TRY(detail::for_each_tile(arena, static_cast<std::uint32_t>(dirty.size()), relax));
    dirty = fold_pass(dirty, results, tiles, field);
    ++field.passes;
  }
  return field;
}

namespace {

// creases.bin: "GRCF", version, tile count, crease edges, passes, then per tile its distances (count, then
// (local u32, mm f64) each), the shared edges (count, then (a u64, b u64, counting tile u32) each), and last the
// hash_bytes() of everything before it. Little-endian, as the machines grain runs on.
constexpr char kCreaseMagic[4] = {'G', 'R', 'C', 'F'};
constexpr std::uint32_t kCreaseVersion = 1;

template <class T>
void put(std::vector<std::byte>& out, const T& value) {
  const auto* b = reinterpret_cast<const std::byte*>(&value);
  out.insert(out.end(), b, b + sizeof value);
}

/// Reads values off the front of the bytes; any overrun makes the reader fail and every later read return zeros.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::byte> bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    T value{};
    if (at_ + sizeof value > bytes_.size()) {
      failed_ = true;
      return value;
    }
    std::memcpy(&value, bytes_.data() + at_, sizeof value);
    at_ += sizeof value;
    return value;
  }
  /// Whether `count` elements of `size` bytes can still be read.
  bool holds(std::uint64_t count, std::size_t size) const { return count <= (bytes_.size() - at_) / size; }
  bool ok() const { return !failed_ && at_ == bytes_.size(); }
  bool failed() const { return failed_; }

 private:
  std::span<const std::byte> bytes_;
  std::size_t at_ = 0;
  bool failed_ = false;
};

std::vector<std::byte> encode_crease_field(const CreaseField& field) {
  std::vector<std::byte> out;
  out.insert(out.end(), reinterpret_cast<const std::byte*>(kCreaseMagic),
             reinterpret_cast<const std::byte*>(kCreaseMagic) + 4);
  put(out, kCreaseVersion);
  put(out, static_cast<std::uint32_t>(field.distances.size()));
  put(out, field.crease_edges);
  put(out, field.passes);
  for (const CreaseField::Distances& d : field.distances) {
    put(out, static_cast<std::uint64_t>(d.size()));
    for (const auto& [local, mm] : d) {
      put(out, local);
      put(out, mm);
    }
  }
  put(out, static_cast<std::uint64_t>(field.shared.size()));
  for (const SharedEdge& e : field.shared) {
    put(out, e.a.value);
    put(out, e.b.value);
    put(out, e.counting_tile);
  }
  put(out, hash_bytes(out));
  return out;
}

// The field the bytes hold for `tiles` tiles; nullopt for anything else (another tiling, damage, an old version).
std::optional<CreaseField> decode_crease_field(std::span<const std::byte> bytes, std::uint32_t tiles) {
  if (bytes.size() < 8 + sizeof(std::uint64_t) || std::memcmp(bytes.data(), kCreaseMagic, 4) != 0) return std::nullopt;
  const auto body = bytes.first(bytes.size() - sizeof(std::uint64_t));
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + body.size(), sizeof stored);
  if (stored != hash_bytes(body)) return std::nullopt;
  ByteReader in(body.subspan(4));
  CreaseField field;
  if (in.get<std::uint32_t>() != kCreaseVersion || in.get<std::uint32_t>() != tiles) return std::nullopt;
  field.crease_edges = in.get<std::uint64_t>();
  field.passes = in.get<std::uint32_t>();
  field.distances.resize(tiles);
  for (CreaseField::Distances& d : field.distances) {
    const auto count = in.get<std::uint64_t>();
    if (in.failed() || !in.holds(count, 12)) return std::nullopt;
    d.resize(count);
    for (auto& [local, mm] : d) {
      local = in.get<std::uint32_t>();
      mm = in.get<double>();
    }
  }
  const auto shared = in.get<std::uint64_t>();
  if (in.failed() || !in.holds(shared, 20)) return std::nullopt;
  field.shared.resize(shared);
  for (SharedEdge& e : field.shared) {
    e.a.value = in.get<std::uint64_t>();
    e.b.value = in.get<std::uint64_t>();
    e.counting_tile = in.get<std::uint32_t>();
  }
  if (!in.ok()) return std::nullopt;
  return field;
}

}  // namespace

Result<CreaseField> kept_crease_field(TileStore& store, tbb::task_arena& arena, const CreaseFieldOptions& options) {
  const std::filesystem::path path = crease_field_path(store.work_dir());
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    auto bytes = detail::read_whole_file(path);
    if (bytes.ok()) {
      if (auto kept = decode_crease_field(bytes.value(), store.tile_count())) return std::move(*kept);
    }
  }
  auto found = find_crease_field(store, arena, options);
  GRAIN_TRY(found);
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(encode_crease_field(found.value())));
  GRAIN_TRY(file.value().commit());
  return found;
}

}  // namespace grain::streaming::apply_detail
