#include "grain/core/refine.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <vector>

#include "grain/core/demo_parts.hpp"
#include "grain/core/mesh_analysis.hpp"
#include "grain/core/mesh_welder.hpp"
#include "support/named_meshes.hpp"

namespace grain {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The analysis's edge buffer: small meshes here, and a 256 MiB default would dominate the run time under ASan.
const MeshAnalysisOptions kSmallBudget{std::uint64_t{1} << 20};

/// A small deterministic generator (no std::uniform_real_distribution: its output differs between libraries).
class Lcg {
 public:
  explicit Lcg(std::uint64_t seed) : state_(seed) {}
  double uniform() {  // [0, 1)
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return double(state_ >> 11) * (1.0 / 9007199254740992.0);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

Triangle tri(Vec3f a, Vec3f b, Vec3f c) { return Triangle{{a, b, c}}; }

TriangleRefiner make_refiner(double edge) {
  Result<TriangleRefiner> r = TriangleRefiner::create(RefineOptions{edge});
  EXPECT_TRUE(r.ok());
  return std::move(r).value();
}

std::vector<Triangle> refine_all(TriangleRefiner& refiner, const std::vector<Triangle>& soup) {
  std::vector<Triangle> out;
  for (const Triangle& t : soup) {
    Result<std::size_t> n = refiner.refine(t, out);
    EXPECT_TRUE(n.ok()) << (n.ok() ? "" : n.error().message);
  }
  return out;
}

WeldedMesh weld(const std::vector<Triangle>& soup) {
  Result<MeshWelder> welder = MeshWelder::create();
  EXPECT_TRUE(welder.ok());
  EXPECT_TRUE(welder.value().add(soup).ok());
  return welder.value().release();
}

MeshStatistics analyze(const std::vector<Triangle>& soup) {
  const WeldedMesh mesh = weld(soup);
  Result<MeshStatistics> stats = analyze_mesh(mesh.positions, mesh.triangles, kSmallBudget);
  EXPECT_TRUE(stats.ok());
  return stats.ok() ? stats.value() : MeshStatistics{};
}

double edge_length(Vec3f a, Vec3f b) { return norm(vec_cast<double>(b) - vec_cast<double>(a)); }

double longest_edge(const Triangle& t) {
  return std::max({edge_length(t.v[0], t.v[1]), edge_length(t.v[1], t.v[2]), edge_length(t.v[2], t.v[0])});
}

/// Smallest interior angle in degrees (double, from the float corners).
double smallest_angle_deg(const Triangle& t) {
  double smallest = 180.0;
  for (int i = 0; i < 3; ++i) {
    const Vec3d a = vec_cast<double>(t.v[i]), b = vec_cast<double>(t.v[(i + 1) % 3]),
                c = vec_cast<double>(t.v[(i + 2) % 3]);
    const Vec3d u = b - a, v = c - a;
    const double angle = std::atan2(norm(cross(u, v)), dot(u, v)) * 180.0 / kPi;
    smallest = std::min(smallest, angle);
  }
  return smallest;
}

Vec3d raw_normal(const Triangle& t) {
  const Vec3d a = vec_cast<double>(t.v[0]), b = vec_cast<double>(t.v[1]), c = vec_cast<double>(t.v[2]);
  return cross(b - a, c - a);
}

/// Checks that `out` is a valid refinement of `t` at edge `e`: edges <= e, every triangle counter-clockwise about
/// t's normal with positive area, no duplicates, areas sum to t's area, and the welded output is a disc whose
/// boundary is exactly the split edges of t.
void expect_valid_refinement(const Triangle& t, const std::vector<Triangle>& out, double e) {
  ASSERT_FALSE(out.empty());
  const Vec3d n = normalized(raw_normal(t));
  double area = 0;
  for (const Triangle& o : out) {
    ASSERT_LE(longest_edge(o), e);
    const double signed_area = 0.5 * dot(raw_normal(o), n);
    ASSERT_GT(signed_area, 0.0) << "inverted or zero-area output triangle";
    area += signed_area;
  }
  // Within rounding: the new float points move by up to an ulp of the coordinates, across the perimeter.
  double perimeter = 0, coordinate = 0;
  for (int k = 0; k < 3; ++k) {
    perimeter += edge_length(t.v[k], t.v[(k + 1) % 3]);
    for (int c = 0; c < 3; ++c) coordinate = std::max(coordinate, std::fabs(double(t.v[k][c])));
  }
  EXPECT_NEAR(area, triangle_area(t), 1e-9 * triangle_area(t) + perimeter * coordinate * 2.4e-7);

  const WeldedMesh mesh = weld(out);
  Result<MeshStatistics> stats = analyze_mesh(mesh.positions, mesh.triangles, kSmallBudget);
  ASSERT_TRUE(stats.ok());
  const MeshStatistics& s = stats.value();
  EXPECT_EQ(s.non_manifold_edge_count, 0u);
  EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
  EXPECT_EQ(s.degenerate_triangle_count, 0u);
  EXPECT_EQ(s.boundary_loop_count, 1u);
  EXPECT_EQ(s.euler_characteristic(), 1);
  std::uint64_t segments = 0;
  std::set<std::array<std::uint32_t, 3>> unique;
  for (TriangleIds ids : mesh.triangles) {
    std::array<std::uint32_t, 3> sorted = ids;
    std::sort(sorted.begin(), sorted.end());
    unique.insert(sorted);
  }
  EXPECT_EQ(unique.size(), mesh.triangles.size()) << "duplicate triangles";
  // The boundary vertices are exactly the per-edge points.
  std::set<std::array<float, 3>> expected;
  for (int k = 0; k < 3; ++k) {
    const std::uint32_t m = edge_segment_count(t.v[k], t.v[(k + 1) % 3], e);
    segments += m;
    for (std::uint32_t i = 0; i < m; ++i) {
      const Vec3f p = edge_point(t.v[k], t.v[(k + 1) % 3], i, m);
      expected.insert({p.x, p.y, p.z});
    }
  }
  EXPECT_EQ(s.boundary_edge_count, segments);
  std::set<std::array<float, 3>> boundary;
  {
    // Boundary vertices: ends of edges used once.
    std::set<std::pair<std::uint32_t, std::uint32_t>> once, twice;
    for (TriangleIds ids : mesh.triangles) {
      for (int k = 0; k < 3; ++k) {
        std::pair<std::uint32_t, std::uint32_t> edge{std::min(ids[k], ids[(k + 1) % 3]),
                                                     std::max(ids[k], ids[(k + 1) % 3])};
        if (once.count(edge)) {
          once.erase(edge);
          twice.insert(edge);
        } else {
          once.insert(edge);
        }
      }
    }
    for (auto [a, b] : once) {
      for (std::uint32_t v : {a, b}) boundary.insert({mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z});
    }
  }
  EXPECT_EQ(boundary, expected);
}

Triangle random_well_shaped(Lcg& rng, double scale) {
  // Angles >= 30 degrees: pick two angles in [30, 120] whose third is >= 30.
  for (;;) {
    const double a = rng.uniform(30.0, 120.0), b = rng.uniform(30.0, 120.0), c = 180.0 - a - b;
    if (c < 30.0) continue;
    const double ra = a * kPi / 180.0, rb = b * kPi / 180.0;
    // Base 0 -> 1 of length 1; corner 2 from the angles at 0 (a) and 1 (b).
    const double side = std::sin(rb) / std::sin(ra + rb);
    const double x = side * std::cos(ra), y = side * std::sin(ra);
    const double rot = rng.uniform(0.0, 2.0 * kPi), tilt = rng.uniform(0.0, kPi);
    const Vec3d ex{std::cos(rot), std::sin(rot), 0.0};
    const Vec3d ey{-std::sin(rot) * std::cos(tilt), std::cos(rot) * std::cos(tilt), std::sin(tilt)};
    const Vec3d o{rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)};
    const Vec3d p1 = o + ex * scale, p2 = o + (ex * x + ey * y) * scale;
    const Triangle t{{vec_cast<float>(o), vec_cast<float>(p1), vec_cast<float>(p2)}};
    if (smallest_angle_deg(t) >= 30.0) return t;
  }
}

TEST(EdgeRule, SegmentCountIsSymmetricAndKeepsSegmentsBelowTheTarget) {
  Lcg rng(1);
  for (int k = 0; k < 1000; ++k) {
    const Vec3f a{float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100))};
    const Vec3f b{float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100))};
    const double e = rng.uniform(0.01, 20.0);
    const std::uint32_t n = edge_segment_count(a, b, e);
    ASSERT_EQ(n, edge_segment_count(b, a, e));
    ASSERT_GE(n, 1u);
    for (std::uint32_t i = 0; i < n; ++i) {
      ASSERT_LE(edge_length(edge_point(a, b, i, n), edge_point(a, b, i + 1, n)), e);
    }
    // Not more segments than needed: one fewer would be too long.
    if (n > 1) {
      EXPECT_GT(edge_length(a, b) / double(n - 1), e * (1 - 1e-3));
    }
  }
}

TEST(EdgeRule, PointsAreBitwiseIndependentOfTheEndOrder) {
  Lcg rng(2);
  for (int k = 0; k < 1000; ++k) {
    const Vec3f a{float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)), -0.0f};
    const Vec3f b{float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)), 0.0f};
    const std::uint32_t n = edge_segment_count(a, b, 0.3);
    for (std::uint32_t i = 0; i <= n; ++i) {
      const Vec3f p = edge_point(a, b, i, n), q = edge_point(b, a, n - i, n);
      ASSERT_EQ(std::memcmp(&p, &q, sizeof p), 0);
    }
  }
  EXPECT_EQ(edge_point({1, 2, 3}, {4, 5, 6}, 0, 3), (Vec3f{1, 2, 3}));
  EXPECT_EQ(edge_point({1, 2, 3}, {4, 5, 6}, 3, 3), (Vec3f{4, 5, 6}));
}

TEST(EdgeRule, RefusesEdgeLengthsBelowFloatResolution) {
  EXPECT_EQ(edge_segment_count({1e6f, 0, 0}, {1e6f + 1.0f, 0, 0}, 0.1), 0u);
  EXPECT_EQ(edge_segment_count({0, 0, 0}, {1, 0, 0}, 0.0), 0u);
  EXPECT_EQ(edge_segment_count({0, 0, 0}, {1, 0, 0}, 0.1), 11u);  // 1 / (0.1 (1 - 1e-6) - ...) > 10
}

TEST(TriangleRefiner, RejectsInvalidOptions) {
  EXPECT_EQ(TriangleRefiner::create(RefineOptions{0.0}).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(TriangleRefiner::create(RefineOptions{std::nan("")}).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(TriangleRefiner::create(RefineOptions{1e7}).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(TriangleRefiner::create(RefineOptions{1.0, 0}).error().code, ErrorCode::InvalidArgument);
}

TEST(TriangleRefiner, ReturnsSmallTrianglesUnchanged) {
  TriangleRefiner refiner = make_refiner(1.0);
  const Triangle t = tri({0.5f, -0.0f, 2}, {0.1f, 0.7f, 2}, {0.2f, 0.3f, 2.5f});
  std::vector<Triangle> out;
  Result<std::size_t> n = refiner.refine(t, out);
  ASSERT_TRUE(n.ok());
  ASSERT_EQ(n.value(), 1u);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(std::memcmp(&out[0], &t, sizeof t), 0);
  EXPECT_EQ(refiner.statistics().unchanged_count, 1u);
  EXPECT_EQ(refiner.max_output_count(t), 1u);
  EXPECT_EQ(refiner.estimated_output_count(t), 1u);
}

TEST(TriangleRefiner, RefusesNonFiniteAndOversizedInputs) {
  TriangleRefiner refiner = make_refiner(0.01);
  std::vector<Triangle> out;
  const Triangle nan = tri({0, 0, 0}, {1, 0, 0}, {0, std::nanf(""), 0});
  EXPECT_EQ(refiner.refine(nan, out).error().code, ErrorCode::InvalidArgument);
  const Triangle big = tri({0, 0, 0}, {100, 0, 0}, {0, 100, 0});  // ~2e8 triangles
  EXPECT_EQ(refiner.refine(big, out).error().code, ErrorCode::TooLarge);
  const Triangle far = tri({1e6f, 0, 0}, {1e6f + 1, 0, 0}, {1e6f, 1, 0});
  EXPECT_EQ(refiner.refine(far, out).error().code, ErrorCode::Unsupported);
  EXPECT_TRUE(out.empty());
  // Still usable.
  const Triangle ok = tri({0, 0, 0}, {0.05f, 0, 0}, {0, 0.05f, 0});
  EXPECT_TRUE(refiner.refine(ok, out).ok());
}

TEST(TriangleRefiner, RefinedTrianglesTileTheInputWithShortEdges) {
  Lcg rng(3);
  TriangleRefiner refiner = make_refiner(0.1);
  for (int k = 0; k < 60; ++k) {
    Triangle t;
    const Vec3f o{float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20))};
    for (Vec3f& v : t.v) {
      v = o + Vec3f{float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-1.5, 1.5)), float(rng.uniform(-1.5, 1.5))};
    }
    if (smallest_angle_deg(t) < 1.0) continue;
    std::vector<Triangle> out;
    Result<std::size_t> n = refiner.refine(t, out);
    ASSERT_TRUE(n.ok()) << n.error().message;
    ASSERT_EQ(n.value(), out.size());
    ASSERT_LE(out.size(), refiner.max_output_count(t));
    SCOPED_TRACE(k);
    expect_valid_refinement(t, out, 0.1);
  }
}

TEST(TriangleRefiner, WellShapedInputsGiveAnglesOfAtLeast20Degrees) {
  Lcg rng(4);
  std::vector<Triangle> inputs;
  const double e = 0.1;
  // Named shapes: equilateral, 30-60-90, isosceles 30-75-75 and 120-30-30, at several sizes.
  for (double size : {0.15, 0.25, 0.37, 0.6, 1.0, 2.3, 5.0}) {
    const float s = float(size);
    inputs.push_back(tri({0, 0, 0}, {s, 0, 0}, {0.5f * s, 0.8660254f * s, 0}));
    inputs.push_back(tri({0, 0, 0}, {s, 0, 0}, {0, 0.57735027f * s, 0}));
    inputs.push_back(tri({0, 0, 0}, {s, 0, 0}, {0.5f * s, 1.8660254f * s, 0}));
    inputs.push_back(tri({0, 0, 0}, {s, 0, 0}, {0.5f * s, 0.28867513f * s, 0}));
  }
  for (int k = 0; k < 300; ++k) inputs.push_back(random_well_shaped(rng, rng.uniform(0.12, 3.0)));
  TriangleRefiner refiner = make_refiner(e);
  double worst = 180.0;
  for (const Triangle& t : inputs) {
    if (smallest_angle_deg(t) < 30.0 - 1e-4) continue;
    std::vector<Triangle> out;
    Result<std::size_t> n = refiner.refine(t, out);
    ASSERT_TRUE(n.ok()) << n.error().message << " " << t.v[0].x << " " << t.v[0].y << " " << t.v[0].z << " "
                        << t.v[1].x << " " << t.v[1].y << " " << t.v[1].z << " " << t.v[2].x << " " << t.v[2].y
                        << " " << t.v[2].z;
    for (const Triangle& o : out) worst = std::min(worst, smallest_angle_deg(o));
  }
  RecordProperty("smallest_angle_deg", std::to_string(worst));
  std::printf("smallest output angle over %zu well-shaped inputs: %.2f deg\n", inputs.size(), worst);
  EXPECT_GE(worst, 20.0);
}

std::vector<Triangle> demo_part(DemoShape shape, double edge) {
  Result<DemoPartGenerator> generator = DemoPartGenerator::create(DemoPartOptions{shape, edge});
  EXPECT_TRUE(generator.ok());
  std::vector<Triangle> soup(generator.value().triangle_count());
  generator.value().generate(soup);
  return soup;
}

double total_area(const std::vector<Triangle>& soup) {
  double area = 0;
  for (const Triangle& t : soup) area += triangle_area(t);
  return area;
}

TEST(TriangleRefiner, SharedEdgeGivesIdenticalPointsInAnyCornerOrder) {
  const Vec3f a{0.1f, 0.2f, 0.3f}, b{3.7f, 0.9f, -0.4f}, c{1.5f, 2.8f, 0.2f}, d{2.2f, -2.1f, 1.1f};
  const double e = 0.23;
  std::uint64_t outer = 0;
  for (auto [p, q] : {std::pair{b, c}, std::pair{c, a}, std::pair{a, d}, std::pair{d, b}}) {
    outer += edge_segment_count(p, q, e);
  }
  for (int r1 = 0; r1 < 3; ++r1) {
    for (int r2 = 0; r2 < 3; ++r2) {
      std::array<Vec3f, 3> t1{a, b, c}, t2{b, a, d};
      std::rotate(t1.begin(), t1.begin() + r1, t1.end());
      std::rotate(t2.begin(), t2.begin() + r2, t2.end());
      TriangleRefiner first = make_refiner(e), second = make_refiner(e);  // independent callers
      std::vector<Triangle> out;
      ASSERT_TRUE(first.refine(Triangle{t1}, out).ok());
      ASSERT_TRUE(second.refine(Triangle{t2}, out).ok());
      const MeshStatistics s = analyze(out);
      EXPECT_EQ(s.non_manifold_edge_count, 0u);
      EXPECT_EQ(s.orientation_inconsistent_edge_count, 0u);
      EXPECT_EQ(s.boundary_edge_count, outer);
      EXPECT_EQ(s.boundary_loop_count, 1u);
      EXPECT_EQ(s.euler_characteristic(), 1);
    }
  }
}

TEST(TriangleRefiner, ClosedMeshesStayClosedWithTheSameEulerCharacteristic) {
  struct Case {
    std::vector<Triangle> soup;
    double edge;
  };
  const Case cases[] = {{test::unit_cube(), 0.13}, {test::tetrahedron(), 0.21}, {demo_part(DemoShape::Box, 10.0), 1.7}};
  for (const Case& c : cases) {
    TriangleRefiner refiner = make_refiner(c.edge);
    const std::vector<Triangle> out = refine_all(refiner, c.soup);
    const MeshStatistics before = analyze(c.soup), after = analyze(out);
    ASSERT_TRUE(before.is_closed_manifold());
    EXPECT_TRUE(after.is_closed_manifold());
    EXPECT_EQ(after.euler_characteristic(), before.euler_characteristic());
    EXPECT_EQ(after.degenerate_triangle_count, 0u);
    EXPECT_LE(after.edge_length_max_mm, c.edge);
    EXPECT_NEAR(total_area(out), total_area(c.soup), 1e-5 * total_area(c.soup));
    EXPECT_GT(out.size(), 4 * c.soup.size());
  }
}

/// Distance from p to the segment (a, b).
double distance_to_segment(Vec3f p, Vec3f a, Vec3f b) {
  const Vec3d pd = vec_cast<double>(p), ad = vec_cast<double>(a), bd = vec_cast<double>(b);
  const Vec3d ab = bd - ad;
  const double t = std::clamp(dot(pd - ad, ab) / dot(ab, ab), 0.0, 1.0);
  return norm(pd - (ad + ab * t));
}

TEST(TriangleRefiner, OpenMeshesKeepTheirBoundaryLoops) {
  struct Case {
    std::vector<Triangle> soup;
    double edge;
  };
  const Case cases[] = {{test::open_square(), 0.09}, {test::open_cone(8), 0.15}, {demo_part(DemoShape::Octant, 6.0), 1.1}};
  for (const Case& c : cases) {
    TriangleRefiner refiner = make_refiner(c.edge);
    const std::vector<Triangle> out = refine_all(refiner, c.soup);
    const MeshStatistics before = analyze(c.soup), after = analyze(out);
    EXPECT_EQ(after.boundary_loop_count, before.boundary_loop_count);
    EXPECT_EQ(after.non_manifold_edge_count, 0u);
    EXPECT_EQ(after.orientation_inconsistent_edge_count, 0u);
    EXPECT_EQ(after.euler_characteristic(), before.euler_characteristic());
    // Every boundary vertex of the output lies on a boundary edge of the input.
    const WeldedMesh in = weld(c.soup), refined = weld(out);
    auto boundary_edges = [](const WeldedMesh& m) {
      std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
      for (TriangleIds ids : m.triangles) {
        for (int k = 0; k < 3; ++k) ++uses[{std::min(ids[k], ids[(k + 1) % 3]), std::max(ids[k], ids[(k + 1) % 3])}];
      }
      std::vector<std::pair<std::uint32_t, std::uint32_t>> once;
      for (auto [edge, n] : uses) {
        if (n == 1) once.push_back(edge);
      }
      return once;
    };
    const auto in_boundary = boundary_edges(in);
    for (auto [u, v] : boundary_edges(refined)) {
      for (std::uint32_t w : {u, v}) {
        double nearest = 1e30;
        for (auto [p, q] : in_boundary) {
          nearest = std::min(nearest, distance_to_segment(refined.positions[w], in.positions[p], in.positions[q]));
        }
        ASSERT_LT(nearest, 1e-5);
      }
    }
  }
}

TEST(TriangleRefiner, PiecesOfBigTrianglesStayCrackFreeWithTheirNeighbours) {
  // Every other triangle is cut into pieces and refined piece by piece, the others whole: the welded result must
  // be as closed as the input, so the pieces' sides carry exactly the points of the edges they lie on.
  const std::vector<Triangle> soup = test::unit_cube();
  const double e = 0.04;
  TriangleRefiner refiner = make_refiner(e);
  std::vector<Triangle> out;
  std::size_t piece_count = 0;
  for (std::size_t i = 0; i < soup.size(); ++i) {
    if (i % 2 == 1) {
      ASSERT_TRUE(refiner.refine(soup[i], out).ok());
      continue;
    }
    std::vector<RefinePiece> pieces;
    ASSERT_TRUE(refiner.split_into_pieces(soup[i], 300, pieces).ok());
    EXPECT_GT(pieces.size(), 4u);
    piece_count += pieces.size();
    for (const RefinePiece& piece : pieces) {
      EXPECT_LE(refiner.max_output_count(piece), 300u);
      Result<std::size_t> n = refiner.refine(piece, out);
      ASSERT_TRUE(n.ok()) << n.error().message;
    }
  }
  EXPECT_GT(piece_count, 6 * 4u);
  const MeshStatistics before = analyze(soup), after = analyze(out);
  EXPECT_TRUE(after.is_closed_manifold()) << "boundary edges " << after.boundary_edge_count;
  EXPECT_EQ(after.euler_characteristic(), before.euler_characteristic());
  EXPECT_EQ(after.degenerate_triangle_count, 0u);
  EXPECT_LE(after.edge_length_max_mm, e);
  EXPECT_NEAR(total_area(out), total_area(soup), 1e-5 * total_area(soup));
  EXPECT_GE(after.smallest_angle_deg, 20.0);
}

TEST(TriangleRefiner, ASmallTriangleIsOnePiece) {
  TriangleRefiner refiner = make_refiner(0.1);
  const Triangle t = tri({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  std::vector<RefinePiece> pieces;
  ASSERT_TRUE(refiner.split_into_pieces(t, refiner.max_output_count(t), pieces).ok());
  ASSERT_EQ(pieces.size(), 1u);
  std::vector<Triangle> whole, piecewise;
  ASSERT_TRUE(refiner.refine(t, whole).ok());
  ASSERT_TRUE(refiner.refine(pieces[0], piecewise).ok());
  ASSERT_EQ(whole.size(), piecewise.size());
  EXPECT_EQ(std::memcmp(whole.data(), piecewise.data(), whole.size() * sizeof(Triangle)), 0);
}

TEST(TriangleRefiner, SliversAndNeedlesGiveValidOutput) {
  Lcg rng(5);
  TriangleRefiner refiner = make_refiner(0.5);
  int checked = 0;
  for (double aspect : {1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6}) {
    for (int k = 0; k < 20; ++k) {
      // A long edge of 2..10 mm and an apex at aspect * length from it: caps (apex over the edge), needles
      // (apex beyond an end) and right-angled slivers.
      const double length = rng.uniform(2.0, 10.0), along = rng.uniform(-0.3, 1.3);
      const Vec3d o{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)};
      const Vec3d ex = normalized(Vec3d{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)});
      const Vec3d ey = normalized(cross(ex, Vec3d{0.3, -0.7, 0.64}));
      const Triangle t = tri(vec_cast<float>(o), vec_cast<float>(o + ex * length),
                             vec_cast<float>(o + ex * (along * length) + ey * (aspect * length)));
      if (triangle_area(t) == 0) continue;
      std::vector<Triangle> out;
      Result<std::size_t> n = refiner.refine(t, out);
      ASSERT_TRUE(n.ok()) << n.error().message;
      SCOPED_TRACE(testing::Message() << "aspect " << aspect << " case " << k);
      expect_valid_refinement(t, out, 0.5);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(TriangleRefiner, DegenerateInputsKeepTheirEdgeSplits) {
  TriangleRefiner refiner = make_refiner(0.3);
  // Collinear corners: a zero-area strip whose boundary is the three split edges.
  const Triangle flat = tri({0, 0, 0}, {2.9f, 0, 0}, {1.1f, 0, 0});
  std::vector<Triangle> out;
  ASSERT_TRUE(refiner.refine(flat, out).ok());
  std::uint64_t segments = 0;
  for (int k = 0; k < 3; ++k) segments += edge_segment_count(flat.v[k], flat.v[(k + 1) % 3], 0.3);
  for (const Triangle& o : out) {
    EXPECT_EQ(triangle_area(o), 0.0);
    EXPECT_LE(longest_edge(o), 0.3);
  }
  EXPECT_EQ(out.size(), segments - 2);  // a triangulated polygon without interior points
  const MeshStatistics s = analyze(out);
  EXPECT_EQ(s.boundary_edge_count + 2 * (s.edge_count - s.boundary_edge_count), 3 * out.size());
  EXPECT_EQ(s.boundary_edge_count, segments);
  EXPECT_EQ(refiner.statistics().degenerate_count, 1u);
  // Two equal corners: dropped.
  out.clear();
  Result<std::size_t> n = refiner.refine(tri({0, 0, 0}, {2, 1, 0}, {0, 0, 0}), out);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n.value(), 0u);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(refiner.statistics().collapsed_count, 1u);
}

/// Output count over 4 area / (sqrt(3) E^2).
double count_ratio(const std::vector<Triangle>& soup, double e) {
  TriangleRefiner refiner = make_refiner(e);
  const std::vector<Triangle> out = refine_all(refiner, soup);
  return double(out.size()) / (4.0 * total_area(soup) / (std::sqrt(3.0) * e * e));
}

TEST(TriangleRefiner, CountIsNearTheEquilateralCountForLargeTriangles) {
  Lcg rng(6);
  std::vector<Triangle> soup;
  for (int k = 0; k < 40; ++k) soup.push_back(random_well_shaped(rng, rng.uniform(1.0, 10.0)));
  const double ratio = count_ratio(soup, 0.1);  // triangles 10-100 E across
  std::printf("count ratio, random triangles 10-100 E: %.3f\n", ratio);
  EXPECT_GT(ratio, 1.0);  // no mesh with all edges <= E has fewer
  EXPECT_LT(ratio, 1.10);
}

TEST(TriangleRefiner, CountOfGridsAndDemoPartsStaysBelowTheMeasuredBound) {
  // Inputs of 10-30 E lose more to the band along their sides: measured 1.21 for a unit-square grid at 0.05 and
  // 1.36 for the demo box at 5 mm refined to 0.5 mm (the 15 % target is met for larger inputs, see above).
  std::vector<Triangle> grid;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const Vec3f a{float(i), float(j), 0}, b{float(i + 1), float(j), 0}, c{float(i + 1), float(j + 1), 0},
          d{float(i), float(j + 1), 0};
      grid.push_back(tri(a, b, c));
      grid.push_back(tri(a, c, d));
    }
  }
  const double grid_ratio = count_ratio(grid, 0.05), box_ratio = count_ratio(demo_part(DemoShape::Box, 5.0), 0.5);
  std::printf("count ratio, unit-square grid at 0.05: %.3f, demo box 5 -> 0.5 mm: %.3f\n", grid_ratio, box_ratio);
  EXPECT_LT(grid_ratio, 1.25);
  EXPECT_LT(box_ratio, 1.4);
}

TEST(TriangleRefiner, IsDeterministicAndIndependentOfTheOrder) {
  const std::vector<Triangle> soup = demo_part(DemoShape::Octant, 5.0);
  TriangleRefiner one = make_refiner(0.7), two = make_refiner(0.7);
  const std::vector<Triangle> first = refine_all(one, soup), second = refine_all(two, soup);
  ASSERT_EQ(first.size(), second.size());
  EXPECT_EQ(std::memcmp(first.data(), second.data(), first.size() * sizeof(Triangle)), 0);
  std::vector<Triangle> reversed_soup(soup.rbegin(), soup.rend());
  std::vector<Triangle> reversed = refine_all(one, reversed_soup);
  auto bytes = [](const std::vector<Triangle>& v) {
    std::vector<std::array<unsigned char, sizeof(Triangle)>> b(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) std::memcpy(b[i].data(), &v[i], sizeof(Triangle));
    std::sort(b.begin(), b.end());
    return b;
  };
  EXPECT_EQ(bytes(first), bytes(reversed));
}

}  // namespace
}  // namespace grain
