// ingest_mesh: exact round trips, determinism over threads and budgets, ownership and ghosts, welding and dropping,
// resuming, refusing and redoing.
#include "grain/streaming/ingest.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <utility>

#include "grain/core/mesh_analysis.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/refine.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/tile_store.hpp"
#include "streaming/ingest_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

Result<IngestReport> ingest(const IngestOptions& options) { return ingest_mesh(options); }

void expect_round_trip(const std::filesystem::path& input, const ScratchDir& dir, std::uint32_t tile_triangles,
                       const std::string& tag, const io::MeshReadOptions& read = {}) {
  const auto work = dir / ("work_" + tag);
  auto report = ingest(small_options(input, work, tile_triangles));
  ASSERT_TRUE(report.ok()) << input << ": " << report.error().message;
  auto original = test::read_all_triangles(input, read);
  ASSERT_TRUE(original.ok());
  const auto exported = exported_triangles(work, dir / ("out_" + tag + ".stl"));
  EXPECT_EQ(sorted_bits(exported, false), sorted_bits(original.value())) << input << " at " << tile_triangles;
  const IngestCounts& c = report.value().manifest.counts;
  EXPECT_EQ(c.input_triangles, original.value().size());
  EXPECT_EQ(c.triangles + c.collapsed_dropped, c.input_triangles);
  EXPECT_EQ(c.merged_corners, 3 * c.triangles - c.vertices);
}

TEST(Ingest, RoundTripsADemoPartAtTheSmallestAndALargeTileSize) {
  ScratchDir dir;
  const auto input = dir / "octant.stl";
  write_demo_part(input, DemoShape::Octant, 0.5);
  expect_round_trip(input, dir, kMinTileTriangles, "small");
  expect_round_trip(input, dir, kMaxTileTriangles, "one");
  auto manifest = read_manifest(dir / "work_small");
  ASSERT_TRUE(manifest.ok());
  EXPECT_GT(manifest.value().tiles.size(), 4u);
  auto one = read_manifest(dir / "work_one");
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one.value().tiles.size(), 1u);
  EXPECT_EQ(one.value().tiles[0].ghosts, 0u);
}

// A stop asked in any pass (scan, distribute, weld, encode) ends the stage with Cancelled and no manifest; the next
// call ingests anew, with the bytes of an uninterrupted one.
TEST(Ingest, StopsWhenCancelledAtAnyPassAndTheNextCallStartsOver) {
  ScratchDir dir;
  const auto input = dir / "octant.stl";
  write_demo_part(input, DemoShape::Octant, 0.5);
  auto reference = ingest(small_options(input, dir / "reference", kMinTileTriangles));
  ASSERT_TRUE(reference.ok()) << reference.error().message;
  for (int after : {0, 1, 3, 9, 16}) {
    const auto work = dir / ("cancelled_" + std::to_string(after));
    IngestOptions o = small_options(input, work, kMinTileTriangles);
    int asked = 0;
    o.is_cancelled = [&] { return asked++ >= after; };
    auto stopped = ingest(o);
    ASSERT_FALSE(stopped.ok()) << "asked " << asked << " times";
    EXPECT_EQ(stopped.error().code, ErrorCode::Cancelled) << stopped.error().message;
    EXPECT_FALSE(std::filesystem::exists(work / "manifest.json"));
    auto again = ingest(small_options(input, work, kMinTileTriangles));
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(again.value().manifest.tiles, reference.value().manifest.tiles);
  }
}

TEST(Ingest, RoundTripsTheSharedMeshes) {
  bool any = false;
  for (const char* name : {"meshes/bwb_ascii.stl", "meshes/counter_mm.stl", "meshes/cube_ascii_leading_space_crlf.stl",
                           "meshes/cube_binary_solid_header.stl", "meshes/featuretype_inch.stl", "meshes/fandisk.obj"}) {
    const auto path = test::shared_data_file(name);
    if (!path) continue;
    any = true;
    ScratchDir dir;
    expect_round_trip(*path, dir, kMinTileTriangles, "small");
    expect_round_trip(*path, dir, kMaxTileTriangles, "one");
  }
  if (!any) GTEST_SKIP() << "shared data absent";
}

TEST(Ingest, VertexCountIsTheExactWeldOfTheInput) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 1.5);
  auto report = ingest(small_options(input, dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  auto triangles = test::read_all_triangles(input);
  ASSERT_TRUE(triangles.ok());
  auto welder = MeshWelder::create();
  ASSERT_TRUE(welder.ok());
  ASSERT_TRUE(welder.value().add(triangles.value()).ok());
  EXPECT_EQ(report.value().manifest.counts.vertices, welder.value().vertex_count());
  EXPECT_EQ(report.value().manifest.counts.merged_corners, welder.value().merged_corner_count());
}

/// An exported mesh welded (bitwise-equal corners) and analysed.
struct Welded {
  std::size_t vertices = 0;
  Result<MeshStatistics> stats = Error{};
};

Welded weld_and_analyze(const std::vector<Triangle>& triangles) {
  auto welder = MeshWelder::create();
  if (!welder.ok()) return {0, welder.error()};
  if (Status added = welder.value().add(triangles); !added.ok()) return {0, added.error()};
  const WeldedMesh mesh = welder.value().release();
  return {mesh.positions.size(), analyze_mesh(mesh.positions, mesh.triangles)};
}

std::vector<std::string> tile_bytes(const std::filesystem::path& work) {
  auto manifest = read_manifest(work);
  EXPECT_TRUE(manifest.ok());
  std::vector<std::string> bytes;
  if (!manifest.ok()) return bytes;
  for (TileId id = 0; id < manifest.value().tiles.size(); ++id) bytes.push_back(test::read_bytes(tile_file_path(work, id)));
  return bytes;
}

/// Ingests into DIR/one on one thread and DIR/two on two, with the options `options_for` gives for each folder.
std::pair<Result<IngestReport>, Result<IngestReport>> ingest_on_one_and_two_threads(
    const ScratchDir& dir, const std::function<IngestOptions(const std::filesystem::path&, bool two)>& options_for) {
  tbb::task_arena one(1), two(2);
  Result<IngestReport> a = Error{}, b = Error{};
  one.execute([&] { a = ingest(options_for(dir / "one", false)); });
  two.execute([&] { b = ingest(options_for(dir / "two", true)); });
  return {std::move(a), std::move(b)};
}

TEST(Ingest, TileBytesAreTheSameForOneAndTwoThreadsAndAnyBudget) {
  ScratchDir dir;
  const auto input = dir / "panel.stl";
  write_demo_part(input, DemoShape::Panel, 1.0);
  auto [a, b] = ingest_on_one_and_two_threads(dir, [&](const std::filesystem::path& work, bool two) {
    IngestOptions o = small_options(input, work);
    if (two) o.memory_budget_bytes = std::uint64_t{1} << 30;
    return o;
  });
  ASSERT_TRUE(a.ok() && b.ok());
  const auto bytes_one = tile_bytes(dir / "one");
  EXPECT_GT(bytes_one.size(), 10u);
  EXPECT_EQ(bytes_one, tile_bytes(dir / "two"));
  EXPECT_EQ(a.value().manifest.tiles, b.value().manifest.tiles);
}

TEST(Ingest, RefinedTileBytesAreTheSameForOneAndTwoThreads) {
  // Refinement runs on the workers of an in-order pipeline: the thread count must not show in the tiles.
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 5.0);
  auto [a, b] = ingest_on_one_and_two_threads(dir, [&](const std::filesystem::path& work, bool) {
    IngestOptions o = small_options(input, work);
    o.edge_length_mm = 0.7;
    return o;
  });
  ASSERT_TRUE(a.ok() && b.ok());
  const auto bytes_one = tile_bytes(dir / "one");
  EXPECT_GT(bytes_one.size(), 4u);
  EXPECT_EQ(bytes_one, tile_bytes(dir / "two"));
  EXPECT_EQ(a.value().manifest.counts.triangles, b.value().manifest.counts.triangles);
  EXPECT_GT(a.value().manifest.counts.triangles, 20 * a.value().manifest.counts.input_triangles);
}

TEST(Ingest, EveryVertexIsOwnedOnceByItsLocatedTileAndGhostsCopyTheOwner) {
  ScratchDir dir;
  const auto input = dir / "panel.stl";
  write_demo_part(input, DemoShape::Panel, 1.5);
  ASSERT_TRUE(ingest(small_options(input, dir / "w")).ok());
  auto store = TileStore::open(dir / "w", 64 << 20);
  ASSERT_TRUE(store.ok()) << store.error().message;
  std::set<std::array<std::uint32_t, 3>> owned;
  std::uint64_t owned_total = 0, ghost_total = 0;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    ASSERT_TRUE(tile.ok()) << tile.error().message;
    const Tile& t = *tile.value();
    for (const Vec3f& p : t.owned_positions) {
      EXPECT_EQ(store.value().locate(p), id);
      owned.insert({std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y),
                    std::bit_cast<std::uint32_t>(p.z)});
    }
    owned_total += t.owned_count();
    ghost_total += t.ghost_count();
    for (std::uint32_t g = 0; g < t.ghost_count(); ++g) {
      const GhostVertex ghost = t.ghosts[g];
      EXPECT_NE(ghost.owner, id);
      EXPECT_EQ(store.value().locate(t.ghost_positions[g]), ghost.owner);
      auto owner = store.value().tile(ghost.owner);
      ASSERT_TRUE(owner.ok());
      ASSERT_LT(ghost.owner_local, owner.value()->owned_count());
      using Bits = std::array<std::uint32_t, 3>;
      const Bits owner_bits = std::bit_cast<Bits>(owner.value()->owned_positions[ghost.owner_local]);
      EXPECT_EQ(owner_bits, std::bit_cast<Bits>(t.ghost_positions[g]));
    }
  }
  EXPECT_EQ(owned.size(), owned_total) << "no position is owned by two tiles";
  EXPECT_EQ(owned_total, store.value().manifest().counts.vertices);
  EXPECT_GT(ghost_total, 0u);
}

TEST(Ingest, SecondIngestOfTheSameInputIsANoOp) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 3.0);
  ASSERT_TRUE(ingest(small_options(input, dir / "w")).ok());
  const auto before = tile_bytes(dir / "w");
  // A copy of the input elsewhere is the same input: size and hash decide.
  const auto copy = dir / "copy.stl";
  std::filesystem::copy_file(input, copy);
  auto again = ingest(small_options(copy, dir / "w"));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_TRUE(again.value().already_done);
  EXPECT_EQ(tile_bytes(dir / "w"), before);
}

TEST(Ingest, RefusesAnotherInputOrOtherParameters) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  const auto other = dir / "octant.stl";
  write_demo_part(input, DemoShape::Box, 3.0);
  write_demo_part(other, DemoShape::Octant, 3.0);
  ASSERT_TRUE(ingest(small_options(input, dir / "w")).ok());
  auto refused = ingest(small_options(other, dir / "w"));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(refused.error().message.find("was made from another input"), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find("size/hash differ"), std::string::npos);
  IngestOptions o = small_options(input, dir / "w");
  o.weld_tolerance_mm = 0.01;
  auto params = ingest(o);
  ASSERT_FALSE(params.ok());
  EXPECT_NE(params.error().message.find("`weld_tolerance_mm` differ"), std::string::npos) << params.error().message;
  EXPECT_TRUE(read_manifest(dir / "w").ok()) << "a refused ingest leaves the folder as it was";
}

TEST(Ingest, RedoesAnInterruptedIngest) {
  ScratchDir dir;
  const auto input = dir / "octant.stl";
  write_demo_part(input, DemoShape::Octant, 1.0);
  ASSERT_TRUE(ingest(small_options(input, dir / "w")).ok());
  const auto before = tile_bytes(dir / "w");
  // A killed run: tiles present, a stray partial tile and a bucket file, no manifest.
  std::filesystem::remove(manifest_path(dir / "w"));
  test::write_bytes(dir / "w" / "tiles" / "000777.tile", "partial");
  std::filesystem::create_directories(dir / "w" / "tmp");
  test::write_bytes(dir / "w" / "tmp" / "000001.tri", "junk");
  auto again = ingest(small_options(input, dir / "w"));
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_FALSE(again.value().already_done);
  EXPECT_EQ(tile_bytes(dir / "w"), before);
  EXPECT_FALSE(std::filesystem::exists(dir / "w" / "tiles" / "000777.tile"));
  EXPECT_FALSE(std::filesystem::exists(dir / "w" / "tmp"));
}

TEST(Ingest, RefusesAFolderHoldingOtherFiles) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 3.0);
  std::filesystem::create_directories(dir / "w");
  test::write_bytes(dir / "w" / "notes.txt", "mine");
  auto refused = ingest(small_options(input, dir / "w"));
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("notes.txt"), std::string::npos) << refused.error().message;
  EXPECT_TRUE(std::filesystem::exists(dir / "w" / "notes.txt"));
}

TEST(Ingest, DropsAndCountsCollapsedTriangles) {
  ScratchDir dir;
  std::vector<Triangle> triangles = test::grid_triangles(40, 30);
  const std::size_t kept = triangles.size();
  triangles.push_back({{Vec3f{1, 1, 0}, Vec3f{1, 1, 0}, Vec3f{2, 1, 0}}});
  triangles.push_back({{Vec3f{3, 1, 0}, Vec3f{4, 1, 0}, Vec3f{4, 1, 0}}});
  triangles.push_back({{Vec3f{0.0f, 1, 0}, Vec3f{-0.0f, 1, 0}, Vec3f{2, 1, 0}}});  // -0 and +0 are one position
  const auto input = dir / "grid.stl";
  test::write_mesh(input, triangles, io::MeshFormat::StlBinary);
  auto report = ingest(small_options(input, dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report.value().manifest.counts.collapsed_dropped, 3u);
  EXPECT_EQ(report.value().manifest.counts.triangles, kept);
  EXPECT_EQ(exported_triangles(dir / "w", dir / "out.stl").size(), kept);
}

TEST(Ingest, WeldToleranceMergesNearCoincidentCorners) {
  ScratchDir dir;
  // Two triangles sharing an edge whose ends differ by about 1e-7 mm between the two copies.
  const std::vector<Triangle> triangles{{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}},
                                        {{Vec3f{1.0000001f, 0, 0}, Vec3f{1, 1, 0}, Vec3f{0, 1.0000001f, 0}}}};
  const auto input = dir / "pair.stl";
  test::write_mesh(input, triangles, io::MeshFormat::StlBinary);
  auto exact = ingest(small_options(input, dir / "exact"));
  ASSERT_TRUE(exact.ok()) << exact.error().message;
  EXPECT_EQ(exact.value().manifest.counts.vertices, 6u);
  IngestOptions o = small_options(input, dir / "welded");
  o.weld_tolerance_mm = 0.001;
  auto welded = ingest(o);
  ASSERT_TRUE(welded.ok()) << welded.error().message;
  EXPECT_EQ(welded.value().manifest.counts.vertices, 4u);
  EXPECT_EQ(welded.value().manifest.counts.merged_corners, 2u);
}

TEST(Ingest, NonFiniteTrianglesAreRejectedOrDroppedAndCounted) {
  ScratchDir dir;
  std::vector<Triangle> triangles = test::grid_triangles(10, 10);
  triangles.push_back({{Vec3f{std::numeric_limits<float>::quiet_NaN(), 0, 0}, Vec3f{1, 0, 0}, Vec3f{0, 1, 0}}});
  const auto input = dir / "nan.stl";
  test::write_mesh(input, triangles, io::MeshFormat::StlBinary);
  auto rejected = ingest(small_options(input, dir / "a"));
  ASSERT_FALSE(rejected.ok());
  EXPECT_EQ(rejected.error().code, ErrorCode::Malformed);
  IngestOptions o = small_options(input, dir / "b");
  o.drop_nonfinite = true;
  auto dropped = ingest(o);
  ASSERT_TRUE(dropped.ok()) << dropped.error().message;
  EXPECT_EQ(dropped.value().manifest.counts.nonfinite_dropped, 1u);
  EXPECT_EQ(dropped.value().manifest.counts.triangles, triangles.size() - 1);
}

TEST(Ingest, AnEmptyMeshGivesOneEmptyTile) {
  ScratchDir dir;
  const auto input = dir / "empty.stl";
  test::write_mesh(input, {}, io::MeshFormat::StlBinary);
  auto report = ingest(small_options(input, dir / "w"));
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_EQ(report.value().manifest.tiles.size(), 1u);
  EXPECT_TRUE(exported_triangles(dir / "w", dir / "out.stl").empty());
}

TEST(Ingest, RejectsOptionsOutOfRange) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 3.0);
  IngestOptions o = small_options(input, dir / "w");
  o.tile_triangles = 1000;
  EXPECT_EQ(ingest(o).error().code, ErrorCode::InvalidArgument);
  o = small_options(input, dir / "w");
  o.memory_budget_bytes = 1 << 20;
  EXPECT_EQ(ingest(o).error().code, ErrorCode::InvalidArgument);
  o = small_options(input, dir / "w");
  o.units = "furlong";
  EXPECT_EQ(ingest(o).error().code, ErrorCode::InvalidArgument);
  o = small_options(input, dir / "w");
  o.edge_length_mm = -1.0;
  EXPECT_EQ(ingest(o).error().code, ErrorCode::InvalidArgument);
  o = small_options(dir / "missing.stl", dir / "w");
  EXPECT_EQ(ingest(o).error().code, ErrorCode::Io);
}

TEST(Ingest, RefinedTilesAreCrackFreeWithEdgesAtMostTheTarget) {
  ScratchDir dir;
  const auto input = dir / "box.stl";
  write_demo_part(input, DemoShape::Box, 5.0);
  IngestOptions o = small_options(input, dir / "w");
  o.edge_length_mm = 1.0;
  auto report = ingest(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  EXPECT_GT(report.value().manifest.tiles.size(), 4u);
  const auto triangles = exported_triangles(dir / "w", dir / "out.stl");
  ASSERT_EQ(triangles.size(), report.value().manifest.counts.triangles);
  const Welded welded = weld_and_analyze(triangles);
  ASSERT_TRUE(welded.stats.ok()) << welded.stats.error().message;
  const auto& stats = welded.stats;
  EXPECT_TRUE(stats.value().is_closed_manifold()) << "boundary edges " << stats.value().boundary_edge_count;
  EXPECT_EQ(stats.value().euler_characteristic(), 2);
  EXPECT_LE(stats.value().edge_length_max_mm, 1.0);
  EXPECT_EQ(welded.vertices, report.value().manifest.counts.vertices);
}

TEST(Ingest, BigInputTrianglesAreRefinedInPiecesWithoutCracks) {
  // Two triangles of 0.5 mm^2 at E = 5 um: about 46 000 output triangles each, more than one refinement step
  // may make, so each is cut into pieces; the square must keep exactly its one boundary loop.
  ScratchDir dir;
  const auto input = dir / "square.stl";
  const Vec3f a{0, 0, 0}, b{1, 0, 0}, c{1, 1, 0}, d{0, 1, 0};
  const std::vector<Triangle> square{Triangle{{a, b, c}}, Triangle{{a, c, d}}};
  test::write_mesh(input, square, io::MeshFormat::StlBinary);
  auto refiner = TriangleRefiner::create({.max_edge_length_mm = 0.005});
  ASSERT_TRUE(refiner.ok());
  ASSERT_GT(refiner.value().max_output_count(square[0]), std::uint64_t{1} << 16);  // ingest's piece limit
  IngestOptions o = small_options(input, dir / "w");
  o.edge_length_mm = 0.005;
  auto report = ingest(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const auto triangles = exported_triangles(dir / "w", dir / "out.stl");
  const Welded welded = weld_and_analyze(triangles);
  ASSERT_TRUE(welded.stats.ok()) << welded.stats.error().message;
  const auto& stats = welded.stats;
  EXPECT_EQ(stats.value().boundary_loop_count, 1u);
  EXPECT_EQ(stats.value().non_manifold_edge_count, 0u);
  EXPECT_EQ(stats.value().euler_characteristic(), 1);
  EXPECT_LE(stats.value().edge_length_max_mm, 0.005);
  const double ideal = 4.0 / (std::sqrt(3.0) * 0.005 * 0.005);
  EXPECT_GT(double(triangles.size()), ideal);
  EXPECT_LT(double(triangles.size()), 1.1 * ideal);
}

}  // namespace
}  // namespace grain::streaming
