// TriangleRefiner: the per-edge split rule, the plan of a triangle (frame, grid, output bound), the strip used
// for degenerate inputs, and the dispatch between unchanged, collapsed, degenerate and general triangles.
#include "grain/core/refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "refine_workspace.hpp"

namespace grain {
namespace {

constexpr double kFloatUlpFactor = 1.0 / 8388608.0;  // 2^-23: ulp(x) <= |x| * 2^-23 for floats
constexpr double kSqrt3 = 1.7320508075688772;
constexpr double kMaxLengthInEdges = 262144.0;  // 2^18: keeps the grid step below E / 1024
// A triangle whose apex is closer than this many grid steps to its base line is made as a strip.
constexpr double kThinGridUnits = 16.0;
// Output triangles per boundary segment beyond the area's equilateral count (estimated_output_count).
constexpr double kBoundaryShare = 0.5;

Vec3f canonical_zero(Vec3f p) { return {p.x + 0.0f, p.y + 0.0f, p.z + 0.0f}; }

bool less_point(Vec3f a, Vec3f b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

double max_abs_coordinate(Vec3f p) {
  return std::max({std::fabs(double{p.x}), std::fabs(double{p.y}), std::fabs(double{p.z})});
}

double length_between(Vec3f a, Vec3f b) { return norm(vec_cast<double>(b) - vec_cast<double>(a)); }

/// The segment length the per-edge rule aims at for an edge whose ends have coordinates up to m.
double edge_target(double max_edge, double m) { return max_edge * (1.0 - kRefineRelativeMargin) - 2.0 * m * kFloatUlpFactor; }

std::uint64_t saturating(double x) {
  if (!(x < 9.2e18)) return std::uint64_t{1} << 63;
  return x <= 0 ? 0 : static_cast<std::uint64_t>(x);
}

}  // namespace

std::uint32_t edge_segment_count(Vec3f a, Vec3f b, double max_edge_length_mm) {
  if (!(max_edge_length_mm > 0)) return 0;
  const double target = edge_target(max_edge_length_mm, std::max(max_abs_coordinate(a), max_abs_coordinate(b)));
  if (!(target > 0.5 * max_edge_length_mm)) return 0;
  // The length in double is the same whatever the ends' order or the sign of a zero coordinate.
  const Vec3d d = vec_cast<double>(b) - vec_cast<double>(a);
  const double squared = dot(d, d);
  // Clearly shorter than the target, as most edges of a fine input are: one segment, without the root and division
  // (they had been a sixth of an already fine part's ingest).
  if (squared < 0.999999 * target * target) return 1;
  const double n = std::ceil(std::sqrt(squared) / target);
  if (!(n < 4294967295.0)) return 0xFFFFFFFFu;
  return n <= 1 ? 1u : static_cast<std::uint32_t>(n);
}

Vec3f edge_point(Vec3f a, Vec3f b, std::uint32_t i, std::uint32_t n) {
  GRAIN_ASSERT(n >= 1 && i <= n);
  if (i == 0) return a;
  if (i == n) return b;
  Vec3f s = canonical_zero(a), e = canonical_zero(b);
  if (less_point(e, s)) {
    std::swap(s, e);
    i = n - i;
  }
  const double t = static_cast<double>(i) / static_cast<double>(n);
  const Vec3d sd = vec_cast<double>(s), ed = vec_cast<double>(e);
  return vec_cast<float>(sd + (ed - sd) * t);
}

namespace detail {

Result<RefinePiece> whole_piece(const Triangle& t, double max_edge) {
  RefinePiece piece;
  for (int s = 0; s < 3; ++s) {
    const Vec3f a = t.v[s], b = t.v[(s + 1) % 3];
    const std::uint32_t n = edge_segment_count(a, b, max_edge);
    if (n == 0) {
      return error_in(ErrorCode::Unsupported, "refine",
                      "triangle coordinates too large to place float points the edge length apart");
    }
    piece.corner[s] = a;
    piece.side[s] = RefineSide{a, b, n, 0, n};
  }
  return piece;
}

Result<RefinePlan> plan_refinement(const RefinePiece& piece, double max_edge) {
  std::array<std::uint32_t, 3> n{};
  std::array<double, 3> len{};
  for (int s = 0; s < 3; ++s) {
    n[s] = piece.side[s].segments();
    len[s] = length_between(piece.corner[s], piece.corner[(s + 1) % 3]);
  }
  // The base: most segments, then longest, then the smaller start point (independent of the corner rotation).
  int base = 0;
  for (int s = 1; s < 3; ++s) {
    const bool better = n[s] != n[base] ? n[s] > n[base]
                        : len[s] != len[base] ? len[s] > len[base]
                                              : less_point(canonical_zero(piece.corner[s]), canonical_zero(piece.corner[base]));
    if (better) base = s;
  }
  RefinePlan plan;
  for (int s = 0; s < 3; ++s) {
    plan.corner[s] = piece.corner[(base + s) % 3];
    plan.side[s] = piece.side[(base + s) % 3];
    plan.segments[s] = n[(base + s) % 3];
    plan.side_length_mm[s] = len[(base + s) % 3];
  }
  plan.base_mm = plan.side_length_mm[0];
  if (plan.base_mm > kMaxLengthInEdges * max_edge) {
    return error_in(ErrorCode::TooLarge, "refine", "triangle edge longer than 2^18 times the edge length");
  }
  const Vec3d p = vec_cast<double>(plan.corner[0]), q = vec_cast<double>(plan.corner[1]),
              r = vec_cast<double>(plan.corner[2]);
  const Vec3d normal = cross(q - p, r - p);
  plan.collinear = normal == Vec3d{};
  plan.origin = p;
  plan.e1 = (q - p) / plan.base_mm;
  plan.e2 = plan.collinear ? Vec3d{} : cross(normalized(normal), plan.e1);
  plan.rx_mm = std::clamp(dot(r - p, plan.e1), 0.0, plan.base_mm);
  plan.ry_mm = plan.collinear ? 0.0 : std::max(0.0, dot(r - p, plan.e2));
  plan.scale = std::ldexp(1.0, 28 - std::ilogb(plan.base_mm));

  const double m = std::max({max_abs_coordinate(plan.corner[0]), max_abs_coordinate(plan.corner[1]),
                             max_abs_coordinate(plan.corner[2])});
  plan.target_mm = edge_target(max_edge, m) - 2.0 / plan.scale;
  // The lattice takes the base's segment length as its pitch, so that its first row is the base's layer of
  // equilateral apexes: no transition band along the base.
  plan.lattice_mm = std::min(plan.base_mm / double(plan.segments[0]), plan.target_mm - 3.0 / plan.scale);

  // Output bound: a triangulated polygon with B boundary and I interior vertices has 2 I + B - 2 triangles.
  plan.boundary_points = 0;
  for (std::uint32_t s : plan.segments) plan.boundary_points += s;
  plan.layer_bound = plan.boundary_points;
  const double row_pitch = 0.5 * kSqrt3 * plan.lattice_mm;
  const double area = 0.5 * plan.base_mm * plan.ry_mm;
  const double lattice = area / (row_pitch * plan.lattice_mm) + plan.ry_mm / row_pitch + 2.0;
  plan.lattice_bound = saturating(lattice);
  plan.repair_bound = saturating(2.0 * (lattice + double(plan.layer_bound)) + 4.0 * double(plan.boundary_points) + 64.0);
  const double bound =
      2.0 * (double(plan.layer_bound) + double(plan.lattice_bound) + double(plan.repair_bound)) + double(plan.boundary_points);
  plan.output_bound = saturating(bound);
  return plan;
}

namespace {

void append_side(const RefinePlan& plan, int side, bool reversed, double x0, double x1,
                 std::vector<ChainPoint>& chain) {
  const std::uint32_t n = plan.segments[side];
  for (std::uint32_t k = 0; k < n; ++k) {  // the chain's far end comes with the next side (or at the end)
    const std::uint32_t i = reversed ? n - k : k;
    chain.push_back({x0 + (x1 - x0) * (double(k) / double(n)), plan.side[side].point(i)});
  }
}

}  // namespace

void RefineWorkspace::append_strip(const RefinePlan& plan, std::vector<Triangle>& out) {
  GRAIN_ASSERT(plan.segments[0] >= 2);
  std::vector<ChainPoint>& lower = lower_;
  std::vector<ChainPoint>& upper = upper_;
  lower.clear();
  upper.clear();
  append_side(plan, 0, false, 0.0, plan.base_mm, lower);
  lower.push_back({plan.base_mm, plan.corner[1]});
  append_side(plan, 2, true, 0.0, plan.rx_mm, upper);  // corner 0 -> 2 runs side 2 backwards
  append_side(plan, 1, true, plan.rx_mm, plan.base_mm, upper);
  upper.push_back({plan.base_mm, plan.corner[1]});
  const std::size_t m = lower.size() - 1, k = upper.size() - 1;  // m >= 2, k >= 2
  // Never step onto corner 1 before the last triangle: it is collinear with the side points next to it.
  out.push_back(Triangle{{lower[0].p, lower[1].p, upper[1].p}});
  std::size_t i = 1, j = 1;
  while (i + 1 < k || j + 1 < m) {
    const bool can_lower = j + 1 < m, can_upper = i + 1 < k;
    if (can_lower && (!can_upper || lower[j + 1].x < upper[i + 1].x)) {
      out.push_back(Triangle{{upper[i].p, lower[j].p, lower[j + 1].p}});
      ++j;
    } else {
      out.push_back(Triangle{{upper[i + 1].p, upper[i].p, lower[j].p}});
      ++i;
    }
  }
  out.push_back(Triangle{{upper[k - 1].p, lower[m - 1].p, lower[m].p}});
}

}  // namespace detail

namespace {

bool has_equal_corners(const Triangle& t) { return t.v[0] == t.v[1] || t.v[1] == t.v[2] || t.v[2] == t.v[0]; }

bool is_unsplit(const Triangle& t, double max_edge) {
  for (int s = 0; s < 3; ++s) {
    if (edge_segment_count(t.v[s], t.v[(s + 1) % 3], max_edge) != 1) return false;
  }
  return true;
}

bool is_unsplit(const RefinePiece& piece) {
  return piece.side[0].segments() == 1 && piece.side[1].segments() == 1 && piece.side[2].segments() == 1;
}

}  // namespace

Result<TriangleRefiner> TriangleRefiner::create(const RefineOptions& options) {
  const double e = options.max_edge_length_mm;
  if (!(e >= kMinRefineEdgeLengthMm && e <= kMaxRefineEdgeLengthMm)) {
    return error_in(ErrorCode::InvalidArgument, "refine", "max edge length must be in [1e-6, 1e6] mm");
  }
  if (options.max_output_triangles_per_input == 0) {
    return error_in(ErrorCode::InvalidArgument, "refine", "max output triangles per input must be at least 1");
  }
  return TriangleRefiner(options);
}

TriangleRefiner::TriangleRefiner(const RefineOptions& options)
    : options_(options), workspace_(std::make_unique<detail::RefineWorkspace>()) {}
TriangleRefiner::TriangleRefiner(TriangleRefiner&&) noexcept = default;
TriangleRefiner& TriangleRefiner::operator=(TriangleRefiner&&) noexcept = default;
TriangleRefiner::~TriangleRefiner() = default;

Result<std::size_t> TriangleRefiner::refine(const Triangle& t, std::vector<Triangle>& out) {
  if (!is_finite(t)) return error_in(ErrorCode::InvalidArgument, "refine", "triangle corner not finite");
  if (has_equal_corners(t)) {
    ++statistics_.input_count;
    ++statistics_.collapsed_count;
    return std::size_t{0};
  }
  Result<RefinePiece> piece = detail::whole_piece(t, options_.max_edge_length_mm);
  GRAIN_TRY(piece);
  return refine(piece.value(), out);
}

Result<std::size_t> TriangleRefiner::refine(const RefinePiece& piece, std::vector<Triangle>& out) {
  const Triangle t{piece.corner};
  if (!is_finite(t)) return error_in(ErrorCode::InvalidArgument, "refine", "triangle corner not finite");
  if (is_unsplit(piece)) {
    out.push_back(t);
    ++statistics_.input_count;
    ++statistics_.unchanged_count;
    ++statistics_.output_count;
    return std::size_t{1};
  }
  Result<detail::RefinePlan> planned = detail::plan_refinement(piece, options_.max_edge_length_mm);
  GRAIN_TRY(planned);
  const detail::RefinePlan& plan = planned.value();
  if (plan.output_bound > options_.max_output_triangles_per_input) {
    return error_in(ErrorCode::TooLarge, "refine",
                    "triangle would give up to " + std::to_string(plan.output_bound) +
                        " triangles, above the limit of " + std::to_string(options_.max_output_triangles_per_input));
  }
  const std::size_t first = out.size();
  bool made = false;
  if (!plan.collinear && plan.ry_mm * plan.scale >= kThinGridUnits) {
    std::uint64_t steiner = 0;
    Result<bool> general = workspace_->triangulate(plan, out, steiner);
    if (!general.ok()) {
      out.resize(first);
      return general.error();
    }
    made = general.value();
    statistics_.steiner_count += steiner;
  }
  if (made) {
    ++statistics_.refined_count;
  } else {
    out.resize(first);
    workspace_->append_strip(plan, out);
    ++statistics_.degenerate_count;
  }
  const std::size_t added = out.size() - first;
  GRAIN_ASSERT(added <= plan.output_bound);
  ++statistics_.input_count;
  statistics_.output_count += added;
  return added;
}

std::uint64_t TriangleRefiner::max_output_count(const Triangle& t) const {
  if (!is_finite(t) || has_equal_corners(t)) return 0;
  if (is_unsplit(t, options_.max_edge_length_mm)) return 1;
  Result<RefinePiece> piece = detail::whole_piece(t, options_.max_edge_length_mm);
  return piece.ok() ? max_output_count(piece.value()) : 0;
}

std::uint64_t TriangleRefiner::max_output_count(const RefinePiece& piece) const {
  if (is_unsplit(piece)) return 1;
  Result<detail::RefinePlan> plan = detail::plan_refinement(piece, options_.max_edge_length_mm);
  return plan.ok() ? plan.value().output_bound : std::uint64_t{1} << 63;
}

Status TriangleRefiner::split_into_pieces(const Triangle& t, std::uint64_t max_outputs_per_piece,
                                          std::vector<RefinePiece>& out) const {
  if (!is_finite(t)) return error_in(ErrorCode::InvalidArgument, "refine", "triangle corner not finite");
  const double e = options_.max_edge_length_mm;
  Result<RefinePiece> whole = detail::whole_piece(t, e);
  GRAIN_TRY(whole);
  if (is_unsplit(whole.value())) {  // a fine input's case: what the loop below gives, without its lengths and plan
    out.push_back(whole.value());
    return {};
  }
  std::vector<RefinePiece> stack{whole.value()};
  while (!stack.empty()) {
    const RefinePiece piece = stack.back();
    stack.pop_back();
    int cut = 0;  // the side with the most segments (the first of equals: a fixed rule)
    for (int s = 1; s < 3; ++s) {
      if (piece.side[s].segments() > piece.side[cut].segments()) cut = s;
    }
    const RefineSide& side = piece.side[cut];
    double longest = 0;
    for (int s = 0; s < 3; ++s) longest = std::max(longest, length_between(piece.corner[s], piece.corner[(s + 1) % 3]));
    const bool small = max_output_count(piece) <= max_outputs_per_piece && longest <= kMaxLengthInEdges / 2 * e;
    if (small || side.segments() < 2) {
      out.push_back(piece);
      continue;
    }
    // Bisect side `cut` at its middle edge point m; the new edge from m to the opposite corner is split by the
    // edge rule of its own ends, the same in both halves.
    const std::uint32_t half = side.segments() / 2;
    const std::uint32_t middle = side.from < side.to ? side.from + half : side.from - half;
    const Vec3f m = side.point(half);
    const int next = (cut + 1) % 3, opposite = (cut + 2) % 3;
    const Vec3f apex = piece.corner[opposite];
    const std::uint32_t n = edge_segment_count(m, apex, e);
    if (n == 0) {
      return error_in(ErrorCode::Unsupported, "refine",
                      "triangle coordinates too large to place float points the edge length apart");
    }
    RefinePiece first, second;  // (corner cut, m, apex) and (m, corner next, apex): t's orientation
    first.corner = {piece.corner[cut], m, apex};
    first.side = {RefineSide{side.a, side.b, side.n, side.from, middle}, RefineSide{m, apex, n, 0, n},
                  piece.side[opposite]};
    second.corner = {m, piece.corner[next], apex};
    second.side = {RefineSide{side.a, side.b, side.n, middle, side.to}, piece.side[next],
                   RefineSide{m, apex, n, n, 0}};
    stack.push_back(second);
    stack.push_back(first);
  }
  return {};
}

std::uint64_t TriangleRefiner::estimated_output_count(const Triangle& t) const {
  if (!is_finite(t) || has_equal_corners(t)) return 0;
  const double e = options_.max_edge_length_mm;
  if (is_unsplit(t, e)) return 1;
  std::uint64_t segments = 0;
  for (int s = 0; s < 3; ++s) segments += edge_segment_count(t.v[s], t.v[(s + 1) % 3], e);
  // Equilateral triangles of edge E over the area, plus the boundary's share (measured, see the tests).
  const double estimate = 4.0 * triangle_area(t) / (kSqrt3 * e * e) + kBoundaryShare * double(segments);
  return std::max<std::uint64_t>(saturating(std::round(estimate)), segments - 2);
}

}  // namespace grain
