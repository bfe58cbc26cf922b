// analyze_mesh: one pass for the per-triangle measures and components, then the edge passes and the median.
#include "grain/core/mesh_analysis.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <new>
#include <numbers>
#include <string>

#include "mesh_analysis_parts.hpp"

namespace grain {
namespace detail {

namespace {

template <class Visit>
void for_each_side_bits(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles, Visit&& visit) {
  for (const TriangleIds& t : triangles) {
    if (is_collapsed(t)) continue;
    for (int c = 0; c < 3; ++c) visit(std::bit_cast<std::uint64_t>(side_length(positions, t[c], t[(c + 1) % 3])));
  }
}

}  // namespace

Result<double> select_side_length(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                                  std::uint64_t rank, std::uint64_t budget_bytes) {
  // Lengths are >= 0, so their bit patterns sort like the values. Each pass fixes the next 16 bits.
  constexpr int kDigitBits = 16;
  const std::uint64_t capacity = std::max<std::uint64_t>(budget_bytes / 8, 8);
  std::vector<std::uint64_t> histogram(std::size_t{1} << kDigitBits);
  std::uint64_t prefix = 0;
  for (int fixed = 0; fixed < 64; fixed += kDigitBits) {
    const int shift = 64 - fixed - kDigitBits;
    std::fill(histogram.begin(), histogram.end(), 0);
    for_each_side_bits(positions, triangles, [&](std::uint64_t bits) {
      if (fixed == 0 || (bits >> (shift + kDigitBits)) == prefix) ++histogram[(bits >> shift) & 0xFFFFu];
    });
    std::size_t digit = 0;
    while (rank >= histogram[digit]) rank -= histogram[digit++];  // rank < total, so this stays in range
    prefix = (prefix << kDigitBits) | digit;
    if (shift == 0) return std::bit_cast<double>(prefix);
    if (histogram[digit] <= capacity) {
      std::vector<std::uint64_t> candidates;
      candidates.reserve(histogram[digit]);
      for_each_side_bits(positions, triangles, [&](std::uint64_t bits) {
        if ((bits >> shift) == prefix) candidates.push_back(bits);
      });
      const auto nth = candidates.begin() + static_cast<std::ptrdiff_t>(rank);
      std::nth_element(candidates.begin(), nth, candidates.end());
      return std::bit_cast<double>(*nth);
    }
  }
  return Error{ErrorCode::Internal, "mesh analysis: median selection did not converge"};
}

}  // namespace detail

namespace {

// The smallest angle of a non-degenerate triangle is the one opposite its shortest side.
double smallest_angle_deg(const Vec3d (&p)[3], const double (&side)[3]) {
  int shortest = 0;  // side k runs from p[k] to p[k+1]; the opposite corner is p[k+2]
  if (side[1] < side[shortest]) shortest = 1;
  if (side[2] < side[shortest]) shortest = 2;
  const Vec3d apex = p[(shortest + 2) % 3];
  const Vec3d u = p[shortest] - apex, v = p[(shortest + 1) % 3] - apex;
  return std::atan2(norm(cross(u, v)), dot(u, v)) * (180.0 / std::numbers::pi);
}

Status measure_triangles(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                         MeshStatistics& stats, UnionFind& components) {
  double min_length = std::numeric_limits<double>::infinity(), max_length = 0;
  double min_angle = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const TriangleIds& t = triangles[i];
    for (std::uint32_t id : t) {
      if (id >= positions.size()) {
        return Error{ErrorCode::InvalidArgument, "mesh analysis: triangle " + std::to_string(i) + " uses vertex id " +
                                                     std::to_string(id) + " of " + std::to_string(positions.size())};
      }
    }
    components.unite(t[0], t[1]);
    components.unite(t[1], t[2]);
    if (detail::is_collapsed(t)) {
      ++stats.collapsed_triangle_count;
      ++stats.degenerate_triangle_count;
      continue;
    }
    const Vec3d p[3] = {vec_cast<double>(positions[t[0]]), vec_cast<double>(positions[t[1]]),
                        vec_cast<double>(positions[t[2]])};
    double side[3];
    for (int c = 0; c < 3; ++c) {
      side[c] = detail::side_length(positions, t[c], t[(c + 1) % 3]);
      min_length = std::min(min_length, side[c]);
      max_length = std::max(max_length, side[c]);
    }
    const double area = 0.5 * norm(cross(p[1] - p[0], p[2] - p[0]));
    stats.total_area_mm2 += area;
    if (area == 0.0) {
      ++stats.degenerate_triangle_count;
    } else {
      min_angle = std::min(min_angle, smallest_angle_deg(p, side));
    }
  }
  if (std::isfinite(min_length)) {
    stats.edge_length_min_mm = min_length;
    stats.edge_length_max_mm = max_length;
  }
  if (std::isfinite(min_angle)) stats.smallest_angle_deg = min_angle;
  return {};
}

void measure_bounds(std::span<const Vec3f> positions, MeshStatistics& stats) {
  if (positions.empty()) return;
  stats.bbox_min = stats.bbox_max = positions[0];
  for (const Vec3f& p : positions) {
    stats.bbox_min = component_min(stats.bbox_min, p);
    stats.bbox_max = component_max(stats.bbox_max, p);
  }
}

Result<MeshStatistics> analyze(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                               const MeshAnalysisOptions& options) {
  MeshStatistics stats;
  stats.triangle_count = triangles.size();
  stats.vertex_count = positions.size();
  measure_bounds(positions, stats);

  UnionFind graph;
  if (!graph.assign_unset(positions.size()).ok()) {
    return Error{ErrorCode::TooLarge, "mesh analysis: cannot allocate the union-find array for " +
                                          std::to_string(positions.size()) + " vertices"};
  }
  GRAIN_TRY(measure_triangles(positions, triangles, stats, graph));
  stats.unreferenced_vertex_count = graph.unset_count();
  stats.component_count = graph.set_count();

  graph.reset();  // reused for the graph of boundary edges
  Result<detail::EdgeCensus> census = detail::count_edges(triangles, options.memory_budget_bytes, graph);
  if (!census.ok()) return census.error();
  stats.edge_count = census.value().edges;
  stats.boundary_edge_count = census.value().boundary;
  stats.non_manifold_edge_count = census.value().non_manifold;
  stats.orientation_inconsistent_edge_count = census.value().inconsistent;
  stats.edge_pass_count = census.value().passes;
  stats.boundary_loop_count = graph.set_count();

  const std::uint64_t sides = 3 * (stats.triangle_count - stats.collapsed_triangle_count);
  if (sides > 0) {
    Result<double> median =
        detail::select_side_length(positions, triangles, (sides - 1) / 2, options.memory_budget_bytes);
    if (!median.ok()) return median.error();
    stats.edge_length_median_mm = median.value();
  }
  return stats;
}

}  // namespace

Result<MeshStatistics> analyze_mesh(std::span<const Vec3f> positions, std::span<const TriangleIds> triangles,
                                    const MeshAnalysisOptions& options) {
  if (options.memory_budget_bytes < kMinAnalysisBudgetBytes) {
    return Error{ErrorCode::InvalidArgument, "mesh analysis: memory budget " +
                                                 std::to_string(options.memory_budget_bytes) + " bytes is below " +
                                                 std::to_string(kMinAnalysisBudgetBytes)};
  }
  if (positions.size() > std::uint64_t{kMaxWeldedVertices} + 1) {
    return Error{ErrorCode::InvalidArgument, "mesh analysis: more than 2^32 - 1 vertices"};
  }
  try {
    return analyze(positions, triangles, options);
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::TooLarge, "mesh analysis: out of memory"};
  }
}

}  // namespace grain
