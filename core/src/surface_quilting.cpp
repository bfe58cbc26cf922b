// Zhou 2006 §5: mesh quilting over a curved surface, patch by patch: grow and flatten a patch, quilt its plane, embed
// the elements that lie over it and keep clear of those placed before.
#include "grain/core/surface_quilting.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "element_field.hpp"
#include "grain/core/quilting.hpp"

namespace grain {

namespace {

// Where an element's vertex sits over the base mesh (Zhou 2006 §5: base triangle, barycentric coordinates, height),
// to map it into later patches' planes.
struct BaseLocation {
  std::uint32_t triangle = 0;
  std::array<double, 3> barycentric{};
  double height = 0;
};

struct Placed {
  std::vector<BaseLocation> vertices;  // one per vertex of its mesh
};

// Area-weighted vertex normals of a mesh's own faces (a patch's: no crease is blended in).
std::vector<Vec3d> vertex_normals(const SurfaceMesh& m) {
  std::vector<Vec3d> n(m.positions.size());
  for (const TriangleIds& t : m.triangles) {
    const Vec3d face = cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    for (std::uint32_t v : t) n[v] += face;
  }
  for (Vec3d& v : n) v = normalized(v);
  return n;
}

// Edge neighbours, with those across a crease (faces turning by more than the angle) cut.
std::vector<std::array<std::uint32_t, 3>> smooth_neighbours(const SurfaceMesh& m, double crease_angle_deg) {
  std::vector<std::array<std::uint32_t, 3>> out = triangle_neighbours(m);
  const double cos_crease = std::cos(crease_angle_deg * 3.14159265358979323846 / 180.0);
  const auto normal = [&](std::uint32_t f) {
    const TriangleIds& t = m.triangles[f];
    return normalized(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
  };
  for (std::uint32_t f = 0; f < out.size(); ++f) {
    for (std::uint32_t& g : out[f]) {
      if (g != kNoTriangle && dot(normal(f), normal(g)) < cos_crease) g = kNoTriangle;
    }
  }
  return out;
}

double embedded_bottom_area(const SwatchElement& planar, const SwatchElement& embedded) {
  double area = 0;
  for (const TriangleIds& t : planar.triangles) {
    if (!is_base_face(planar, t)) continue;
    const Vec3d a = vec_cast<double>(embedded.positions[t[0]]), b = vec_cast<double>(embedded.positions[t[1]]),
                c = vec_cast<double>(embedded.positions[t[2]]);
    area += 0.5 * norm(cross(b - a, c - a));
  }
  return area;
}

// An embedded element's height: the largest distance of a vertex from the base under the element (the triangles its
// vertices sit over). Where the surface curves tighter than the element is high the offsets fold and this falls short
// of the planar height; bending over a fillet alone does not change it.
double height_over_base(const SwatchElement& embedded, const std::vector<BaseLocation>& where,
                        const SurfaceMesh& base) {
  std::vector<std::uint32_t> under;
  for (const BaseLocation& at : where) under.push_back(at.triangle);
  std::sort(under.begin(), under.end());
  under.erase(std::unique(under.begin(), under.end()), under.end());
  double height = 0;
  for (std::size_t v = 0; v < embedded.positions.size(); ++v) {
    if (where[v].height <= kBaseToleranceMm) continue;
    const Vec3d x = vec_cast<double>(embedded.positions[v]);
    double nearest = std::numeric_limits<double>::infinity();
    for (std::uint32_t f : under) {
      const TriangleIds& t = base.triangles[f];
      nearest = std::min(nearest, element_detail::point_triangle_distance2(x, base.positions[t[0]], base.positions[t[1]],
                                                                           base.positions[t[2]]));
    }
    height = std::max(height, std::sqrt(nearest));
  }
  return height;
}

class SurfaceQuilter {
 public:
  SurfaceQuilter(const SurfaceMesh& base, const PreparedSwatch& swatch, const SurfaceQuiltingOptions& options)
      : base_(base), prepared_(swatch), swatch_(swatch.swatch()), options_(options),
        neighbours_(smooth_neighbours(base, options.crease_angle_deg)), covered_(base.triangles.size(), 0),
        elements_on_triangle_(base.triangles.size()), local_of_(base.triangles.size(), -1) {}

  Status run();
  SurfaceQuiltingResult finish();

 private:
  Status quilt_patch(std::uint32_t seed);
  void cover_interior(const SurfacePatch& patch);
  std::vector<std::uint32_t> earlier_elements(const SurfacePatch& patch) const;
  std::optional<Vec2d> in_plane(const SurfacePatch& patch, const BaseLocation& at) const;
  void place(const SurfacePatch& patch, const PatchEmbedding& embedding, const QuiltedElement& planar, Vec2d shift,
             std::vector<std::vector<Vec2d>>& footprints);

  const SurfaceMesh& base_;
  const PreparedSwatch& prepared_;
  const Swatch& swatch_;
  const SurfaceQuiltingOptions& options_;
  std::vector<std::array<std::uint32_t, 3>> neighbours_;
  std::vector<std::uint8_t> covered_;
  std::vector<std::vector<std::uint32_t>> elements_on_triangle_;
  std::vector<std::int64_t> local_of_;  // base triangle -> triangle of the current patch, -1 outside it
  std::vector<Placed> placed_;
  SurfaceQuiltingResult result_;
  double patch_area_sum_ = 0;
};

Status SurfaceQuilter::run() {
  for (std::uint32_t seed = 0; seed < base_.triangles.size(); ++seed) {
    if (covered_[seed]) continue;
    if (options_.is_cancelled && options_.is_cancelled()) {
      return error_in(ErrorCode::Cancelled, "element quilting", "cancelled");
    }
    GRAIN_TRY(quilt_patch(seed));
  }
  return {};
}

// The earlier elements with a vertex over the patch.
std::vector<std::uint32_t> SurfaceQuilter::earlier_elements(const SurfacePatch& patch) const {
  std::vector<std::uint32_t> ids;
  for (std::uint32_t f : patch.triangles) ids.insert(ids.end(), elements_on_triangle_[f].begin(), elements_on_triangle_[f].end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

// A vertex's point in the patch's parameter plane, when its base triangle is in the patch.
std::optional<Vec2d> SurfaceQuilter::in_plane(const SurfacePatch& patch, const BaseLocation& at) const {
  const std::int64_t local = local_of_[at.triangle];
  if (local < 0) return std::nullopt;
  const TriangleIds& t = patch.mesh.triangles[static_cast<std::size_t>(local)];
  Vec2d p{};
  for (int k = 0; k < 3; ++k) p = p + patch.map.uv[t[static_cast<std::size_t>(k)]] * at.barycentric[static_cast<std::size_t>(k)];
  return p;
}

Status SurfaceQuilter::quilt_patch(std::uint32_t seed) {
  const double spacing = element_spacing_mm(swatch_);
  const double area = options_.patch_area_mm2 > 0 ? options_.patch_area_mm2 : 100 * spacing * spacing;
  auto patch = grow_patch(base_, neighbours_, seed, {},
                          {.max_area_mm2 = area, .max_area_distortion = options_.max_area_distortion, .min_triangles = 1});
  GRAIN_TRY(patch);
  const SurfacePatch& p = patch.value();
  for (std::uint32_t k = 0; k < p.triangles.size(); ++k) local_of_[p.triangles[k]] = k;
  SurfaceQuiltingReport& r = result_.report;
  r.patch_area_min_mm2 = r.patches == 0 ? p.area_mm2 : std::min(r.patch_area_min_mm2, p.area_mm2);
  patch_area_sum_ += p.area_mm2;
  r.max_area_distortion = std::max(r.max_area_distortion, p.map.max_area_distortion);
  r.patch_shrink_steps += p.shrink_steps;
  const auto patch_number = r.patches++;

  const std::vector<Vec3d> normals = vertex_normals(p.mesh);
  const PatchEmbedding embedding(p, normals);
  Vec2d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()}, hi{-lo.x, -lo.y};
  for (Vec2d q : p.map.uv) {
    lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
    hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
  }
  // The earlier elements: those wholly over the patch are given to the synthesis as output already there (so the
  // patch matches them, §5), the others' footprints are kept clear of.
  std::vector<QuiltedElement> existing;
  std::vector<std::vector<Vec2d>> footprints;
  for (std::uint32_t id : earlier_elements(p)) {
    QuiltedElement e;
    e.mesh.triangles = result_.elements[id].mesh.triangles;
    e.sources = result_.elements[id].sources;
    std::vector<Vec2d> base_points;
    bool whole = true;
    for (const BaseLocation& at : placed_[id].vertices) {
      const auto q = in_plane(p, at);
      if (!q) {
        whole = false;
        continue;
      }
      e.mesh.positions.push_back({static_cast<float>(q->x - lo.x), static_cast<float>(q->y - lo.y), static_cast<float>(at.height)});
      if (std::abs(at.height) <= kBaseToleranceMm) base_points.push_back(*q);
    }
    if (whole) existing.push_back(std::move(e));
    if (!base_points.empty()) footprints.push_back(convex_hull(std::move(base_points)));
  }
  const auto cell_state = [&](Vec2d a, Vec2d b) {
    const auto at = embedding.locate((a + b) * 0.5 + lo);
    if (!at) return CellState::Outside;
    return covered_[p.triangles[at->triangle]] ? CellState::Done : CellState::Quilt;
  };
  if (hi.x > lo.x && hi.y > lo.y) {
    quilting::QuiltRng rng = quilting::QuiltRng::for_stream(options_.seed, patch_number);
    ElementQuiltingOptions planar_options{.size = hi - lo,
                                          .cell_mm = 0.0,
                                          .tolerance = options_.tolerance,
                                          .normal_weight = options_.normal_weight,
                                          .seed = rng.next(),
                                          .deform = options_.deform,
                                          .is_cancelled = options_.is_cancelled,
                                          .cell_state = cell_state,
                                          .existing = std::move(existing)};
    auto planar = quilt_elements(prepared_, planar_options);
    GRAIN_TRY(planar);
    r.planar_elements += planar.value().elements.size();
    for (const QuiltedElement& e : planar.value().elements) place(p, embedding, e, lo, footprints);
  }
  cover_interior(p);
  for (std::uint32_t f : p.triangles) local_of_[f] = -1;
  return {};
}

// Marks as covered the patch's triangles more than an element spacing (in its plane) from where the patch borders
// smooth surface not covered yet: elements near that border were left out as not wholly over the patch, so the
// triangles there stay for a later patch to seed and fill. The seed is always covered, so every patch makes progress.
void SurfaceQuilter::cover_interior(const SurfacePatch& p) {
  std::vector<Vec2d> border;
  for (std::uint32_t k = 0; k < p.triangles.size(); ++k) {
    const std::uint32_t f = p.triangles[k];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t g = neighbours_[f][static_cast<std::size_t>(e)];
      // A crease, the base's own border, the patch itself or a part done before: no element will cross there.
      if (g == kNoTriangle || local_of_[g] >= 0 || covered_[g]) continue;
      border.push_back(p.map.uv[p.mesh.triangles[k][static_cast<std::size_t>(e)]]);
      border.push_back(p.map.uv[p.mesh.triangles[k][static_cast<std::size_t>((e + 1) % 3)]]);
    }
  }
  const double margin = element_spacing_mm(swatch_);
  for (std::uint32_t k = 0; k < p.triangles.size(); ++k) {
    const TriangleIds& t = p.mesh.triangles[k];
    const Vec2d c = (p.map.uv[t[0]] + p.map.uv[t[1]] + p.map.uv[t[2]]) * (1.0 / 3.0);
    double nearest = std::numeric_limits<double>::infinity();
    for (Vec2d b : border) nearest = std::min(nearest, std::hypot(c.x - b.x, c.y - b.y));
    if (nearest > margin || k == 0) covered_[p.triangles[k]] = 1;
  }
}

// Embeds one planar element (moved by `shift` into the patch's parameter plane) when its centre and every vertex lie
// over the patch and its footprint keeps clear of the earlier ones.
void SurfaceQuilter::place(const SurfacePatch& patch, const PatchEmbedding& embedding, const QuiltedElement& planar,
                           Vec2d shift, std::vector<std::vector<Vec2d>>& footprints) {
  SurfaceQuiltingReport& r = result_.report;
  ElementShape shape = measure_element(planar.mesh);
  for (Vec2d& q : shape.footprint) q = q + shift;
  const Vec2d centre = shape.centre + shift;
  if (!embedding.locate(centre)) return;  // another patch's
  const double clearance = 1e-3 * element_spacing_mm(swatch_);
  for (const auto& other : footprints) {
    if (convex_polygons_overlap(shape.footprint, other, clearance)) {
      ++r.collided;
      return;
    }
  }
  std::vector<Vec3f> positions;
  Placed record;
  for (Vec3f v : planar.mesh.positions) {
    const Vec2d q = Vec2d{v.x, v.y} + shift;
    const auto at = embedding.locate(q);
    if (!at) {
      ++r.outside_patch;
      return;
    }
    positions.push_back(vec_cast<float>(embedding.embed(*at, v.z)));
    record.vertices.push_back({patch.triangles[at->triangle], at->barycentric, v.z});
  }
  SurfaceElement e;
  e.mesh = {std::move(positions), planar.mesh.triangles};
  e.sources = planar.sources;
  e.patch = static_cast<std::uint32_t>(r.patches - 1);
  // The shift moved only the footprint: the shape's areas and height are the planar element's.
  e.footprint_area_ratio = shape.base_area_mm2 > 0 ? embedded_bottom_area(planar.mesh, e.mesh) / shape.base_area_mm2 : 1;
  e.height_ratio = shape.height_mm > 0 ? height_over_base(e.mesh, record.vertices, base_) / shape.height_mm : 1;
  const auto id = static_cast<std::uint32_t>(placed_.size());
  for (const BaseLocation& at : record.vertices) {
    auto& list = elements_on_triangle_[at.triangle];
    if (list.empty() || list.back() != id) list.push_back(id);
  }
  footprints.push_back(shape.footprint);
  placed_.push_back(std::move(record));
  r.merged += planar.is_merge();
  ++r.placed;
  result_.elements.push_back(std::move(e));
}

SurfaceQuiltingResult SurfaceQuilter::finish() {
  SurfaceQuiltingReport& r = result_.report;
  if (r.patches > 0) r.patch_area_mean_mm2 = patch_area_sum_ / static_cast<double>(r.patches);
  std::uint64_t footprint_ok = 0, height_ok = 0;
  for (const SurfaceElement& e : result_.elements) {
    footprint_ok += std::abs(e.footprint_area_ratio - 1) <= 0.05;
    height_ok += std::abs(e.height_ratio - 1) <= 0.05;
  }
  if (!result_.elements.empty()) {
    r.footprint_within_5pct = static_cast<double>(footprint_ok) / static_cast<double>(result_.elements.size());
    r.height_within_5pct = static_cast<double>(height_ok) / static_cast<double>(result_.elements.size());
  }
  return std::move(result_);
}

}  // namespace

Result<SurfaceQuiltingResult> quilt_elements_on_surface(const SurfaceMesh& base, const Swatch& swatch,
                                                        const SurfaceQuiltingOptions& options) {
  if (base.triangles.empty()) return error_in(ErrorCode::InvalidArgument, "surface", "has no triangles");
  if (swatch.elements.empty()) return error_in(ErrorCode::InvalidArgument, "swatch", "has no elements");
  if (!(options.patch_area_mm2 >= 0) || !std::isfinite(options.patch_area_mm2)) {
    return error_in(ErrorCode::InvalidArgument, "`patch_area_mm2`", "must be 0 (from the swatch) or positive");
  }
  if (!(options.crease_angle_deg > 0) || !(options.crease_angle_deg <= 180)) {
    return error_in(ErrorCode::InvalidArgument, "`crease_angle_deg`", "must be in (0, 180]");
  }
  if (!(options.max_area_distortion > 0) || !std::isfinite(options.max_area_distortion)) {
    return error_in(ErrorCode::InvalidArgument, "`max_area_distortion`", "must be positive and finite");
  }
  auto prepared = PreparedSwatch::create(swatch, options.cell_mm);
  GRAIN_TRY(prepared);
  SurfaceQuilter quilter(base, prepared.value(), options);
  GRAIN_TRY(quilter.run());
  return quilter.finish();
}

}  // namespace grain
