// KdPartition: building the balanced tree from a sample, rebuilding it from its splits, locating points.
#include "grain/streaming/partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace grain::streaming {

namespace {

bool is_finite_box(const Box3f& box) {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(box.min[a]) || !std::isfinite(box.max[a]) || box.min[a] > box.max[a]) return false;
  }
  return true;
}

// The axis of the largest extent; the lowest axis among equals, so the choice is a pure function of the box.
int longest_axis(const Box3f& box) {
  int best = 0;
  for (int a = 1; a < 3; ++a) {
    if (box.max[a] - box.min[a] > box.max[best] - box.min[best]) best = a;
  }
  return best;
}

struct Builder {
  std::vector<KdSplit>& splits;

  // Pre-order: this node's split, then the left subtree, then the right one.
  void split_node(std::span<Vec3f> samples, const Box3f& box, std::uint32_t leaves) {
    if (leaves == 1) return;
    const std::uint32_t left_leaves = leaves / 2;
    const int axis = choose_axis(samples, box);
    float value = 0.5f * box.min[axis] + 0.5f * box.max[axis];
    if (!samples.empty()) {
      const std::size_t k = static_cast<std::size_t>(std::uint64_t{samples.size()} * left_leaves / leaves);
      const auto less = [axis](const Vec3f& a, const Vec3f& b) {
        if (a[axis] != b[axis]) return a[axis] < b[axis];
        if (a.x != b.x) return a.x < b.x;
        if (a.y != b.y) return a.y < b.y;
        return a.z < b.z;
      };
      std::nth_element(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(k), samples.end(), less);
      value = samples[k][axis];
    }
    value = std::clamp(value, box.min[axis], box.max[axis]);
    if (value == 0.0f) value = 0.0f;  // -0 written as +0: the same comparisons, a cleaner manifest
    splits.push_back({static_cast<std::uint8_t>(axis), value});
    // The children get exactly the samples that locate() sends to them.
    const auto mid = std::partition(samples.begin(), samples.end(), [&](const Vec3f& p) { return p[axis] < value; });
    const auto left_count = static_cast<std::size_t>(mid - samples.begin());
    Box3f left_box = box, right_box = box;
    left_box.max[axis] = value;
    right_box.min[axis] = value;
    split_node(samples.first(left_count), left_box, left_leaves);
    split_node(samples.subspan(left_count), right_box, leaves - left_leaves);
  }

  static int choose_axis(std::span<const Vec3f> samples, const Box3f& box) {
    if (samples.size() >= 2) {
      Box3f sample_box{samples[0], samples[0]};
      for (const Vec3f& p : samples) {
        sample_box.min = component_min(sample_box.min, p);
        sample_box.max = component_max(sample_box.max, p);
      }
      const int axis = longest_axis(sample_box);
      if (sample_box.max[axis] > sample_box.min[axis]) return axis;
    }
    return longest_axis(box);
  }
};

}  // namespace

Result<KdPartition> KdPartition::build(std::span<Vec3f> samples, const Box3f& root_box, std::uint32_t leaf_count) {
  if (leaf_count == 0 || leaf_count > kMaxPartitionLeaves) {
    return Error{ErrorCode::InvalidArgument, "k-d partition: leaf count " + std::to_string(leaf_count) +
                                                 " outside 1.." + std::to_string(kMaxPartitionLeaves)};
  }
  if (!is_finite_box(root_box)) {
    return Error{ErrorCode::InvalidArgument, "k-d partition: root box not finite or inverted"};
  }
  for (const Vec3f& p : samples) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return Error{ErrorCode::InvalidArgument, "k-d partition: a sample point is not finite"};
    }
  }
  std::vector<KdSplit> splits;
  splits.reserve(leaf_count - 1);
  Builder{splits}.split_node(samples, root_box, leaf_count);
  return from_splits(root_box, leaf_count, std::move(splits));
}

Result<KdPartition> KdPartition::from_splits(const Box3f& root_box, std::uint32_t leaf_count,
                                             std::vector<KdSplit> splits) {
  if (leaf_count == 0 || leaf_count > kMaxPartitionLeaves) {
    return Error{ErrorCode::InvalidArgument, "k-d partition: leaf count " + std::to_string(leaf_count) +
                                                 " outside 1.." + std::to_string(kMaxPartitionLeaves)};
  }
  if (splits.size() != std::size_t{leaf_count} - 1) {
    return Error{ErrorCode::InvalidArgument, "k-d partition: " + std::to_string(splits.size()) + " splits for " +
                                                 std::to_string(leaf_count) + " leaves (needs leaves - 1)"};
  }
  if (!is_finite_box(root_box)) {
    return Error{ErrorCode::InvalidArgument, "k-d partition: root box not finite or inverted"};
  }
  for (std::size_t i = 0; i < splits.size(); ++i) {
    if (splits[i].axis > 2 || !std::isfinite(splits[i].value)) {
      return Error{ErrorCode::InvalidArgument,
                   "k-d partition: split " + std::to_string(i) + " has an axis above 2 or a value not finite"};
    }
  }
  KdPartition partition;
  partition.root_box_ = root_box;
  partition.leaf_count_ = leaf_count;
  partition.splits_ = std::move(splits);
  partition.link_nodes();
  for (const Box3f& box : partition.leaf_boxes_) {
    if (!is_finite_box(box)) {
      return Error{ErrorCode::InvalidArgument, "k-d partition: a split value lies outside its node's box"};
    }
  }
  return partition;
}

void KdPartition::link_nodes() {
  nodes_.clear();
  leaf_boxes_.clear();
  reach_.clear();
  nodes_.reserve(splits_.size());
  leaf_boxes_.reserve(leaf_count_);
  reach_.reserve(leaf_count_);
  std::size_t next_split = 0;
  // Depth is about log2(leaf_count) <= 25, so recursion is fine.
  const auto make = [&](const auto& self, std::uint32_t leaves, const Box3f& box, const Reach& reach) -> std::uint32_t {
    if (leaves == 1) {
      leaf_boxes_.push_back(box);
      reach_.push_back(reach);
      return kLeafFlag | static_cast<std::uint32_t>(leaf_boxes_.size() - 1);
    }
    const KdSplit split = splits_[next_split++];
    const auto index = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    Box3f left_box = box, right_box = box;
    left_box.max[split.axis] = split.value;
    right_box.min[split.axis] = split.value;
    Reach left_reach = reach, right_reach = reach;
    left_reach.hi[split.axis] = split.value;
    right_reach.lo[split.axis] = split.value;
    const std::uint32_t left = self(self, leaves / 2, left_box, left_reach);
    const std::uint32_t right = self(self, leaves - leaves / 2, right_box, right_reach);
    nodes_[index] = {left, right, split.value, split.axis};
    return index;
  };
  const float inf = std::numeric_limits<float>::infinity();
  make(make, leaf_count_, root_box_, Reach{{-inf, -inf, -inf}, {inf, inf, inf}});
}

TileId KdPartition::locate(Vec3f p) const {
  if (nodes_.empty()) return 0;
  std::uint32_t code = 0;
  while ((code & kLeafFlag) == 0) {
    const Node& node = nodes_[code];
    code = p[node.axis] < node.value ? node.left : node.right;
  }
  return code & ~kLeafFlag;
}

}  // namespace grain::streaming
