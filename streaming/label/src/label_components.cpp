// Phases "ghosts", "shared" and "label" of the label stage, and the global step that joins the tiles' same-bin
// components over their border edges into bin components (Miura 2011 §4.1) and merges the small ones.
#include <algorithm>
#include <map>
#include <mutex>
#include <string>

#include "grain/core/region_merge.hpp"
#include "grain/streaming/normals.hpp"
#include "label_internal.hpp"

namespace grain::streaming::regions_detail {

std::uint32_t Context::grain_of(const Triangle& t) const {
  for (std::size_t k = 0; k < grains->mask_count(); ++k) {
    if (grains->holds(k, t)) return static_cast<std::uint32_t>(k + 1);
  }
  return 0;
}

Status Context::for_each_tile(std::string_view phase, const std::function<Status(TileId)>& body) {
  return detail::for_each_tile(
      arena, store.tile_count(),
      [&](TileId id) -> Status {
        if (options.is_cancelled && options.is_cancelled()) {
          return error_in(ErrorCode::Cancelled, options.work_dir.string(), "label stage cancelled");
        }
        return body(id);
      },
      options.on_progress, phase);
}

Status gather_ghost_normals(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<std::vector<GhostVertex>> ghosts(tiles);
  const auto body = [&](TileId id) -> Status {
    auto tile = ctx.store.tile(id);
    GRAIN_TRY(tile);
    ghosts[id] = tile.value()->ghosts;
    return {};
  };
  GRAIN_TRY(ctx.for_each_tile("ghosts", body));
  // Who asks each owner for what: (asking tile, ghost index), in tile order.
  struct Request {
    TileId tile;
    std::uint32_t ghost;
  };
  std::vector<std::vector<Request>> requests(tiles);
  ctx.ghost_normals.assign(tiles, {});
  for (TileId t = 0; t < tiles; ++t) {
    ctx.ghost_normals[t].resize(ghosts[t].size());
    for (std::uint32_t g = 0; g < ghosts[t].size(); ++g) {
      if (ghosts[t][g].owner >= tiles) {
        return error_in(ErrorCode::Malformed, ctx.store.tile_path(t).string(),
                        "ghost " + std::to_string(g) + " names tile " + std::to_string(ghosts[t][g].owner));
      }
      requests[ghosts[t][g].owner].push_back({t, g});
    }
  }
  ctx.shared_owned.assign(tiles, {});
  return ctx.for_each_tile("shared", [&](TileId owner) -> Status {
    if (requests[owner].empty()) return {};
    auto tile = ctx.store.tile(owner);
    GRAIN_TRY(tile);
    const auto smoothed = tile.value()->vertex_attribute<Vec3f>(kSmoothedNormalStream);
    const std::filesystem::path path = ctx.store.tile_path(owner);
    if (!smoothed || smoothed->size() != tile.value()->owned_count()) {
      return stage_missing_in(ErrorCode::Malformed, path.string(),
                              "has no smoothed_normal stream of one value per owned vertex (made by the normals stage)",
                              kNormalsStage);
    }
    std::vector<std::uint32_t>& shared = ctx.shared_owned[owner];
    for (const Request& r : requests[owner]) {
      const std::uint32_t local = ghosts[r.tile][r.ghost].owner_local;
      if (local >= smoothed->size()) {
        return error_in(ErrorCode::Malformed, ctx.store.tile_path(r.tile).string(),
                        "ghost " + std::to_string(r.ghost) + " names vertex " + std::to_string(local) + " of " +
                            path.string() + ", which owns " + std::to_string(smoothed->size()));
      }
      ctx.ghost_normals[r.tile][r.ghost] = (*smoothed)[local];  // distinct elements per request: no race
      shared.push_back(local);
    }
    std::sort(shared.begin(), shared.end());
    shared.erase(std::unique(shared.begin(), shared.end()), shared.end());
    return {};
  });
}

namespace {

Measures triangle_measures(const TriangleData& d, const Tile& tile, std::uint32_t t) {
  Measures m;
  m.triangles = 1;
  m.area = to_fixed(d.area[t]);
  for (int i = 0; i < 3; ++i) {
    if (d.has_normal[t]) m.normal[i] = to_fixed(d.area[t] * d.normal[t][i]);
    m.centroid[i] = to_fixed(d.area[t] * d.centroid[t][i]);
  }
  const auto& tri = tile.triangles[t];
  m.key = triangle_key(tile.position(tri[0]), tile.position(tri[1]), tile.position(tri[2]));
  return m;
}

// Per component: the normals that can support its smallest cone (for the minimax projection).
void collect_cone_points(Context& ctx, const TriangleData& d, std::span<const std::uint32_t> comp,
                         std::vector<Component>& components) {
  std::vector<std::vector<Vec3d>> normals(components.size());
  for (std::uint32_t t = 0; t < comp.size(); ++t) {
    if (!d.has_normal[t]) continue;
    // A repeat of the last normal (neighbouring faces of a plane, in Morton order) adds no support candidate.
    std::vector<Vec3d>& n = normals[comp[t]];
    if (n.empty() || !(n.back() == d.normal[t])) n.push_back(d.normal[t]);
  }
  for (std::size_t c = 0; c < components.size(); ++c) {
    if (normals[c].empty()) continue;
    const Vec3d centre = components[c].bin != kNoBin ? ctx.bins.centre(components[c].bin) : normals[c].front();
    components[c].cone_points = cone_support_candidates(normals[c], centre);
  }
}

// The edges along which same-bin triangles join one component: all, but for charts none across a crease (so every
// crease is an atom border, which the chart merge can keep).
std::vector<InteriorEdge> joining_edges(const Context& ctx, const std::vector<InteriorEdge>& interior) {
  if (!ctx.charts()) return interior;
  std::vector<InteriorEdge> out;
  out.reserve(interior.size());
  for (const InteriorEdge& e : interior) {
    if (!e.crease) out.push_back(e);
  }
  return out;
}

Status label_tile(Context& ctx, TileId id, TileComponents& out, std::vector<BorderSide>& border) {
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  auto data = triangle_data(tile, ctx.ghost_normals[id], ctx.store.tile_path(id), ctx.normal_source());
  GRAIN_TRY(data);
  const TriangleData& d = data.value();
  TileEdges edges = tile_edges(tile, shared_flags(tile, ctx.shared_owned[id]));
  mark_creases(edges.interior, d, ctx.crease_cos);
  const std::uint32_t n = tile.triangle_count();
  std::vector<std::uint32_t> bin(n), grain(n, 0);
  std::vector<std::uint64_t> bin_key(n);  // components join faces of one bin and one grain
  for (std::uint32_t t = 0; t < n; ++t) {
    bin[t] = d.has_normal[t] ? ctx.bins.bin_of(d.normal[t]) : kNoBin;
    if (ctx.grains != nullptr) grain[t] = ctx.grain_of(tile.triangle(t));
    bin_key[t] = std::uint64_t{bin[t]} | std::uint64_t{grain[t]} << 32;
  }
  GRAIN_TRY(write_labels(labels_path(ctx.store.work_dir(), "bin", id), bin));  // the write phase's bin stream
  const std::vector<std::uint64_t> same(n, 0);
  std::uint32_t count = 0, part_count = 0;
  const std::vector<std::uint32_t> comp = local_components(bin_key, joining_edges(ctx, edges.interior), count);
  const std::vector<std::uint32_t> part = local_components(same, edges.interior, part_count);
  out.components.assign(count, {});
  for (std::uint32_t t = 0; t < n; ++t) {
    Component& c = out.components[comp[t]];
    c.bin = bin[t];
    c.grain = grain[t];
    c.local_part = part[t];
    c.measures.add(triangle_measures(d, tile, t));
  }
  if (ctx.projection() == ProjectionRule::Minimax) collect_cone_points(ctx, d, comp, out.components);
  out.boundaries = local_boundaries(comp, edges.interior);
  out.boundary_edges = edges.boundary_edges;
  out.non_manifold_edges = edges.non_manifold_edges;
  out.degenerate = d.degenerate;
  out.unbinned = d.unbinned;
  border = std::move(edges.border);
  for (BorderSide& s : border) {
    s.label = comp[s.triangle];
    s.face_normal = d.face_normal[s.triangle];
  }
  return write_labels(labels_path(ctx.store.work_dir(), "comp", id), comp);
}

}  // namespace

Result<std::vector<TileComponents>> label_tiles(Context& ctx) {
  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<TileComponents> out(tiles);
  std::vector<std::vector<BorderSide>> border(tiles);
  GRAIN_TRY(ctx.for_each_tile("label", [&](TileId id) { return label_tile(ctx, id, out[id], border[id]); }));
  ctx.border = match_border(border, ctx.crease_cos);
  return out;
}

namespace {

// Bins: every region under the minimum area (or without a bin) merges into a neighbour.
std::vector<std::uint32_t> small_region_hosts(const Context& ctx, const RegionTable& bc) {
  std::vector<std::int64_t> area(bc.size());
  std::vector<std::uint8_t> must(bc.size());
  std::vector<RegionBoundary> boundaries;
  for (std::uint32_t r = 0; r < bc.size(); ++r) {
    area[r] = static_cast<std::int64_t>(bc.measures[r].area);
    must[r] = bc.bin[r] == kNoBin ? 1 : 0;
  }
  for (const ChartBorder& b : bc.boundaries) boundaries.push_back({b.a, b.b, b.length});
  return merge_small_regions(area, boundaries, to_fixed(ctx.options.min_region_area_mm2), must);
}

// Charts: atoms grown into charts under the cone bound. No chart is merged past the bound, whatever its area: the
// planner places small charts too. A chart is represented by its lowest atom with a bin (the chart's bin), or by its
// lowest atom when none has one.
std::vector<std::uint32_t> chart_hosts(const Context& ctx, const RegionTable& atoms, std::uint64_t& refused) {
  ChartMergeOptions options;
  options.max_half_angle_rad = chart_half_angle_rad(ctx.options.max_elongation_percent);
  std::vector<std::int64_t> area(atoms.size());
  for (std::uint32_t r = 0; r < atoms.size(); ++r) area[r] = static_cast<std::int64_t>(atoms.measures[r].area);
  const ChartMergeResult charts = merge_charts(area, atoms.cone_points, atoms.boundaries, options);
  refused = charts.rejected;
  const std::size_t n = atoms.size();
  std::vector<std::uint32_t> rep(n, kNone);  // per chart (by its lowest atom): the representative atom
  for (std::uint32_t a = 0; a < n; ++a) {
    std::uint32_t& r = rep[charts.chart_of_atom[a]];
    if (r == kNone || (atoms.bin[r] == kNoBin && atoms.bin[a] != kNoBin)) r = a;
  }
  std::vector<std::uint32_t> host(n);
  for (std::uint32_t a = 0; a < n; ++a) host[a] = rep[charts.chart_of_atom[a]];
  return host;
}

}  // namespace

MergedRegions merge_components(Context& ctx, std::vector<TileComponents>& tiles) {
  MergedRegions merged;
  merged.comp_offset.push_back(0);
  for (const TileComponents& t : tiles) merged.comp_offset.push_back(merged.comp_offset.back() + t.components.size());
  const std::uint64_t total = merged.comp_offset.back();
  std::vector<const Component*> comp(total);
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    for (std::size_t c = 0; c < tiles[t].components.size(); ++c) comp[merged.comp_offset[t] + c] = &tiles[t].components[c];
  }
  const BorderTable& border = ctx.border;
  const auto global_comp = [&](std::uint64_t side) {
    return static_cast<std::uint32_t>(merged.comp_offset[border.tile_of(side)] + border.side_label[side]);
  };
  UnionFind by_bin(total), by_part(total);
  std::vector<ChartBorder> comp_boundaries;
  for (const BorderTable::Pair& p : border.pairs) {
    const std::uint32_t a = global_comp(p.s0), b = global_comp(p.s1);
    by_part.unite(a, b);
    if (comp[a]->bin == comp[b]->bin && comp[a]->grain == comp[b]->grain && !(ctx.charts() && p.crease)) {
      by_bin.unite(a, b);
    } else {
      comp_boundaries.push_back({a, b, p.length, p.crease_length()});
    }
  }
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    const std::uint64_t base = merged.comp_offset[t];
    std::map<std::uint32_t, std::uint32_t> first_of_part;
    for (std::uint32_t c = 0; c < tiles[t].components.size(); ++c) {
      const auto [it, added] = first_of_part.emplace(tiles[t].components[c].local_part, c);
      if (!added) by_part.unite(static_cast<std::uint32_t>(base + it->second), static_cast<std::uint32_t>(base + c));
    }
    for (const LocalBoundary& b : tiles[t].boundaries) {
      comp_boundaries.push_back(
          {static_cast<std::uint32_t>(base + b.a), static_cast<std::uint32_t>(base + b.b), b.length, b.crease_length});
    }
  }
  std::vector<TriangleKey> keys(total);
  for (std::uint64_t c = 0; c < total; ++c) keys[c] = comp[c]->measures.key;
  std::uint32_t bin_count = 0, part_count = 0;
  const std::vector<std::uint32_t> bin_comp = canonical_ids(by_bin, keys, bin_count);
  const std::vector<std::uint32_t> part_of = canonical_ids(by_part, keys, part_count);
  keys = {};
  merged.bin_components = bin_count;
  merged.parts = part_count;

  // The bin components' measures and boundaries, then the merge.
  RegionTable bc;
  bc.bin.assign(bin_count, kNoBin);
  bc.grain.assign(bin_count, 0);
  bc.part.assign(bin_count, 0);
  bc.measures.assign(bin_count, {});
  bc.cone_points.assign(bin_count, {});
  for (std::uint64_t c = 0; c < total; ++c) {
    const std::uint32_t r = bin_comp[c];
    bc.bin[r] = comp[c]->bin;
    bc.grain[r] = comp[c]->grain;
    bc.part[r] = part_of[c];
    bc.measures[r].add(comp[c]->measures);
    bc.cone_points[r].insert(bc.cone_points[r].end(), comp[c]->cone_points.begin(), comp[c]->cone_points.end());
  }
  // A grain border is a border no merge crosses: the merges see only the boundaries within a grain.
  for (const ChartBorder& b : comp_boundaries) {
    const std::uint32_t a = bin_comp[b.a], c = bin_comp[b.b];
    if (a != c && bc.grain[a] == bc.grain[c]) bc.boundaries.push_back({a, c, b.length, b.crease_length});
  }
  // What the merge needs is in bc now: the components' own tables go (in bins mode, with many small components,
  // they were a fifth of the stage's peak).
  comp_boundaries = {};
  comp = {};
  for (TileComponents& t : tiles) t.components = {};
  const std::vector<std::uint32_t> host =
      ctx.charts() ? chart_hosts(ctx, bc, merged.chart_merges_refused) : small_region_hosts(ctx, bc);

  // Merged regions in the order of their smallest key (a host's key may be larger than a guest's).
  std::vector<std::uint32_t> hosts;
  std::vector<TriangleKey> host_key(bin_count, kMaxTriangleKey);
  for (std::uint32_t r = 0; r < bin_count; ++r) {
    if (host[r] == r) hosts.push_back(r);
    host_key[host[r]] = std::min(host_key[host[r]], bc.measures[r].key);
  }
  std::sort(hosts.begin(), hosts.end(), [&](std::uint32_t a, std::uint32_t b) { return host_key[a] < host_key[b]; });
  std::vector<std::uint32_t> id_of_host(bin_count, kNone);
  for (std::uint32_t k = 0; k < hosts.size(); ++k) id_of_host[hosts[k]] = k;
  RegionTable& out = merged.regions;
  out.bin.resize(hosts.size());
  out.grain.resize(hosts.size());
  out.part.resize(hosts.size());
  out.measures.assign(hosts.size(), {});
  out.cone_points.assign(hosts.size(), {});
  for (std::uint32_t k = 0; k < hosts.size(); ++k) {
    out.bin[k] = bc.bin[hosts[k]];
    out.grain[k] = bc.grain[hosts[k]];
    out.part[k] = bc.part[hosts[k]];
  }
  for (std::uint32_t r = 0; r < bin_count; ++r) {
    const std::uint32_t k = id_of_host[host[r]];
    out.measures[k].add(bc.measures[r]);
    out.cone_points[k].insert(out.cone_points[k].end(), bc.cone_points[r].begin(), bc.cone_points[r].end());
  }
  merged.region_of_comp.resize(total);
  for (std::uint64_t c = 0; c < total; ++c) merged.region_of_comp[c] = id_of_host[host[bin_comp[c]]];
  return merged;
}

}  // namespace grain::streaming::regions_detail
