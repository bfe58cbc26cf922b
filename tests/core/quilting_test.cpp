// The shared quilting core: seeded choice within tolerance, the grid DP cut, the graph cut and path, blend weights.
#include "grain/core/quilting.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <set>

namespace grain::quilting {
namespace {

std::vector<double> random_errors(std::size_t n, std::uint64_t seed) {
  QuiltRng rng(seed);
  std::vector<double> e(n);
  for (double& v : e) v = static_cast<double>(rng.uniform_below(1000)) / 100.0;
  return e;
}

TEST(QuiltRng, SameSeedSameNumbersAndStreamsDiffer) {
  QuiltRng a(42);
  QuiltRng b(42);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.next(), b.next());
  QuiltRng s0 = QuiltRng::for_stream(42, 0);
  QuiltRng s1 = QuiltRng::for_stream(42, 1);
  EXPECT_NE(s0.next(), s1.next());
  QuiltRng again = QuiltRng::for_stream(42, 1);
  QuiltRng s1b = QuiltRng::for_stream(42, 1);
  EXPECT_EQ(again.next(), s1b.next());
}

TEST(QuiltRng, UniformBelowStaysInRangeAndReachesEveryValue) {
  QuiltRng rng(7);
  std::vector<int> seen(7, 0);
  for (int i = 0; i < 700; ++i) {
    const std::uint64_t v = rng.uniform_below(7);
    ASSERT_LT(v, 7u);
    ++seen[v];
  }
  for (const int count : seen) EXPECT_GT(count, 50);
  EXPECT_EQ(rng.uniform_below(1), 0u);
}

TEST(SelectWithinTolerance, ChoosesOnlyCandidatesWithinTheThresholdAndAllOfThem) {
  const std::vector<double> errors{5.0, 1.05, 1.2, 1.0, 1.1, 9.0};
  std::set<std::size_t> chosen;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    QuiltRng rng(seed);
    const auto c = select_within_tolerance(errors, 0.1, rng);
    ASSERT_TRUE(c.has_value());
    EXPECT_EQ(c->candidate_count, 3u);  // 1.0, 1.05, 1.1 (1.1 <= 1.1 * 1.0)
    EXPECT_DOUBLE_EQ(c->best_error, 1.0);
    EXPECT_LE(errors[c->index], c->threshold);
    chosen.insert(c->index);
  }
  EXPECT_EQ(chosen, (std::set<std::size_t>{1, 3, 4}));
}

TEST(SelectWithinTolerance, ZeroToleranceTakesTheBestAndSkipsNonFinite) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<double> errors{inf, 3.0, 2.0, std::nan(""), 4.0};
  QuiltRng rng(1);
  const auto c = select_within_tolerance(errors, 0.0, rng);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->index, 2u);
  EXPECT_EQ(c->candidate_count, 1u);
  const std::vector<double> none{inf, std::nan("")};
  EXPECT_FALSE(select_within_tolerance(none, 0.1, rng).has_value());
  EXPECT_FALSE(select_within_tolerance({}, 0.1, rng).has_value());
}

TEST(SelectWithinTolerance, SameSeedSameChoice) {
  const std::vector<double> errors = random_errors(1000, 3);
  QuiltRng a(99);
  QuiltRng b(99);
  EXPECT_EQ(select_within_tolerance(errors, 2.0, a)->index, select_within_tolerance(errors, 2.0, b)->index);
}

// Every 8-connected top-to-bottom path through the band, by enumeration.
double brute_force_vertical(const ErrorGrid& g, std::int32_t band) {
  std::function<double(std::int32_t, std::int32_t)> best_from = [&](std::int32_t x, std::int32_t y) {
    if (y == g.height - 1) return g.at(x, y);
    double b = std::numeric_limits<double>::infinity();
    for (std::int32_t dx = -1; dx <= 1; ++dx) {
      if (x + dx >= 0 && x + dx < band) b = std::min(b, best_from(x + dx, y + 1));
    }
    return g.at(x, y) + b;
  };
  double best = std::numeric_limits<double>::infinity();
  for (std::int32_t x = 0; x < band; ++x) best = std::min(best, best_from(x, 0));
  return best;
}

TEST(VerticalMinErrorPath, IsConnectedAndAsCheapAsEveryOtherPath) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const std::vector<double> e = random_errors(6 * 7, seed);
    const ErrorGrid grid{e, 6, 7};
    const std::vector<std::int32_t> path = vertical_min_error_path(grid, 4);
    ASSERT_EQ(path.size(), 7u);
    double cost = 0.0;
    for (std::int32_t y = 0; y < 7; ++y) {
      ASSERT_GE(path[y], 0);
      ASSERT_LT(path[y], 4);
      if (y > 0) {
        EXPECT_LE(std::abs(path[y] - path[y - 1]), 1);
      }
      cost += grid.at(path[y], y);
    }
    EXPECT_DOUBLE_EQ(cost, brute_force_vertical(grid, 4)) << "seed " << seed;
  }
}

TEST(VerticalMinErrorPath, FollowsAZeroErrorValley) {
  // Ones everywhere except a staircase of zeros: the path must take it.
  const std::vector<std::int32_t> valley{0, 1, 2, 2, 3, 2, 1};
  std::vector<double> e(5 * 7, 1.0);
  for (std::int32_t y = 0; y < 7; ++y) e[static_cast<std::size_t>(y * 5 + valley[static_cast<std::size_t>(y)])] = 0.0;
  EXPECT_EQ(vertical_min_error_path({e, 5, 7}, 5), valley);
}

TEST(MinErrorBoundaryCut, LeftOverlapKeepsOldLeftOfThePath) {
  const std::vector<double> e = random_errors(8 * 8, 11);
  const ErrorGrid grid{e, 8, 8};
  const BlockCut cut = min_error_boundary_cut(grid, 3, 0);
  const std::vector<std::int32_t> path = vertical_min_error_path(grid, 3);
  for (std::int32_t y = 0; y < 8; ++y) {
    for (std::int32_t x = 0; x < 8; ++x) EXPECT_EQ(cut.is_new[y * 8 + x], x >= path[y] ? 1 : 0);
  }
}

TEST(MinErrorBoundaryCut, TopOverlapIsTheTransposedCase) {
  const std::vector<double> e = random_errors(7 * 5, 12);
  std::vector<double> t(e.size());
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 7; ++x) t[x * 5 + y] = e[y * 7 + x];
  }
  const BlockCut top = min_error_boundary_cut({e, 7, 5}, 0, 2);
  const BlockCut left = min_error_boundary_cut({t, 5, 7}, 2, 0);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 7; ++x) EXPECT_EQ(top.is_new[y * 7 + x], left.is_new[x * 5 + y]);
  }
  EXPECT_DOUBLE_EQ(top.seam_error, left.seam_error);
}

TEST(MinErrorBoundaryCut, LShapeJoinsAtTheCheapestCornerPixel) {
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const int n = 7;
    const int o = 3;
    const std::vector<double> e = random_errors(n * n, 100 + seed);
    const ErrorGrid grid{e, n, n};
    const BlockCut cut = min_error_boundary_cut(grid, o, o);
    // Outside the overlap everything is new; the far corner pixel is old.
    for (int y = o; y < n; ++y) {
      for (int x = o; x < n; ++x) EXPECT_EQ(cut.is_new[y * n + x], 1);
    }
    EXPECT_EQ(cut.is_new[0], 0);
    // Brute force: every junction, the best monotone path down from it and right from it.
    std::vector<double> t(e.size());
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) t[x * n + y] = e[y * n + x];
    }
    double best = std::numeric_limits<double>::infinity();
    for (int jy = 0; jy < o; ++jy) {
      for (int jx = 0; jx < o; ++jx) {
        const ErrorGrid down{std::span(e).subspan(jy * n), n, n - jy};
        const ErrorGrid right{std::span(t).subspan(jx * n), n, n - jx};
        // Paths forced to start at the junction: make every other start pixel prohibitively costly.
        std::vector<double> d(down.errors.begin(), down.errors.end());
        std::vector<double> r(right.errors.begin(), right.errors.end());
        for (int x = 0; x < n; ++x) {
          if (x != jx) d[x] = 1e9;
          if (x != jy) r[x] = 1e9;
        }
        const double cost = brute_force_vertical({d, n, n - jy}, o) + brute_force_vertical({r, n, n - jx}, o) -
                            grid.at(jx, jy);
        best = std::min(best, cost);
      }
    }
    EXPECT_NEAR(cut.seam_error, best, 1e-9) << "seed " << seed;
  }
}

TEST(MinErrorBoundaryCut, NoOverlapMeansAllNew) {
  const std::vector<double> e(16, 1.0);
  const BlockCut cut = min_error_boundary_cut({e, 4, 4}, 0, 0);
  EXPECT_EQ(std::count(cut.is_new.begin(), cut.is_new.end(), 1), 16);
}

// --- graph forms ---------------------------------------------------------------------------------------------------

struct TestGraph {
  std::vector<double> errors;
  SeamAdjacency adjacency;
  SeamGraph view() const { return {errors, adjacency.offsets, adjacency.neighbours}; }
};

TestGraph random_graph(std::size_t n, std::uint64_t seed) {
  QuiltRng rng(seed);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::uint32_t v = 1; v < n; ++v) edges.emplace_back(static_cast<std::uint32_t>(rng.uniform_below(v)), v);
  for (std::size_t k = 0; k < n; ++k) {
    edges.emplace_back(static_cast<std::uint32_t>(rng.uniform_below(n)), static_cast<std::uint32_t>(rng.uniform_below(n)));
  }
  return {random_errors(n, seed + 1000), make_seam_adjacency(n, edges)};
}

double cut_cost(const TestGraph& g, std::uint32_t mask) {
  double cost = 0.0;
  for (std::uint32_t v = 0; v < g.errors.size(); ++v) {
    for (std::uint64_t k = g.adjacency.offsets[v]; k < g.adjacency.offsets[v + 1]; ++k) {
      const std::uint32_t w = g.adjacency.neighbours[k];
      if (v < w && ((mask >> v) & 1u) != ((mask >> w) & 1u)) cost += g.errors[v] + g.errors[w];
    }
  }
  return cost;
}

TEST(MakeSeamAdjacency, SymmetricSortedWithoutLoopsOrDuplicates) {
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> edges{{0, 1}, {1, 0}, {2, 2}, {2, 0}, {1, 2}};
  const SeamAdjacency a = make_seam_adjacency(4, edges);
  EXPECT_EQ(a.offsets, (std::vector<std::uint64_t>{0, 2, 4, 6, 6}));
  EXPECT_EQ(a.neighbours, (std::vector<std::uint32_t>{1, 2, 0, 2, 0, 1}));
}

TEST(MinimumErrorCut, MatchesExhaustiveSearchOnSmallGraphs) {
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    const std::size_t n = 11;
    const TestGraph g = random_graph(n, seed);
    const std::vector<std::uint32_t> old_nodes{0, 1};
    const std::vector<std::uint32_t> new_nodes{9, 10};
    const auto cut = minimum_error_cut(g.view(), old_nodes, new_nodes);
    ASSERT_TRUE(cut.ok()) << cut.error().message;
    std::uint32_t found = 0;
    for (std::uint32_t v = 0; v < n; ++v) found |= static_cast<std::uint32_t>(cut.value().is_new[v]) << v;
    EXPECT_EQ(found & 3u, 0u);
    EXPECT_EQ(found >> 9, 3u);
    double best = std::numeric_limits<double>::infinity();
    for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
      if ((mask & 3u) == 0 && (mask >> 9) == 3u) best = std::min(best, cut_cost(g, mask));
    }
    EXPECT_NEAR(cut.value().cut_error, best, 1e-9 * (1.0 + best)) << "seed " << seed;
    EXPECT_DOUBLE_EQ(cut.value().cut_error, cut_cost(g, found));
  }
}

TEST(MinimumErrorCut, CutsABandAlongItsCheapestRing) {
  // A band of 4 rings of 8 nodes (node r * 8 + k): ring 0 forced old, ring 3 forced new, ring 2 matches (error 0).
  // Radial edges next to ring 2 cost 1 + 0, every other edge 2: the cut crosses the 8 radial edges at ring 2.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::uint32_t r = 0; r < 4; ++r) {
    for (std::uint32_t k = 0; k < 8; ++k) {
      edges.emplace_back(r * 8 + k, r * 8 + (k + 1) % 8);
      if (r + 1 < 4) edges.emplace_back(r * 8 + k, (r + 1) * 8 + k);
    }
  }
  TestGraph g{std::vector<double>(32, 1.0), make_seam_adjacency(32, edges)};
  for (std::uint32_t k = 0; k < 8; ++k) g.errors[16 + k] = 0.0;  // ring 2 matches
  std::vector<std::uint32_t> outer;
  std::vector<std::uint32_t> inner;
  for (std::uint32_t k = 0; k < 8; ++k) {
    outer.push_back(k);
    inner.push_back(24 + k);
  }
  const auto cut = minimum_error_cut(g.view(), outer, inner);
  ASSERT_TRUE(cut.ok());
  EXPECT_EQ(cut.value().cut_edge_count, 8u);
  EXPECT_DOUBLE_EQ(cut.value().cut_error, 8.0);
}

TEST(MinimumErrorCut, RejectsBadInput) {
  const TestGraph g = random_graph(6, 5);
  const std::vector<std::uint32_t> both{2};
  EXPECT_FALSE(minimum_error_cut(g.view(), both, both).ok());
  const std::vector<std::uint32_t> out_of_range{6};
  EXPECT_FALSE(minimum_error_cut(g.view(), out_of_range, {}).ok());
  // One-sided edge 0 -> 1.
  const std::vector<double> errors{1.0, 1.0};
  const std::vector<std::uint64_t> offsets{0, 1, 1};
  const std::vector<std::uint32_t> neighbours{1};
  const auto lopsided = minimum_error_cut({errors, offsets, neighbours}, {}, {});
  ASSERT_FALSE(lopsided.ok());
  EXPECT_EQ(lopsided.error().code, ErrorCode::InvalidArgument);
  const std::vector<double> negative{-1.0, 1.0};
  const std::vector<std::uint64_t> no_edges{0, 0, 0};
  EXPECT_FALSE(minimum_error_cut({negative, no_edges, {}}, {}, {}).ok());
  // An edge listed twice from one end and once from the other, with ascending lists and without.
  const std::vector<double> three{1.0, 1.0, 1.0};
  const std::vector<std::uint64_t> uneven_offsets{0, 3, 4, 5};
  const std::vector<std::uint32_t> ascending{1, 1, 2, 0, 0};
  EXPECT_FALSE(minimum_error_cut({three, uneven_offsets, ascending}, {}, {}).ok());
  const std::vector<std::uint32_t> unordered{2, 1, 1, 0, 0};
  EXPECT_FALSE(minimum_error_cut({three, uneven_offsets, unordered}, {}, {}).ok());
  // The same edges listed evenly are a graph either way, and cut alike.
  const std::vector<std::uint64_t> even_offsets{0, 2, 3, 4};
  const std::vector<std::uint32_t> even_ascending{1, 2, 0, 0}, even_unordered{2, 1, 0, 0};
  const std::vector<std::uint32_t> old_node{1}, new_node{2};
  const auto a = minimum_error_cut({three, even_offsets, even_ascending}, old_node, new_node);
  const auto b = minimum_error_cut({three, even_offsets, even_unordered}, old_node, new_node);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.value().is_new, b.value().is_new);
  EXPECT_EQ(a.value().cut_edge_count, b.value().cut_edge_count);
}

TEST(MinimumErrorPath, FindsTheCheapestRouteBetweenSets) {
  // 0 - 1 - 2 - 5 and 0 - 3 - 4 - 5; the lower route is cheaper.
  const std::vector<std::pair<std::uint32_t, std::uint32_t>> edges{{0, 1}, {1, 2}, {2, 5}, {0, 3}, {3, 4}, {4, 5}, {6, 7}};
  TestGraph g{{1.0, 5.0, 5.0, 1.0, 2.0, 1.0, 0.0, 0.0}, make_seam_adjacency(8, edges)};
  const std::vector<std::uint32_t> start{0};
  const std::vector<std::uint32_t> end{5};
  const auto path = minimum_error_path(g.view(), start, end);
  ASSERT_TRUE(path.ok());
  EXPECT_EQ(path.value().nodes, (std::vector<std::uint32_t>{0, 3, 4, 5}));
  EXPECT_DOUBLE_EQ(path.value().error, 5.0);
  const std::vector<std::uint32_t> island{6};
  EXPECT_FALSE(minimum_error_path(g.view(), island, end).ok());
}

TEST(MinimumErrorPath, MatchesBellmanFordOnRandomGraphs) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const std::size_t n = 40;
    const TestGraph g = random_graph(n, 500 + seed);
    const std::vector<std::uint32_t> start{0, 1, 2};
    const std::vector<std::uint32_t> end{37, 38, 39};
    // Node-weighted distances by repeated relaxation.
    std::vector<double> dist(n, std::numeric_limits<double>::infinity());
    for (const std::uint32_t s : start) dist[s] = g.errors[s];
    for (std::size_t round = 0; round < n; ++round) {
      for (std::uint32_t v = 0; v < n; ++v) {
        for (std::uint64_t k = g.adjacency.offsets[v]; k < g.adjacency.offsets[v + 1]; ++k) {
          const std::uint32_t w = g.adjacency.neighbours[k];
          dist[w] = std::min(dist[w], dist[v] + g.errors[w]);
        }
      }
    }
    const double expected = std::min({dist[37], dist[38], dist[39]});
    const auto path = minimum_error_path(g.view(), start, end);
    ASSERT_TRUE(path.ok());
    EXPECT_NEAR(path.value().error, expected, 1e-12) << "seed " << seed;
    double sum = 0.0;
    for (std::size_t i = 0; i < path.value().nodes.size(); ++i) {
      const std::uint32_t v = path.value().nodes[i];
      sum += g.errors[v];
      if (i > 0) {
        const std::uint32_t u = path.value().nodes[i - 1];
        const auto first = g.adjacency.neighbours.begin() + static_cast<std::ptrdiff_t>(g.adjacency.offsets[u]);
        const auto last = g.adjacency.neighbours.begin() + static_cast<std::ptrdiff_t>(g.adjacency.offsets[u + 1]);
        EXPECT_NE(std::find(first, last, v), last) << "path steps along an edge";
      }
    }
    EXPECT_NEAR(sum, path.value().error, 1e-12);
  }
}

TEST(SeamDistances, CountHalfEdgesFromTheSeamWithSign) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}};
  TestGraph g{std::vector<double>(7, 0.0), make_seam_adjacency(7, edges)};
  const std::vector<std::uint8_t> is_new{0, 0, 0, 1, 1, 1, 1};
  const std::vector<double> d = seam_distances(g.view(), is_new);
  EXPECT_EQ(d[0], -2.5);
  EXPECT_EQ(d[2], -0.5);
  EXPECT_EQ(d[3], 0.5);
  EXPECT_EQ(d[5], 2.5);
  EXPECT_EQ(d[6], std::numeric_limits<double>::infinity());  // isolated, new
}

TEST(BlendWeight, RampsFromOldToNewAcrossTheBlendWidth) {
  EXPECT_EQ(blend_weight(-3.0, 3.0), 0.0);
  EXPECT_EQ(blend_weight(-10.0, 3.0), 0.0);
  EXPECT_EQ(blend_weight(0.0, 3.0), 0.5);
  EXPECT_EQ(blend_weight(3.0, 3.0), 1.0);
  double previous = 0.0;
  for (double d = -3.0; d <= 3.0; d += 0.25) {
    const double w = blend_weight(d, 3.0);
    EXPECT_GE(w, previous);
    previous = w;
  }
  EXPECT_NEAR(blend_weight(1.0, 3.0) + blend_weight(-1.0, 3.0), 1.0, 1e-15);
  EXPECT_EQ(blend_weight(0.5, 0.0), 1.0);
  EXPECT_EQ(blend_weight(-0.5, 0.0), 0.0);
}

}  // namespace
}  // namespace grain::quilting
