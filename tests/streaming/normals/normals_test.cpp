// The normals stage: the tiled streams are bitwise those of an in-memory reference of the same formulas at any
// tile size, thread count and budget; closed parts get outward unit normals; degenerate triangles are counted and
// change nothing; K = 0 keeps the area-weighted normals; a finished stage is not redone; a cancelled one is.
// Also the store's reads past its cache, on an ingested part (the stages' view caches use them).
#include "grain/streaming/normals.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "grain/core/mesh_welder.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/tile_store.hpp"
#include "streaming/ingest_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

// ---- The reference: the formulas of normals.hpp on one welded in-memory mesh, written out again here ----

using Key = std::array<std::uint32_t, 3>;

Key key_of(Vec3f p) {
  return {std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
}

std::optional<Vec3d> reference_area_vector(std::array<Vec3f, 3> p) {
  int first = 0;
  for (int i = 1; i < 3; ++i) {
    if (key_of(p[i]) < key_of(p[first])) first = i;
  }
  std::rotate(p.begin(), p.begin() + first, p.end());
  const auto d = [](Vec3f a, Vec3f b) { return Vec3d{double(a.x) - b.x, double(a.y) - b.y, double(a.z) - b.z}; };
  const Vec3d e1 = d(p[1], p[0]), e2 = d(p[2], p[0]), e3 = d(p[2], p[1]);
  const Vec3d v = cross(e1, e2);
  const double longest = std::max({dot(e1, e1), dot(e2, e2), dot(e3, e3)});
  if (dot(v, v) <= kDegenerateAreaRatio * kDegenerateAreaRatio * longest * longest) return std::nullopt;
  return v;
}

Vec3f reference_unit(Vec3d s, Vec3f if_zero) {
  const double n = std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
  if (!(n > 0.0)) return if_zero;
  return {float(s.x / n), float(s.y / n), float(s.z / n)};
}

struct Reference {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normal;
  std::vector<Vec3f> smoothed;
  std::uint64_t degenerate = 0;
  std::uint64_t isolated = 0;
};

Reference reference_normals(std::vector<Triangle> soup, std::uint32_t passes) {
  for (Triangle& t : soup) {
    for (Vec3f& p : t.v) {
      for (int a = 0; a < 3; ++a) p[a] = p[a] == 0.0f ? 0.0f : p[a];  // ingest welds -0 as +0
    }
  }
  auto welder = MeshWelder::create();
  EXPECT_TRUE(welder.ok());
  EXPECT_TRUE(welder.value().add(soup).ok());
  WeldedMesh mesh = welder.value().release();
  Reference r;
  r.positions = mesh.positions;
  const std::size_t n = mesh.positions.size();
  std::vector<std::vector<Vec3d>> areas(n);
  std::vector<std::vector<std::uint32_t>> rings(n);
  for (const TriangleIds& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // collapsed: ingest drops them
    const auto area = reference_area_vector({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]});
    r.degenerate += area ? 0 : 1;
    for (int i = 0; i < 3; ++i) {
      if (area) areas[t[i]].push_back(*area);
      rings[t[i]].push_back(t[(i + 1) % 3]);
      rings[t[i]].push_back(t[(i + 2) % 3]);
    }
  }
  r.normal.resize(n);
  for (std::size_t v = 0; v < n; ++v) {
    auto& a = areas[v];
    const auto bits = [](const Vec3d& x) {
      return std::array{std::bit_cast<std::uint64_t>(x.x), std::bit_cast<std::uint64_t>(x.y),
                        std::bit_cast<std::uint64_t>(x.z)};
    };
    std::sort(a.begin(), a.end(), [&](const Vec3d& x, const Vec3d& y) { return bits(x) < bits(y); });
    Vec3d sum{};
    for (const Vec3d& c : a) sum = sum + c;
    r.isolated += a.empty() ? 1 : 0;
    r.normal[v] = reference_unit(sum, Vec3f{});
    auto& ring = rings[v];
    std::sort(ring.begin(), ring.end(),
              [&](std::uint32_t x, std::uint32_t y) { return key_of(mesh.positions[x]) < key_of(mesh.positions[y]); });
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  }
  std::vector<Vec3f> current = r.normal, next(n);
  const auto is_zero = [](Vec3f x) { return x.x == 0.0f && x.y == 0.0f && x.z == 0.0f; };
  for (std::uint32_t pass = 0; pass < passes; ++pass) {
    for (std::size_t v = 0; v < n; ++v) {
      if (is_zero(current[v])) {
        next[v] = current[v];
        continue;
      }
      Vec3d sum = vec_cast<double>(current[v]);
      for (const std::uint32_t j : rings[v]) {
        if (!is_zero(current[j])) sum = sum + vec_cast<double>(current[j]);
      }
      next[v] = reference_unit(sum, current[v]);
    }
    std::swap(current, next);
  }
  r.smoothed = current;
  return r;
}

// ---- Helpers ----

struct TiledNormals {
  std::map<Key, std::pair<Vec3f, Vec3f>> by_position;  // normal, smoothed_normal
  std::uint32_t tiles = 0;
};

TiledNormals read_tiled_normals(const std::filesystem::path& work) {
  TiledNormals out;
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok()) << (store.ok() ? "" : store.error().message);
  if (!store.ok()) return out;
  out.tiles = store.value().tile_count();
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    EXPECT_TRUE(tile.ok());
    if (!tile.ok()) return out;
    const Tile& t = *tile.value();
    const auto normal = t.vertex_attribute<Vec3f>(kNormalStream);
    const auto smoothed = t.vertex_attribute<Vec3f>(kSmoothedNormalStream);
    EXPECT_TRUE(normal && smoothed) << "tile " << id << " lacks the normal streams";
    if (!normal || !smoothed) return out;
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      const bool added = out.by_position.emplace(key_of(t.owned_positions[v]), std::pair{(*normal)[v], (*smoothed)[v]}).second;
      EXPECT_TRUE(added) << "two owned vertices at one position";
    }
  }
  return out;
}

bool same_bits(Vec3f a, Vec3f b) { return key_of(a) == key_of(b); }

// Every reference vertex has a tiled vertex at its position with bitwise the same normals, and no others exist.
void expect_matches_reference(const TiledNormals& tiled, const Reference& ref, const std::string& what) {
  ASSERT_EQ(tiled.by_position.size(), ref.positions.size()) << what;
  std::size_t normal_diffs = 0, smoothed_diffs = 0;
  for (std::size_t v = 0; v < ref.positions.size(); ++v) {
    const auto it = tiled.by_position.find(key_of(ref.positions[v]));
    ASSERT_NE(it, tiled.by_position.end()) << what << ": vertex " << v << " missing";
    normal_diffs += same_bits(it->second.first, ref.normal[v]) ? 0 : 1;
    smoothed_diffs += same_bits(it->second.second, ref.smoothed[v]) ? 0 : 1;
  }
  EXPECT_EQ(normal_diffs, 0u) << what << ": area-weighted normals differ from the reference";
  EXPECT_EQ(smoothed_diffs, 0u) << what << ": smoothed normals differ from the reference";
}

Result<NormalsReport> run_normals(const std::filesystem::path& work, std::uint32_t passes, int threads = 2,
                                  std::uint64_t memory = std::uint64_t{1} << 30) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  NormalsOptions o;
  o.work_dir = work;
  o.smoothing_passes = passes;
  o.memory_budget_bytes = memory;
  return compute_normals(o);
}

void ingest(const std::filesystem::path& input, const std::filesystem::path& work, std::uint32_t tile_triangles) {
  auto report = ingest_mesh(small_options(input, work, tile_triangles));
  ASSERT_TRUE(report.ok()) << report.error().message;
}

std::vector<Triangle> read_soup(const std::filesystem::path& path) {
  auto triangles = test::read_all_triangles(path);
  EXPECT_TRUE(triangles.ok());
  return triangles.ok() ? triangles.value() : std::vector<Triangle>{};
}

std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---- The formulas ----

TEST(NormalsFormula, AreaVectorIsTheSameBitsForEveryRotationAndFlipsWithOrientation) {
  const Vec3f a{0.1f, 2.3f, -1.7f}, b{3.9f, 0.2f, 0.4f}, c{-0.8f, 1.1f, 5.5f};
  const auto abc = triangle_area_vector(a, b, c), bca = triangle_area_vector(b, c, a), cab = triangle_area_vector(c, a, b);
  ASSERT_TRUE(abc && bca && cab);
  const auto bits = [](Vec3d v) { return std::array{std::bit_cast<std::uint64_t>(v.x), std::bit_cast<std::uint64_t>(v.y), std::bit_cast<std::uint64_t>(v.z)}; };
  EXPECT_EQ(bits(*abc), bits(*bca));
  EXPECT_EQ(bits(*abc), bits(*cab));
  const auto acb = triangle_area_vector(a, c, b);
  ASSERT_TRUE(acb);
  EXPECT_NEAR(acb->x, -abc->x, 1e-9);
  EXPECT_NEAR(acb->y, -abc->y, 1e-9);
  EXPECT_NEAR(acb->z, -abc->z, 1e-9);
  EXPECT_NEAR(norm(*abc) / 2, triangle_area(Triangle{{a, b, c}}), 1e-9);
}

TEST(NormalsFormula, CollinearAndCoincidentCornersAreDegenerate) {
  EXPECT_FALSE(triangle_area_vector({0, 0, 0}, {2, 0, 0}, {1, 0, 0}));
  EXPECT_FALSE(triangle_area_vector({1, 1, 1}, {1, 1, 1}, {1, 1, 1}));
  EXPECT_FALSE(triangle_area_vector({0, 0, 0}, {0, 0, 0}, {1, 0, 0}));
  // A sliver of height 1e-11 over an edge of 1 is degenerate; one of height 1e-9 is not.
  EXPECT_FALSE(triangle_area_vector({0, 0, 0}, {1, 0, 0}, {0.5f, 1e-11f, 0}));
  EXPECT_TRUE(triangle_area_vector({0, 0, 0}, {1, 0, 0}, {0.5f, 1e-9f, 0}));
}

TEST(NormalsFormula, AreaWeightedNormalDoesNotDependOnTheOrderOfContributions) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3d> c(9);
  for (Vec3d& v : c) v = {u(rng) * 1e-3, u(rng), u(rng) * 1e3};
  std::vector<Vec3d> shuffled = c;
  const Vec3f first = area_weighted_normal(c);
  for (int i = 0; i < 20; ++i) {
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    ASSERT_TRUE(same_bits(area_weighted_normal(shuffled), first));
  }
  EXPECT_NEAR(norm(vec_cast<double>(first)), 1.0, 1e-6);
  // Terms whose double sum depends on the order ((1e17 + 1) - 1e17 is 0, (1e17 - 1e17) + 1 is 1): every order of
  // them gives the same bits.
  std::vector<Vec3d> cancelling{{1e17, 0, 1}, {1, 0, 0}, {-1e17, 0, 0}};
  const Vec3f expected = area_weighted_normal(cancelling);
  std::sort(cancelling.begin(), cancelling.end(), [](const Vec3d& a, const Vec3d& b) { return a.x < b.x; });
  do {
    std::vector<Vec3d> order = cancelling;
    ASSERT_TRUE(same_bits(area_weighted_normal(order), expected));
  } while (std::next_permutation(cancelling.begin(), cancelling.end(),
                                 [](const Vec3d& a, const Vec3d& b) { return a.x < b.x; }));
  EXPECT_TRUE(same_bits(area_weighted_normal(std::span<Vec3d>()), Vec3f{}));
  std::vector<Vec3d> opposite{{1, 2, 3}, {-1, -2, -3}};
  EXPECT_TRUE(same_bits(area_weighted_normal(opposite), Vec3f{}));
}

TEST(NormalsFormula, SmoothingStepSkipsZeroNeighboursAndKeepsZeroAndCancelledVertices) {
  const Vec3f up{0, 0, 1}, x{1, 0, 0};
  const std::vector<Vec3f> with_zero{x, Vec3f{}}, only_x{x};
  EXPECT_TRUE(same_bits(smoothed_normal_step(up, with_zero), smoothed_normal_step(up, only_x)));
  const Vec3f s = smoothed_normal_step(up, only_x);
  EXPECT_NEAR(s.x, std::sqrt(0.5), 1e-7);
  EXPECT_NEAR(s.z, std::sqrt(0.5), 1e-7);
  EXPECT_TRUE(same_bits(smoothed_normal_step(Vec3f{}, only_x), Vec3f{}));
  const std::vector<Vec3f> down{{0, 0, -1}};
  EXPECT_TRUE(same_bits(smoothed_normal_step(up, down), up));
}

TEST(NormalsFormula, SmoothRingAppliesTheStepToEveryOwnedVertex) {
  NormalRing ring;
  ring.offsets = {0, 2, 3};
  ring.neighbours = {1, 2, 0};
  const std::vector<Vec3f> values{{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
  std::vector<Vec3f> out(2);
  smooth_ring(ring, values, out);
  const std::vector<Vec3f> n0{values[1], values[2]}, n1{values[0]};
  EXPECT_TRUE(same_bits(out[0], smoothed_normal_step(values[0], n0)));
  EXPECT_TRUE(same_bits(out[1], smoothed_normal_step(values[1], n1)));
}

// ---- The stage ----

struct Part {
  DemoShape shape;
  double edge_mm;
};

class NormalsReferenceTest : public ::testing::TestWithParam<Part> {};

TEST_P(NormalsReferenceTest, TiledStreamsEqualTheReferenceAtEveryTileSizeThreadCountAndBudget) {
  ScratchDir dir;
  const std::filesystem::path input = dir / "part.stl";
  write_jittered_demo_part(input, GetParam().shape, GetParam().edge_mm);
  const std::vector<Triangle> soup = read_soup(input);
  ASSERT_GT(soup.size(), 4000u);
  ASSERT_LT(soup.size(), 30000u);
  constexpr std::uint32_t kPasses = kDefaultSmoothingPasses;
  const Reference ref = reference_normals(soup, kPasses);

  struct Run {
    std::uint32_t tile_triangles;
    int threads;
    std::uint64_t memory;
  };
  const Run runs[] = {{kMinTileTriangles, 1, std::uint64_t{1} << 30},
                      {kMinTileTriangles, 2, std::uint64_t{1} << 30},
                      {kMinTileTriangles, 2, kMinNormalsMemoryBytes},
                      {kMaxTileTriangles, 1, std::uint64_t{1} << 30},
                      {kMaxTileTriangles, 2, std::uint64_t{1} << 30}};
  for (const Run& run : runs) {
    std::ostringstream label;
    label << "tile triangles " << run.tile_triangles << ", " << run.threads << " threads, memory " << run.memory;
    const std::string what = label.str();
    const std::filesystem::path work = dir / std::to_string(&run - runs);
    ingest(input, work, run.tile_triangles);
    auto report = run_normals(work, kPasses, run.threads, run.memory);
    ASSERT_TRUE(report.ok()) << report.error().message;
    EXPECT_EQ(report.value().record.counts.degenerate_triangles, ref.degenerate) << what;
    EXPECT_EQ(report.value().record.counts.isolated_vertices, ref.isolated) << what;
    const TiledNormals tiled = read_tiled_normals(work);
    if (run.tile_triangles == kMinTileTriangles) {
      EXPECT_GT(tiled.tiles, 3u) << what;
    } else {
      EXPECT_EQ(tiled.tiles, 1u) << what;
    }
    expect_matches_reference(tiled, ref, what);
  }
}

INSTANTIATE_TEST_SUITE_P(DemoParts, NormalsReferenceTest,
                         ::testing::Values(Part{DemoShape::Box, 1.5}, Part{DemoShape::Panel, 2.0},
                                           Part{DemoShape::Octant, 0.6}),
                         [](const ::testing::TestParamInfo<Part>& part) {
                           return std::string(demo_shape_name(part.param.shape));
                         });

TEST(Normals, ClosedBoxNormalsPointOutwardAndStayUnitLength) {
  ScratchDir dir;
  write_demo_part(dir / "box.stl", DemoShape::Box, 2.0);
  ingest(dir / "box.stl", dir / "w", kMinTileTriangles);
  auto report = run_normals(dir / "w", kDefaultSmoothingPasses);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report.value().record.counts.isolated_vertices, 0u);
  EXPECT_EQ(report.value().record.counts.degenerate_triangles, 0u);
  const TiledNormals tiled = read_tiled_normals(dir / "w");
  ASSERT_GT(tiled.by_position.size(), 1000u);
  for (const auto& [key, n] : tiled.by_position) {
    const Vec3f p{std::bit_cast<float>(key[0]), std::bit_cast<float>(key[1]), std::bit_cast<float>(key[2])};
    for (const Vec3f& v : {n.first, n.second}) {
      ASSERT_GT(dot(vec_cast<double>(v), vec_cast<double>(p)), 0.0);  // the box is centred on the origin
      ASSERT_NEAR(norm(vec_cast<double>(v)), 1.0, 1e-6);
    }
  }
}

TEST(Normals, DegenerateTrianglesAreCountedAndChangeNoOtherVertex) {
  ScratchDir dir;
  write_demo_part(dir / "box.stl", DemoShape::Box, 2.0);
  std::vector<Triangle> soup = read_soup(dir / "box.stl");
  // Needles from 40 mesh vertices (collinear corners: degenerate, not collapsed) and 5 flat triangles off the part.
  std::vector<Triangle> needles;
  for (std::size_t i = 0; i < 40; ++i) {
    const Vec3f a = soup[i * 97].v[0];
    needles.push_back({{a, Vec3f{a.x + 0.25f, a.y, a.z}, Vec3f{a.x + 0.5f, a.y, a.z}}});
  }
  for (int i = 0; i < 5; ++i) {
    const float x = 100.0f + 2.0f * static_cast<float>(i);
    needles.push_back({{Vec3f{x, 0, 0}, Vec3f{x, 1, 0}, Vec3f{x, 2, 0}}});
  }
  soup.insert(soup.begin() + 500, needles.begin(), needles.end());
  auto writer = io::StlWriter::create(dir / "needles.stl");
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(soup).ok());
  ASSERT_TRUE(writer.value().finish().ok());

  ingest(dir / "box.stl", dir / "clean", kMinTileTriangles);
  ingest(dir / "needles.stl", dir / "w", kMinTileTriangles);
  ASSERT_TRUE(run_normals(dir / "clean", 4).ok());
  auto report = run_normals(dir / "w", 4);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const Reference ref = reference_normals(soup, 4);
  EXPECT_EQ(report.value().record.counts.degenerate_triangles, 45u);
  EXPECT_EQ(ref.degenerate, 45u);
  EXPECT_EQ(report.value().record.counts.isolated_vertices, ref.isolated);
  EXPECT_GE(ref.isolated, 15u);  // at least the off-part triangles' corners (and the needles' far corners)
  const TiledNormals with = read_tiled_normals(dir / "w");
  expect_matches_reference(with, ref, "with needles");
  const TiledNormals without = read_tiled_normals(dir / "clean");
  std::size_t differing = 0;
  for (const auto& [key, n] : without.by_position) {
    const auto it = with.by_position.find(key);
    ASSERT_NE(it, with.by_position.end());
    differing += same_bits(it->second.first, n.first) && same_bits(it->second.second, n.second) ? 0 : 1;
  }
  EXPECT_EQ(differing, 0u);
  std::size_t zero = 0;
  for (const auto& [key, n] : with.by_position) zero += same_bits(n.first, Vec3f{}) && same_bits(n.second, Vec3f{}) ? 1 : 0;
  EXPECT_EQ(zero, ref.isolated);
  EXPECT_EQ(with.by_position.size(), without.by_position.size() + zero);  // only the needles' new corners are new
}

TEST(Normals, ZeroPassesKeepTheAreaWeightedNormals) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ingest(dir / "octant.stl", dir / "w", kMinTileTriangles);
  auto report = run_normals(dir / "w", 0);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const TiledNormals tiled = read_tiled_normals(dir / "w");
  const Reference ref = reference_normals(read_soup(dir / "octant.stl"), 0);
  expect_matches_reference(tiled, ref, "K = 0");
  for (const auto& [key, n] : tiled.by_position) ASSERT_TRUE(same_bits(n.first, n.second));
}

TEST(Normals, FinishedStageWithTheSamePassesIsNotRedoneAndOtherPassesAre) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ingest(dir / "octant.stl", dir / "w", kMinTileTriangles);
  auto first = run_normals(dir / "w", 3);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_FALSE(first.value().already_done);
  EXPECT_FALSE(std::filesystem::exists(dir / "w" / "tmp" / "normals"));
  const std::string tile0 = file_text(tile_file_path(dir / "w", 0));
  const auto time0 = std::filesystem::last_write_time(tile_file_path(dir / "w", 0));

  auto again = run_normals(dir / "w", 3);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_TRUE(again.value().already_done);
  EXPECT_EQ(again.value().record.counts, first.value().record.counts);
  EXPECT_EQ(std::filesystem::last_write_time(tile_file_path(dir / "w", 0)), time0);

  auto other = run_normals(dir / "w", 5);
  ASSERT_TRUE(other.ok()) << other.error().message;
  EXPECT_FALSE(other.value().already_done);
  auto record = read_normals_record(dir / "w");
  ASSERT_TRUE(record.ok()) << record.error().message;
  EXPECT_EQ(record.value().smoothing_passes, 5u);
  EXPECT_EQ(record.value().counts, first.value().record.counts);
  EXPECT_NE(file_text(tile_file_path(dir / "w", 0)), tile0);
  const Reference ref = reference_normals(read_soup(dir / "octant.stl"), 5);
  expect_matches_reference(read_tiled_normals(dir / "w"), ref, "redone with 5 passes");
  auto store = TileStore::open(dir / "w", 16 << 20);
  ASSERT_TRUE(store.ok());
  EXPECT_TRUE(store.value().manifest().is_stage_done(std::string(kNormalsStage)));
}

TEST(TileStoreReads, ReadTileGoesPastTheCacheAndDroppingEmptiesIt) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.6);
  ingest(dir / "octant.stl", dir / "w", kMinTileTriangles);
  auto store = TileStore::open(dir / "w", 16 << 20);
  ASSERT_TRUE(store.ok());
  TileStore& s = store.value();
  auto cached = s.tile(0);
  ASSERT_TRUE(cached.ok()) << cached.error().message;
  const LruCacheStats before = s.cache_stats();
  EXPECT_GT(before.resident_bytes, 0u);
  auto read = s.read_tile(0);
  ASSERT_TRUE(read.ok()) << read.error().message;
  EXPECT_TRUE(read.value() == *cached.value());
  const LruCacheStats after = s.cache_stats();
  EXPECT_EQ(after.hits, before.hits);
  EXPECT_EQ(after.misses, before.misses);
  EXPECT_EQ(after.resident_bytes, before.resident_bytes);
  auto missing = s.read_tile(s.tile_count());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code, ErrorCode::InvalidArgument);
  s.drop_cached_tiles();
  EXPECT_EQ(s.cache_stats().resident_bytes, 0u);
  EXPECT_EQ(cached.value()->id, 0u) << "a tile a caller holds outlives the drop";
}

TEST(Normals, CancelledRunIsNotDoneAndTheNextRunComputesEverything) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.6);
  ingest(dir / "octant.stl", dir / "w", kMinTileTriangles);
  std::uint32_t tiles = 0;
  {
    auto store = TileStore::open(dir / "w", 16 << 20);
    ASSERT_TRUE(store.ok());
    tiles = store.value().tile_count();
  }
  NormalsOptions o;
  o.work_dir = dir / "w";
  o.smoothing_passes = 4;
  std::atomic<std::uint32_t> asked{0};
  o.is_cancelled = [&] { return ++asked > 3 * tiles + 1; };  // in the second smoothing pass
  auto cancelled = compute_normals(o);
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(cancelled.error().code, ErrorCode::Cancelled);
  EXPECT_FALSE(std::filesystem::exists(normals_record_path(dir / "w")));
  {
    auto store = TileStore::open(dir / "w", 16 << 20);
    ASSERT_TRUE(store.ok());
    EXPECT_FALSE(store.value().manifest().is_stage_done(std::string(kNormalsStage)));
  }
  o.is_cancelled = nullptr;
  auto resumed = compute_normals(o);
  ASSERT_TRUE(resumed.ok()) << resumed.error().message;
  EXPECT_FALSE(resumed.value().already_done);
  EXPECT_GE(tiles, 4u);
  const Reference ref = reference_normals(read_soup(dir / "octant.stl"), 4);
  expect_matches_reference(read_tiled_normals(dir / "w"), ref, "after a cancelled run");
}

TEST(Normals, RefusesBadOptionsAndUnfinishedFolders) {
  ScratchDir dir;
  NormalsOptions o;
  o.work_dir = dir / "nothing";
  auto missing = compute_normals(o);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nothing"), std::string::npos) << missing.error().message;
  o.memory_budget_bytes = kMinNormalsMemoryBytes - 1;
  auto small = compute_normals(o);
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(small.error().message.find("`memory_budget_bytes`"), std::string::npos);
  o.memory_budget_bytes = kMinNormalsMemoryBytes;
  o.smoothing_passes = kMaxSmoothingPasses + 1;
  auto many = compute_normals(o);
  ASSERT_FALSE(many.ok());
  EXPECT_NE(many.error().message.find("`smoothing_passes`"), std::string::npos);
}

TEST(Normals, RecordRejectsMissingKeysByName) {
  ScratchDir dir;
  std::filesystem::create_directories(dir / "tiles");
  std::ofstream(normals_record_path(dir.path())) << R"({"version": 1, "smoothing_passes": 3, "counts": {}})";
  auto record = read_normals_record(dir.path());
  ASSERT_FALSE(record.ok());
  EXPECT_EQ(record.error().code, ErrorCode::Malformed);
  EXPECT_NE(record.error().message.find("counts.triangles"), std::string::npos) << record.error().message;
  std::ofstream(normals_record_path(dir.path())) << "{\"version\": ";
  EXPECT_FALSE(read_normals_record(dir.path()).ok());
}

TEST(NormalsCommand, ComputesOnceAndSaysSoTheSecondTime) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ingest(dir / "octant.stl", dir / "w", kMinTileTriangles);
  std::ostringstream args;
  args << "normals --work '" << (dir / "w").string() << "'";
  const std::string base = args.str();
  const test::CommandOutput first = test::run_grain(base + " --smoothing-passes 2 --memory 256M --threads 2");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("smoothing passes 2"), std::string::npos) << first.output;
  const test::CommandOutput second = test::run_grain(base + " --smoothing-passes 2");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("already done"), std::string::npos) << second.output;
  const test::CommandOutput bad = test::run_grain(base + " --memory 1M");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  std::ostringstream none;
  none << "normals --work '" << (dir / "none").string() << "'";
  const test::CommandOutput absent = test::run_grain(none.str());
  EXPECT_NE(absent.exit_code, 0) << absent.output;
}

}  // namespace
}  // namespace grain::streaming
