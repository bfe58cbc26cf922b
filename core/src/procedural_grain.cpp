// Procedural grains from periodic hash-based noise: gradient noise, value noise and cellular (Worley) noise whose
// lattices repeat with the image, so the result tiles; every pixel is a pure function of (x, y, seed).
#include "grain/core/procedural_grain.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace grain {

std::string_view procedural_grain_kind_name(ProceduralGrainKind kind) {
  switch (kind) {
    case ProceduralGrainKind::Leather: return "leather";
    case ProceduralGrainKind::Cells: return "cells";
  }
  return "unknown";
}

std::optional<ProceduralGrainKind> parse_procedural_grain_kind(std::string_view name) {
  if (name == "leather") return ProceduralGrainKind::Leather;
  if (name == "cells") return ProceduralGrainKind::Cells;
  return std::nullopt;
}

namespace {

// --- integer hashing -----------------------------------------------------------------------------------------------

// SplitMix64's finaliser: a bijective 64-bit mix with full avalanche.
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Hash of a lattice point (i, j) of noise layer `key` (the key already mixes in the seed).
std::uint64_t hash_point(std::uint64_t key, std::int64_t i, std::int64_t j) {
  std::uint64_t h = mix64(key ^ (static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ULL));
  return mix64(h ^ (static_cast<std::uint64_t>(j) * 0xc2b2ae3d27d4eb4fULL));
}

// Uniform in [0, 1) from the top 53 bits.
double unit_interval(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// i mod period in [0, period). Most lattice indices are already in range: they skip the divisions.
std::int64_t wrap_index(std::int64_t i, std::int64_t period) {
  if (i >= 0 && i < period) return i;
  const std::int64_t r = i % period;
  return r < 0 ? r + period : r;
}

// A cell's feature point for cellular noise: its jitter inside the cell (0.8 × uniform, added to the cell's corner
// + 0.1) and the cell's hash.
struct Feature {
  double jx, jy;
  std::uint64_t id;
};

Feature feature_of(std::uint64_t h) { return {0.8 * unit_interval(h), 0.8 * unit_interval(mix64(h)), h}; }
std::uint64_t hash_of(std::uint64_t h) { return h; }

// What one noise layer reads at each point of its periodic lattice (ps x pt points), `of` its hash, each computed
// once: every pixel reads a few corners or cells, and neighbouring pixels share them. A lattice too large for a
// table is computed on the fly.
template <class Value, Value (*of)(std::uint64_t)>
class Lattice {
 public:
  Lattice(std::uint64_t key, std::int64_t ps, std::int64_t pt) : key_(key), ps_(ps), pt_(pt) {
    if (ps * pt > kMaxTabledBytes / static_cast<std::int64_t>(sizeof(Value))) return;
    table_.resize(static_cast<std::size_t>(ps * pt));
    for (std::int64_t j = 0; j < pt; ++j) {
      for (std::int64_t i = 0; i < ps; ++i) table_[static_cast<std::size_t>(j * ps + i)] = of(hash_point(key, i, j));
    }
  }
  /// The value of lattice point (i, j), wrapped into the period.
  Value at(std::int64_t i, std::int64_t j) const {
    i = wrap_index(i, ps_);
    j = wrap_index(j, pt_);
    return table_.empty() ? of(hash_point(key_, i, j)) : table_[static_cast<std::size_t>(j * ps_ + i)];
  }

 private:
  static constexpr std::int64_t kMaxTabledBytes = std::int64_t{32} << 20;
  std::uint64_t key_;
  std::int64_t ps_, pt_;
  std::vector<Value> table_;
};

using HashLattice = Lattice<std::uint64_t, hash_of>;  // gradient and value noise: the corners' hashes
using FeatureLattice = Lattice<Feature, feature_of>;   // cellular noise: the cells' feature points

double clamp01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }
double smoothstep01(double v) {
  v = clamp01(v);
  return v * v * (3.0 - 2.0 * v);
}
double quintic(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

// --- periodic noises (lattice coordinates; periods are integer lattice counts) ---------------------------------------

// Perlin-style gradient noise in about [-1, 1]; f(s + ps, t) = f(s, t + pt) = f(s, t) for the lattice's periods.
double gradient_noise(double s, double t, const HashLattice& lattice) {
  static constexpr double kDiag = 0.70710678118654752;
  static constexpr std::array<double, 8> kGx = {1.0, -1.0, 0.0, 0.0, kDiag, -kDiag, kDiag, -kDiag};
  static constexpr std::array<double, 8> kGy = {0.0, 0.0, 1.0, -1.0, kDiag, kDiag, -kDiag, -kDiag};
  const double fs = std::floor(s);
  const double ft = std::floor(t);
  const auto i = static_cast<std::int64_t>(fs);
  const auto j = static_cast<std::int64_t>(ft);
  const double u = s - fs;
  const double v = t - ft;
  const auto corner = [&](std::int64_t di, std::int64_t dj) {
    const std::uint64_t g = lattice.at(i + di, j + dj) & 7U;
    return kGx[g] * (u - static_cast<double>(di)) + kGy[g] * (v - static_cast<double>(dj));
  };
  const double a = quintic(u);
  const double b = quintic(v);
  const double n0 = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * a;
  const double n1 = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * a;
  return (n0 + (n1 - n0) * b) * 1.41421356237309505;
}

// Smooth value noise in [0, 1], periodic like gradient_noise.
double value_noise(double s, double t, const HashLattice& lattice) {
  const double fs = std::floor(s);
  const double ft = std::floor(t);
  const auto i = static_cast<std::int64_t>(fs);
  const auto j = static_cast<std::int64_t>(ft);
  const auto corner = [&](std::int64_t di, std::int64_t dj) {
    return unit_interval(lattice.at(i + di, j + dj));
  };
  const double a = quintic(s - fs);
  const double b = quintic(t - ft);
  const double n0 = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * a;
  const double n1 = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * a;
  return n0 + (n1 - n0) * b;
}

// Distances (in cell units) to the nearest and second-nearest feature points, and the nearest cell's hash.
struct Cellular {
  double f1;
  double f2;
  std::uint64_t id;
};

// The 5x5 neighbourhood ordered by distance from the centre cell, so that the box-distance test below prunes most
// of the outer ring after the inner cells have been seen.
constexpr std::array<std::array<int, 2>, 25> kCellOrder = {{
    {0, 0},  {1, 0},   {-1, 0}, {0, 1},  {0, -1}, {1, 1},   {-1, 1}, {1, -1}, {-1, -1}, {2, 0},  {-2, 0}, {0, 2},  {0, -2},
    {2, 1},  {2, -1},  {-2, 1}, {-2, -1}, {1, 2}, {-1, 2},  {1, -2}, {-1, -2}, {2, 2},  {-2, 2}, {2, -2}, {-2, -2},
}};

// Worley noise with one feature point per cell, jittered within the middle 80 % of the cell (more even cell sizes
// than full jitter, like real grain); the lattice repeats with its periods.
Cellular cellular_noise(double s, double t, const FeatureLattice& lattice) {
  const double fs = std::floor(s);
  const double ft = std::floor(t);
  const auto i = static_cast<std::int64_t>(fs);
  const auto j = static_cast<std::int64_t>(ft);
  const double u = s - fs;  // position inside the centre cell
  const double v = t - ft;
  double d1 = 1e30;
  double d2 = 1e30;
  std::uint64_t id = 0;
  for (const auto& offset : kCellOrder) {
    const double ox = static_cast<double>(offset[0]);
    const double oy = static_cast<double>(offset[1]);
    // Squared distance from the point to the neighbour cell's box [ox, ox+1] x [oy, oy+1]: no feature point in it
    // can be closer, so the cell is skipped when it cannot improve d2.
    const double bx = std::max({ox - u, 0.0, u - (ox + 1.0)});
    const double by = std::max({oy - v, 0.0, v - (oy + 1.0)});
    if (bx * bx + by * by >= d2) continue;
    const Feature f = lattice.at(i + offset[0], j + offset[1]);
    const double px = ox + 0.1 + f.jx;
    const double py = oy + 0.1 + f.jy;
    const double d = (px - u) * (px - u) + (py - v) * (py - v);
    if (d < d1) {
      d2 = d1;
      d1 = d;
      id = f.id;
    } else if (d < d2) {
      d2 = d;
    }
  }
  return {std::sqrt(d1), std::sqrt(d2), id};
}

// --- the grains --------------------------------------------------------------------------------------------------

// Lattice counts across the image for every layer, derived once from the physical sizes (mm) and the image extent.
struct GrainLayout {
  std::int64_t cells = 1;       // pebbles across the image
  std::int64_t sub_cells = 1;   // finer secondary cells
  std::int64_t warp = 1;        // domain-warp lattice
  std::int64_t fine = 1;        // fine noise lattice
  // Two wrinkle layers, each along an integer direction (a, b) so that the rotated lattice still tiles.
  struct Wrinkle {
    std::int64_t a = 1;
    std::int64_t b = 0;
    std::int64_t across = 1;  // lattice count across the wrinkles (short wavelength)
    std::int64_t along = 1;   // lattice count along them (long wavelength)
  };
  std::array<Wrinkle, 2> wrinkles;
  std::uint64_t seed_key = 0;
};

std::int64_t lattice_count(double extent_mm, double wavelength_mm, std::int64_t max_count) {
  const double n = std::round(extent_mm / wavelength_mm);
  return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::min(n, 1e9)), 1, std::max<std::int64_t>(1, max_count));
}

GrainLayout make_layout(const ProceduralGrainOptions& o) {
  GrainLayout layout;
  layout.seed_key = mix64(o.seed ^ 0x6a09e667f3bcc909ULL);
  const double extent_mm = static_cast<double>(o.size_px) * o.pixel_pitch_mm;
  const std::int64_t max_cells = o.size_px / 3;  // keep cells at least 3 px wide
  const double cell = o.cell_size_mm;
  layout.cells = lattice_count(extent_mm, cell, max_cells);
  layout.sub_cells = lattice_count(extent_mm, cell / 2.6, max_cells);
  layout.warp = lattice_count(extent_mm, cell * 2.5, max_cells);
  layout.fine = lattice_count(extent_mm, std::max(cell * 0.22, 2.0 * o.pixel_pitch_mm), o.size_px / 2);
  // Directions of small integer vectors (every angle class of leather creases); both layers differ.
  static constexpr std::array<std::array<std::int64_t, 2>, 8> kDirections = {
      {{1, 0}, {0, 1}, {1, 1}, {1, -1}, {2, 1}, {1, 2}, {2, -1}, {1, -2}}};
  const std::uint64_t pick = mix64(layout.seed_key ^ 0x3c6ef372fe94f82bULL);
  const std::size_t first = pick % kDirections.size();
  const std::size_t second = (first + 1 + (pick >> 8) % (kDirections.size() - 1)) % kDirections.size();
  const std::array<std::size_t, 2> chosen = {first, second};
  for (std::size_t k = 0; k < 2; ++k) {
    GrainLayout::Wrinkle& w = layout.wrinkles[k];
    w.a = kDirections[chosen[k]][0];
    w.b = kDirections[chosen[k]][1];
    const double length = std::sqrt(static_cast<double>(w.a * w.a + w.b * w.b));
    const double across_mm = cell * (k == 0 ? 3.0 : 2.0);
    const double along_mm = cell * (k == 0 ? 10.0 : 6.0);
    w.across = lattice_count(extent_mm / length, across_mm, max_cells);
    w.along = lattice_count(extent_mm / length, along_mm, max_cells);
  }
  return layout;
}

// Keys of the noise layers (each an independent stream of the same seed).
std::uint64_t layer_key(const GrainLayout& layout, std::uint64_t layer) {
  return mix64(layout.seed_key + layer * 0xbb67ae8584caa73bULL);
}

// The lattices of the leather's layers, tabled once per image.
struct LeatherLattices {
  explicit LeatherLattices(const GrainLayout& l)
      : warp_x(layer_key(l, 1), l.warp, l.warp),
        warp_y(layer_key(l, 2), l.warp, l.warp),
        cells(layer_key(l, 3), l.cells, l.cells),
        sub_cells(layer_key(l, 4), l.sub_cells, l.sub_cells),
        fine(layer_key(l, 5), l.fine, l.fine),
        relief(layer_key(l, 6), l.warp, l.warp),
        wrinkles{HashLattice(layer_key(l, 10), l.wrinkles[0].across, l.wrinkles[0].along),
                 HashLattice(layer_key(l, 11), l.wrinkles[1].across, l.wrinkles[1].along)},
        bends{HashLattice(layer_key(l, 20), l.wrinkles[0].across, 2 * l.wrinkles[0].along),
              HashLattice(layer_key(l, 21), l.wrinkles[1].across, 2 * l.wrinkles[1].along)} {}
  HashLattice warp_x, warp_y;
  FeatureLattice cells, sub_cells;
  HashLattice fine, relief;
  std::array<HashLattice, 2> wrinkles, bends;
};

// A crease profile from the Worley "edge distance" f2 - f1 (0 on a cell boundary): 0 in the groove, rising with
// rounded shoulders to 1 on the cell's plateau at `width` (cell units).
double shoulder(double edge, double width) {
  const double s = clamp01(edge / width);
  return 1.0 - (1.0 - s) * (1.0 - s);
}

// Ridged directional noise: close to 1 on narrow lines where the noise crosses zero (the wrinkles), 0 elsewhere.
double wrinkle(const GrainLayout& layout, const LeatherLattices& lattices, std::size_t k, double x, double y) {
  const GrainLayout::Wrinkle& w = layout.wrinkles[k];
  const double s = (static_cast<double>(w.a) * x + static_cast<double>(w.b) * y) * static_cast<double>(w.across);
  const double t = (static_cast<double>(-w.b) * x + static_cast<double>(w.a) * y) * static_cast<double>(w.along);
  // Bend the lines: a second noise on the same periodic lattice shifts them across by up to about a wavelength.
  const double bend = 0.9 * gradient_noise(s, 2.0 * t, lattices.bends[k]);
  const double n = gradient_noise(s + bend, t, lattices.wrinkles[k]);
  const double r = clamp01(1.0 - std::fabs(n) * 1.8);
  return r * r;
}

// Leather: warped pebbles (irregular rounded cells of varying height) between creases, a faint finer secondary
// cell pattern, two directional wrinkle families that cut across pebbles as furrows, slow variation of the pebble
// relief, and a little fine noise (pores).
double leather_height(const GrainLayout& layout, const LeatherLattices& lattices, double x, double y) {
  const double cells = static_cast<double>(layout.cells);
  const double warp = static_cast<double>(layout.warp);
  const double wx = 0.32 * gradient_noise(x * warp, y * warp, lattices.warp_x);
  const double wy = 0.32 * gradient_noise(x * warp, y * warp, lattices.warp_y);
  const Cellular c = cellular_noise(x * cells + wx, y * cells + wy, lattices.cells);
  const double relief = 0.55 + 0.45 * value_noise(x * warp, y * warp, lattices.relief);
  const double pebble = shoulder(c.f2 - c.f1, 0.7) * (1.0 - 0.45 * std::min(c.f1 * c.f1, 1.0)) *
                        (0.7 + 0.3 * unit_interval(mix64(c.id))) * relief;

  const double sub = static_cast<double>(layout.sub_cells);
  const Cellular f = cellular_noise(x * sub + 0.5 * wx, y * sub + 0.5 * wy, lattices.sub_cells);
  const double secondary = shoulder(f.f2 - f.f1, 0.5);

  const double creases = wrinkle(layout, lattices, 0, x, y) + 0.6 * wrinkle(layout, lattices, 1, x, y);
  const double fine_n = static_cast<double>(layout.fine);
  const double fine = value_noise(x * fine_n, y * fine_n, lattices.fine);
  return 0.62 * pebble + 0.05 * secondary - 0.4 * creases + 0.05 * fine;
}

// Cells: clean flat-topped Voronoi cells with smooth grooves, no warp or noise.
double cells_height(const GrainLayout& layout, const FeatureLattice& lattice, double x, double y) {
  const double cells = static_cast<double>(layout.cells);
  const Cellular c = cellular_noise(x * cells, y * cells, lattice);
  return smoothstep01((c.f2 - c.f1) / 0.3);
}

Status check_options(const ProceduralGrainOptions& o) {
  if (o.size_px < 1 || o.size_px > ProceduralGrainOptions::kMaxSizePx) {
    return Error{ErrorCode::InvalidArgument, "procedural grain size " + std::to_string(o.size_px) +
                                                 " px is outside 1.." +
                                                 std::to_string(ProceduralGrainOptions::kMaxSizePx)};
  }
  if (!std::isfinite(o.pixel_pitch_mm) || o.pixel_pitch_mm <= 0.0) {
    return Error{ErrorCode::InvalidArgument, "procedural grain pixel pitch must be a positive number of mm"};
  }
  if (!std::isfinite(o.cell_size_mm) || o.cell_size_mm <= 0.0) {
    return Error{ErrorCode::InvalidArgument, "procedural grain cell size must be a positive number of mm"};
  }
  return {};
}

}  // namespace

Result<HeightMap> make_procedural_grain(const ProceduralGrainOptions& options) {
  GRAIN_TRY(check_options(options));
  Result<HeightMap> created = HeightMap::create(options.size_px, options.size_px, options.pixel_pitch_mm);
  if (!created.ok()) return created.error();
  HeightMap map = std::move(created).value();
  const GrainLayout layout = make_layout(options);
  const std::int32_t n = options.size_px;
  const double inv_n = 1.0 / static_cast<double>(n);
  const bool leather = options.kind == ProceduralGrainKind::Leather;
  const std::optional<LeatherLattices> leather_lattices =
      leather ? std::optional<LeatherLattices>(layout) : std::nullopt;
  const std::optional<FeatureLattice> cell_lattice =
      leather ? std::nullopt
              : std::optional<FeatureLattice>(std::in_place, layer_key(layout, 3), layout.cells, layout.cells);
  tbb::parallel_for(tbb::blocked_range<std::int32_t>(0, n), [&](const tbb::blocked_range<std::int32_t>& rows) {
    for (std::int32_t y = rows.begin(); y != rows.end(); ++y) {
      std::span<float> out = map.row(y);
      // Image units in [0, 1): every layer has an integer lattice count across the image, hence the seamless wrap.
      const double v = (static_cast<double>(y) + 0.5) * inv_n;
      for (std::int32_t x = 0; x < n; ++x) {
        const double u = (static_cast<double>(x) + 0.5) * inv_n;
        out[static_cast<std::size_t>(x)] =
            static_cast<float>(leather ? leather_height(layout, *leather_lattices, u, v)
                                       : cells_height(layout, *cell_lattice, u, v));
      }
    }
  });
  normalize_to_unit_range(map);
  return map;
}

}  // namespace grain
