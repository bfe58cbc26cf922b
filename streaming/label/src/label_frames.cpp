// The projection frame of every merged region (Miura 2011 §4.1: the cap's bin centre and the other regions' central
// triangle; or the mean normal; or the smallest cone's axis), and the split of regions larger than max_extent_mm on a
// grid in their projection plane (progress phases "centre" or "cones", "extent", "split").
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <string>

#include "grain/core/region_merge.hpp"
#include "grain/streaming/normals.hpp"
#include "label_internal.hpp"

namespace grain::streaming::regions_detail {

namespace {

Vec3d fixed_vector(const std::array<Int128, 3>& v) { return {from_fixed(v[0]), from_fixed(v[1]), from_fixed(v[2])}; }

// The direction used when a region has no usable normal sum: its bin's centre, or the pole without a bin.
Vec3d fallback_normal(const Context& ctx, std::uint32_t bin) {
  return bin != kNoBin ? ctx.bins.centre(bin) : ctx.bins.frame().pole;
}

Vec3d mean_normal(const Context& ctx, const Measures& m, std::uint32_t bin) {
  const Vec3d sum = fixed_vector(m.normal);
  return norm(sum) > 0 ? normalized(sum) : fallback_normal(ctx, bin);
}

// The region's local labels per triangle of a tile, mapped to merged regions.
Result<std::vector<std::uint32_t>> merged_region_of_triangles(const Context& ctx, const MergedRegions& merged,
                                                              TileId id, std::uint32_t triangles) {
  auto comp = read_labels(labels_path(ctx.store.work_dir(), "comp", id), triangles);
  GRAIN_TRY(comp);
  std::vector<std::uint32_t> region = std::move(comp).value();
  for (std::uint32_t& r : region) r = merged.region_of_comp[merged.comp_offset[id] + r];
  return region;
}

// The paper's central triangle: the one whose centroid is nearest the region's area centroid.
struct Central {
  double distance2 = std::numeric_limits<double>::infinity();
  TriangleKey key = kMaxTriangleKey;
  Vec3d normal{};
  bool better_than(const Central& o) const { return distance2 != o.distance2 ? distance2 < o.distance2 : key < o.key; }
};

Result<std::vector<Vec3d>> central_normals(Context& ctx, const MergedRegions& merged) {
  const RegionTable& regions = merged.regions;
  std::vector<Vec3d> centroid(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    const double area = from_fixed(regions.measures[r].area);
    centroid[r] = area > 0 ? fixed_vector(regions.measures[r].centroid) / area : Vec3d{};
  }
  std::vector<std::map<std::uint32_t, Central>> per_tile(ctx.store.tile_count());
  const auto body = [&](TileId id) -> Status {
    auto loaded = ctx.store.tile(id);
    GRAIN_TRY(loaded);
    const Tile& tile = *loaded.value();
    auto data = triangle_data(tile, ctx.ghost_normals[id], ctx.store.tile_path(id), ctx.normal_source());
    GRAIN_TRY(data);
    auto region = merged_region_of_triangles(ctx, merged, id, tile.triangle_count());
    GRAIN_TRY(region);
    auto& best = per_tile[id];
    for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
      if (!data.value().has_normal[t]) continue;
      const std::uint32_t r = region.value()[t];
      if (ctx.bins.is_cap(regions.bin[r])) continue;
      const Vec3d d = data.value().centroid[t] - centroid[r];
      Central c{dot(d, d), {}, data.value().normal[t]};
      Central& current = best[r];
      if (c.distance2 > current.distance2) continue;
      const auto& tri = tile.triangles[t];
      c.key = triangle_key(tile.position(tri[0]), tile.position(tri[1]), tile.position(tri[2]));
      if (c.better_than(current)) current = c;
    }
    return {};
  };
  GRAIN_TRY(ctx.for_each_tile("centre", body));
  std::vector<Central> best(regions.size());
  for (const auto& tile : per_tile) {
    for (const auto& [r, c] : tile) {
      if (c.better_than(best[r])) best[r] = c;
    }
  }
  std::vector<Vec3d> out(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    if (ctx.bins.is_cap(regions.bin[r])) {
      out[r] = ctx.bins.centre(regions.bin[r]);
    } else if (std::isfinite(best[r].distance2)) {
      out[r] = best[r].normal;
    } else {
      out[r] = fallback_normal(ctx, regions.bin[r]);
    }
  }
  return out;
}

}  // namespace

Result<std::vector<Frame>> region_frames(Context& ctx, const MergedRegions& merged) {
  const RegionTable& regions = merged.regions;
  std::vector<Vec3d> normal(regions.size());
  std::vector<std::optional<double>> cone_angle(regions.size());
  switch (ctx.projection()) {
    case ProjectionRule::Paper: {
      auto central = central_normals(ctx, merged);
      GRAIN_TRY(central);
      normal = std::move(central).value();
      break;
    }
    case ProjectionRule::Mean:
      for (std::size_t r = 0; r < regions.size(); ++r) normal[r] = mean_normal(ctx, regions.measures[r], regions.bin[r]);
      break;
    case ProjectionRule::Minimax: {
      // The cones can take a while on parts with many regions: reported as a phase of its own.
      detail::PhaseProgress cones(ctx.options.on_progress, "cones", regions.size(), "regions");
      for (std::size_t r = 0; r < regions.size(); ++r) {
        const auto cone = smallest_enclosing_cone(regions.cone_points[r]);
        normal[r] = cone ? cone->axis : mean_normal(ctx, regions.measures[r], regions.bin[r]);
        if (cone) cone_angle[r] = cone->half_angle_rad;
        cones.advance();
      }
      cones.finish();
      break;
    }
  }
  std::vector<Frame> frames(regions.size());
  for (std::size_t r = 0; r < regions.size(); ++r) {
    frames[r] = {normal[r], plane_axes(ctx.bins.frame(), normal[r]), cone_angle[r]};
  }
  return frames;
}

FinalRegions unsplit_regions(const MergedRegions& merged, std::vector<Frame> frames,
                             std::vector<TileComponents>& tiles) {
  FinalRegions out;
  out.label_kind = "comp";
  out.final_of_local.resize(tiles.size());
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    auto& map = out.final_of_local[t];
    map.resize(merged.comp_offset[t + 1] - merged.comp_offset[t]);
    for (std::size_t c = 0; c < map.size(); ++c) map[c] = merged.region_of_comp[merged.comp_offset[t] + c];
    out.local_boundaries.push_back(std::move(tiles[t].boundaries));
  }
  out.frames = std::move(frames);
  out.bin = merged.regions.bin;
  out.grain = merged.regions.grain;
  out.part = merged.regions.part;
  return out;
}

// ---- Splitting for max_extent_mm ----

namespace {

// A box in a projection plane, mm.
struct PlaneBox {
  double u0 = std::numeric_limits<double>::infinity(), u1 = -std::numeric_limits<double>::infinity();
  double v0 = std::numeric_limits<double>::infinity(), v1 = -std::numeric_limits<double>::infinity();
  void add(double u, double v) {
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  void add(const PlaneBox& b) {
    u0 = std::min(u0, b.u0);
    u1 = std::max(u1, b.u1);
    v0 = std::min(v0, b.v0);
    v1 = std::max(v1, b.v1);
  }
  bool fits(double side) const { return u1 - u0 <= side && v1 - v0 <= side; }
};

struct Extent {
  PlaneBox box;
  double longest_edge = 0;
};

// The grid that splits one region: cells of side `cell` centred on the region's box.
struct Grid {
  bool split = false;
  double cell = 0, u0 = 0, v0 = 0;
  std::uint32_t nu = 1, nv = 1;
  std::uint32_t cell_of(double u, double v) const {
    if (!split) return 0;
    const auto index = [&](double x, double origin, std::uint32_t n) {
      return static_cast<std::uint32_t>(std::clamp(std::floor((x - origin) / cell), 0.0, double(n - 1)));
    };
    return index(u, u0, nu) * nv + index(v, v0, nv);
  }
};

Vec3d position_d(const Tile& tile, std::uint32_t ref) { return vec_cast<double>(tile.position(ref)); }

Result<std::vector<Extent>> region_extents(Context& ctx, const MergedRegions& merged, const std::vector<Frame>& frames) {
  std::vector<std::map<std::uint32_t, Extent>> per_tile(ctx.store.tile_count());
  const auto body = [&](TileId id) -> Status {
    auto loaded = ctx.store.tile(id);
    GRAIN_TRY(loaded);
    const Tile& tile = *loaded.value();
    auto region = merged_region_of_triangles(ctx, merged, id, tile.triangle_count());
    GRAIN_TRY(region);
    for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
      const std::uint32_t r = region.value()[t];
      Extent& e = per_tile[id][r];
      const auto& tri = tile.triangles[t];
      for (int i = 0; i < 3; ++i) {
        const Vec3d p = position_d(tile, tri[i]);
        e.box.add(dot(p, frames[r].axes.u), dot(p, frames[r].axes.v));
        e.longest_edge = std::max(e.longest_edge, norm(p - position_d(tile, tri[(i + 1) % 3])));
      }
    }
    return {};
  };
  GRAIN_TRY(ctx.for_each_tile("extent", body));
  std::vector<Extent> out(merged.regions.size());
  for (const auto& tile : per_tile) {
    for (const auto& [r, e] : tile) {
      out[r].box.add(e.box);
      out[r].longest_edge = std::max(out[r].longest_edge, e.longest_edge);
    }
  }
  return out;
}

Result<std::vector<Grid>> region_grids(const std::vector<Extent>& extents, double side) {
  std::vector<Grid> grids(extents.size());
  for (std::size_t r = 0; r < extents.size(); ++r) {
    const PlaneBox& b = extents[r].box;
    if (b.fits(side)) continue;
    // A vertex is within 2/3 of the longest edge of its triangle's centroid, so cells this much smaller than the
    // side keep every piece's projection inside the side.
    const double cell = side - 4.0 / 3.0 * extents[r].longest_edge;
    if (!(cell >= side / 4)) {
      return error_in(ErrorCode::InvalidArgument, "`max_extent_mm`",
                      std::to_string(side) + " mm is too small for triangles with edges up to " +
                          std::to_string(extents[r].longest_edge) + " mm (region " + std::to_string(r) + ")");
    }
    Grid& g = grids[r];
    g.split = true;
    g.cell = cell;
    g.nu = static_cast<std::uint32_t>(std::max(1.0, std::ceil((b.u1 - b.u0) / cell)));
    g.nv = static_cast<std::uint32_t>(std::max(1.0, std::ceil((b.v1 - b.v0) / cell)));
    g.u0 = (b.u0 + b.u1) / 2 - g.nu * cell / 2;
    g.v0 = (b.v0 + b.v1) / 2 - g.nv * cell / 2;
  }
  return grids;
}

// A piece: the triangles of one region and one grid cell connected in one tile.
struct Piece {
  std::uint32_t region = 0;
  std::uint32_t cell = 0;
  Measures measures;
  PlaneBox box;
};

struct TilePieces {
  std::vector<Piece> pieces;
  std::vector<LocalBoundary> boundaries;
};

Status split_tile(Context& ctx, const MergedRegions& merged, const std::vector<Frame>& frames,
                  const std::vector<Grid>& grids, TileId id, TilePieces& out) {
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  const Tile& tile = *loaded.value();
  auto region = merged_region_of_triangles(ctx, merged, id, tile.triangle_count());
  GRAIN_TRY(region);
  const std::uint32_t n = tile.triangle_count();
  std::vector<std::uint64_t> key(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const std::uint32_t r = region.value()[t];
    const auto& tri = tile.triangles[t];
    const Vec3d c = (position_d(tile, tri[0]) + position_d(tile, tri[1]) + position_d(tile, tri[2])) / 3.0;
    key[t] = (std::uint64_t{r} << 32) | grids[r].cell_of(dot(c, frames[r].axes.u), dot(c, frames[r].axes.v));
  }
  const TileEdges edges = tile_edges(tile, shared_flags(tile, ctx.shared_owned[id]));
  std::uint32_t count = 0;
  const std::vector<std::uint32_t> piece = local_components(key, edges.interior, count);
  out.pieces.assign(count, {});
  for (std::uint32_t t = 0; t < n; ++t) {
    Piece& p = out.pieces[piece[t]];
    const std::uint32_t r = region.value()[t];
    p.region = r;
    p.cell = static_cast<std::uint32_t>(key[t]);
    const auto& tri = tile.triangles[t];
    Measures m;
    m.triangles = 1;
    const auto area = triangle_area_vector(tile.position(tri[0]), tile.position(tri[1]), tile.position(tri[2]));
    m.area = area ? to_fixed(norm(*area) / 2) : 0;
    m.key = triangle_key(tile.position(tri[0]), tile.position(tri[1]), tile.position(tri[2]));
    p.measures.add(m);
    for (int i = 0; i < 3; ++i) {
      const Vec3d q = position_d(tile, tri[i]);
      p.box.add(dot(q, frames[r].axes.u), dot(q, frames[r].axes.v));
    }
  }
  out.boundaries = local_boundaries(piece, edges.interior);
  ctx.border.set_labels(id, piece);
  return write_labels(labels_path(ctx.store.work_dir(), "piece", id), piece);
}

}  // namespace

Result<FinalRegions> split_regions(Context& ctx, const MergedRegions& merged, const std::vector<Frame>& frames) {
  const double side = *ctx.options.max_extent_mm;
  auto extents = region_extents(ctx, merged, frames);
  GRAIN_TRY(extents);
  auto grids = region_grids(extents.value(), side);
  GRAIN_TRY(grids);
  FinalRegions out;
  for (const Grid& g : grids.value()) out.split_regions += g.split ? 1 : 0;
  if (out.split_regions == 0) return out;  // the caller falls back to unsplit_regions()

  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<TilePieces> per_tile(tiles);
  GRAIN_TRY(ctx.for_each_tile(
      "split", [&](TileId id) { return split_tile(ctx, merged, frames, grids.value(), id, per_tile[id]); }));

  std::vector<std::uint64_t> offset{0};
  for (const TilePieces& t : per_tile) offset.push_back(offset.back() + t.pieces.size());
  const std::uint64_t total = offset.back();
  std::vector<const Piece*> piece(total);
  std::vector<TriangleKey> keys(total);
  for (TileId t = 0; t < tiles; ++t) {
    for (std::size_t p = 0; p < per_tile[t].pieces.size(); ++p) {
      piece[offset[t] + p] = &per_tile[t].pieces[p];
      keys[offset[t] + p] = per_tile[t].pieces[p].measures.key;
    }
  }
  UnionFind uf(total);
  std::vector<RegionBoundary> raw;
  const BorderTable& border = ctx.border;
  const auto global_piece = [&](std::uint64_t side_index) {
    return static_cast<std::uint32_t>(offset[border.tile_of(side_index)] + border.side_label[side_index]);
  };
  for (const BorderTable::Pair& p : border.pairs) {
    const std::uint32_t a = global_piece(p.s0), b = global_piece(p.s1);
    if (piece[a]->region != piece[b]->region) continue;
    if (piece[a]->cell == piece[b]->cell) {
      uf.unite(a, b);
    } else {
      raw.push_back({a, b, p.length});
    }
  }
  for (TileId t = 0; t < tiles; ++t) {
    for (const LocalBoundary& b : per_tile[t].boundaries) {
      const auto a = static_cast<std::uint32_t>(offset[t] + b.a), c = static_cast<std::uint32_t>(offset[t] + b.b);
      if (piece[a]->region == piece[c]->region) raw.push_back({a, c, b.length});
    }
  }
  std::uint32_t count = 0;
  const std::vector<std::uint32_t> id = canonical_ids(uf, keys, count);
  std::vector<std::uint32_t> region(count);
  std::vector<Measures> measures(count);
  std::vector<PlaneBox> box(count);
  for (std::uint64_t p = 0; p < total; ++p) {
    region[id[p]] = piece[p]->region;
    measures[id[p]].add(piece[p]->measures);
    box[id[p]].add(piece[p]->box);
  }
  std::vector<RegionBoundary> boundaries;
  boundaries.reserve(raw.size());
  for (const RegionBoundary& b : raw) {
    if (id[b.a] != id[b.b]) boundaries.push_back({id[b.a], id[b.b], b.length});
  }
  // Small pieces join a piece of the same region while the union still fits.
  std::vector<std::int64_t> area(count);
  for (std::uint32_t p = 0; p < count; ++p) area[p] = static_cast<std::int64_t>(measures[p].area);
  MergeHooks hooks;
  hooks.can_merge = [&](std::uint32_t small, std::uint32_t host) {
    PlaneBox b = box[host];
    b.add(box[small]);
    return b.fits(side);
  };
  hooks.merged = [&](std::uint32_t small, std::uint32_t host) { box[host].add(box[small]); };
  const std::vector<std::uint32_t> host =
      merge_small_regions(area, boundaries, to_fixed(ctx.options.min_region_area_mm2), {}, hooks);

  std::vector<std::uint32_t> hosts;
  std::vector<TriangleKey> host_key(count, kMaxTriangleKey);
  for (std::uint32_t p = 0; p < count; ++p) {
    if (host[p] == p) hosts.push_back(p);
    host_key[host[p]] = std::min(host_key[host[p]], measures[p].key);
  }
  out.merged_pieces = count - hosts.size();
  std::sort(hosts.begin(), hosts.end(), [&](std::uint32_t a, std::uint32_t b) { return host_key[a] < host_key[b]; });
  std::vector<std::uint32_t> final_of_host(count, kNone);
  for (std::uint32_t k = 0; k < hosts.size(); ++k) {
    final_of_host[hosts[k]] = k;
    const std::uint32_t r = region[hosts[k]];
    out.frames.push_back(frames[r]);
    out.bin.push_back(merged.regions.bin[r]);
    out.grain.push_back(merged.regions.grain[r]);
    out.part.push_back(merged.regions.part[r]);
  }
  out.label_kind = "piece";
  out.final_of_local.resize(tiles);
  for (TileId t = 0; t < tiles; ++t) {
    auto& map = out.final_of_local[t];
    map.resize(per_tile[t].pieces.size());
    for (std::size_t p = 0; p < map.size(); ++p) map[p] = final_of_host[host[id[offset[t] + p]]];
  }
  return out;
}

}  // namespace grain::streaming::regions_detail
