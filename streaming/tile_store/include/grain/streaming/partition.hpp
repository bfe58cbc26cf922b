// The spatial partition of the tile store: a balanced k-d tree whose leaves are the tiles (DESIGN.md §2.1).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::streaming {

/// Most leaves (tiles) a partition may have.
inline constexpr std::uint32_t kMaxPartitionLeaves = std::uint32_t{1} << 24;

/// An axis-aligned box in mm, closed on both sides.
struct Box3f {
  Vec3f min;
  Vec3f max;
  friend constexpr bool operator==(const Box3f&, const Box3f&) = default;
};

/// One split of the tree, in pre-order: points with p[axis] < value go to the left child, the others to the right.
struct KdSplit {
  std::uint8_t axis = 0;  ///< 0 x, 1 y, 2 z
  float value = 0.0f;
  friend constexpr bool operator==(const KdSplit&, const KdSplit&) = default;
};

/// A k-d tree with a fixed number of leaves over a root box.
///
/// Shape: the shape depends only on the leaf count L. A node with n leaves (n >= 2) gives floor(n / 2) to its left
/// child and the rest to its right one; a node with one leaf is a leaf. Leaves are numbered 0..L-1 left to right
/// (tree order), and the splits are kept in pre-order, so (root box, L, splits) is the whole description: what
/// the manifest stores so that every process locates points identically.
///
/// Boxes: the root box is given; a left child's box ends at its parent's split value on the split axis and the right
/// child's starts there. Leaf boxes tile the root box. locate() answers for any point, also outside the root box (it
/// walks the tree with comparisons only), and a point inside the root box lies in the box of its leaf.
/// Immutable after construction; safe to share between threads.
class KdPartition {
 public:
  /// An empty partition (no leaves, locate() answers 0) until a built one is assigned.
  KdPartition() = default;

  /// Builds a balanced tree over `samples` (reordered in place): each node splits its samples on the longest axis of
  /// their bounding box (of its own box when it holds fewer than two distinct samples) at the sample that gives its
  /// left child floor(n/2)/n of them; samples are ordered by (coordinate on the axis, x, y, z) with -0 equal to +0,
  /// a total order, so the result depends only on the sample values and their order. The split value is that
  /// sample's coordinate, clamped into the node's box. Time O(samples * log L); memory O(L) beyond the samples.
  /// Errors: InvalidArgument (leaf_count 0 or above kMaxPartitionLeaves, a root box not finite or with min > max,
  /// a sample not finite).
  static Result<KdPartition> build(std::span<Vec3f> samples, const Box3f& root_box, std::uint32_t leaf_count);

  /// Rebuilds a tree from its description (from a manifest). Errors: InvalidArgument (leaf count out of range,
  /// splits.size() != leaf_count - 1, an axis above 2, a value not finite, a root box not finite or inverted).
  static Result<KdPartition> from_splits(const Box3f& root_box, std::uint32_t leaf_count, std::vector<KdSplit> splits);

  /// The leaf containing `p` (p[axis] < value goes left at every node). O(depth) comparisons, no allocation.
  TileId locate(Vec3f p) const;
  /// locate(p), first asking whether p lies in leaf `hint`'s part of space (six comparisons): for points that
  /// mostly lie in a known tile (a tile's own corners), where the descent's branches mispredict. hint < leaf_count().
  TileId locate(Vec3f p, TileId hint) const {
    const Reach& r = reach_[hint];
    const bool inside = r.lo.x <= p.x && p.x < r.hi.x && r.lo.y <= p.y && p.y < r.hi.y && r.lo.z <= p.z && p.z < r.hi.z;
    return inside ? hint : locate(p);
  }

  std::uint32_t leaf_count() const { return leaf_count_; }
  const Box3f& root_box() const { return root_box_; }
  /// The box of leaf `leaf` (< leaf_count()).
  const Box3f& leaf_box(TileId leaf) const { return leaf_boxes_[leaf]; }
  /// The splits in pre-order (leaf_count() - 1 of them).
  std::span<const KdSplit> splits() const { return splits_; }

  friend bool operator==(const KdPartition& a, const KdPartition& b) {
    return a.leaf_count_ == b.leaf_count_ && a.root_box_ == b.root_box_ && a.splits_ == b.splits_;
  }

 private:
  // An inner node; a child below kLeafFlag is an inner node index, else (kLeafFlag | leaf number).
  struct Node {
    std::uint32_t left = 0;
    std::uint32_t right = 0;
    float value = 0.0f;
    std::uint8_t axis = 0;
  };
  static constexpr std::uint32_t kLeafFlag = 0x80000000u;
  // The points a leaf takes: lo <= p < hi on every axis (the splits on its path; unbounded at the root box's sides,
  // as locate() answers outside it too).
  struct Reach {
    Vec3f lo;
    Vec3f hi;
  };

  void link_nodes();

  Box3f root_box_;
  std::uint32_t leaf_count_ = 0;
  std::vector<KdSplit> splits_;
  std::vector<Node> nodes_;
  std::vector<Box3f> leaf_boxes_;
  std::vector<Reach> reach_;
};

}  // namespace grain::streaming
