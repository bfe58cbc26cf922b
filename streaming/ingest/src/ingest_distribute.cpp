// Pass 2 of ingest: every triangle to the bucket of the tile holding its centroid, every corner that another tile
// owns to that tile's corner bucket, through one fixed buffer per bucket sized from the memory budget.
#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

#include "ingest_internal.hpp"

namespace grain::streaming::detail {

namespace {

constexpr std::size_t kTriangleRecord = sizeof(Triangle);  // 36 B: 9 floats, native order (a temporary)
constexpr std::size_t kCornerRecord = sizeof(Vec3f);       // 12 B
static_assert(kTriangleRecord == 36 && kCornerRecord == 12);
constexpr std::size_t kMinRecordsPerBuffer = 32;

// Appends records to per-tile buffers and each full buffer to its file (opened, appended, closed: the number of
// open files stays one, whatever the tile count).
class BucketWriter {
 public:
  BucketWriter(const std::filesystem::path& work_dir, std::uint32_t tiles, std::size_t triangle_buffer,
               std::size_t corner_buffer)
      : work_dir_(work_dir),
        triangle_buffer_(triangle_buffer),
        corner_buffer_(corner_buffer),
        arena_(new std::byte[std::size_t{tiles} * (triangle_buffer + corner_buffer)]),  // pages touched on use
        triangle_used_(tiles, 0),
        corner_used_(tiles, 0) {
    counts_.triangles.assign(tiles, 0);
    counts_.foreign_corners.assign(tiles, 0);
  }

  Status add_triangle(TileId tile, const Triangle& t) {
    ++counts_.triangles[tile];
    return append(tile, &t, kTriangleRecord, triangle_used_, triangle_buffer_, 0, "tri");
  }
  Status add_corner(TileId tile, Vec3f p) {
    ++counts_.foreign_corners[tile];
    return append(tile, &p, kCornerRecord, corner_used_, corner_buffer_, triangle_buffer_, "corner");
  }

  Status flush_all() {
    for (TileId tile = 0; tile < triangle_used_.size(); ++tile) {
      GRAIN_TRY(flush(tile, triangle_used_, triangle_buffer_, 0, "tri"));
      GRAIN_TRY(flush(tile, corner_used_, corner_buffer_, triangle_buffer_, "corner"));
    }
    return {};
  }

  BucketCounts take_counts() { return std::move(counts_); }

 private:
  std::byte* buffer(TileId tile, std::size_t offset) {
    return arena_.get() + std::size_t{tile} * (triangle_buffer_ + corner_buffer_) + offset;
  }

  Status append(TileId tile, const void* record, std::size_t size, std::vector<std::size_t>& used,
                std::size_t capacity, std::size_t offset, const char* kind) {
    if (used[tile] + size > capacity) GRAIN_TRY(flush(tile, used, capacity, offset, kind));
    std::memcpy(buffer(tile, offset) + used[tile], record, size);
    used[tile] += size;
    return {};
  }

  Status flush(TileId tile, std::vector<std::size_t>& used, std::size_t /*capacity*/, std::size_t offset,
               const char* kind) {
    if (used[tile] == 0) return {};
    GRAIN_TRY(append_to_file(bucket_path(work_dir_, tile, kind), std::span(buffer(tile, offset), used[tile])));
    used[tile] = 0;
    return {};
  }

  std::filesystem::path work_dir_;
  std::size_t triangle_buffer_;
  std::size_t corner_buffer_;
  std::unique_ptr<std::byte[]> arena_;
  std::vector<std::size_t> triangle_used_;
  std::vector<std::size_t> corner_used_;
  BucketCounts counts_;
};

std::size_t round_down(std::uint64_t bytes, std::size_t record, std::size_t min_bytes, std::size_t max_bytes) {
  const std::uint64_t clamped = std::clamp<std::uint64_t>(bytes, min_bytes, max_bytes);
  return static_cast<std::size_t>(clamped / record * record);
}

}  // namespace

Result<BucketCounts> distribute_triangles(const IngestOptions& options, const KdPartition& partition) {
  // A quarter of the budget for the buffers, four fifths of each tile's share for triangles (three corners per
  // triangle at most go elsewhere, and in practice a few per cent do).
  const std::uint32_t tiles = partition.leaf_count();
  const std::uint64_t share = options.memory_budget_bytes / 4 / tiles;
  const std::size_t triangle_buffer =
      round_down(share / 5 * 4, kTriangleRecord, kMinRecordsPerBuffer * kTriangleRecord, std::size_t{1} << 20);
  const std::size_t corner_buffer =
      round_down(share / 5, kCornerRecord, kMinRecordsPerBuffer * kCornerRecord, std::size_t{1} << 18);
  if (std::uint64_t{tiles} * (triangle_buffer + corner_buffer) > options.memory_budget_bytes / 2) {
    return Error{ErrorCode::TooLarge, std::to_string(tiles) + " tiles need more bucket buffers than " +
                                          "`memory_budget_bytes` " + std::to_string(options.memory_budget_bytes >> 20) +
                                          " MiB allows; raise `memory_budget_bytes` or `tile_triangles`"};
  }
  BucketWriter writer(options.work_dir, tiles, triangle_buffer, corner_buffer);
  const auto progress = input_progress(options, "distribute");
  auto counts = stream_triangles(options, /*refine=*/true, [&](std::span<const Triangle> triangles) -> Status {
    for (const Triangle& t : triangles) {
      const TileId home = partition.locate(centroid_of(t));
      GRAIN_TRY(writer.add_triangle(home, t));
      for (const Vec3f& p : t.v) {
        const TileId owner = partition.locate(p, home);
        if (owner != home) GRAIN_TRY(writer.add_corner(owner, p));
      }
    }
    return {};
  }, *progress);
  GRAIN_TRY(counts);
  GRAIN_TRY(writer.flush_all());
  progress->finish();
  BucketCounts result = writer.take_counts();
  result.stream = counts.value();
  return result;
}

}  // namespace grain::streaming::detail
