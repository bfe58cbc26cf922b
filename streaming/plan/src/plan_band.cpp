// The band walk of the plan stage (Miura 2011 §4.3.1, rings form): from the vertices a region shares with the
// textured set, graph rings through textured vertices, paging in only the tiles that hold the walked vertices'
// triangles (a vertex's triangles are in its owner tile and in the tiles holding it as a ghost).
#include <algorithm>
#include <numeric>
#include <string>
#include <unordered_set>

#include "grain/core/id_map.hpp"
#include "grain/core/pair_sort.hpp"
#include "grain/streaming/normals.hpp"
#include "plan_internal.hpp"

namespace grain::streaming::plan_detail {

std::optional<std::uint32_t> TileView::local_ref(GlobalVertexId g) const {
  if (g.tile() == tile->id) {
    if (g.local() >= tile->owned_count()) return std::nullopt;
    return g.local();
  }
  const GhostVertex key{g.tile(), g.local()};
  const auto it = std::lower_bound(tile->ghosts.begin(), tile->ghosts.end(), key);
  if (it == tile->ghosts.end() || *it != key) return std::nullopt;
  return tile->owned_count() + static_cast<std::uint32_t>(it - tile->ghosts.begin());
}

std::pair<std::uint32_t, std::uint32_t> TileView::triangle_range(std::int32_t r) const {
  const auto it = std::lower_bound(region_spans.begin(), region_spans.end(), r,
                                   [](const RegionSpan& s, std::int32_t x) { return s.region < x; });
  if (it == region_spans.end() || it->region != r) return {0, 0};
  return {it->first, it->last + 1};
}

namespace {

std::vector<TileView::RegionSpan> region_spans(std::span<const std::int32_t> region) {
  std::vector<TileView::RegionSpan> spans;
  for (std::uint32_t t = 0; t < region.size(); ++t) {
    if (spans.empty() || spans.back().region != region[t]) spans.push_back({region[t], t, t});
    spans.back().last = t;
  }
  std::sort(spans.begin(), spans.end(), [](const auto& a, const auto& b) { return a.region < b.region; });
  std::vector<TileView::RegionSpan> merged;  // one span per region, from its first to its last triangle
  for (const auto& s : spans) {
    if (!merged.empty() && merged.back().region == s.region) {
      merged.back().first = std::min(merged.back().first, s.first);
      merged.back().last = std::max(merged.back().last, s.last);
    } else {
      merged.push_back(s);
    }
  }
  return merged;
}

Result<TileView> make_view(TileStore& store, TileId id) {
  // The views are the cache (the store's would hold the same tiles again), of the streams the walk reads only.
  auto loaded = store.read_tile(id);
  GRAIN_TRY(loaded);
  Tile kept = std::move(loaded).value();
  std::vector<std::string> unread;
  for (const AttributeStream& s : kept.attributes.streams()) {
    if (s.name != kRegionStream && s.name != kNormalStream) unread.push_back(s.name);
  }
  for (const std::string& name : unread) kept.attributes.erase(name);
  TileView view;
  view.tile = std::make_shared<const Tile>(std::move(kept));
  const Tile& tile = *view.tile;
  const std::string path = store.tile_path(id).string();
  auto region = tile.triangle_attribute<std::int32_t>(kRegionStream);
  if (!region) {
    return stage_missing_in(ErrorCode::Malformed, path, "has no region stream (made by the label stage)", kLabelStage);
  }
  auto normal = tile.vertex_attribute<Vec3f>(kNormalStream);
  if (!normal || normal->size() != tile.owned_count()) {
    return stage_missing_in(ErrorCode::Malformed, path, "has no normal stream (made by the normals stage)",
                            kNormalsStage);
  }
  view.region = *region;
  view.normal = *normal;
  view.incident_offsets.assign(tile.vertex_count() + 1, 0);
  for (const auto& tri : tile.triangles) {
    for (const std::uint32_t ref : tri) ++view.incident_offsets[ref + 1];
  }
  std::partial_sum(view.incident_offsets.begin(), view.incident_offsets.end(), view.incident_offsets.begin());
  view.incident.resize(view.incident_offsets.back());
  std::vector<std::uint32_t> fill(view.incident_offsets.begin(), view.incident_offsets.end() - 1);
  for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
    for (const std::uint32_t ref : tile.triangles[t]) view.incident[fill[ref]++] = t;
  }
  view.region_spans = region_spans(view.region);
  view.bytes = tile.memory_bytes() + 4 * (view.incident_offsets.size() + view.incident.size()) +
               sizeof(TileView::RegionSpan) * view.region_spans.size();
  return view;
}

}  // namespace

ViewCache::ViewCache(TileStore& store, std::uint64_t budget_bytes)
    : cache_(
          budget_bytes,
          [&store](const TileId& id) -> Result<std::shared_ptr<const TileView>> {
            auto view = make_view(store, id);
            GRAIN_TRY(view);
            return std::make_shared<const TileView>(std::move(view).value());
          },
          [](const TileView& view) { return view.bytes; }) {}

namespace {

// The walk's state: vertices met (by global id) and triangles collected (by tile and index).
class Walk {
 public:
  Walk(Context& ctx, ViewCache& views, std::uint32_t rank) : ctx_(ctx), views_(views), rank_(rank) {}

  // The last few views used stay at hand: walks run in parallel, and one shared-cache lookup per vertex would make
  // them queue for its lock. A few, so a walk pins little beyond the cache's budget. The view is the walk's to use
  // until its next view() call (no shared_ptr copy per call: both threads would bounce its count between them).
  Result<const TileView*> view(TileId id) {
    for (std::size_t i = 0; i < recent_.size(); ++i) {
      if (recent_[i] && recent_[i]->tile->id == id) {
        if (i > 0) std::rotate(recent_.begin(), recent_.begin() + static_cast<std::ptrdiff_t>(i), recent_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        return recent_[0].get();
      }
    }
    touched_.insert(id);
    auto v = views_.get(id);
    GRAIN_TRY(v);
    std::rotate(recent_.begin(), recent_.end() - 1, recent_.end());
    recent_[0] = std::move(v).value();
    return recent_[0].get();
  }

  // The index of vertex g in the walk, added with its position on first sight.
  std::uint32_t vertex(GlobalVertexId g, Vec3f position) {
    const auto [index, added] = index_.try_emplace(g.value, static_cast<std::uint32_t>(band_.id.size()));
    if (added) {
      band_.id.push_back(g);
      band_.position.push_back(position);
      band_.ring.push_back(-1);
    }
    return index;
  }

  // Every triangle using g, from its owner and its ghost holders; calls visit(view, triangle index).
  template <class Visit>
  Status for_each_triangle_at(GlobalVertexId g, Visit&& visit) {
    const auto in_tile = [&](TileId t) -> Status {
      auto v = view(t);
      GRAIN_TRY(v);
      const TileView& tv = *v.value();
      const auto ref = tv.local_ref(g);
      if (!ref) {
        return error_in(ErrorCode::Malformed, ctx_.store.tile_path(t).string(),
                        "does not hold vertex " + std::to_string(g.value) + " that the ghost lists say it uses");
      }
      for (const std::uint32_t tri : tv.triangles_at(*ref)) GRAIN_TRY(visit(tv, tri));
      return {};
    };
    GRAIN_TRY(in_tile(g.tile()));  // the owner, then the ghost holders in their order
    if (!ctx_.vertices.is_held(g)) return {};
    const auto& holders = ctx_.vertices.holders[g.tile()];
    const auto first = std::lower_bound(holders.begin(), holders.end(), std::pair<std::uint32_t, TileId>{g.local(), 0});
    for (auto it = first; it != holders.end() && it->first == g.local(); ++it) GRAIN_TRY(in_tile(it->second));
    return {};
  }

  // Collects the triangle once; returns its corners' walk indices.
  std::array<std::uint32_t, 3> triangle(const TileView& tv, std::uint32_t t) {
    const Tile& tile = *tv.tile;
    std::array<std::uint32_t, 3> corners{};
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t ref = tile.triangles[t][static_cast<std::size_t>(i)];
      corners[static_cast<std::size_t>(i)] = vertex(tile.global_id(ref), tile.position(ref));
    }
    std::uint64_t& word = seen_bits(tile)[t / 64];
    const std::uint64_t bit = std::uint64_t{1} << (t % 64);
    if ((word & bit) == 0) {
      word |= bit;
      const std::uint32_t r = ctx_.rank_of_region[static_cast<std::size_t>(tv.region[t])];
      band_.triangles.push_back(corners);
      band_.triangle_side.push_back(r == rank_ ? 0 : r < rank_ ? 1 : 2);
    }
    return corners;
  }

  Band& band() { return band_; }
  std::uint32_t rank() const { return rank_; }
  const VertexTables& vertices() const { return ctx_.vertices; }
  std::uint32_t tiles_touched() const { return static_cast<std::uint32_t>(touched_.size()); }

 private:
  // The triangles collected so far: a bit per triangle of each tile met (a map from triangle to index took a
  // hundred MB and more on the largest bands, where a tile's bits take 16 KB).
  std::uint64_t* seen_bits(const Tile& tile) {
    if (tile.id == last_seen_tile_) return last_seen_bits_;
    const auto [slot, added] = seen_slot_.try_emplace(tile.id, static_cast<std::uint32_t>(seen_.size()));
    if (added) seen_.emplace_back((tile.triangle_count() + 63) / 64, 0);
    last_seen_tile_ = tile.id;
    last_seen_bits_ = seen_[slot].data();  // stays valid as seen_ grows: the inner buffers move, not copy
    return last_seen_bits_;
  }

  Context& ctx_;
  ViewCache& views_;
  std::uint32_t rank_;
  Band band_;
  IdMap index_;           ///< global vertex id -> walk index
  IdMap seen_slot_;  ///< tile id -> its bits in seen_
  std::vector<std::vector<std::uint64_t>> seen_;
  TileId last_seen_tile_ = ~TileId{0};
  std::uint64_t* last_seen_bits_ = nullptr;
  std::unordered_set<TileId> touched_;
  std::array<std::shared_ptr<const TileView>, 4> recent_;
};

// Rings 0 and 1: the region's triangles in its seed tiles that touch textured vertices; their textured corners
// are ring 1, their own corners ring 0.
Result<std::vector<std::uint32_t>> first_rings(Context& ctx, Walk& walk) {
  const std::uint32_t region = ctx.order.sequence[walk.rank()];
  std::vector<std::uint32_t> ring1;
  for (const TileId t : ctx.seed_tiles[walk.rank()]) {
    auto v = walk.view(t);
    GRAIN_TRY(v);
    const TileView& tv = *v.value();
    const Tile& tile = *tv.tile;
    const auto [begin, end] = tv.triangle_range(static_cast<std::int32_t>(region));
    for (std::uint32_t tri = begin; tri < end; ++tri) {
      if (tv.region[tri] != static_cast<std::int32_t>(region)) continue;
      bool touches = false;
      for (const std::uint32_t ref : tile.triangles[tri]) touches |= walk.vertices().rank_of(tile.global_id(ref)) < walk.rank();
      if (!touches) continue;
      const auto corners = walk.triangle(tv, tri);
      for (const std::uint32_t c : corners) {
        std::int32_t& ring = walk.band().ring[c];
        if (ring >= 0) continue;
        const bool textured = walk.vertices().rank_of(walk.band().id[c]) < walk.rank();
        ring = textured ? 1 : 0;
        if (textured) ring1.push_back(c);
      }
    }
  }
  return ring1;
}

// Triangles of every ring-0 vertex (for the paper's boundary line) and the rings 2..n through textured vertices.
Status walk_rings(Walk& walk, std::vector<std::uint32_t> frontier, std::int32_t loops) {
  Band& band = walk.band();
  std::vector<std::uint32_t> ring0;
  for (std::uint32_t i = 0; i < band.ring.size(); ++i) {
    if (band.ring[i] == 0) ring0.push_back(i);
  }
  for (const std::uint32_t v : ring0) {
    const Status walked = walk.for_each_triangle_at(band.id[v], [&](const TileView& tv, std::uint32_t t) -> Status {
      walk.triangle(tv, t);
      return {};
    });
    GRAIN_TRY(walked);
  }
  for (std::int32_t ring = 1; ring <= loops && !frontier.empty(); ++ring) {
    std::vector<std::uint32_t> next;
    for (const std::uint32_t v : frontier) {
      const Status walked = walk.for_each_triangle_at(band.id[v], [&](const TileView& tv, std::uint32_t t) -> Status {
        for (const std::uint32_t c : walk.triangle(tv, t)) {
          if (ring == loops || band.ring[c] >= 0) continue;
          if (walk.vertices().rank_of(band.id[c]) >= walk.rank()) continue;
          band.ring[c] = ring + 1;
          next.push_back(c);
        }
        return {};
      });
      GRAIN_TRY(walked);
    }
    frontier = std::move(next);
  }
  return {};
}

// Geometric normals of the band's vertices, from their owner tiles.
Status fetch_normals(Walk& walk) {
  Band& band = walk.band();
  band.normal.assign(band.id.size(), Vec3f{});
  for (std::uint32_t i = 0; i < band.id.size(); ++i) {
    if (band.ring[i] < 0) continue;
    auto v = walk.view(band.id[i].tile());
    GRAIN_TRY(v);
    band.normal[i] = v.value()->normal[band.id[i].local()];
  }
  return {};
}

// The walk's vertices in ascending (position key, global id): the sort order of canonicalise(). (An index sort:
// keys held beside the indices doubled the memory of the largest bands' sorts for a few per cent of speed.)
std::vector<std::uint32_t> canonical_order(const Band& band) {
  const std::size_t n = band.id.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::vector<PositionKey> keys(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = position_key(band.position[i]);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return keys[a] != keys[b] ? position_key_less(keys[a], keys[b]) : band.id[a] < band.id[b];
  });
  return order;
}

// The band's triangles, corners renumbered and rotated so the smallest comes first (orientation kept), sorted by
// (corners, side).
void sort_triangles(Band& band, std::span<const std::uint32_t> new_index) {
  std::vector<std::pair<std::array<std::uint32_t, 3>, std::uint8_t>> tris(band.triangles.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    std::array<std::uint32_t, 3> c{new_index[band.triangles[t][0]], new_index[band.triangles[t][1]],
                                   new_index[band.triangles[t][2]]};
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    tris[t] = {c, band.triangle_side[t]};
  }
  std::sort(tris.begin(), tris.end());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    band.triangles[t] = tris[t].first;
    band.triangle_side[t] = tris[t].second;
  }
}

// Renumbers the walk by position key, then derives the edges between ring >= 0 vertices.
void canonicalise(Band& band) {
  const std::size_t n = band.id.size();
  const std::vector<std::uint32_t> order = canonical_order(band);
  std::vector<std::uint32_t> new_index(n);
  for (std::uint32_t i = 0; i < n; ++i) new_index[order[i]] = i;
  const auto permute = [&](auto& values) {
    auto copy = values;
    for (std::size_t i = 0; i < n; ++i) values[i] = copy[order[i]];
  };
  permute(band.id);
  permute(band.position);
  permute(band.normal);
  permute(band.ring);
  sort_triangles(band, new_index);
  derive_band_edges(band);
}

}  // namespace

void derive_band_edges(Band& band) {
  band.edges.clear();
  for (const auto& tri : band.triangles) {
    for (int i = 0; i < 3; ++i) {
      std::uint32_t a = tri[static_cast<std::size_t>(i)], b = tri[static_cast<std::size_t>((i + 1) % 3)];
      if (band.ring[a] < 0 || band.ring[b] < 0) continue;
      if (a > b) std::swap(a, b);
      band.edges.emplace_back(a, b);
    }
  }
  sort_unique_node_pairs(band.edges, band.id.size());
}

namespace {

// The walk: the band as met, its index tables and views freed on return.
Result<Band> walk_band(Context& ctx, ViewCache& views, std::uint32_t rank) {
  Walk walk(ctx, views, rank);
  auto ring1 = first_rings(ctx, walk);
  GRAIN_TRY(ring1);
  GRAIN_TRY(walk_rings(walk, std::move(ring1).value(), ctx.options.loops));
  GRAIN_TRY(fetch_normals(walk));
  Band band = std::move(walk.band());
  band.tiles_touched = walk.tiles_touched();
  return band;
}

}  // namespace

Result<Band> gather_band(Context& ctx, ViewCache& views, std::uint32_t rank) {
  auto band = walk_band(ctx, views, rank);  // the walk's tables go before the renumbering's copies are made
  GRAIN_TRY(band);
  canonicalise(band.value());
  return band;
}

}  // namespace grain::streaming::plan_detail
