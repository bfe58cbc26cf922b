// check_merged_output: the merged file read back beside the displaced tiles it came from, measured as a weld of its
// corners by exact position would measure it, in bounded memory: the tiles give every corner's vertex (global ids),
// a hash-bucketed pass finds distinct vertices at one position, and edges are counted per tile but for those
// between two vertices that other tiles also use, which are counted together at the end.
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cstring>
#include <span>
#include <unordered_map>

#include "apply_internal.hpp"
#include "grain/core/union_find.hpp"
#include "grain/io/mesh_reader.hpp"
#include "grain/streaming/merge.hpp"
#include "grain/streaming/stage_support.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/whole_file.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

namespace {

/// The vertices of the merged mesh, numbered as the PLY writer numbers them: a tile's owned vertices after those of
/// the tiles before it; a ghost is its owner's vertex.
class VertexNumbers {
 public:
  explicit VertexNumbers(const WorkManifest& manifest) {
    std::uint64_t next = 0;
    for (const TileRecord& t : manifest.tiles) {
      first_.push_back(next);
      next += t.owned_vertices;
    }
    count_ = next;
  }
  std::uint64_t count() const { return count_; }
  std::uint32_t of(const Tile& tile, std::uint32_t ref) const {
    if (ref < tile.owned_count()) return static_cast<std::uint32_t>(first_[tile.id] + ref);
    const GhostVertex& g = tile.ghosts[ref - tile.owned_count()];
    return static_cast<std::uint32_t>(first_[g.owner] + g.owner_local);
  }

 private:
  std::vector<std::uint64_t> first_;
  std::uint64_t count_ = 0;
};

/// A vertex's position bits and number, as the coincidence pass spills them.
struct PositionEntry {
  std::array<std::uint32_t, 3> bits;
  std::uint32_t vertex;
  friend auto operator<=>(const PositionEntry&, const PositionEntry&) = default;
};

std::array<std::uint32_t, 3> bits_of(const Vec3f& p) {
  std::array<std::uint32_t, 3> b;
  std::memcpy(b.data(), &p, sizeof b);
  return b;
}

std::uint64_t hash_of(const std::array<std::uint32_t, 3>& bits) {
  return (std::uint64_t{bits[0]} * 0x9E3779B97F4A7C15ull) ^ (std::uint64_t{bits[1]} * 0xC2B2AE3D27D4EB4Full) ^
         (std::uint64_t{bits[2]} * 0x165667B19E3779F9ull);
}

/// What the passes share: the numbering, the shared-vertex bits, the welds of coincident vertices.
struct CheckState {
  const CheckOptions& options;
  const WorkManifest& manifest;
  VertexNumbers numbers;
  std::vector<bool> shared;  ///< used by more than one tile, or at one position with another vertex
  std::vector<std::uint32_t> position_hash;  ///< of each vertex's owned position bits, to check its ghost copies
  std::unordered_map<std::uint32_t, std::uint32_t> welded;  ///< vertex -> the lowest vertex at its position
  std::uint64_t coincident = 0;                              ///< vertices welded to a lower one
  std::uint32_t weld(std::uint32_t v) const {
    if (welded.empty()) return v;
    const auto it = welded.find(v);
    return it == welded.end() ? v : it->second;
  }
};

Result<Tile> load_applied(const CheckState& s, TileId id) {
  return apply_detail::read_displaced_tile(s.options.work_dir, id, s.manifest.tiles[id]);
}

std::filesystem::path bucket_path(const std::filesystem::path& spill_dir, std::uint32_t bucket) {
  return spill_dir / (std::to_string(bucket) + ".pos");
}

/// Entries gathered for a bucket before they are appended to its file.
constexpr std::size_t kBucketBufferEntries = std::size_t{1} << 16;

Status cancelled_check(const CheckOptions& o) {
  if (o.is_cancelled && o.is_cancelled()) return error_in(ErrorCode::Cancelled, o.output.string(), "check cancelled");
  return {};
}

// Pass 1: marks the vertices other tiles use (their ghosts), and spills every owned vertex's position into
// buckets by a hash of its bits, few enough entries a bucket to sort in a quarter of the budget.
Status spill_positions(CheckState& s, const std::filesystem::path& spill_dir, std::uint32_t buckets) {
  std::vector<std::vector<PositionEntry>> pending(buckets);
  const auto flush = [&](std::uint32_t b) -> Status {
    GRAIN_TRY(detail::append_to_file(bucket_path(spill_dir, b), std::as_bytes(std::span(pending[b]))));
    pending[b].clear();
    return {};
  };
  detail::PhaseProgress progress(s.options.on_progress, "positions", s.manifest.tiles.size(), "tiles");
  for (TileId id = 0; id < s.manifest.tiles.size(); ++id) {
    GRAIN_TRY(cancelled_check(s.options));
    auto tile = load_applied(s, id);
    GRAIN_TRY(tile);
    const Tile& t = tile.value();
    for (std::uint32_t g = 0; g < t.ghost_count(); ++g) s.shared[s.numbers.of(t, t.owned_count() + g)] = true;
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      const PositionEntry e{bits_of(t.owned_positions[v]), s.numbers.of(t, v)};
      const std::uint64_t hash = hash_of(e.bits);
      s.position_hash[e.vertex] = static_cast<std::uint32_t>(hash);
      const auto b = static_cast<std::uint32_t>((hash >> 32) % buckets);
      pending[b].push_back(e);
      if (pending[b].size() == kBucketBufferEntries) GRAIN_TRY(flush(b));
    }
    progress.advance_to(id + 1);
  }
  for (std::uint32_t b = 0; b < buckets; ++b) GRAIN_TRY(flush(b));  // (an empty bucket gets its empty file)
  progress.finish();
  return {};
}

// Pass 2: in each bucket, vertices at one position are welded to the lowest of them, as welding the file's corners
// would; they count as shared, so their edges are counted with every tile's.
Status weld_coincident(CheckState& s, const std::filesystem::path& spill_dir, std::uint32_t buckets) {
  std::vector<PositionEntry> entries;
  for (std::uint32_t b = 0; b < buckets; ++b) {
    const std::filesystem::path path = bucket_path(spill_dir, b);
    GRAIN_TRY(detail::read_whole_file_into(path, [&](std::uint64_t bytes) {
      entries.resize(bytes / sizeof(PositionEntry));  // a torn size reads as a span of another size: an error
      return std::as_writable_bytes(std::span(entries));
    }));
    tbb::parallel_sort(entries.begin(), entries.end());  // by bits, then vertex: a run starts with its lowest
    std::uint32_t lowest = 0;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      if (i == 0 || entries[i].bits != entries[i - 1].bits) {
        lowest = entries[i].vertex;
        continue;
      }
      s.welded.emplace(entries[i].vertex, lowest);
      s.shared[entries[i].vertex] = s.shared[lowest] = true;
      ++s.coincident;
    }
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  return {};
}

/// One use of an undirected edge: (smaller << 32 | larger), and whether the triangle runs larger -> smaller.
struct EdgeUse {
  std::uint64_t key;
  std::uint32_t backward;
  friend auto operator<=>(const EdgeUse&, const EdgeUse&) = default;
};

/// The census of the edges: counts, and the ends of the boundary edges (for the loops).
struct EdgeTally {
  std::uint64_t edges = 0, boundary = 0, non_manifold = 0, inconsistent = 0;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> boundary_ends;

  void count_sorted(const std::vector<EdgeUse>& uses) {
    for (std::size_t i = 0; i < uses.size();) {
      std::size_t j = i;
      std::uint64_t backward = 0;
      for (; j < uses.size() && uses[j].key == uses[i].key; ++j) backward += uses[j].backward;
      const std::uint64_t n = j - i, forward = n - backward;
      ++edges;
      if (n == 1) {
        ++boundary;
        boundary_ends.emplace_back(static_cast<std::uint32_t>(uses[i].key >> 32),
                                   static_cast<std::uint32_t>(uses[i].key & 0xFFFFFFFFu));
      }
      if (n > 2) ++non_manifold;
      if (forward > 1 || backward > 1) ++inconsistent;
      i = j;
    }
  }
};

// A ghost must have its owner's bits (then the file has one position for each vertex number); by a 32-bit hash
// of them, so a difference goes unseen once in 2^32.
Status compare_ghosts(const CheckState& s, const Tile& t) {
  for (std::uint32_t g = 0; g < t.ghost_count(); ++g) {
    const std::uint32_t v = s.numbers.of(t, t.owned_count() + g);
    if (static_cast<std::uint32_t>(hash_of(bits_of(t.ghost_positions[g]))) != s.position_hash[v]) {
      return error_in(ErrorCode::Malformed, applied_tile_path(s.options.work_dir, t.id).string(),
                      "ghost " + std::to_string(g) + " is not at its owner's position (tile " +
                          std::to_string(t.ghosts[g].owner) + ", vertex " + std::to_string(t.ghosts[g].owner_local) +
                          "): the output does not weld there");
    }
  }
  return {};
}

// The tile's triangles must be the next ones of the file, bit for bit.
Status compare_triangles(const CheckState& s, const Tile& t, io::MeshReader& reader, std::vector<Triangle>& read,
                         std::uint64_t first_triangle) {
  read.resize(t.triangle_count());
  std::size_t got = 0;
  while (got < read.size()) {
    auto n = reader.read(std::span(read).subspan(got));
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    got += n.value();
  }
  if (got != read.size()) {
    return error_in(ErrorCode::Malformed, s.options.output.string(),
                    "ends after " + std::to_string(first_triangle + got) + " triangles; the tiles hold more");
  }
  for (std::uint32_t i = 0; i < t.triangle_count(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = t.position(t.triangles[i][c]);
      if (std::memcmp(&p, &read[i].v[c], sizeof p) != 0) {
        return error_in(ErrorCode::Malformed, s.options.output.string(),
                        "triangle " + std::to_string(first_triangle + i) + " is not tile " + std::to_string(t.id) +
                            "'s triangle " + std::to_string(i));
      }
    }
  }
  return {};
}

// Pass 3: the file beside the tiles, triangle for triangle; components over the welded vertices; each tile's edges
// counted at once unless both ends are shared, those gathered and counted at the end.
Status count_edges(CheckState& s, MeshStatistics& stats, UnionFind& components, EdgeTally& tally) {
  auto reader = io::open_mesh_reader(s.options.output, {});
  GRAIN_TRY(reader);
  std::vector<EdgeUse> local, across;
  std::vector<Triangle> read;
  detail::PhaseProgress progress(s.options.on_progress, "edges", s.manifest.tiles.size(), "tiles");
  std::uint64_t triangles = 0;
  for (TileId id = 0; id < s.manifest.tiles.size(); ++id) {
    GRAIN_TRY(cancelled_check(s.options));
    auto tile = load_applied(s, id);
    GRAIN_TRY(tile);
    const Tile& t = tile.value();
    GRAIN_TRY(compare_ghosts(s, t));
    GRAIN_TRY(compare_triangles(s, t, *reader.value(), read, triangles));
    triangles += t.triangle_count();
    local.clear();
    for (const auto& tri : t.triangles) {
      const std::array<std::uint32_t, 3> v{s.weld(s.numbers.of(t, tri[0])), s.weld(s.numbers.of(t, tri[1])),
                                           s.weld(s.numbers.of(t, tri[2]))};
      components.unite(v[0], v[1]);
      components.unite(v[1], v[2]);
      if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) {
        ++stats.collapsed_triangle_count;
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t a = v[c], b = v[(c + 1) % 3];
        const EdgeUse use{(std::uint64_t{std::min(a, b)} << 32) | std::max(a, b), a > b ? 1u : 0u};
        (s.shared[a] && s.shared[b] ? across : local).push_back(use);
      }
    }
    std::sort(local.begin(), local.end());
    tally.count_sorted(local);
    progress.advance_to(id + 1);
  }
  Triangle extra;
  auto more = reader.value()->read(std::span(&extra, 1));
  GRAIN_TRY(more);
  if (more.value() != 0) {
    return error_in(ErrorCode::Malformed, s.options.output.string(),
                    "holds more than the tiles' " + std::to_string(triangles) + " triangles");
  }
  tbb::parallel_sort(across.begin(), across.end());
  tally.count_sorted(across);
  stats.triangle_count = triangles;
  progress.finish();
  return {};
}

}  // namespace

Result<MeshStatistics> check_merged_output(const CheckOptions& options) {
  auto store = TileStore::open(options.work_dir, kMinApplyMemoryBytes);
  GRAIN_TRY(store);
  const WorkManifest& manifest = store.value().manifest();
  CheckState s{options, manifest, VertexNumbers(manifest), {}, {}, {}, 0};
  const std::uint64_t vertices = s.numbers.count();
  if (vertices > kMaxCheckedVertices) {
    return error_in(ErrorCode::TooLarge, options.work_dir.string(),
                    std::to_string(vertices) + " vertices are more than the check numbers (2^32 - 1)");
  }
  const std::uint64_t fixed = vertices * 8 + vertices / 8;  // union-find, position hashes, shared bits
  if (fixed > options.memory_budget_bytes / 2) {
    return error_in(ErrorCode::TooLarge, options.output.string(),
                    "checking " + std::to_string(vertices) + " vertices needs " + std::to_string(fixed >> 20) +
                        " MiB of tables, more than half of the memory budget");
  }
  s.shared.assign(vertices, false);
  s.position_hash.assign(vertices, 0);
  const std::uint64_t sort_bytes = std::max<std::uint64_t>(options.memory_budget_bytes / 4, 1 << 20);
  const auto buckets = static_cast<std::uint32_t>(
      std::max<std::uint64_t>(1, (vertices * sizeof(PositionEntry) + sort_bytes - 1) / sort_bytes));
  const std::filesystem::path spill_dir = options.work_dir / "tmp" / "check";
  std::error_code ec;
  std::filesystem::remove_all(spill_dir, ec);
  std::filesystem::create_directories(spill_dir, ec);
  if (ec) return io_error(spill_dir, "cannot create the folder", ec.value());
  Status spilled = spill_positions(s, spill_dir, buckets);
  if (spilled.ok()) spilled = weld_coincident(s, spill_dir, buckets);
  std::filesystem::remove_all(spill_dir, ec);
  GRAIN_TRY(spilled);

  MeshStatistics stats;
  UnionFind graph;
  GRAIN_TRY(graph.assign_unset(vertices));
  EdgeTally tally;
  GRAIN_TRY(count_edges(s, stats, graph, tally));
  stats.vertex_count = vertices - s.coincident;
  stats.component_count = graph.set_count();
  graph.reset();
  for (const auto& [a, b] : tally.boundary_ends) graph.unite(a, b);
  stats.boundary_loop_count = graph.set_count();
  stats.edge_count = tally.edges;
  stats.boundary_edge_count = tally.boundary;
  stats.non_manifold_edge_count = tally.non_manifold;
  stats.orientation_inconsistent_edge_count = tally.inconsistent;
  return stats;
}

}  // namespace grain::streaming
