// Triangle measures used by readers, writers and inspection.
#include "grain/core/geometry.hpp"

namespace grain {

namespace {
Vec3d doubled_area_vector(const Triangle& t) {
  const Vec3d a = vec_cast<double>(t.v[0]);
  return cross(vec_cast<double>(t.v[1]) - a, vec_cast<double>(t.v[2]) - a);
}
}  // namespace

Vec3d triangle_normal(const Triangle& t) { return normalized(doubled_area_vector(t)); }

double triangle_area(const Triangle& t) { return 0.5 * norm(doubled_area_vector(t)); }

bool is_finite(const Triangle& t) {
  for (const Vec3f& p : t.v) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
  }
  return true;
}

}  // namespace grain
