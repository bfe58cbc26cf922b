// Private to ingest: the weld rule, the triangle stream both input passes read, and the passes' entry points.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/ingest.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/partition.hpp"
#include "grain/streaming/tile_store.hpp"
#include "grain/streaming/whole_file.hpp"
#include "grain/streaming/work_folder.hpp"
#include "grain/streaming/stage_support.hpp"

namespace grain::streaming::detail {

/// The one place of the weld rule: with tolerance T > 0 each coordinate becomes T * round(x / T) (round half away
/// from zero, in double, the lattice of MeshWelderOptions::tolerance_mm) rounded to float; -0 becomes +0. After
/// this, "same vertex" is bitwise equality. May return a non-finite value for coordinates near FLT_MAX.
inline Vec3f weld_position(Vec3f p, double tolerance_mm) {
  Vec3f out;
  for (int a = 0; a < 3; ++a) {
    float v = p[a];
    if (tolerance_mm > 0.0) v = static_cast<float>(tolerance_mm * std::round(static_cast<double>(v) / tolerance_mm));
    out[a] = v == 0.0f ? 0.0f : v;
  }
  return out;
}

/// The centroid in float, summed in corner order: the value every pass locates a triangle by.
inline Vec3f centroid_of(const Triangle& t) {
  return {(t.v[0].x + t.v[1].x + t.v[2].x) / 3.0f, (t.v[0].y + t.v[1].y + t.v[2].y) / 3.0f,
          (t.v[0].z + t.v[1].z + t.v[2].z) / 3.0f};
}

/// Bitwise equality of two welded positions (no -0 and no NaN among them).
inline bool same_position(Vec3f a, Vec3f b) {
  return std::bit_cast<std::uint32_t>(a.x) == std::bit_cast<std::uint32_t>(b.x) &&
         std::bit_cast<std::uint32_t>(a.y) == std::bit_cast<std::uint32_t>(b.y) &&
         std::bit_cast<std::uint32_t>(a.z) == std::bit_cast<std::uint32_t>(b.z);
}

/// A 63-bit Morton code of `p` quantised to 2^21 steps per axis of `box` (clamped), the spatial order of tiles.
std::uint64_t morton_code(Vec3f p, const Box3f& box);

/// Total order on welded positions: Morton code in the root box, then the x, y, z bits.
struct PositionKey {
  std::uint64_t morton = 0;
  std::uint32_t x = 0, y = 0, z = 0;
  friend constexpr auto operator<=>(const PositionKey&, const PositionKey&) = default;
};
PositionKey position_key(Vec3f p, const Box3f& root_box);

/// What streaming the input counted.
struct StreamCounts {
  std::uint64_t input_triangles = 0;    ///< handed out by the reader
  std::uint64_t nonfinite_dropped = 0;  ///< reported by the reader
  std::uint64_t collapsed_dropped = 0;
  std::uint64_t triangles = 0;          ///< given to the sink
};

/// Reads the input in chunks, welds each corner, drops collapsed triangles, refines (edge_length_mm, when `refine`),
/// and hands the resulting triangles to `sink` in batches of about kStreamBatchTriangles (more only when one
/// triangle refines into more). Refinement runs on TBB workers in a pipeline that keeps the input order, so the
/// same input and options give the same triangles in the same order at any thread count. After each batch the sink
/// took, `progress` advances to the input bytes that batch was read from (the caller finishes it).
inline constexpr std::size_t kStreamBatchTriangles = std::size_t{1} << 15;
Result<StreamCounts> stream_triangles(const IngestOptions& options, bool refine,
                                      const std::function<Status(std::span<const Triangle>)>& sink,
                                      PhaseProgress& progress);

/// The progress of a pass over the input: `phase` in "bytes" of the input file.
std::unique_ptr<PhaseProgress> input_progress(const IngestOptions& options, std::string_view phase);

/// Cancelled when options.is_cancelled asks to stop, else success.
inline Status unless_cancelled(const IngestOptions& options) {
  if (!options.is_cancelled || !options.is_cancelled()) return {};
  return error_in(ErrorCode::Cancelled, options.work_dir.string(), "ingest stage cancelled");
}

/// Pass 1: counts, bounding box of the welded positions, and a bounded deterministic sample of centroids. With
/// edge_length_mm the input is not refined here: the box is the input's (refinement stays inside its triangles), the
/// count is the refiner's estimate and the samples are spread over each input triangle in proportion to its
/// estimated output, which is all the partition needs; the exact counts come from pass 2.
struct ScanResult {
  StreamCounts counts;
  Box3f bbox;
  std::vector<Vec3f> samples;
};
inline constexpr std::size_t kMaxSamples = std::size_t{1} << 20;
Result<ScanResult> scan_input(const IngestOptions& options);

/// Ingest's temporaries: DIR/tmp and the bucket files in it (the rest of the folder: work_folder.hpp).
std::filesystem::path tmp_dir(const std::filesystem::path& work_dir);
std::filesystem::path bucket_path(const std::filesystem::path& work_dir, TileId id, const char* kind);

/// Pass 2: per tile, DIR/tmp/NNNNNN.tri (36 B triangles whose centroid it holds) and DIR/tmp/NNNNNN.corner (12 B
/// corners located in it used by other tiles' triangles). Counts of both per tile.
struct BucketCounts {
  StreamCounts stream;  ///< of the stream that was distributed
  std::vector<std::uint64_t> triangles;
  std::vector<std::uint64_t> foreign_corners;
};
Result<BucketCounts> distribute_triangles(const IngestOptions& options, const KdPartition& partition);

/// Bytes one tile in flight may need in passes 3 and 4 (for the budget).
std::uint64_t tile_work_bytes(std::uint64_t tile_triangles);

/// Passes 3 and 4: DIR/tmp/NNNNNN.owned for every tile, then DIR/tiles/NNNNNN.tile; the tile records.
Result<std::vector<TileRecord>> weld_and_encode_tiles(const IngestOptions& options, const KdPartition& partition,
                                                     const BucketCounts& buckets,
                                                     const std::function<void(std::string_view, double)>& on_pass);

/// Reads bucket `path` of exactly out.size() bytes; a bucket never created is empty. Errors: those of
/// read_exact_file() (whole_file.hpp).
Status read_bucket_file(const std::filesystem::path& path, std::span<std::byte> out);

}  // namespace grain::streaming::detail
