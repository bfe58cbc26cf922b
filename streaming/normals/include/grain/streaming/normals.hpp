// The normals stage (DESIGN.md §2.2): area-weighted vertex normals over a work folder's tiles, then K passes of
// Laplacian smoothing of the normal field, stored as the vertex streams "normal" and "smoothed_normal".
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"
#include "grain/streaming/progress.hpp"
#include "grain/streaming/work_folder.hpp"

namespace grain::streaming {

/// Smoothing passes when none are asked for: Miura 2011 uses 10.
inline constexpr std::uint32_t kDefaultSmoothingPasses = 10;
inline constexpr std::uint32_t kMaxSmoothingPasses = 10000;
/// The smallest memory_budget_bytes the normals stage accepts.
inline constexpr std::uint64_t kMinNormalsMemoryBytes = std::uint64_t{64} << 20;
/// A triangle is degenerate when |area vector| <= kDegenerateAreaRatio * (its longest edge)^2, i.e. when its
/// height over the longest edge is at most 1e-10 of that edge (about 1/600 of a float's relative precision: only
/// triangles whose corners are collinear up to rounding).
inline constexpr double kDegenerateAreaRatio = 1e-10;

/// The vertex stream names the stage writes (AttributeType::Vec3f, one per owned vertex).
inline constexpr std::string_view kNormalStream = "normal";
inline constexpr std::string_view kSmoothedNormalStream = "smoothed_normal";
/// The stage's name in the manifest.
inline constexpr std::string_view kNormalsStage = "normals";

// ---- The formulas (pure functions; the stage and any reference implementation must agree bit for bit) ----

/// A position's sort key: the IEEE bit patterns of (x, y, z), compared lexicographically as unsigned integers. It
/// depends only on the position, never on tiles or ids, so orders by it are the same at any tiling.
using PositionKey = std::array<std::uint32_t, 3>;
PositionKey position_key(Vec3f p);
/// a < b in that order (the same as the array's operator<, written out: it is the hot comparison of the stage).
inline bool position_key_less(const PositionKey& a, const PositionKey& b) {
  if (a[0] != b[0]) return a[0] < b[0];
  if (a[1] != b[1]) return a[1] < b[1];
  return a[2] < b[2];
}

/// The area vector of triangle (a, b, c): the corners are rotated cyclically (orientation kept) so that the corner
/// with the smallest position_key() comes first, q0 q1 q2, then cross(q1 - q0, q2 - q0) is computed in double from
/// the float coordinates. Its length is twice the area; direction by the right-hand rule over a -> b -> c. The
/// rotation makes the bits a pure function of the triangle, whatever corner a file or a tile lists first.
/// nullopt when the triangle is degenerate: |v| <= kDegenerateAreaRatio * max |q_i - q_j|^2 (edges in double).
std::optional<Vec3d> triangle_area_vector(Vec3f a, Vec3f b, Vec3f c);

/// The area-weighted normal of a vertex from the area vectors of its non-degenerate incident triangles: sorts
/// `contributions` in place by the bits of (x, y, z) (each an unsigned 64-bit integer, lexicographic), sums them in
/// double in that order, and returns s / |s| (in double, then rounded to float). Zero when `contributions` is empty
/// or s is the zero vector. Sorting by value makes the sum a function of the multiset of contributions only.
Vec3f area_weighted_normal(std::span<Vec3d> contributions);

/// One vertex's step of the smoothing: s = self + sum of `neighbours` in the order given (their 1-ring order,
/// ascending position_key()), skipping zero vectors, summed in double; returns s / |s| rounded to float. A zero
/// `self` stays zero, and when s is the zero vector `self` is kept. `neighbours` holds the previous pass's values.
Vec3f smoothed_normal_step(Vec3f self, std::span<const Vec3f> neighbours);

/// The 1-rings of a tile's owned vertices in compressed-row form, over a value table whose first `owned` entries
/// are the owned vertices (the rest: vertices other tiles own).
/// Contract: offsets.size() == owned + 1, offsets[0] == 0, non-decreasing, offsets.back() == neighbours.size();
/// the 1-ring of owned vertex v is neighbours[offsets[v] .. offsets[v + 1]), value-table indices in ascending
/// position_key() of the vertices they denote, each vertex once, never v itself.
struct NormalRing {
  std::vector<std::uint32_t> offsets{0};
  std::vector<std::uint32_t> neighbours;

  std::uint32_t owned_count() const { return static_cast<std::uint32_t>(offsets.size() - 1); }
};

/// One smoothing pass over a ring: out[v] = smoothed_normal_step(values[v], values of v's neighbours) for every owned
/// v. values.size() must exceed every index in ring.neighbours (asserted) and out.size() == ring.owned_count().
/// No allocation; thread-safe for distinct outputs.
void smooth_ring(const NormalRing& ring, std::span<const Vec3f> values, std::span<Vec3f> out);

// ---- The stage ----

struct NormalsOptions {
  std::filesystem::path work_dir;  ///< a folder whose ingest has finished
  /// Laplacian passes after the area-weighted normals, 0..kMaxSmoothingPasses (0: smoothed_normal == normal).
  std::uint32_t smoothing_passes = kDefaultSmoothingPasses;
  /// Bound on the memory the stage holds: tile cache, previous-pass value cache and per-tile scratch; at least
  /// kMinNormalsMemoryBytes.
  std::uint64_t memory_budget_bytes = std::uint64_t{1} << 30;
  /// Called after each phase with its name ("spill", "area", "smooth 1" .. "smooth K", "write") and seconds.
  std::function<void(std::string_view phase, double seconds)> on_phase_done;
  /// Asked once per tile; true stops the stage with ErrorCode::Cancelled (nothing is marked done).
  std::function<bool()> is_cancelled;
  /// Progress of the same phases as on_phase_done, each in "tiles" (progress.hpp).
  ProgressCallback on_progress;
};

/// What the stage counted. Stored in DIR/tiles/normals.json beside the tiles it describes.
struct NormalsCounts {
  std::uint64_t triangles = 0;
  std::uint64_t vertices = 0;
  std::uint64_t degenerate_triangles = 0;  ///< triangles whose area vector was discarded (see kDegenerateAreaRatio)
  std::uint64_t isolated_vertices = 0;     ///< vertices with no non-degenerate incident triangle: zero normal
  std::uint64_t cancelled_vertices = 0;    ///< vertices whose area vectors summed to exactly zero: zero normal
  friend bool operator==(const NormalsCounts&, const NormalsCounts&) = default;
};

/// The record of a finished normals stage (DIR/tiles/normals.json).
struct NormalsRecord {
  std::uint32_t smoothing_passes = 0;
  NormalsCounts counts;
  double seconds = 0.0;
  std::uint64_t peak_rss_bytes = 0;
  std::vector<std::pair<std::string, double>> phase_seconds;  ///< in the order the phases ran
};

struct NormalsReport {
  /// True when the folder already held normals made with the same number of passes: nothing was done.
  bool already_done = false;
  NormalsRecord record;
};

/// Reads DIR/tiles/normals.json. Errors: Io (missing, unreadable), Malformed naming the file and the key.
Result<NormalsRecord> read_normals_record(const std::filesystem::path& work_dir);

/// Computes the vertex normals of every tile of options.work_dir and writes them into the tiles.
///
/// Formulas (docs/design.md §7, "Normals"): normal(v) = area_weighted_normal(area vectors of v's non-degenerate
/// incident triangles, whichever tile holds them). The 1-ring of v is every vertex that shares an edge with v in any
/// of its incident triangles (degenerate ones included: an edge is an edge), in every tile. n_0 = normal; pass k
/// sets n_k(v) = smoothed_normal_step(n_{k-1}(v), n_{k-1}(1-ring of v)); smoothed_normal = n_K.
/// Deterministic: every sum runs in an order fixed by positions, so the streams are bitwise the same at any tile
/// size, thread count and memory budget.
///
/// Work: phase "spill" reads each tile once and writes, for every triangle corner that is a ghost, a record to the
/// owner tile (DIR/tmp/normals/spill); phase "area" reads each tile and the records sent to it, and writes each
/// tile's area-weighted normals and 1-rings (DIR/tmp/normals/p0, ring); each smoothing pass reads the previous
/// pass's values of a tile and of the tiles owning its ring's other vertices and writes the next (double
/// buffered); phase "write" stores both streams into every tile (TileStore::write_tile, atomic per tile), writes
/// the record, marks the stage done in the manifest and removes DIR/tmp/normals.
/// Resuming: when the manifest has the stage done and the record says the same number of passes, nothing is done
/// (already_done). Otherwise the record and any temporaries of a killed run are removed first and everything is
/// computed anew; the record is written only when every tile holds its streams.
/// Memory: a quarter of the budget for the tile cache, a quarter for the previous pass's values of other tiles,
/// and per tile in flight about 200 B x its triangles (fewer tiles run at once when the budget is small).
/// Threads: tiles run in parallel on the calling thread's TBB arena.
/// Errors: InvalidArgument (options out of range, a folder whose ingest has not finished), those of the store
/// (Io, Malformed naming the tile file), Io naming a temporary or the record, Malformed when a temporary does not
/// have the size its header says (changed by another process), Cancelled.
Result<NormalsReport> compute_normals(const NormalsOptions& options);

}  // namespace grain::streaming
