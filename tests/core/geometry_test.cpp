#include "grain/core/geometry.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace grain {
namespace {

TEST(Geometry, RightTriangleHasHalfUnitAreaAndUpNormal) {
  const Triangle t{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}};
  EXPECT_DOUBLE_EQ(triangle_area(t), 0.5);
  EXPECT_EQ(triangle_normal(t), (Vec3d{0, 0, 1}));
}

TEST(Geometry, DegenerateTriangleHasZeroNormal) {
  const Triangle t{{Vec3f{0, 0, 0}, Vec3f{1, 1, 1}, Vec3f{2, 2, 2}}};
  EXPECT_EQ(triangle_area(t), 0.0);
  EXPECT_EQ(triangle_normal(t), (Vec3d{0, 0, 0}));
}

TEST(Geometry, NanOrInfCornerIsNotFinite) {
  Triangle t{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}};
  EXPECT_TRUE(is_finite(t));
  t.v[1].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(is_finite(t));
  t.v[1].y = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(is_finite(t));
}

}  // namespace
}  // namespace grain
