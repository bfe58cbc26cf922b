// One region of the plan (Miura 2011 §4.3): its band's heights, placement in the texture (§4.3.3), the seam
// (§4.3.4) and the blend (§4.3.5), written as height overrides of the band's vertices.
#include <algorithm>
#include <cmath>
#include <string>

#include "grain/core/placement.hpp"
#include "grain/core/quilting.hpp"
#include "plan_internal.hpp"

namespace grain::streaming::plan_detail {

namespace {

using quilting::QuiltRng;

// A seam running over a crease vertex costs this share of its height mismatch: the crease hides it.
constexpr double kCreaseSeamCost = 0.1;

// Where a region's points fall in texture pixels before the offset: (p·u − origin_u) / pixel, likewise v.
struct RegionPixels {
  const PlannedRegion& region;
  double inv_pixel;
  std::array<double, 2> at(Vec3f p) const {
    const Vec3d q = vec_cast<double>(p);
    return {(dot(q, region.u) - region.origin_mm[0]) * inv_pixel, (dot(q, region.v) - region.origin_mm[1]) * inv_pixel};
  }
};

// Whether the angle between a and b is more than the angle whose cosine is `cos_limit` (a zero vector: more than
// any angle under 180°). Compares cosines: no acos per vertex and triangle corner.
bool angle_exceeds(Vec3d a, Vec3d b, double cos_limit) {
  const double la = norm(a), lb = norm(b);
  if (!(la > 0) || !(lb > 0)) return cos_limit > -1.0;
  return std::clamp(dot(a, b) / (la * lb), -1.0, 1.0) < cos_limit;
}

// Per band vertex: left out (its normal is too far from the region's), and on a crease (its triangles' normals
// spread wider than the crease angle).
struct Classes {
  std::vector<std::uint8_t> excluded, crease;
};
Classes classify(const Band& band, const PlannedRegion& region, double crease_rad) {
  const std::size_t n = band.id.size();
  Classes c{std::vector<std::uint8_t>(n, 0), std::vector<std::uint8_t>(n, 0)};
  const double cos_crease = std::cos(crease_rad);
  const double cos_half_crease = std::cos(crease_rad / 2);
  for (std::size_t i = 0; i < n; ++i) {
    if (band.ring[i] >= 1) c.excluded[i] = angle_exceeds(vec_cast<double>(band.normal[i]), region.normal, cos_crease);
  }
  for (const auto& tri : band.triangles) {
    const Vec3d a = vec_cast<double>(band.position[tri[0]]);
    const Vec3d face = cross(vec_cast<double>(band.position[tri[1]]) - a, vec_cast<double>(band.position[tri[2]]) - a);
    if (!(norm(face) > 0)) continue;
    for (const std::uint32_t v : tri) {
      if (band.ring[v] < 0) continue;
      if (angle_exceeds(face, vec_cast<double>(band.normal[v]), cos_half_crease)) c.crease[v] = 1;
    }
  }
  return c;
}

double texture_height_at(const HeightMap& texture, std::array<double, 2> px, std::array<double, 2> offset) {
  return texture.sample_bilinear_px(px[0] + offset[0], px[1] + offset[1], Wrap::Repeat);
}

// The region whose texture a textured band vertex takes.
const PlannedRegion& home_region(const Context& ctx, GlobalVertexId g) {
  return ctx.regions[ctx.order.sequence[ctx.vertices.rank_of(g)]];
}

// The current height of a textured band vertex, in its home region's grain: its override, else its home region's
// texture.
double old_height(const Context& ctx, GlobalVertexId g, Vec3f p) {
  if (const auto o = ctx.vertices.override_of(g)) return *o;
  const PlannedRegion& home = home_region(ctx, g);
  const GrainView& grain = ctx.grain_of(home);
  return region_texture_height(home, *grain.texture, grain.pixel_size_mm, p);
}

struct Template {
  PlacementTemplate pixels;
  std::array<double, 2> lo{0, 0};  // template pixel (0, 0) starts here (region pixels)
};

// The band's old heights rasterised on the texture grid (each used vertex in the pixel holding it) over a box that
// holds the used vertices and the region's own projection [0, extent], folded onto the torus: a box wider or taller
// than the texture wraps, so pixels one period apart fall on the same template pixel and add, and the template is
// never larger than the texture (nor its memory). The region's projection is in the box, though the torus does not
// need it, because the pyramid's depth is bounded by the template's shorter side (min_coarse_side_px): the band of
// a region that touches the textured set on one side only is a thin strip, which could get no coarse level and be
// searched at full resolution over every offset.
Template make_template(const Band& band, std::span<const std::uint8_t> used, std::span<const std::array<double, 2>> px,
                       std::span<const double> h_old, std::array<double, 2> extent, const HeightMap& texture) {
  Template t;
  std::array<double, 2> hi = extent;
  for (std::size_t i = 0; i < band.id.size(); ++i) {
    if (!used[i]) continue;
    for (int a = 0; a < 2; ++a) {
      t.lo[a] = std::min(t.lo[a], px[i][a]);
      hi[a] = std::max(hi[a], px[i][a]);
    }
  }
  for (int a = 0; a < 2; ++a) t.lo[a] = std::floor(t.lo[a]);
  const std::array<std::int64_t, 2> period{texture.width(), texture.height()};
  const auto side = [&](int a) {
    return static_cast<std::int32_t>(std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(hi[a] - t.lo[a])) + 1,
                                                             period[static_cast<std::size_t>(a)]));
  };
  t.pixels.width = side(0);
  t.pixels.height = side(1);
  const std::size_t size = static_cast<std::size_t>(t.pixels.width) * static_cast<std::size_t>(t.pixels.height);
  t.pixels.weight.assign(size, 0.0);
  t.pixels.weighted_value.assign(size, 0.0);
  for (std::size_t i = 0; i < band.id.size(); ++i) {
    if (!used[i]) continue;
    const auto x = static_cast<std::size_t>(static_cast<std::int64_t>(std::floor(px[i][0] - t.lo[0])) % period[0]);
    const auto y = static_cast<std::size_t>(static_cast<std::int64_t>(std::floor(px[i][1] - t.lo[1])) % period[1]);
    const std::size_t k = y * static_cast<std::size_t>(t.pixels.width) + x;
    t.pixels.weight[k] += 1.0;
    t.pixels.weighted_value[k] += h_old[i];
  }
  return t;
}

// The region's offset for a placement of its template: texture pixel = template pixel + placement (mod the size), and
// template pixel = region pixel - lo, so offset = placement - lo, reduced into [0, size) (lo is a whole number).
std::array<double, 2> region_offset(const Placement& placed, const Template& t, const HeightMap& texture) {
  const auto reduce = [](std::int64_t v, std::int64_t n) { return static_cast<double>(((v % n) + n) % n); };
  return {reduce(placed.offset_x - static_cast<std::int64_t>(t.lo[0]), texture.width()),
          reduce(placed.offset_y - static_cast<std::int64_t>(t.lo[1]), texture.height())};
}

// An initial region (§4.2): a uniformly chosen offset on the torus (any offset holds any region).
void place_initial(const Context& ctx, PlannedRegion& r, QuiltRng& rng) {
  const HeightMap& texture = *ctx.grain_of(r).texture;
  const auto width = static_cast<std::uint64_t>(texture.width());
  const auto height = static_cast<std::uint64_t>(texture.height());
  r.offset_px = {static_cast<double>(rng.uniform_below(width)), static_cast<double>(rng.uniform_below(height))};
}

// The grain of each band vertex's home (the region's own for ring 0 and corners). With grain lines, another grain's
// vertices are left out of the band, so the border stays a hard line.
std::vector<std::uint32_t> band_home_grains(const Context& ctx, const Band& band, const PlannedRegion& region,
                                            Classes& classes) {
  std::vector<std::uint32_t> home_grain(band.id.size(), region.grain);
  if (ctx.grains.size() < 2) return home_grain;
  for (std::size_t i = 0; i < band.id.size(); ++i) {
    if (band.ring[i] < 1) continue;
    home_grain[i] = home_region(ctx, band.id[i]).grain;
    if (ctx.options.grain_lines && home_grain[i] != region.grain) classes.excluded[i] = 1;
  }
  return home_grain;
}

// The loops blended each side of the seam. Two grains never agree as two placements of one texture can: where the
// band meets another grain, the seam is blended over the whole band (a cross-fade), not over the blend loops alone.
std::int32_t seam_blend_loops(const PlanOptions& o, std::span<const std::uint8_t> used,
                              std::span<const std::uint32_t> home_grain, std::uint32_t grain) {
  for (std::size_t i = 0; i < used.size(); ++i) {
    if (used[i] && home_grain[i] != grain) return std::max(o.blend_loops, (o.loops - 1) / 2);
  }
  return o.blend_loops;
}

struct SeamInput {
  std::vector<double> error;
  std::vector<std::uint32_t> old_nodes, new_nodes;
};

SeamInput seam_input(const Band& band, const Classes& c, std::span<const std::uint8_t> used,
                     std::span<const double> h_old, std::span<const double> h_new, std::int32_t n, std::int32_t m) {
  SeamInput s;
  s.error.assign(band.id.size(), 0.0);
  for (std::uint32_t i = 0; i < band.id.size(); ++i) {
    const std::int32_t ring = band.ring[i];
    if (ring < 0) continue;
    if (ring == 0) {
      s.new_nodes.push_back(i);
      continue;
    }
    if (!used[i]) {
      s.old_nodes.push_back(i);
      continue;
    }
    const double d = h_new[i] - h_old[i];
    s.error[i] = d * d * (c.crease[i] ? kCreaseSeamCost : 1.0);
    if (ring > n - m) {
      s.old_nodes.push_back(i);
    } else if (ring <= m) {
      s.new_nodes.push_back(i);
    }
  }
  return s;
}

}  // namespace

Status plan_region(const Context& ctx, std::uint32_t rank, Band& band, RegionOutcome& out) {
  SeamSums& sums = out.sums;
  const PlanOptions& o = ctx.options;
  const std::uint32_t id = ctx.order.sequence[rank];
  PlannedRegion& region = ctx.regions[id];
  out.grain = region.grain;
  QuiltRng rng = QuiltRng::for_stream(o.seed, id);
  if (region.initial) {
    place_initial(ctx, region, rng);
    return {};
  }
  region.tiles_touched = band.tiles_touched;
  const std::size_t n = band.id.size();
  for (const std::int32_t ring : band.ring) {
    region.band_rings = std::max(region.band_rings, static_cast<std::uint32_t>(std::max(ring, 0)));
  }
  const GrainView& grain = ctx.grain_of(region);
  const RegionPixels pixels{region, 1.0 / grain.pixel_size_mm};
  Classes classes = classify(band, region, o.crease_angle_deg * M_PI / 180.0);
  const std::vector<std::uint32_t> home_grain = band_home_grains(ctx, band, region, classes);
  std::optional<PaperBand> paper_loops;
  if (o.band == BandMode::Paper) {
    paper_loops = apply_paper_loops(band, classes.excluded, o.loops);
    region.band_fallback = !paper_loops;
  }

  std::vector<std::array<double, 2>> px(n);
  std::vector<double> h_old(n, 0.0), h_new(n, 0.0);
  std::vector<std::uint8_t> used(n, 0);  // band vertices that take part: textured and facing the region
  for (std::size_t i = 0; i < n; ++i) {
    if (band.ring[i] < 0) continue;
    px[i] = pixels.at(band.position[i]);
    if (band.ring[i] == 0) continue;
    ++region.band_vertices;
    used[i] = !classes.excluded[i];
    if (!used[i]) ++region.excluded_vertices;
    h_old[i] = ctx.convert_height(old_height(ctx, band.id[i], band.position[i]), home_grain[i], region.grain);
  }
  if (region.band_vertices == region.excluded_vertices) {
    region.no_band = true;
    place_initial(ctx, region, rng);  // nothing to match: plain projection
  } else {
    const Template tmpl = make_template(band, used, px, h_old,
                                        {region.extent_mm[0] / grain.pixel_size_mm, region.extent_mm[1] / grain.pixel_size_mm},
                                        *grain.texture);
    auto placed = find_placement(*grain.placement, tmpl.pixels,
                                 PlacementOptions{.tolerance = o.tolerance, .wrap = true}, rng);
    GRAIN_TRY(placed);
    region.offset_px = region_offset(placed.value(), tmpl, *grain.texture);
    region.placement_rms = std::sqrt(placed.value().error);
    region.placement_candidates = placed.value().candidate_count;
  }
  double before_sq = 0;
  std::uint64_t before_count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (band.ring[i] < 0) continue;
    h_new[i] = texture_height_at(*grain.texture, px[i], region.offset_px);
    if (!used[i]) continue;
    before_sq += (h_new[i] - h_old[i]) * (h_new[i] - h_old[i]);
    ++before_count;
  }
  if (before_count > 0) region.seam_rms_before = std::sqrt(before_sq / static_cast<double>(before_count));
  sums.before_sq += before_sq;
  sums.before_count += before_count;

  // The seam: which band vertices take the new texture.
  const std::int32_t m = seam_blend_loops(o, used, home_grain, region.grain);
  const SeamInput seam = seam_input(band, classes, used, h_old, h_new, o.loops, m);
  const quilting::SeamAdjacency adjacency = quilting::make_seam_adjacency(n, band.edges);
  const quilting::SeamGraph graph{seam.error, adjacency.offsets, adjacency.neighbours};
  std::vector<std::uint8_t> is_new(n, 0);
  switch (o.seam) {
    case SeamMode::None:
      for (std::size_t i = 0; i < n; ++i) is_new[i] = band.ring[i] == 0;
      break;
    case SeamMode::GraphCut: {
      auto cut = quilting::minimum_error_cut(graph, seam.old_nodes, seam.new_nodes);
      GRAIN_TRY(cut);
      is_new = std::move(cut.value().is_new);
      break;
    }
    case SeamMode::Paper: {
      auto traced = paper_loops ? paper_seam_sides(band, *paper_loops, seam.error, m)
                                : std::nullopt;
      region.seam_fallback = !traced;
      if (traced) {
        is_new = std::move(*traced);
        break;
      }
      auto cut = quilting::minimum_error_cut(graph, seam.old_nodes, seam.new_nodes);  // no circuit: the cut
      GRAIN_TRY(cut);
      is_new = std::move(cut.value().is_new);
      break;
    }
  }

  // Blend over m loops each side of the seam (§4.3.5); none keeps the hard cut and writes nothing.
  std::vector<double> h_final(n, 0.0);
  const std::vector<double> distance =
      o.seam == SeamMode::None ? std::vector<double>() : quilting::seam_distances(graph, is_new);
  for (std::size_t i = 0; i < n; ++i) {
    if (band.ring[i] < 0) continue;
    if (band.ring[i] == 0) {
      h_final[i] = h_new[i];
      continue;
    }
    h_final[i] = h_old[i];
    if (!used[i] || distance.empty()) continue;
    const double w = quilting::blend_weight(distance[i], m);
    if (!(w > 0)) continue;
    const double blended = h_old[i] + w * (h_new[i] - h_old[i]);
    // The vertex keeps its home's texture elsewhere, so its override is in its home's grain.
    const auto stored = static_cast<float>(ctx.convert_height(blended, region.grain, home_grain[i]));
    out.overrides.emplace_back(band.id[i], stored);
    h_final[i] = home_grain[i] == region.grain ? stored : blended;
    ++region.overrides;
  }
  double after_sq = 0;
  for (const auto& [a, b] : band.edges) {
    if (is_new[a] == is_new[b]) continue;
    const double jump = h_final[a] - h_final[b];
    after_sq += jump * jump;
    ++region.seam_edges;
    if (ctx.grains.size() < 2) continue;
    const double jump_mm = jump * grain.depth_mm;
    const bool across = home_grain[is_new[a] ? b : a] != region.grain;
    (across ? sums.across_sq_mm : sums.within_sq_mm) += jump_mm * jump_mm;
    ++(across ? sums.across_count : sums.within_count);
  }
  if (region.seam_edges > 0) region.seam_rms_after = std::sqrt(after_sq / static_cast<double>(region.seam_edges));
  sums.after_sq += after_sq;
  sums.after_count += region.seam_edges;
  return {};
}

}  // namespace grain::streaming::plan_detail
