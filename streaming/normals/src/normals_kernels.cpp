// The normals stage's formulas on in-memory values: canonical triangle area vectors, the order-fixed sums of the
// area-weighted normal and of one smoothing step, and the smoothing of a tile's ring.
#include <algorithm>
#include <bit>
#include <cmath>

#include "grain/core/assert.hpp"
#include "grain/streaming/normals.hpp"

namespace grain::streaming {

namespace {

using Bits3 = std::array<std::uint64_t, 3>;

Bits3 bits_of(const Vec3d& v) {
  return {std::bit_cast<std::uint64_t>(v.x), std::bit_cast<std::uint64_t>(v.y), std::bit_cast<std::uint64_t>(v.z)};
}

// s / |s| in double, rounded to float; nullopt for the zero vector.
std::optional<Vec3f> unit_float(const Vec3d& s) {
  const double length = std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
  if (!(length > 0.0)) return std::nullopt;
  return Vec3f{static_cast<float>(s.x / length), static_cast<float>(s.y / length), static_cast<float>(s.z / length)};
}

double squared_length(const Vec3d& v) { return v.x * v.x + v.y * v.y + v.z * v.z; }

bool is_zero(const Vec3f& v) { return v.x == 0.0f && v.y == 0.0f && v.z == 0.0f; }

}  // namespace

PositionKey position_key(Vec3f p) {
  return {std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
}

std::optional<Vec3d> triangle_area_vector(Vec3f a, Vec3f b, Vec3f c) {
  const PositionKey ka = position_key(a), kb = position_key(b), kc = position_key(c);
  // Rotate so the smallest key leads; ties (coincident corners) keep the earlier corner, and give a zero vector.
  std::array<Vec3f, 3> q{a, b, c};
  if (position_key_less(kb, ka) && !position_key_less(kc, kb)) {
    q = {b, c, a};
  } else if (position_key_less(kc, ka) && position_key_less(kc, kb)) {
    q = {c, a, b};
  }
  const Vec3d q0 = vec_cast<double>(q[0]);
  const Vec3d e1 = vec_cast<double>(q[1]) - q0;
  const Vec3d e2 = vec_cast<double>(q[2]) - q0;
  const Vec3d e3 = vec_cast<double>(q[2]) - vec_cast<double>(q[1]);
  const Vec3d v = cross(e1, e2);
  const double longest = std::max({squared_length(e1), squared_length(e2), squared_length(e3)});
  // Compare squares: |v|^2 <= ratio^2 * longest^2, no square root needed.
  if (squared_length(v) <= kDegenerateAreaRatio * kDegenerateAreaRatio * longest * longest) return std::nullopt;
  return v;
}

Vec3f area_weighted_normal(std::span<Vec3d> contributions) {
  // Insertion sort: a vertex has about six incident triangles, and this allocates nothing.
  for (std::size_t i = 1; i < contributions.size(); ++i) {
    const Vec3d value = contributions[i];
    const Bits3 key = bits_of(value);
    std::size_t j = i;
    for (; j > 0 && key < bits_of(contributions[j - 1]); --j) contributions[j] = contributions[j - 1];
    contributions[j] = value;
  }
  Vec3d sum{};
  for (const Vec3d& c : contributions) sum += c;
  return unit_float(sum).value_or(Vec3f{});
}

Vec3f smoothed_normal_step(Vec3f self, std::span<const Vec3f> neighbours) {
  if (is_zero(self)) return self;
  Vec3d sum = vec_cast<double>(self);
  for (const Vec3f& n : neighbours) {
    if (!is_zero(n)) sum += vec_cast<double>(n);
  }
  return unit_float(sum).value_or(self);
}

void smooth_ring(const NormalRing& ring, std::span<const Vec3f> values, std::span<Vec3f> out) {
  const std::uint32_t owned = ring.owned_count();
  GRAIN_ASSERT(out.size() == owned && values.size() >= owned);
  for (std::uint32_t v = 0; v < owned; ++v) {
    // The step of smoothed_normal_step(), inlined over indices so no neighbour values are copied.
    const Vec3f self = values[v];
    if (is_zero(self)) {
      out[v] = self;
      continue;
    }
    Vec3d sum = vec_cast<double>(self);
    for (std::uint32_t e = ring.offsets[v]; e < ring.offsets[v + 1]; ++e) {
      GRAIN_ASSERT(ring.neighbours[e] < values.size());
      const Vec3f n = values[ring.neighbours[e]];
      if (!is_zero(n)) sum += vec_cast<double>(n);
    }
    out[v] = unit_float(sum).value_or(self);
  }
}

}  // namespace grain::streaming
