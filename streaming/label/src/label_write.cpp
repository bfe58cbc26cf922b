// Phase "write" of the label stage: each tile gets its "region" and "bin" streams; the final regions' areas,
// elongations (Miura 2011 eq. 4.1, measured against the projection used), extents and neighbours are gathered.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <utility>

#include "label_internal.hpp"

namespace grain::streaming::regions_detail {

namespace {

// One final region's totals over one tile (then over all tiles, in tile order).
struct Totals {
  Measures measures;
  double max_angle = 0;          // largest φ over triangles with a normal
  double elongation_sum = 0;     // Σ area · e, finite e only
  double weight_sum = 0;         // Σ area
  double plain_sum = 0;          // Σ e (for regions of zero area)
  std::uint64_t with_normal = 0;
  bool infinite = false;         // some φ >= 90°
  double u0 = std::numeric_limits<double>::infinity(), u1 = -std::numeric_limits<double>::infinity();
  double v0 = std::numeric_limits<double>::infinity(), v1 = -std::numeric_limits<double>::infinity();

  void add(const Totals& o) {
    measures.add(o.measures);
    max_angle = std::max(max_angle, o.max_angle);
    elongation_sum += o.elongation_sum;
    weight_sum += o.weight_sum;
    plain_sum += o.plain_sum;
    with_normal += o.with_normal;
    infinite = infinite || o.infinite;
    u0 = std::min(u0, o.u0);
    u1 = std::max(u1, o.u1);
    v0 = std::min(v0, o.v0);
    v1 = std::max(v1, o.v1);
  }
};

struct TileResult {
  std::map<std::uint32_t, Totals> totals;
  std::vector<LocalBoundary> boundaries;
};

// Tile id's boundaries between final regions: its components' boundaries renamed, when the local labels are the
// components (sums of the same edges' fixed-point lengths), else from its interior edges.
std::vector<LocalBoundary> final_boundaries(const Context& ctx, const FinalRegions& fr, TileId id, const Tile& tile,
                                            const TriangleData& d, std::span<const std::uint32_t> final_id) {
  if (fr.local_boundaries.empty()) {
    TileEdges edges = tile_edges(tile, shared_flags(tile, ctx.shared_owned[id]));
    mark_creases(edges.interior, d, ctx.crease_cos);
    return local_boundaries(final_id, edges.interior);
  }
  std::vector<LocalBoundary> out;
  for (const LocalBoundary& b : fr.local_boundaries[id]) {
    const std::uint32_t x = fr.final_of_local[id][b.a], y = fr.final_of_local[id][b.b];
    if (x != y) out.push_back({std::min(x, y), std::max(x, y), b.length, b.crease_length});
  }
  return out;
}

Status write_tile(Context& ctx, const FinalRegions& fr, TileId id, TileResult& out) {
  auto loaded = ctx.store.tile(id);
  GRAIN_TRY(loaded);
  Tile tile = *loaded.value();
  loaded.value().reset();
  const std::uint32_t n = tile.triangle_count();
  auto data = triangle_data(tile, ctx.ghost_normals[id], ctx.store.tile_path(id), ctx.normal_source());
  GRAIN_TRY(data);
  const TriangleData& d = data.value();
  auto local = read_labels(labels_path(ctx.store.work_dir(), fr.label_kind, id), n);
  GRAIN_TRY(local);
  std::vector<std::uint32_t> final_id = std::move(local).value();
  auto bins = read_labels(labels_path(ctx.store.work_dir(), "bin", id), n);  // the label phase's
  GRAIN_TRY(bins);
  for (std::uint32_t& r : final_id) r = fr.final_of_local[id][r];

  std::vector<std::int32_t> region_stream(n), bin_stream(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    const std::uint32_t r = final_id[t];
    region_stream[t] = static_cast<std::int32_t>(r);
    bin_stream[t] = bins.value()[t] == kNoBin ? -1 : static_cast<std::int32_t>(bins.value()[t]);
    Totals& s = out.totals[r];
    const Frame& f = fr.frames[r];
    const auto& tri = tile.triangles[t];
    s.measures.triangles += 1;
    s.measures.area += to_fixed(d.area[t]);
    for (int i = 0; i < 3; ++i) {
      const Vec3d p = vec_cast<double>(tile.position(tri[i]));
      const double u = dot(p, f.axes.u), v = dot(p, f.axes.v);
      s.u0 = std::min(s.u0, u);
      s.u1 = std::max(s.u1, u);
      s.v0 = std::min(s.v0, v);
      s.v1 = std::max(s.v1, v);
    }
    if (!d.has_normal[t]) continue;
    const double angle = angle_between(d.normal[t], f.normal);
    const double e = elongation_percent(angle);
    s.max_angle = std::max(s.max_angle, angle);
    ++s.with_normal;
    if (std::isinf(e)) {
      s.infinite = true;
      continue;
    }
    s.elongation_sum += d.area[t] * e;
    s.weight_sum += d.area[t];
    s.plain_sum += e;
  }
  out.boundaries = final_boundaries(ctx, fr, id, tile, d, final_id);
  ctx.border.set_labels(id, final_id);
  tile.set_triangle_attribute(std::string(kRegionStream), std::move(region_stream));
  tile.set_triangle_attribute(std::string(kBinStream), std::move(bin_stream));
  return ctx.store.write_tile(std::move(tile));
}

std::optional<double> finite(double x) { return std::isfinite(x) ? std::optional(x) : std::nullopt; }

}  // namespace

Result<std::vector<RegionRecord>> write_regions(Context& ctx, const FinalRegions& fr) {
  const std::uint32_t tiles = ctx.store.tile_count();
  std::vector<TileResult> per_tile(tiles);
  GRAIN_TRY(ctx.for_each_tile("write", [&](TileId id) { return write_tile(ctx, fr, id, per_tile[id]); }));

  const std::size_t count = fr.frames.size();
  std::vector<Totals> totals(count);
  std::vector<std::map<std::uint32_t, std::int64_t>> neighbours(count);
  std::vector<std::int64_t> crease_length(count, 0);
  const auto add_boundary = [&](std::uint32_t a, std::uint32_t b, std::int64_t length, std::int64_t crease) {
    neighbours[a][b] += length;
    neighbours[b][a] += length;
    crease_length[a] += crease;
    crease_length[b] += crease;
  };
  for (TileId t = 0; t < tiles; ++t) {
    for (const auto& [r, s] : per_tile[t].totals) totals[r].add(s);
    for (const LocalBoundary& b : per_tile[t].boundaries) add_boundary(b.a, b.b, b.length, b.crease_length);
  }
  const BorderTable& border = ctx.border;
  for (const BorderTable::Pair& p : border.pairs) {
    const std::uint32_t a = border.side_label[p.s0], b = border.side_label[p.s1];
    if (a != b) add_boundary(a, b, p.length, p.crease_length());
  }
  const double chart_angle = chart_half_angle_rad(ctx.options.max_elongation_percent);
  std::vector<RegionRecord> out(count);
  for (std::uint32_t r = 0; r < count; ++r) {
    RegionRecord& rec = out[r];
    const Totals& s = totals[r];
    rec.id = r;
    rec.bin = fr.bin[r] == kNoBin ? -1 : static_cast<std::int32_t>(fr.bin[r]);
    rec.grain = fr.grain[r];
    rec.part = fr.part[r];
    rec.area_mm2 = from_fixed(s.measures.area);
    rec.triangles = s.measures.triangles;
    rec.normal = fr.frames[r].normal;
    rec.u = fr.frames[r].axes.u;
    rec.v = fr.frames[r].axes.v;
    rec.origin_mm = {s.u0, s.v0};
    rec.extent_mm = {s.u1 - s.u0, s.v1 - s.v0};
    if (ctx.charts() || fr.bin[r] != kNoBin) {
      const double theta = ctx.charts() ? chart_angle : ctx.bins.max_angle_rad(fr.bin[r]);
      rec.elongation_bound_percent = finite(elongation_percent(theta));
      rec.elongation_bound2_percent = finite(elongation2_percent(theta));
    }
    if (s.with_normal > 0 && !s.infinite) {
      rec.elongation_max_percent = finite(elongation_percent(s.max_angle));
      rec.elongation_mean_percent =
          s.weight_sum > 0 ? s.elongation_sum / s.weight_sum : s.plain_sum / static_cast<double>(s.with_normal);
    }
    if (fr.frames[r].cone_half_angle_rad) rec.cone_angle_deg = *fr.frames[r].cone_half_angle_rad * 180.0 / std::numbers::pi;
    std::int64_t border_length = 0;
    for (const auto& [other, length] : neighbours[r]) {
      rec.neighbours.push_back({other, from_fixed(length)});
      border_length += length;
    }
    rec.border_length_mm = from_fixed(border_length);
    rec.crease_border_length_mm = from_fixed(crease_length[r]);
  }
  return out;
}

}  // namespace grain::streaming::regions_detail
