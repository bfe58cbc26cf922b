// Generated swatches (`grain gen swatch`): studs, domes, hexagonal cells, diamond knurl and stitches, each element a
// closed polar mesh around its centre, placed row by row on a jittered lattice so that no two footprints meet.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "grain/core/swatch.hpp"

namespace grain {

std::string_view swatch_kind_name(SwatchKind kind) {
  switch (kind) {
    case SwatchKind::Studs: return "studs";
    case SwatchKind::Domes: return "domes";
    case SwatchKind::Hex: return "hex";
    case SwatchKind::Knurl: return "knurl";
    case SwatchKind::Stitches: return "stitches";
  }
  return "unknown";
}

std::optional<SwatchKind> parse_swatch_kind(std::string_view name) {
  for (const SwatchKind kind :
       {SwatchKind::Studs, SwatchKind::Domes, SwatchKind::Hex, SwatchKind::Knurl, SwatchKind::Stitches}) {
    if (name == swatch_kind_name(kind)) return kind;
  }
  return std::nullopt;
}

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDegree = kPi / 180.0;
constexpr std::uint64_t kMaxElements = 1'000'000;
// Float positions keep the finest ring spacing (about 0.004 pitch) several ulps wide up to this many pitches.
constexpr double kMaxPitchesPerSide = 4096.0;
constexpr double kMinLengthMm = 1e-6, kMaxLengthMm = 1e6;
constexpr double kDefaultPitchesPerSide = 12.0;
// An element that collides is shrunk by kShrinkFactor up to kShrinkSteps times (to about half), then dropped.
constexpr int kShrinkSteps = 6;
constexpr double kShrinkFactor = 0.9;
constexpr std::size_t kMaxRings = 6;

// --- reproducible randomness -----------------------------------------------------------------------------------------

// SplitMix64's finaliser: a bijective 64-bit mix with full avalanche.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

enum class Channel : std::uint64_t { OffsetX, OffsetY, Size, Height, Angle, Count };

// Uniform in [0, 1), a pure function of (seed, lattice site, channel): counter-based, so an element's jitter does
// not depend on which elements before it were dropped, and the same on every platform (the standard distributions
// are implementation-defined).
double unit_random(std::uint64_t seed, std::uint64_t site, Channel channel) {
  const std::uint64_t counter = site * static_cast<std::uint64_t>(Channel::Count) + static_cast<std::uint64_t>(channel);
  return static_cast<double>(mix64(mix64(seed ^ 0x9e3779b97f4a7c15ULL) + counter) >> 11) * 0x1p-53;
}

double signed_random(std::uint64_t seed, std::uint64_t site, Channel channel) {
  return 2.0 * unit_random(seed, site, channel) - 1.0;
}

// --- the kinds -------------------------------------------------------------------------------------------------------

enum class Outline { Circle, Hexagon, Diamond, Stadium };

// How a kind lays out and scatters its elements. Lengths in pitches; angles in radians.
struct KindSpec {
  double column_step = 1.0;       // between neighbouring positions of a row
  double row_step = 1.0;          // between rows
  bool is_staggered = false;      // rows take every other position, alternately (hexagonal, 45-degree lattices)
  Outline outline = Outline::Circle;
  std::size_t sectors = 32;       // rim points; a multiple of the outline's corners, so corners are exact vertices
  double size = 0.4;              // pitches per unit of the outline (circle radius, corner radius, stitch width)
  double circumradius = 1.0;      // of the unit outline
  double base_angle = 0.0;
  double position_scatter = 0.5;  // pitches per unit of jitter, per axis
  double angle_scatter = kPi;     // per unit of jitter
  bool is_packed = false;         // cells that nearly touch scatter their size only downwards
};

KindSpec spec_of(SwatchKind kind) {
  const double row_of_hexagons = std::sqrt(3.0) / 2.0;
  switch (kind) {
    case SwatchKind::Studs: return {.outline = Outline::Circle, .sectors = 32, .size = 0.36};
    case SwatchKind::Domes:
      return {.column_step = 0.5,
              .row_step = row_of_hexagons,
              .is_staggered = true,
              .sectors = 32,
              .size = 0.42,
              .position_scatter = 0.35};
    case SwatchKind::Hex:
      // Pointy-top hexagons (apothem 0.46 pitch) face their six neighbours: grooves of 0.08 pitch at jitter 0.
      return {.column_step = 0.5,
              .row_step = row_of_hexagons,
              .is_staggered = true,
              .outline = Outline::Hexagon,
              .sectors = 36,
              .size = 0.46 / std::cos(30 * kDegree),
              .base_angle = 30 * kDegree,
              .position_scatter = 0.1,
              .angle_scatter = 10 * kDegree,
              .is_packed = true};
    case SwatchKind::Knurl:
      // The lattice turned 45 degrees: squares of side 0.8 pitch, their edges along the lattice, corners on x and y;
      // scattered enough that a translation has to find the lattice's phase.
      return {.column_step = std::numbers::sqrt2 / 2,
              .row_step = std::numbers::sqrt2 / 2,
              .is_staggered = true,
              .outline = Outline::Diamond,
              .sectors = 24,
              .size = 0.8 / std::numbers::sqrt2,
              .position_scatter = 0.2,
              .angle_scatter = 10 * kDegree,
              .is_packed = true};
    case SwatchKind::Stitches:
      // Stitches 0.38 x 0.95 pitch slanted 37.5 degrees, a pitch apart along rows 1.2 pitches apart.
      return {.row_step = 1.2,
              .outline = Outline::Stadium,
              .sectors = 36,
              .size = 0.38,
              .circumradius = 1.25,
              .base_angle = 37.5 * kDegree,
              .position_scatter = 0.3,
              .angle_scatter = 20 * kDegree};
  }
  return {};
}

// --- outlines: counter-clockwise rim points around the origin, for unit size -----------------------------------------

std::vector<Vec2d> circle_outline(std::size_t sectors) {
  std::vector<Vec2d> rim(sectors);
  for (std::size_t i = 0; i < sectors; ++i) {
    const double a = 2 * kPi * static_cast<double>(i) / static_cast<double>(sectors);
    rim[i] = {std::cos(a), std::sin(a)};
  }
  return rim;
}

// A regular polygon with corners at radius 1 and angles 2 pi k / corners, its edges sampled evenly.
std::vector<Vec2d> polygon_outline(std::size_t corners, std::size_t sectors) {
  const std::vector<Vec2d> corner = circle_outline(corners);
  const std::size_t per_edge = sectors / corners;
  std::vector<Vec2d> rim(sectors);
  for (std::size_t i = 0; i < sectors; ++i) {
    const std::size_t k = i / per_edge;
    const double f = static_cast<double>(i % per_edge) / static_cast<double>(per_edge);
    rim[i] = corner[k] * (1 - f) + corner[(k + 1) % corners] * f;
  }
  return rim;
}

// A stadium (capsule) of width 1 and length 2.5 along x, sampled evenly by arc length from (0, -1/2).
std::vector<Vec2d> stadium_outline(std::size_t sectors) {
  const double r = 0.5, b = 0.75;  // cap radius; half the straight part
  const double cap = kPi * r, perimeter = 4 * b + 2 * cap;
  std::vector<Vec2d> rim(sectors);
  for (std::size_t i = 0; i < sectors; ++i) {
    const double t = perimeter * static_cast<double>(i) / static_cast<double>(sectors);
    if (t < b) {
      rim[i] = {t, -r};
    } else if (t < b + cap) {
      const double a = -kPi / 2 + (t - b) / r;
      rim[i] = {b + r * std::cos(a), r * std::sin(a)};
    } else if (t < 3 * b + cap) {
      rim[i] = {b - (t - b - cap), r};
    } else if (t < 3 * b + 2 * cap) {
      const double a = kPi / 2 + (t - 3 * b - cap) / r;
      rim[i] = {-b + r * std::cos(a), r * std::sin(a)};
    } else {
      rim[i] = {-b + (t - 3 * b - 2 * cap), -r};
    }
  }
  return rim;
}

std::vector<Vec2d> unit_outline(const KindSpec& spec) {
  switch (spec.outline) {
    case Outline::Circle: return circle_outline(spec.sectors);
    case Outline::Hexagon: return polygon_outline(6, spec.sectors);
    case Outline::Diamond: return polygon_outline(4, spec.sectors);
    case Outline::Stadium: return stadium_outline(spec.sectors);
  }
  return {};
}

// --- profiles: the top as rings at fractions s of the rim, with their heights ----------------------------------------

// Ring 0 is the rim itself (s = 1) at the top of the wall; s decreases inwards; the apex sits over the centre.
struct Profile {
  std::array<double, kMaxRings> ring_s{}, ring_z{};
  std::size_t rings = 0;
  double apex_z = 0;

  void add_ring(double s, double z) {
    ring_s[rings] = s;
    ring_z[rings] = z;
    ++rings;
  }
};

// A flat top whose edge is rounded by a quarter ellipse 0.2 r wide; the wall keeps at least half the height.
Profile stud_profile(double height, double radius) {
  const double wide = 0.2, tall = std::min(0.5 * height, wide * radius);
  Profile p;
  for (const double a : {0.0, 30 * kDegree, 60 * kDegree, 90 * kDegree}) {
    p.add_ring(1 - wide * (1 - std::cos(a)), height - tall + tall * std::sin(a));
  }
  p.add_ring(0.4, height);
  p.apex_z = height;
  return p;
}

// A spherical cap on a wall of 5% of the height; a cap taller than its radius becomes a stretched hemisphere so the
// top stays single-valued. The cap's sag s^2 / (sqrt(R^2 - s^2) + R) is the cancellation-free form.
Profile dome_profile(double height, double radius) {
  const double wall = 0.05 * height, cap = height - wall;
  const double c = std::min(cap / radius, 1.0);  // cap height per radius
  const double sphere = (1 + c * c) / (2 * c);    // sphere radius per footprint radius
  Profile p;
  for (int k = 0; k < 5; ++k) {
    const double s = std::cos(k * 18 * kDegree);
    const double sag = s * s / (std::sqrt(sphere * sphere - s * s) + sphere);
    p.add_ring(s, k == 0 ? wall : wall + cap * std::max(0.0, c - sag) / c);
  }
  p.apex_z = height;
  return p;
}

// A flat plateau with a chamfer 0.4 of the height deep, 5% to 25% of the apothem wide.
Profile hex_profile(double height, double apothem) {
  const double deep = 0.4 * height, wide = std::clamp(deep, 0.05 * apothem, 0.25 * apothem);
  const double edge = 1 - wide / apothem;
  Profile p;
  p.add_ring(1, height - deep);
  for (const double s : {1.0, 0.6, 0.3}) p.add_ring(s * edge, height);
  p.apex_z = height;
  return p;
}

// Height linear in s above a 5% wall: four planar facets meeting at the apex.
Profile knurl_profile(double height) {
  const double wall = 0.05 * height;
  Profile p;
  for (const double s : {1.0, 0.75, 0.5, 0.25}) p.add_ring(s, wall + (height - wall) * (1 - s));
  p.apex_z = height;
  return p;
}

// A pillow: a quarter ellipse from a 10% wall up to the apex, round where it meets the wall.
Profile stitch_profile(double height) {
  const double wall = 0.1 * height;
  Profile p;
  for (int k = 0; k < 5; ++k) {
    const double a = k * 18 * kDegree;
    p.add_ring(std::cos(a), wall + (height - wall) * std::sin(a));
  }
  p.apex_z = height;
  return p;
}

Profile profile_of(SwatchKind kind, double height, double size_mm) {
  switch (kind) {
    case SwatchKind::Studs: return stud_profile(height, size_mm);
    case SwatchKind::Domes: return dome_profile(height, size_mm);
    case SwatchKind::Hex: return hex_profile(height, size_mm * std::cos(30 * kDegree));
    case SwatchKind::Knurl: return knurl_profile(height);
    case SwatchKind::Stitches: return stitch_profile(height);
  }
  return {};
}

// --- one element -----------------------------------------------------------------------------------------------------

Vec2d rounded_to_float(Vec2d p) {
  return {static_cast<double>(static_cast<float>(p.x)), static_cast<double>(static_cast<float>(p.y))};
}

Vec3f vertex(Vec2d p, double z) {
  return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(z)};
}

// Zhou 2006 §3: an element is a closed mesh over the base. Here a polar one: a bottom fan at z = 0 (normals down),
// a vertical wall from the rim up to ring 0, the rings of the profile inwards and a fan to the apex. `offsets` are
// the rim points relative to `centre`; `rim` the same points rounded to float, shared by the bottom, the wall and
// ring 0 so that the wall projects to nothing. Vertices: 2 + S (rings + 1); triangles: S (2 rings + 2).
SwatchElement polar_element(Vec2d centre, std::span<const Vec2d> offsets, std::span<const Vec2d> rim,
                            const Profile& profile) {
  const std::size_t n = offsets.size(), rings = profile.rings;
  SwatchElement e;
  e.positions.reserve(2 + n * (rings + 1));
  e.triangles.reserve(n * (2 * rings + 2));
  e.positions.push_back(vertex(centre, 0));
  for (const Vec2d p : rim) e.positions.push_back(vertex(p, 0));
  for (std::size_t k = 0; k < rings; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2d p = k == 0 ? rim[i] : centre + offsets[i] * profile.ring_s[k];
      e.positions.push_back(vertex(p, profile.ring_z[k]));
    }
  }
  e.positions.push_back(vertex(centre, profile.apex_z));

  const auto apex = static_cast<std::uint32_t>(e.positions.size() - 1);
  auto bottom = [n](std::size_t i) { return static_cast<std::uint32_t>(1 + i % n); };
  auto ring = [n](std::size_t k, std::size_t i) { return static_cast<std::uint32_t>(1 + n * (k + 1) + i % n); };
  for (std::size_t i = 0; i < n; ++i) e.triangles.push_back({0, bottom(i + 1), bottom(i)});
  for (std::size_t i = 0; i < n; ++i) {
    e.triangles.push_back({bottom(i), bottom(i + 1), ring(0, i + 1)});
    e.triangles.push_back({bottom(i), ring(0, i + 1), ring(0, i)});
  }
  for (std::size_t k = 0; k + 1 < rings; ++k) {
    for (std::size_t i = 0; i < n; ++i) {
      e.triangles.push_back({ring(k + 1, i), ring(k, i), ring(k, i + 1)});
      e.triangles.push_back({ring(k + 1, i), ring(k, i + 1), ring(k + 1, i + 1)});
    }
  }
  for (std::size_t i = 0; i < n; ++i) e.triangles.push_back({apex, ring(rings - 1, i), ring(rings - 1, i + 1)});
  return e;
}

// --- layout ----------------------------------------------------------------------------------------------------------

// Lattice positions centred on the base: `columns` positions `step.x` apart in each of `rows` rows `step.y` apart;
// a staggered lattice uses every other position, alternately from row to row.
struct Layout {
  Vec2d first;
  Vec2d step;
  std::uint64_t columns = 0, rows = 0;
  bool is_staggered = false;

  bool has_site(std::uint64_t column, std::uint64_t row) const { return !is_staggered || (column + row) % 2 == 0; }
  std::uint64_t site_count() const {
    if (!is_staggered) return columns * rows;
    return ((columns + 1) / 2) * ((rows + 1) / 2) + (columns / 2) * (rows / 2);
  }
};

// How many positions `step` apart fit in `length` keeping `margin` at both ends, and where the first one goes.
std::pair<std::uint64_t, double> fit_positions(double length, double margin, double step) {
  const double room = length - 2 * margin;
  if (room < 0) return {0, 0.0};
  const auto count = static_cast<std::uint64_t>(std::floor(room / step)) + 1;
  return {count, 0.5 * (length - static_cast<double>(count - 1) * step)};
}

// Half the extent in x and y of an element without jitter, in mm.
Vec2d nominal_extent(std::span<const Vec2d> outline, const KindSpec& spec, double pitch) {
  const double c = std::cos(spec.base_angle), s = std::sin(spec.base_angle), scale = spec.size * pitch;
  Vec2d extent;
  for (const Vec2d p : outline) {
    extent.x = std::max(extent.x, std::abs(c * p.x - s * p.y) * scale);
    extent.y = std::max(extent.y, std::abs(s * p.x + c * p.y) * scale);
  }
  return extent;
}

Layout lay_out(std::span<const Vec2d> outline, const KindSpec& spec, double pitch, Vec2d size) {
  // A little more than half the gap at the border, so that no nominal element grazes it.
  const double border = 0.6 * pitch / 20;
  const Vec2d extent = nominal_extent(outline, spec, pitch);
  const auto [columns, x0] = fit_positions(size.x, extent.x + border, spec.column_step * pitch);
  const auto [rows, y0] = fit_positions(size.y, extent.y + border, spec.row_step * pitch);
  return {{x0, y0}, {spec.column_step * pitch, spec.row_step * pitch}, columns, rows, spec.is_staggered};
}

// --- options ---------------------------------------------------------------------------------------------------------

struct Resolved {
  Vec2d size;
  double height_mm = 0;
};

bool is_length(double v) { return v >= kMinLengthMm && v <= kMaxLengthMm; }  // false for NaN

Result<Resolved> resolve(const SwatchOptions& o) {
  if (!is_length(o.pitch_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`pitch_mm`", "must be a positive number of mm, 1e-6 to 1e6");
  }
  if (!(o.jitter >= 0.0 && o.jitter <= 0.5)) {
    return error_in(ErrorCode::InvalidArgument, "`jitter`", "must be in [0, 0.5]");
  }
  Resolved r{o.size, o.height_mm};
  if (r.size == Vec2d{}) r.size = {kDefaultPitchesPerSide * o.pitch_mm, kDefaultPitchesPerSide * o.pitch_mm};
  for (const double side : {r.size.x, r.size.y}) {
    if (!(side >= 2 * o.pitch_mm && side <= kMaxPitchesPerSide * o.pitch_mm)) {
      return error_in(ErrorCode::InvalidArgument, "`size`",
                      "must be 2 to 4096 pitches in each direction, or 0 for 12 pitches square");
    }
  }
  if (r.height_mm == 0) {
    r.height_mm = o.pitch_mm / 5;
  } else if (!is_length(r.height_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`height_mm`",
                    "must be 0 (a fifth of the pitch) or a positive number of mm, 1e-6 to 1e6");
  }
  return r;
}

// --- placement -------------------------------------------------------------------------------------------------------

// The elements placed so far, bucketed by centre in square cells at least as wide as two elements and the gap, so
// that anything a new element could touch lies in the 3 x 3 cells around its own.
class PlacedElements {
 public:
  PlacedElements(Vec2d size, double cell_mm, std::size_t rim_points)
      : cell_(cell_mm),
        columns_(static_cast<std::size_t>(size.x / cell_mm) + 1),
        rows_(static_cast<std::size_t>(size.y / cell_mm) + 1),
        rim_points_(rim_points),
        cells_(columns_ * rows_) {}

  void add(Vec2d centre, double radius, std::uint32_t element) {
    cells_[cell_of(centre)].push_back(static_cast<std::uint32_t>(centres_.size()));
    centres_.push_back(centre);
    radii_.push_back(radius);
    elements_.push_back(element);
  }

  // Whether `hull` (centre, circumradius) comes within `clearance` of a placed element's footprint.
  bool collides(const Swatch& swatch, std::span<const Vec2d> hull, Vec2d centre, double radius,
                double clearance) const {
    const std::size_t cx = std::min(column_of(centre.x), columns_ - 1), cy = std::min(row_of(centre.y), rows_ - 1);
    for (std::size_t y = cy > 0 ? cy - 1 : 0; y <= std::min(cy + 1, rows_ - 1); ++y) {
      for (std::size_t x = cx > 0 ? cx - 1 : 0; x <= std::min(cx + 1, columns_ - 1); ++x) {
        for (const std::uint32_t j : cells_[y * columns_ + x]) {
          const Vec2d d = centres_[j] - centre;
          if (std::hypot(d.x, d.y) >= radii_[j] + radius + clearance) continue;
          if (convex_polygons_overlap(footprint(swatch.elements[elements_[j]]), hull, clearance)) return true;
        }
      }
    }
    return false;
  }

 private:
  std::size_t column_of(double x) const { return static_cast<std::size_t>(std::max(0.0, x / cell_)); }
  std::size_t row_of(double y) const { return static_cast<std::size_t>(std::max(0.0, y / cell_)); }
  std::size_t cell_of(Vec2d p) const {
    return std::min(row_of(p.y), rows_ - 1) * columns_ + std::min(column_of(p.x), columns_ - 1);
  }
  // The hull of the bottom rim (vertices 1..S of a polar element): what measure_element() calls the footprint.
  std::vector<Vec2d> footprint(const SwatchElement& e) const {
    std::vector<Vec2d> rim(rim_points_);
    for (std::size_t i = 0; i < rim_points_; ++i) rim[i] = {e.positions[1 + i].x, e.positions[1 + i].y};
    return convex_hull(std::move(rim));
  }

  double cell_;
  std::size_t columns_, rows_, rim_points_;
  std::vector<std::vector<std::uint32_t>> cells_;
  std::vector<Vec2d> centres_;
  std::vector<double> radii_;
  std::vector<std::uint32_t> elements_;
};

// One lattice site's element before it is fitted: jittered centre, angle, size and height.
struct Candidate {
  Vec2d centre;
  double angle = 0, size_mm = 0, height_mm = 0;
};

Candidate jittered(const SwatchOptions& o, const KindSpec& spec, double height, Vec2d site, std::uint64_t id) {
  const double j = o.jitter, p = o.pitch_mm;
  const double shift = j * spec.position_scatter * p;
  Candidate c;
  c.centre = site + Vec2d{signed_random(o.seed, id, Channel::OffsetX), signed_random(o.seed, id, Channel::OffsetY)} *
                        shift;
  c.angle = spec.base_angle + j * spec.angle_scatter * signed_random(o.seed, id, Channel::Angle);
  const double size_factor = spec.is_packed ? 1 - 0.5 * j * unit_random(o.seed, id, Channel::Size)
                                            : 1 + 0.5 * j * signed_random(o.seed, id, Channel::Size);
  c.size_mm = spec.size * p * size_factor;
  c.height_mm = height * (1 + 0.5 * j * signed_random(o.seed, id, Channel::Height));
  return c;
}

// Whether every point of `hull` keeps `border` from the edges of the base [0, size].
bool is_inside(std::span<const Vec2d> hull, Vec2d size, double border) {
  return std::all_of(hull.begin(), hull.end(), [&](Vec2d p) {
    return p.x >= border && p.y >= border && p.x <= size.x - border && p.y <= size.y - border;
  });
}

// Places elements row by row, shrinking one that would come too close to the border or to an earlier element.
class Placer {
 public:
  Placer(const SwatchOptions& o, const KindSpec& spec, std::vector<Vec2d> outline, const Resolved& r)
      : options_(o),
        spec_(spec),
        outline_(std::move(outline)),
        size_(r.size),
        height_mm_(r.height_mm),
        gap_mm_(o.pitch_mm / 20),
        // Float rounding of the stored positions moves a footprint by far less than this.
        clearance_mm_(gap_mm_ + 1e-6 * std::max(r.size.x, r.size.y)),
        max_radius_mm_(spec_.circumradius * spec_.size * o.pitch_mm * 1.25),
        placed_(r.size, 2 * max_radius_mm_ + clearance_mm_, spec_.sectors) {}

  void place(Swatch& swatch, Vec2d site, std::uint64_t id) {
    const Candidate c = jittered(options_, spec_, height_mm_, site, id);
    double size_mm = c.size_mm;
    for (int step = 0; step <= kShrinkSteps; ++step, size_mm *= kShrinkFactor) {
      rim_at(c, size_mm);
      const std::vector<Vec2d> hull = convex_hull(rim_);
      const double radius = spec_.circumradius * size_mm;
      if (!is_inside(hull, size_, 0.5 * gap_mm_)) continue;
      if (placed_.collides(swatch, hull, c.centre, radius, clearance_mm_)) continue;
      placed_.add(c.centre, radius, static_cast<std::uint32_t>(swatch.elements.size()));
      swatch.elements.push_back(
          polar_element(c.centre, offsets_, rim_, profile_of(options_.kind, c.height_mm, size_mm)));
      return;
    }
  }

 private:
  // The outline turned by the candidate's angle and scaled: offsets from the centre, and the rim in float.
  void rim_at(const Candidate& c, double size_mm) {
    const double cs = std::cos(c.angle) * size_mm, sn = std::sin(c.angle) * size_mm;
    offsets_.resize(outline_.size());
    rim_.resize(outline_.size());
    for (std::size_t i = 0; i < outline_.size(); ++i) {
      const Vec2d q = outline_[i];
      offsets_[i] = {cs * q.x - sn * q.y, sn * q.x + cs * q.y};
      rim_[i] = rounded_to_float(c.centre + offsets_[i]);
    }
  }

  SwatchOptions options_;
  KindSpec spec_;
  std::vector<Vec2d> outline_;
  Vec2d size_;
  double height_mm_, gap_mm_, clearance_mm_, max_radius_mm_;
  PlacedElements placed_;
  std::vector<Vec2d> offsets_, rim_;
};

}  // namespace

Result<Swatch> make_swatch(const SwatchOptions& options) {
  Result<Resolved> resolved = resolve(options);
  GRAIN_TRY(resolved);
  const KindSpec spec = spec_of(options.kind);
  std::vector<Vec2d> outline = unit_outline(spec);
  const Layout layout = lay_out(outline, spec, options.pitch_mm, resolved.value().size);
  if (layout.site_count() > kMaxElements) {
    return error_in(ErrorCode::InvalidArgument, "`size`",
                    "holds " + std::to_string(layout.site_count()) +
                        " elements at this `pitch_mm`, more than 10^6");
  }
  Placer placer(options, spec, std::move(outline), resolved.value());
  Swatch swatch;
  swatch.size = resolved.value().size;
  swatch.elements.reserve(layout.site_count());
  for (std::uint64_t row = 0; row < layout.rows; ++row) {
    for (std::uint64_t column = 0; column < layout.columns; ++column) {
      if (!layout.has_site(column, row)) continue;
      const Vec2d site = layout.first + Vec2d{layout.step.x * static_cast<double>(column),
                                              layout.step.y * static_cast<double>(row)};
      placer.place(swatch, site, row * layout.columns + column);
    }
  }
  return swatch;
}

}  // namespace grain
