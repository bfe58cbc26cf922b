// Masks of the grained set (mask.hpp).
#include "grain/core/mask.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>

namespace grain {

namespace {

// Exactly `count` comma-separated finite numbers.
Result<std::vector<double>> numbers(std::string_view text, std::size_t count) {
  std::vector<double> out;
  for (std::size_t at = 0; at <= text.size();) {
    const std::size_t end = std::min(text.find(',', at), text.size());
    double v = 0;
    const auto [stop, ec] = std::from_chars(text.data() + at, text.data() + end, v);
    if (end == at || ec != std::errc() || stop != text.data() + end || !std::isfinite(v)) return Error{};
    out.push_back(v);
    at = end + 1;
  }
  if (out.size() != count) return Error{};
  return out;
}

Vec3d centroid(const Triangle& t) {
  return (vec_cast<double>(t.v[0]) + vec_cast<double>(t.v[1]) + vec_cast<double>(t.v[2])) / 3.0;
}

}  // namespace

Result<MaskSpec> parse_mask(std::string_view text, const char* option) {
  MaskSpec m;
  m.text = std::string(text);
  const auto bad = [&](const std::string& why) {
    return error_in(ErrorCode::InvalidArgument, option, "'" + m.text + "': " + why);
  };
  if (text.starts_with("box:")) {
    m.kind = MaskKind::Box;
    auto v = numbers(text.substr(4), 6);
    if (!v.ok()) return bad("a box is box:X0,Y0,Z0,X1,Y1,Z1 (six numbers, mm)");
    for (int k = 0; k < 6; ++k) m.box[k] = v.value()[k];
    if (!(m.box[0] <= m.box[3] && m.box[1] <= m.box[4] && m.box[2] <= m.box[5])) {
      return bad("the box's low corner must not be above its high corner");
    }
    return m;
  }
  if (text.starts_with("draft-below:")) {
    m.kind = MaskKind::DraftBelow;
    auto v = numbers(text.substr(12), 1);
    if (!v.ok() || !(v.value()[0] > 0 && v.value()[0] <= 90)) return bad("draft-below:DEG needs 0 < DEG <= 90");
    m.draft_deg = v.value()[0];
    return m;
  }
  if (text.starts_with("group:")) {
    m.kind = MaskKind::Group;
    m.group = std::string(text.substr(6));
    return m;
  }
  if (text.empty()) return bad("a mask is a mesh file, group:NAME, box:X0,Y0,Z0,X1,Y1,Z1 or draft-below:DEG");
  m.kind = MaskKind::Mesh;
  m.mesh_path = m.text;
  return m;
}

Result<GrainSpec> parse_grain_spec(std::string_view text, const char* option) {
  const auto bad = [&](const std::string& why) {
    return error_in(ErrorCode::InvalidArgument, option, "'" + std::string(text) + "': " + why);
  };
  const std::size_t equals = text.find('=');
  const std::size_t last = text.rfind(':');
  const std::size_t before = last == std::string_view::npos || last == 0 ? std::string_view::npos : text.rfind(':', last - 1);
  if (equals == std::string_view::npos || before == std::string_view::npos || before <= equals) {
    return bad("a grain is MASK=TEXTURE:PIXEL_MM:DEPTH_MM (PIXEL_MM may be 'file', DEPTH_MM 'scan')");
  }
  GrainSpec g;
  auto mask = parse_mask(text.substr(0, equals), option);
  GRAIN_TRY(mask);
  g.mask = mask.value().text;
  g.texture = std::string(text.substr(equals + 1, before - equals - 1));
  if (g.texture.empty()) return bad("the texture is missing");
  const std::string_view pixel = text.substr(before + 1, last - before - 1), depth = text.substr(last + 1);
  if (pixel != "file") {
    auto v = numbers(pixel, 1);
    if (!v.ok() || !(v.value()[0] > 0)) return bad("the pixel size must be a length > 0 mm or 'file'");
    g.pixel_size_mm = v.value()[0];
  }
  if (depth != "scan") {
    auto v = numbers(depth, 1);
    if (!v.ok() || !(v.value()[0] > 0)) return bad("the depth must be a length > 0 mm or 'scan'");
    g.depth_mm = v.value()[0];
  }
  return g;
}

double point_triangle_distance(Vec3d p, Vec3d a, Vec3d b, Vec3d c) {
  // The closest point by the Voronoi regions of the triangle's vertices, edges and face.
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return norm(ap);
  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return norm(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return norm(p - (a + ab * (d1 / (d1 - d3))));
  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return norm(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return norm(p - (a + ac * (d2 / (d2 - d6))));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return norm(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
  }
  const double sum = va + vb + vc;
  if (!(std::abs(sum) > 0)) return std::min({norm(ap), norm(bp), norm(cp)});  // degenerate
  return norm(p - (a + ab * (vb / sum) + ac * (vc / sum)));
}

SurfaceProximity::SurfaceProximity(std::vector<Triangle> triangles, double tolerance_mm)
    : triangles_(std::move(triangles)), tolerance_(tolerance_mm) {
  double edges = 0;
  for (const Triangle& t : triangles_) edges += norm(vec_cast<double>(t.v[1]) - vec_cast<double>(t.v[0]));
  const double mean_edge = triangles_.empty() ? 1.0 : edges / static_cast<double>(triangles_.size());
  cell_ = std::max({4 * tolerance_, 2 * mean_edge, 1e-6});
  for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
    Vec3d lo = vec_cast<double>(triangles_[i].v[0]), hi = lo;
    for (const Vec3f v : triangles_[i].v) {
      lo = component_min(lo, vec_cast<double>(v));
      hi = component_max(hi, vec_cast<double>(v));
    }
    const Vec3d grow{tolerance_, tolerance_, tolerance_};
    const auto c0 = cell_of(lo - grow), c1 = cell_of(hi + grow);
    for (std::int64_t x = c0[0]; x <= c1[0]; ++x) {
      for (std::int64_t y = c0[1]; y <= c1[1]; ++y) {
        for (std::int64_t z = c0[2]; z <= c1[2]; ++z) cells_[key({x, y, z})].push_back(i);
      }
    }
  }
}

std::array<std::int64_t, 3> SurfaceProximity::cell_of(Vec3d p) const {
  return {static_cast<std::int64_t>(std::floor(p.x / cell_)), static_cast<std::int64_t>(std::floor(p.y / cell_)),
          static_cast<std::int64_t>(std::floor(p.z / cell_))};
}

std::uint64_t SurfaceProximity::key(std::array<std::int64_t, 3> c) {
  const auto part = [](std::int64_t v) { return static_cast<std::uint64_t>(v) & 0x1fffff; };
  return part(c[0]) | part(c[1]) << 21 | part(c[2]) << 42;
}

bool SurfaceProximity::near(Vec3d p) const {
  const auto it = cells_.find(key(cell_of(p)));
  if (it == cells_.end()) return false;
  for (const std::uint32_t i : it->second) {
    const Triangle& t = triangles_[i];
    if (point_triangle_distance(p, vec_cast<double>(t.v[0]), vec_cast<double>(t.v[1]), vec_cast<double>(t.v[2])) <=
        tolerance_) {
      return true;
    }
  }
  return false;
}

GrainMasks::GrainMasks(std::vector<MaskSpec> grain_only, std::vector<MaskSpec> no_grain, Vec3d pull,
                       std::vector<SurfaceProximity> surfaces)
    : grain_only_(grain_only.size()), pull_(normalized(pull)), surfaces_(std::move(surfaces)) {
  masks_ = std::move(grain_only);
  masks_.insert(masks_.end(), no_grain.begin(), no_grain.end());
  int next = 0;
  for (const MaskSpec& m : masks_) surface_of_.push_back(m.by_surface() ? next++ : -1);
}

bool GrainMasks::holds(std::size_t k, const Triangle& t) const {
  const MaskSpec& m = masks_[k];
  switch (m.kind) {
    case MaskKind::Box: {
      const Vec3d c = centroid(t);
      return c.x >= m.box[0] && c.y >= m.box[1] && c.z >= m.box[2] && c.x <= m.box[3] && c.y <= m.box[4] &&
             c.z <= m.box[5];
    }
    case MaskKind::DraftBelow: {
      const Vec3d n = triangle_normal(t);
      if (!(dot(n, n) > 0)) return false;
      return std::asin(std::min(1.0, std::abs(dot(n, pull_)))) * 180 / std::numbers::pi < m.draft_deg;
    }
    case MaskKind::Mesh:
    case MaskKind::Group: {
      const SurfaceProximity& s = surfaces_[static_cast<std::size_t>(surface_of_[k])];
      // The corners and the centroid: a face that only bridges points of the mask's border is not on it.
      return std::all_of(t.v.begin(), t.v.end(), [&](Vec3f v) { return s.near(vec_cast<double>(v)); }) &&
             s.near(centroid(t));
    }
  }
  return false;
}

bool GrainMasks::grained_by(std::span<const std::uint8_t> holds) const {
  const auto only = holds.first(grain_only_), no = holds.subspan(grain_only_);
  return (only.empty() || std::any_of(only.begin(), only.end(), [](std::uint8_t h) { return h != 0; })) &&
         std::none_of(no.begin(), no.end(), [](std::uint8_t h) { return h != 0; });
}

double fade_weight(double distance_mm, double fade_mm) {
  if (!(fade_mm > 0)) return 1.0;
  const double t = std::clamp(distance_mm / fade_mm, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace grain
