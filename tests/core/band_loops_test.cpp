// paper_band_loops and trace_paper_seam on generated grids: closed loops around a disc at graph distance k, open
// loops at the border, vanishing loops in a narrow band, R around T, an L-shaped R, Other islands, random diagonals,
// order independence, clean errors; the traced seam follows a cheap loop, splits the band consistently and never
// beats the minimum cut.
#include "grain/core/band_loops.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <utility>

namespace grain {
namespace {

using SideOf = std::function<PatchSide(double x, double y)>;

/// A (w x h)-cell grid of unit squares, each split by a diagonal (a-c, or b-d where a seeded coin says so),
/// counter-clockwise; each triangle's side by its centroid.
BandPatch make_grid(int w, int h, const SideOf& side_of, std::uint64_t flip_seed = 0) {
  BandPatch patch;
  patch.vertex_count = static_cast<std::uint32_t>((w + 1) * (h + 1));
  std::uint64_t state = flip_seed;
  auto id = [w](int i, int j) { return static_cast<std::uint32_t>(j * (w + 1) + i); };
  auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, double cx, double cy) {
    patch.triangles.push_back({a, b, c});
    patch.side.push_back(side_of(cx, cy));
  };
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const bool flip = flip_seed != 0 && (state >> 62) % 2 == 1;
      if (!flip) {
        add(a, b, c, i + 2.0 / 3, j + 1.0 / 3);
        add(a, c, d, i + 1.0 / 3, j + 2.0 / 3);
      } else {
        add(a, b, d, i + 1.0 / 3, j + 1.0 / 3);
        add(b, c, d, i + 2.0 / 3, j + 2.0 / 3);
      }
    }
  }
  return patch;
}

SideOf disc_region(double cx, double cy, double r) {
  return [=](double x, double y) {
    return std::hypot(x - cx, y - cy) < r ? PatchSide::Region : PatchSide::Textured;
  };
}

std::set<std::uint32_t> loop_vertices(const BandLoops& loops, std::size_t k) {
  std::set<std::uint32_t> out;
  for (const BandLine& line : loops.loops[k]) out.insert(line.vertices.begin(), line.vertices.end());
  return out;
}

std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> half_edges(const BandPatch& patch) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> out;
  for (std::size_t t = 0; t < patch.triangles.size(); ++t) {
    const auto& tri = patch.triangles[t];
    for (int c = 0; c < 3; ++c) out[{tri[static_cast<std::size_t>(c)], tri[static_cast<std::size_t>((c + 1) % 3)]}] = t;
  }
  return out;
}

/// The contract's invariants: rings by side, every line edge with the swept side (ring <= k) on its left and the
/// next ring (or, after the last loop, unswept T) on its right, the lines covering that front exactly once, closed
/// lines starting at their smallest vertex, loop 0's vertices at 0 and loop k's at most k.
void expect_loop_invariants(const BandPatch& patch, const BandLoops& loops, std::int32_t n) {
  ASSERT_EQ(loops.loops.size(), static_cast<std::size_t>(n) + 1);
  ASSERT_EQ(loops.loop_of_vertex.size(), patch.vertex_count);
  ASSERT_EQ(loops.ring_of_triangle.size(), patch.triangles.size());
  for (std::size_t t = 0; t < patch.triangles.size(); ++t) {
    const std::int32_t r = loops.ring_of_triangle[t];
    if (patch.side[t] == PatchSide::Region) {
      EXPECT_EQ(r, 0) << "triangle " << t;
    }
    if (patch.side[t] == PatchSide::Other) {
      EXPECT_EQ(r, -1) << "triangle " << t;
    }
    if (patch.side[t] == PatchSide::Textured) {
      EXPECT_TRUE(r == -1 || (r >= 1 && r <= n)) << "triangle " << t;
    }
  }
  const auto he = half_edges(patch);
  auto ring = [&](std::size_t t) { return loops.ring_of_triangle[t]; };
  for (std::int32_t k = 0; k <= n; ++k) {
    std::size_t line_edges = 0;
    for (const BandLine& line : loops.loops[static_cast<std::size_t>(k)]) {
      const auto& vs = line.vertices;
      ASSERT_GE(vs.size(), 2u);
      if (line.is_closed) {
        EXPECT_EQ(vs.front(), *std::min_element(vs.begin(), vs.end())) << "loop " << k;
      }
      const std::size_t edges = line.is_closed ? vs.size() : vs.size() - 1;
      line_edges += edges;
      for (std::size_t i = 0; i < edges; ++i) {
        const std::uint32_t a = vs[i], b = vs[(i + 1) % vs.size()];
        const auto left = he.find({a, b});
        const auto right = he.find({b, a});
        ASSERT_TRUE(left != he.end() && right != he.end()) << "loop " << k << " edge " << a << "-" << b;
        EXPECT_TRUE(ring(left->second) >= 0 && ring(left->second) <= k) << "loop " << k << " edge " << a << "-" << b;
        EXPECT_EQ(patch.side[right->second], PatchSide::Textured);
        EXPECT_EQ(ring(right->second), k < n ? k + 1 : -1) << "loop " << k << " edge " << a << "-" << b;
      }
      for (const std::uint32_t v : vs) {
        if (k == 0) {
          EXPECT_EQ(loops.loop_of_vertex[v], 0);
        }
        EXPECT_TRUE(loops.loop_of_vertex[v] >= 0 && loops.loop_of_vertex[v] <= k) << "vertex " << v;
      }
    }
    // The front after loop k: swept (ring <= k) on the left, unswept T on the right.
    std::size_t front_edges = 0;
    for (const auto& [edge, t] : he) {
      const auto right = he.find({edge.second, edge.first});
      if (right == he.end()) continue;
      const std::size_t s = right->second;
      const bool swept = ring(t) >= 0 && ring(t) <= k;
      const bool open = patch.side[s] == PatchSide::Textured && (ring(s) < 0 || ring(s) > k);
      if (swept && open) ++front_edges;
    }
    EXPECT_EQ(line_edges, front_edges) << "loop " << k;
  }
}

/// Hop distance from loop 0 over edges of T triangles.
std::vector<int> distance_from_loop0(const BandPatch& patch, const BandLoops& loops) {
  std::vector<std::vector<std::uint32_t>> adj(patch.vertex_count);
  for (std::size_t t = 0; t < patch.triangles.size(); ++t) {
    if (patch.side[t] != PatchSide::Textured) continue;
    const auto& tri = patch.triangles[t];
    for (int c = 0; c < 3; ++c) {
      adj[tri[static_cast<std::size_t>(c)]].push_back(tri[static_cast<std::size_t>((c + 1) % 3)]);
      adj[tri[static_cast<std::size_t>((c + 1) % 3)]].push_back(tri[static_cast<std::size_t>(c)]);
    }
  }
  std::vector<int> dist(patch.vertex_count, -1);
  std::vector<std::uint32_t> queue;
  for (const std::uint32_t v : loop_vertices(loops, 0)) {
    dist[v] = 0;
    queue.push_back(v);
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    for (const std::uint32_t u : adj[queue[head]]) {
      if (dist[u] < 0) {
        dist[u] = dist[queue[head]] + 1;
        queue.push_back(u);
      }
    }
  }
  return dist;
}

/// Loop k against the hop distance d from loop 0 over T's edges: each loop's vertices are next to the previous
/// loop's, so d <= k; a line advances a full edge per loop where it runs along the mesh's edges and half an edge
/// where it zigzags across them (of a zigzag only the outer teeth move: the inner ones keep a two-triangle notch that
/// smoothing leaves), so k <= 2 d + slack.
void expect_loops_track_distance(const BandPatch& patch, const BandLoops& loops, int slack) {
  const std::vector<int> dist = distance_from_loop0(patch, loops);
  for (std::uint32_t v = 0; v < patch.vertex_count; ++v) {
    const int k = loops.loop_of_vertex[v];
    if (k < 0) continue;
    EXPECT_LE(dist[v], k) << "vertex " << v;
    EXPECT_LE(k, 2 * dist[v] + slack) << "vertex " << v << " at distance " << dist[v];
  }
}

BandLoops loops_or_die(const BandPatch& patch, std::int32_t n) {
  Result<BandLoops> loops = paper_band_loops(patch, n);
  EXPECT_TRUE(loops.ok()) << (loops.ok() ? "" : loops.error().message);
  return loops.ok() ? std::move(loops).value() : BandLoops{};
}

std::vector<double> random_errors(std::size_t count, std::uint64_t seed) {
  std::vector<double> out(count);
  std::uint64_t state = seed * 0x9e3779b97f4a7c15ull + 1;
  for (double& e : out) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    e = static_cast<double>(state >> 11) / 9007199254740992.0;
  }
  return out;
}

/// The cut's sides agree with the circuit (traced with m): R and loop 0 new, the last loop old, and every band edge
/// from new to old leaves from a circuit vertex.
void expect_consistent_sides(const BandPatch& patch, const BandLoops& loops, const PaperSeam& seam, int m = 3) {
  const auto& is_new = seam.cut.is_new;
  ASSERT_EQ(is_new.size(), patch.vertex_count);
  std::set<std::uint32_t> circuit;
  for (const BandLine& path : seam.circuit) circuit.insert(path.vertices.begin(), path.vertices.end());
  for (const std::uint32_t v : circuit) EXPECT_EQ(is_new[v], 1);
  for (const std::uint32_t v : loop_vertices(loops, 0)) EXPECT_EQ(is_new[v], 1) << "loop-0 vertex " << v;
  for (const std::uint32_t v : loop_vertices(loops, static_cast<std::size_t>(loops.last_loop()))) {
    EXPECT_EQ(is_new[v], 0) << "last-loop vertex " << v;
  }
  for (std::size_t t = 0; t < patch.triangles.size(); ++t) {
    if (patch.side[t] == PatchSide::Region) {
      for (const std::uint32_t v : patch.triangles[t]) EXPECT_EQ(is_new[v], 1);
    }
  }
  const quilting::SeamAdjacency band = band_seam_adjacency(patch, loops);
  for (std::uint32_t v = 0; v < patch.vertex_count; ++v) {
    for (std::uint64_t a = band.offsets[v]; a < band.offsets[v + 1]; ++a) {
      const std::uint32_t u = band.neighbours[a];
      if (is_new[v] && !is_new[u]) {
        EXPECT_TRUE(circuit.count(v)) << "edge " << v << "-" << u << " leaks";
      }
    }
  }
  EXPECT_GE(seam.start_loop, m + 1);
  EXPECT_LE(seam.start_loop, loops.last_loop() - m);
}

// --- loops -----------------------------------------------------------------------------------------------------------

TEST(PaperBandLoops, DiscInAGridGivesOneClosedLoopPerRingAtGraphDistance) {
  const BandPatch patch = make_grid(40, 40, disc_region(20, 20, 6));
  const std::int32_t n = 10;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    EXPECT_TRUE(loops.loops[k][0].is_closed) << "loop " << k;
  }
  EXPECT_EQ(loops.last_loop(), n);
  expect_loops_track_distance(patch, loops, 1);
  // The loops grow: none is shorter than the one inside it, and the last is longer than R's boundary.
  for (std::size_t k = 1; k <= static_cast<std::size_t>(n); ++k) {
    EXPECT_GE(loops.loops[k][0].vertices.size(), loops.loops[k - 1][0].vertices.size()) << "loop " << k;
  }
  EXPECT_GT(loops.loops[static_cast<std::size_t>(n)][0].vertices.size(), loops.loops[0][0].vertices.size() + 20);
}

TEST(PaperBandLoops, RegionAtTheBorderGivesOpenLoopsEndingOnTheBorder) {
  constexpr int w = 30;
  const BandPatch patch = make_grid(w, w, disc_region(0, 15, 5));
  const std::int32_t n = 8;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  auto on_border = [](std::uint32_t v) {
    const int i = static_cast<int>(v) % (w + 1), j = static_cast<int>(v) / (w + 1);
    return i == 0 || j == 0 || i == w || j == w;
  };
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    const BandLine& line = loops.loops[k][0];
    EXPECT_FALSE(line.is_closed);
    EXPECT_TRUE(on_border(line.vertices.front()) && on_border(line.vertices.back())) << "loop " << k;
  }
  expect_loops_track_distance(patch, loops, 1);
}

TEST(PaperBandLoops, LoopsVanishWhenTheTexturedSetIsNarrowerThanN) {
  // R a disc of radius 5, T an annulus out to radius 9, Other beyond.
  const BandPatch patch = make_grid(30, 30, [](double x, double y) {
    const double r = std::hypot(x - 15, y - 15);
    return r < 5 ? PatchSide::Region : r < 9 ? PatchSide::Textured : PatchSide::Other;
  });
  const std::int32_t n = 21;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  const std::int32_t last = loops.last_loop();
  EXPECT_GE(last, 4);   // 4 edges wide where the lines run along edges
  EXPECT_LE(last, 10);  // twice that where they zigzag
  for (std::size_t k = static_cast<std::size_t>(last) + 1; k <= static_cast<std::size_t>(n); ++k) {
    EXPECT_TRUE(loops.loops[k].empty()) << "loop " << k;
  }
  // Every T triangle was swept, and no Other-only vertex is in the band.
  for (std::size_t t = 0; t < patch.triangles.size(); ++t) {
    if (patch.side[t] == PatchSide::Textured) {
      EXPECT_GE(loops.ring_of_triangle[t], 1);
    }
  }
  EXPECT_EQ(loops.loop_of_vertex[0], -1);
}

TEST(PaperBandLoops, RegionSurroundingTheTexturedSetShrinksItsLoopsToNothing) {
  const BandPatch patch = make_grid(30, 30, [](double x, double y) {
    return std::hypot(x - 15, y - 15) < 8 ? PatchSide::Textured : PatchSide::Region;
  });
  const std::int32_t n = 21;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  const std::int32_t last = loops.last_loop();
  EXPECT_GE(last, 5);
  EXPECT_LE(last, 17);
  for (std::size_t k = 0; k + 1 < static_cast<std::size_t>(last); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    EXPECT_TRUE(loops.loops[k][0].is_closed);
    if (k > 0) {
      EXPECT_LT(loops.loops[k][0].vertices.size(), loops.loops[k - 1][0].vertices.size()) << "loop " << k;
    }
  }
  expect_loops_track_distance(patch, loops, 1);
}

TEST(PaperBandLoops, LShapedRegionGivesClosedLoopsRoundTheConcaveCorner) {
  const BandPatch patch = make_grid(40, 40, [](double x, double y) {
    const bool in_l = (x > 12 && x < 28 && y > 12 && y < 18) || (x > 12 && x < 18 && y > 12 && y < 28);
    return in_l ? PatchSide::Region : PatchSide::Textured;
  });
  const std::int32_t n = 8;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    EXPECT_TRUE(loops.loops[k][0].is_closed);
  }
  expect_loops_track_distance(patch, loops, 1);
}

TEST(PaperBandLoops, LineThroughAPinchVertexVisitsItTwiceAndSmoothingClosesThePinch) {
  // Two R squares touching at the corner (15, 15): loop 0 passes that vertex twice; the two single T triangles at
  // the pinch have two R sides each, so ring 1 fills them and loop 1 no longer touches itself.
  const BandPatch patch = make_grid(30, 30, [](double x, double y) {
    const bool a = x > 10 && x < 15 && y > 10 && y < 15;
    const bool b = x > 15 && x < 20 && y > 15 && y < 20;
    return a || b ? PatchSide::Region : PatchSide::Textured;
  });
  const std::int32_t n = 6;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  const std::uint32_t pinch = 15 * 31 + 15;
  ASSERT_EQ(loops.loops[0].size(), 1u);
  const auto& line0 = loops.loops[0][0].vertices;
  EXPECT_EQ(std::count(line0.begin(), line0.end(), pinch), 2);
  for (std::size_t k = 1; k <= static_cast<std::size_t>(n); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    const auto& vs = loops.loops[k][0].vertices;
    EXPECT_EQ(std::set<std::uint32_t>(vs.begin(), vs.end()).size(), vs.size()) << "loop " << k;
  }
}

TEST(PaperBandLoops, LinesOfTwoRegionPartsMergeIntoOne) {
  // Two R discs 16 apart: each has its own closed lines until they meet half way, then one line goes round both.
  const BandPatch patch = make_grid(48, 40, [](double x, double y) {
    const bool a = std::hypot(x - 16, y - 20) < 4;
    const bool b = std::hypot(x - 32, y - 20) < 4;
    return a || b ? PatchSide::Region : PatchSide::Textured;
  });
  const std::int32_t n = 14;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  std::size_t merged = 0;
  while (merged < loops.loops.size() && loops.loops[merged].size() == 2) ++merged;
  EXPECT_GE(merged, 4u);
  EXPECT_LE(merged, 12u);
  for (std::size_t k = merged; k <= static_cast<std::size_t>(n); ++k) {
    ASSERT_EQ(loops.loops[k].size(), 1u) << "loop " << k;
    EXPECT_TRUE(loops.loops[k][0].is_closed);
  }
  expect_loops_track_distance(patch, loops, 1);

  // The seam through merged loops still separates both parts of R from the far side.
  const Result<PaperSeam> seam = trace_paper_seam(patch, loops, random_errors(patch.vertex_count, 4), 3);
  ASSERT_TRUE(seam.ok()) << seam.error().message;
  expect_consistent_sides(patch, loops, seam.value());
}

TEST(PaperBandLoops, OtherIslandSplitsTheLoopsThatReachIt) {
  // A block of Other triangles in T to the right of R: the loops that reach it end on it and go on beyond it.
  const BandPatch patch = make_grid(40, 40, [](double x, double y) {
    if (x > 30 && x < 34 && y > 16 && y < 24) return PatchSide::Other;
    return std::hypot(x - 20, y - 20) < 5 ? PatchSide::Region : PatchSide::Textured;
  });
  const std::int32_t n = 10;
  const BandLoops loops = loops_or_die(patch, n);
  expect_loop_invariants(patch, loops, n);
  bool saw_open = false;
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n); ++k) {
    for (const BandLine& line : loops.loops[k]) saw_open = saw_open || !line.is_closed;
  }
  EXPECT_TRUE(saw_open);
  EXPECT_EQ(loops.loops[2].size(), 1u);
  EXPECT_TRUE(loops.loops[2][0].is_closed);

  // With 14 loops the seam may run from the island round R back to the island: an open seam ending at Other.
  const BandLoops deep = loops_or_die(patch, 14);
  expect_loop_invariants(patch, deep, 14);
  const Result<PaperSeam> seam = trace_paper_seam(patch, deep, random_errors(patch.vertex_count, 4), 3);
  ASSERT_TRUE(seam.ok()) << seam.error().message;
  expect_consistent_sides(patch, deep, seam.value());
}

TEST(PaperBandLoops, RandomDiagonalsKeepTheInvariants) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    const BandPatch patch = make_grid(36, 36, [](double x, double y) {
      const bool in_l = (x > 10 && x < 26 && y > 10 && y < 16) || (x > 10 && x < 16 && y > 10 && y < 26);
      return in_l || std::hypot(x - 24, y - 24) < 4 ? PatchSide::Region : PatchSide::Textured;
    }, seed);
    const std::int32_t n = 9;
    const BandLoops loops = loops_or_die(patch, n);
    expect_loop_invariants(patch, loops, n);
    expect_loops_track_distance(patch, loops, 2);
  }
}

TEST(PaperBandLoops, RandomSidesAndHolesGiveValidLoopsOrACleanError) {
  // Sides from a coarse random field (blobs of R, T and Other), on odd seeds with a tenth of the triangles removed
  // (holes, ragged borders): the loops always keep the invariants, and the seam succeeds consistently or says
  // Unsupported. (Holes scattered through the band split every loop into many open lines whose walks rarely meet
  // up, so there the seam is Unsupported and the caller falls back to the graph cut.)
  int seams_traced = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    SCOPED_TRACE(seed);
    const std::vector<double> field = random_errors(64, seed);
    BandPatch grid = make_grid(24, 24, [&](double x, double y) {
      const double f = field[static_cast<std::size_t>(x / 3) * 8 + static_cast<std::size_t>(y / 3)];
      return f < 0.3 ? PatchSide::Region : f < 0.85 ? PatchSide::Textured : PatchSide::Other;
    }, seed);
    const std::vector<double> coin = random_errors(grid.triangles.size(), seed + 100);
    BandPatch patch;
    patch.vertex_count = grid.vertex_count;
    for (std::size_t t = 0; t < grid.triangles.size(); ++t) {
      if (seed % 2 == 1 && coin[t] < 0.1) continue;
      patch.triangles.push_back(grid.triangles[t]);
      patch.side.push_back(grid.side[t]);
    }
    const Result<BandLoops> loops = paper_band_loops(patch, 8);
    if (!loops.ok()) {
      EXPECT_EQ(loops.error().code, ErrorCode::Unsupported) << loops.error().message;
      continue;
    }
    expect_loop_invariants(patch, loops.value(), 8);
    const Result<PaperSeam> seam = trace_paper_seam(patch, loops.value(), random_errors(patch.vertex_count, seed), 2);
    if (seam.ok()) {
      seams_traced += seed % 2 == 0 ? 1 : 0;
      expect_consistent_sides(patch, loops.value(), seam.value(), 2);
    } else {
      EXPECT_EQ(seam.error().code, ErrorCode::Unsupported) << seam.error().message;
    }
  }
  EXPECT_GT(seams_traced, 0);
}

TEST(PaperBandLoops, ResultDoesNotDependOnTriangleOrder) {
  const BandPatch patch = make_grid(30, 30, disc_region(12, 14, 5), 7);
  BandPatch shuffled = patch;
  std::vector<std::size_t> order(patch.triangles.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = (i * 7919) % order.size();  // 7919 is prime
  ASSERT_EQ(std::set<std::size_t>(order.begin(), order.end()).size(), order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    shuffled.triangles[i] = patch.triangles[order[i]];
    shuffled.side[i] = patch.side[order[i]];
  }
  const BandLoops a = loops_or_die(patch, 9);
  const BandLoops b = loops_or_die(shuffled, 9);
  EXPECT_EQ(a.loop_of_vertex, b.loop_of_vertex);
  ASSERT_EQ(a.loops.size(), b.loops.size());
  for (std::size_t k = 0; k < a.loops.size(); ++k) {
    ASSERT_EQ(a.loops[k].size(), b.loops[k].size());
    for (std::size_t p = 0; p < a.loops[k].size(); ++p) {
      EXPECT_EQ(a.loops[k][p].vertices, b.loops[k][p].vertices);
      EXPECT_EQ(a.loops[k][p].is_closed, b.loops[k][p].is_closed);
    }
  }
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(b.ring_of_triangle[i], a.ring_of_triangle[order[i]]);
}

TEST(PaperBandLoops, RejectsBadArgumentsAndPatches) {
  const BandPatch good = make_grid(10, 10, disc_region(5, 5, 2));
  EXPECT_EQ(paper_band_loops(good, 0).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(paper_band_loops(good, kMaxBandLoopCount + 1).error().code, ErrorCode::InvalidArgument);

  BandPatch bad_index = good;
  bad_index.triangles[17][1] = good.vertex_count;
  const Result<BandLoops> r1 = paper_band_loops(bad_index, 3);
  ASSERT_FALSE(r1.ok());
  EXPECT_EQ(r1.error().code, ErrorCode::Malformed);
  EXPECT_NE(r1.error().message.find("triangle 17"), std::string::npos) << r1.error().message;

  BandPatch repeated = good;
  repeated.triangles[3][2] = repeated.triangles[3][0];
  EXPECT_EQ(paper_band_loops(repeated, 3).error().code, ErrorCode::Malformed);

  BandPatch short_sides = good;
  short_sides.side.pop_back();
  EXPECT_EQ(paper_band_loops(short_sides, 3).error().code, ErrorCode::Malformed);

  const BandPatch no_textured = make_grid(6, 6, [](double, double) { return PatchSide::Region; });
  const Result<BandLoops> r2 = paper_band_loops(no_textured, 3);
  ASSERT_FALSE(r2.ok());
  EXPECT_EQ(r2.error().code, ErrorCode::Unsupported);
  EXPECT_NE(r2.error().message.find("loop 0"), std::string::npos) << r2.error().message;
}

TEST(PaperBandLoops, FailsCleanlyOnlyWhereTheLineReachesABadEdge) {
  // A fin (a third triangle on one grid edge) near R fails; the same fin far outside the band does not.
  auto with_fin = [](std::uint32_t a, std::uint32_t b) {
    BandPatch patch = make_grid(20, 20, disc_region(10, 10, 3));
    const std::uint32_t extra = patch.vertex_count++;
    patch.triangles.push_back({a, b, extra});
    patch.side.push_back(PatchSide::Textured);
    return patch;
  };
  const std::uint32_t near_a = 10 * 21 + 14, near_b = 10 * 21 + 15;  // 4-5 cells right of the centre
  const Result<BandLoops> near = paper_band_loops(with_fin(near_a, near_b), 6);
  ASSERT_FALSE(near.ok());
  EXPECT_EQ(near.error().code, ErrorCode::Unsupported);
  EXPECT_NE(near.error().message.find("non-manifold"), std::string::npos) << near.error().message;
  EXPECT_TRUE(paper_band_loops(with_fin(0, 1), 3).ok());

  // A flipped triangle in the band is an orientation error there.
  BandPatch flipped = make_grid(20, 20, disc_region(10, 10, 3));
  std::size_t t = 0;
  while (!(flipped.triangles[t][0] == 10 * 21 + 14)) ++t;
  std::swap(flipped.triangles[t][1], flipped.triangles[t][2]);
  const Result<BandLoops> r = paper_band_loops(flipped, 6);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Malformed);
  EXPECT_NE(r.error().message.find("orientation"), std::string::npos) << r.error().message;
}

// --- seam ------------------------------------------------------------------------------------------------------------

std::vector<std::uint32_t> as_vector(const std::set<std::uint32_t>& s) { return {s.begin(), s.end()}; }

TEST(PaperSeam, FollowsTheLoopWhereTheErrorIsLowest) {
  const BandPatch patch = make_grid(40, 40, disc_region(20, 20, 6));
  const BandLoops loops = loops_or_die(patch, 12);
  std::vector<double> errors(patch.vertex_count, 1.0);
  const std::set<std::uint32_t> cheap = loop_vertices(loops, 7);
  for (const std::uint32_t v : cheap) errors[v] = 0.0;
  const Result<PaperSeam> seam = trace_paper_seam(patch, loops, errors, 3);
  ASSERT_TRUE(seam.ok()) << seam.error().message;
  std::set<std::uint32_t> circuit;
  for (const BandLine& path : seam.value().circuit) {
    EXPECT_TRUE(path.is_closed);
    circuit.insert(path.vertices.begin(), path.vertices.end());
  }
  EXPECT_EQ(circuit, cheap);
  EXPECT_EQ(seam.value().circuit_error, 0.0);
  expect_consistent_sides(patch, loops, seam.value());
}

TEST(PaperSeam, SidesAreConsistentAndTheCostIsAtLeastTheMinimumCut) {
  struct Case {
    const char* name;
    BandPatch patch;
  };
  const std::vector<Case> cases{
      {"disc", make_grid(36, 36, disc_region(18, 18, 5))},
      {"disc, random diagonals", make_grid(36, 36, disc_region(17, 19, 5), 3)},
      {"border", make_grid(30, 30, disc_region(0, 15, 5), 5)},
      {"L", make_grid(40, 40, [](double x, double y) {
         const bool in_l = (x > 12 && x < 28 && y > 12 && y < 18) || (x > 12 && x < 18 && y > 12 && y < 28);
         return in_l ? PatchSide::Region : PatchSide::Textured;
       })},
  };
  for (const Case& c : cases) {
    const BandLoops loops = loops_or_die(c.patch, 11);
    const quilting::SeamAdjacency band = band_seam_adjacency(c.patch, loops);
    const std::vector<std::uint32_t> new_nodes = as_vector(loop_vertices(loops, 0));
    const std::vector<std::uint32_t> old_nodes = as_vector(loop_vertices(loops, 11));
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      SCOPED_TRACE(std::string(c.name) + ", seed " + std::to_string(seed));
      const std::vector<double> errors = random_errors(c.patch.vertex_count, seed);
      const Result<PaperSeam> seam = trace_paper_seam(c.patch, loops, errors, 3);
      ASSERT_TRUE(seam.ok()) << seam.error().message;
      expect_consistent_sides(c.patch, loops, seam.value());
      const quilting::SeamGraph graph{errors, band.offsets, band.neighbours};
      const Result<quilting::GraphCut> cut = quilting::minimum_error_cut(graph, old_nodes, new_nodes);
      ASSERT_TRUE(cut.ok()) << cut.error().message;
      EXPECT_GT(seam.value().cut.cut_error, 0.0);
      EXPECT_GE(seam.value().cut.cut_error, cut.value().cut_error * (1.0 - 1e-12));
      // Same inputs, same seam.
      const Result<PaperSeam> again = trace_paper_seam(c.patch, loops, errors, 3);
      ASSERT_TRUE(again.ok());
      EXPECT_EQ(again.value().cut.is_new, seam.value().cut.is_new);
      EXPECT_EQ(again.value().cut.cut_error, seam.value().cut.cut_error);
    }
  }
}

TEST(PaperSeam, OpenLoopsGiveAnOpenSeamFromBorderToBorder) {
  constexpr int w = 30;
  const BandPatch patch = make_grid(w, w, disc_region(0, 15, 5));
  const BandLoops loops = loops_or_die(patch, 10);
  const Result<PaperSeam> seam = trace_paper_seam(patch, loops, random_errors(patch.vertex_count, 9), 3);
  ASSERT_TRUE(seam.ok()) << seam.error().message;
  ASSERT_EQ(seam.value().circuit.size(), 1u);
  const BandLine& path = seam.value().circuit[0];
  EXPECT_FALSE(path.is_closed);
  auto on_border = [](std::uint32_t v) {
    const int i = static_cast<int>(v) % (w + 1), j = static_cast<int>(v) / (w + 1);
    return i == 0 || j == 0 || i == w || j == w;
  };
  EXPECT_TRUE(on_border(path.vertices.front()));
  EXPECT_TRUE(on_border(path.vertices.back()));
  expect_consistent_sides(patch, loops, seam.value());
}

TEST(PaperSeam, RejectsBadInputsAndBandsTooNarrowToTrace) {
  const BandPatch patch = make_grid(30, 30, disc_region(15, 15, 5));
  const BandLoops loops = loops_or_die(patch, 10);
  const std::vector<double> errors(patch.vertex_count, 0.5);
  EXPECT_EQ(trace_paper_seam(patch, loops, errors, 0).error().code, ErrorCode::InvalidArgument);
  EXPECT_EQ(trace_paper_seam(patch, loops, std::span(errors).first(10), 3).error().code, ErrorCode::InvalidArgument);
  std::vector<double> with_nan = errors;
  with_nan[5] = std::nan("");
  EXPECT_EQ(trace_paper_seam(patch, loops, with_nan, 3).error().code, ErrorCode::InvalidArgument);
  BandLoops wrong = loops;
  wrong.loop_of_vertex.pop_back();
  EXPECT_EQ(trace_paper_seam(patch, wrong, errors, 3).error().code, ErrorCode::InvalidArgument);
  // 10 loops hold m = 4 (loops 5 .. 6) but not m = 5.
  EXPECT_TRUE(trace_paper_seam(patch, loops, errors, 4).ok());
  const Result<PaperSeam> narrow = trace_paper_seam(patch, loops, errors, 5);
  ASSERT_FALSE(narrow.ok());
  EXPECT_EQ(narrow.error().code, ErrorCode::Unsupported);

  // T narrower than n: the loops end early and the seam cannot be traced with m = 3.
  const BandPatch annulus = make_grid(30, 30, [](double x, double y) {
    const double r = std::hypot(x - 15, y - 15);
    return r < 5 ? PatchSide::Region : r < 7 ? PatchSide::Textured : PatchSide::Other;
  });
  const BandLoops short_loops = loops_or_die(annulus, 21);
  const Result<PaperSeam> r = trace_paper_seam(annulus, short_loops, std::vector<double>(annulus.vertex_count, 0.1), 3);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
}

}  // namespace
}  // namespace grain
