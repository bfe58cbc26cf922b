// KdPartition: balance, locate() against the leaf boxes, rebuilding from the splits, and refusing bad descriptions.
#include "grain/streaming/partition.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace grain::streaming {
namespace {

// A deterministic cloud: points on a wavy sheet with a dense blob, so the density is far from uniform.
std::vector<Vec3f> cloud(std::size_t n) {
  std::vector<Vec3f> points;
  std::uint64_t state = 12345;
  const auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>((state >> 40) & 0xFFFFFF) / float(1 << 24);
  };
  for (std::size_t i = 0; i < n; ++i) {
    float x = next() * 100.0f, y = next() * 60.0f;
    if (i % 3 == 0) {
      x = 10.0f + next() * 5.0f;
      y = 20.0f + next() * 5.0f;
    }
    points.push_back({x, y, std::sin(x * 0.1f) * 5.0f});
  }
  return points;
}

Box3f bounds_of(const std::vector<Vec3f>& points) {
  Box3f box{points[0], points[0]};
  for (const Vec3f& p : points) {
    box.min = component_min(box.min, p);
    box.max = component_max(box.max, p);
  }
  return box;
}

bool contains(const Box3f& box, Vec3f p) {
  for (int a = 0; a < 3; ++a) {
    if (p[a] < box.min[a] || p[a] > box.max[a]) return false;
  }
  return true;
}

TEST(KdPartition, LeavesHoldBalancedShares) {
  const std::vector<Vec3f> points = cloud(100000);
  std::vector<Vec3f> sample = points;
  for (const std::uint32_t leaves : {1u, 2u, 7u, 37u, 256u}) {
    auto partition = KdPartition::build(sample, bounds_of(points), leaves);
    ASSERT_TRUE(partition.ok()) << partition.error().message;
    std::vector<std::uint64_t> counts(leaves, 0);
    for (const Vec3f& p : points) ++counts[partition.value().locate(p)];
    const double target = double(points.size()) / leaves;
    for (std::uint32_t leaf = 0; leaf < leaves; ++leaf) {
      EXPECT_GT(double(counts[leaf]), target * 0.9) << leaves << " leaves, leaf " << leaf;
      EXPECT_LT(double(counts[leaf]), target * 1.1) << leaves << " leaves, leaf " << leaf;
    }
  }
}

TEST(KdPartition, LocateAgreesWithTheLeafBoxes) {
  const std::vector<Vec3f> points = cloud(20000);
  std::vector<Vec3f> sample = points;
  const Box3f root = bounds_of(points);
  auto partition = KdPartition::build(sample, root, 53);
  ASSERT_TRUE(partition.ok());
  double volume = 0;
  for (TileId leaf = 0; leaf < 53; ++leaf) {
    const Box3f& b = partition.value().leaf_box(leaf);
    volume += double(b.max.x - b.min.x) * double(b.max.y - b.min.y) * double(b.max.z - b.min.z);
  }
  const double root_volume =
      double(root.max.x - root.min.x) * double(root.max.y - root.min.y) * double(root.max.z - root.min.z);
  EXPECT_NEAR(volume, root_volume, root_volume * 1e-5) << "leaf boxes tile the root box";
  for (const Vec3f& p : points) {
    EXPECT_TRUE(contains(partition.value().leaf_box(partition.value().locate(p)), p));
  }
  // Points outside the root box still get a leaf, the one whose box is nearest along the split comparisons.
  const TileId far = partition.value().locate({1e6f, -1e6f, 0.0f});
  EXPECT_LT(far, 53u);
}

// locate(p, hint) answers locate(p) for every hint: points in the cloud, on split planes (where a point goes right),
// and outside the root box.
TEST(KdPartition, LocateWithAHintAnswersAsWithout) {
  const std::vector<Vec3f> points = cloud(5000);
  std::vector<Vec3f> sample = points;
  auto partition = KdPartition::build(sample, bounds_of(points), 23);
  ASSERT_TRUE(partition.ok());
  const KdPartition& k = partition.value();
  std::vector<Vec3f> probes(points.begin(), points.begin() + 500);
  for (const KdSplit& split : k.splits()) {
    Vec3f on_plane = points[probes.size() % points.size()];
    on_plane[split.axis] = split.value;
    probes.push_back(on_plane);
    on_plane[split.axis] = std::nextafter(split.value, -1e30f);
    probes.push_back(on_plane);
  }
  probes.push_back({1e6f, -1e6f, 0.0f});
  probes.push_back({-1e6f, 1e6f, 1e6f});
  probes.push_back({-0.0f, 0.0f, -0.0f});
  for (const Vec3f& p : probes) {
    const TileId expected = k.locate(p);
    for (TileId hint = 0; hint < k.leaf_count(); ++hint) {
      ASSERT_EQ(k.locate(p, hint), expected) << p.x << " " << p.y << " " << p.z << " hint " << hint;
    }
  }
}

TEST(KdPartition, RebuildsIdenticallyFromItsSplits) {
  std::vector<Vec3f> sample = cloud(5000);
  const Box3f root = bounds_of(sample);
  auto built = KdPartition::build(sample, root, 19);
  ASSERT_TRUE(built.ok());
  const auto splits = built.value().splits();
  auto rebuilt = KdPartition::from_splits(root, 19, {splits.begin(), splits.end()});
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.error().message;
  EXPECT_TRUE(rebuilt.value() == built.value());
  for (const Vec3f& p : cloud(3000)) EXPECT_EQ(rebuilt.value().locate(p), built.value().locate(p));
  for (TileId leaf = 0; leaf < 19; ++leaf) EXPECT_EQ(rebuilt.value().leaf_box(leaf), built.value().leaf_box(leaf));
}

TEST(KdPartition, IsAPureFunctionOfTheSample) {
  std::vector<Vec3f> a = cloud(4000), b = cloud(4000);
  const Box3f root = bounds_of(a);
  auto pa = KdPartition::build(a, root, 11);
  auto pb = KdPartition::build(b, root, 11);
  ASSERT_TRUE(pa.ok() && pb.ok());
  EXPECT_TRUE(pa.value() == pb.value());
}

TEST(KdPartition, HandlesEmptyAndCoincidentSamples) {
  const Box3f root{{0, 0, 0}, {8, 4, 2}};
  std::vector<Vec3f> none;
  auto empty = KdPartition::build(none, root, 4);
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty.value().leaf_count(), 4u);
  EXPECT_EQ(empty.value().locate({1, 1, 1}), 0u);
  EXPECT_EQ(empty.value().locate({7, 3, 1}), 3u);
  std::vector<Vec3f> same(100, Vec3f{1, 1, 1});
  auto coincident = KdPartition::build(same, root, 8);
  ASSERT_TRUE(coincident.ok());
  for (TileId leaf = 0; leaf < 8; ++leaf) {
    const Box3f& b = coincident.value().leaf_box(leaf);
    for (int a = 0; a < 3; ++a) EXPECT_LE(b.min[a], b.max[a]);
  }
  EXPECT_TRUE(contains(coincident.value().leaf_box(coincident.value().locate({1, 1, 1})), {1, 1, 1}));
}

TEST(KdPartition, RefusesBadDescriptions) {
  const Box3f root{{0, 0, 0}, {1, 1, 1}};
  EXPECT_FALSE(KdPartition::from_splits(root, 0, {}).ok());
  EXPECT_FALSE(KdPartition::from_splits(root, 3, {{0, 0.5f}}).ok()) << "needs 2 splits";
  EXPECT_FALSE(KdPartition::from_splits(root, 2, {{3, 0.5f}}).ok()) << "axis 3";
  EXPECT_FALSE(KdPartition::from_splits(root, 2, {{0, std::nanf("")}}).ok());
  EXPECT_FALSE(KdPartition::from_splits(root, 2, {{0, 2.0f}}).ok()) << "outside the root box";
  EXPECT_FALSE(KdPartition::from_splits({{1, 0, 0}, {0, 1, 1}}, 1, {}).ok()) << "inverted root box";
  std::vector<Vec3f> bad{{0, 0, 0}, {std::nanf(""), 0, 0}};
  EXPECT_FALSE(KdPartition::build(bad, root, 2).ok());
  EXPECT_TRUE(KdPartition::from_splits(root, 2, {{0, 0.5f}}).ok());
}

}  // namespace
}  // namespace grain::streaming
