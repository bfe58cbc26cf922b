// displace_vertex and the draft limit: draft angles, the allowed depth, base and invert, zero normals, options.
#include "grain/core/displacement.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace grain {
namespace {

Vec3d tilted(double draft_deg) {  // a wall normal whose draft against +z is draft_deg
  const double a = draft_deg * std::numbers::pi / 180;
  return {std::cos(a), 0, std::sin(a)};
}

TEST(DraftAngle, IsZeroOnAWallNinetyAcrossAndUnsigned) {
  EXPECT_NEAR(draft_angle_deg({1, 0, 0}, {0, 0, 1}), 0.0, 1e-12);
  EXPECT_NEAR(draft_angle_deg({0, 0, 1}, {0, 0, 1}), 90.0, 1e-9);
  EXPECT_NEAR(draft_angle_deg({0, 0, -1}, {0, 0, 1}), 90.0, 1e-9);
  EXPECT_NEAR(draft_angle_deg(tilted(3), {0, 0, 1}), 3.0, 1e-9);
  EXPECT_NEAR(draft_angle_deg(tilted(-3), {0, 0, 1}), 3.0, 1e-9);
  EXPECT_NEAR(draft_angle_deg(tilted(3) * 7.0, {0, 0, 1}), 3.0, 1e-9);  // any length
  EXPECT_EQ(draft_angle_deg({0, 0, 0}, {0, 0, 1}), 90.0);
}

TEST(AllowedDepth, FollowsTheRuleUpToTheFullDepthAndIsContinuous) {
  DisplacementRule rule;
  rule.depth_mm = 0.1;
  EXPECT_NEAR(allowed_depth_mm(rule, tilted(3)), 3.0 / 60, 1e-12);
  EXPECT_NEAR(allowed_depth_mm(rule, tilted(1.5)), 0.025, 1e-12);  // 1.5° per 0.025 mm
  EXPECT_EQ(allowed_depth_mm(rule, tilted(6)), 0.1);
  EXPECT_EQ(allowed_depth_mm(rule, tilted(45)), 0.1);
  EXPECT_NEAR(allowed_depth_mm(rule, {1, 0, 0}), 0.0, 1e-15);
  double previous = 0;
  for (double d = 0; d <= 10; d += 0.01) {  // non-decreasing in the draft, no jumps
    const double a = allowed_depth_mm(rule, tilted(d));
    EXPECT_GE(a, previous - 1e-15);
    EXPECT_LE(a - previous, 0.01 / 60 + 1e-12);
    previous = a;
  }
  rule.draft_deg_per_mm.reset();
  EXPECT_EQ(allowed_depth_mm(rule, {1, 0, 0}), 0.1);
}

TEST(DisplaceVertex, MovesAlongTheUnitNormalByDepthTimesHeightMinusBase) {
  DisplacementRule rule;
  rule.depth_mm = 0.2;
  rule.draft_deg_per_mm.reset();
  const Vec3f p{1, 2, 3};
  const Vec3f n{0, 0, 2};  // not unit: its direction counts
  EXPECT_FLOAT_EQ(displace_vertex(rule, p, n, 0.75).position.z, 3.15f);
  rule.base = GrainBase::Cut;
  EXPECT_FLOAT_EQ(displace_vertex(rule, p, n, 0.75).offset_mm, -0.05f);
  rule.base = GrainBase::Center;
  EXPECT_FLOAT_EQ(displace_vertex(rule, p, n, 0.75).offset_mm, 0.05f);
  rule.invert = true;
  EXPECT_FLOAT_EQ(displace_vertex(rule, p, n, 0.75).offset_mm, -0.05f);
  const DisplacedVertex still = displace_vertex(rule, p, {0, 0, 0}, 1.0);
  EXPECT_EQ(still.position, p);
  EXPECT_EQ(still.offset_mm, 0.0f);
  EXPECT_FALSE(still.reduced);
}

TEST(DisplaceVertex, FlagsTheVerticesWhoseDepthTheDraftLowered) {
  DisplacementRule rule;
  rule.depth_mm = 0.1;
  const DisplacedVertex wall = displace_vertex(rule, {0, 0, 0}, vec_cast<float>(tilted(3)), 1.0);
  EXPECT_TRUE(wall.reduced);
  EXPECT_NEAR(wall.offset_mm, 0.05, 1e-6);
  EXPECT_FALSE(displace_vertex(rule, {0, 0, 0}, {0, 0, 1}, 1.0).reduced);
}

TEST(DisplacementRuleCheck, RefusesBadDepthsRulesAndDirections) {
  DisplacementRule rule;
  EXPECT_TRUE(validate(rule).ok());
  rule.depth_mm = 0;
  EXPECT_NE(validate(rule).error().message.find("`depth_mm`"), std::string::npos);
  rule.depth_mm = 0.1;
  rule.draft_deg_per_mm = -1;
  EXPECT_NE(validate(rule).error().message.find("`draft_deg_per_mm`"), std::string::npos);
  rule.draft_deg_per_mm = 60;
  rule.eject = {0, 0, 2};
  EXPECT_FALSE(validate(rule).ok());
  EXPECT_TRUE(parse_grain_base("center").ok());
  EXPECT_NE(parse_grain_base("up").error().message.find("`base`"), std::string::npos);
}

}  // namespace
}  // namespace grain
