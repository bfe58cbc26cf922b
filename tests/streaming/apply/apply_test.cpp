// The apply stage and merge: exact displacement on a flat plate, the draft limit on vertical and 3° walls, watertight
// outputs of closed parts (our weld and OpenMesh's reader) and open ones that keep their boundary, ghosts equal to
// their owners, the same bytes at any thread count, the same triangles at any tile size or range split, resuming,
// PLY attributes and refusals.
#include "grain/streaming/apply.hpp"
#include "grain/streaming/merge.hpp"

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <cmath>
#include <numbers>

#include "grain/core/mesh_analysis.hpp"
#include "grain/core/mesh_welder.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/work_folder.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

constexpr double kPixelMm = 0.2;

// Ingest (small tiles), normals, a plan on coarse bins: a folder ready for apply.
void prepare(const std::filesystem::path& input, const std::filesystem::path& work,
             const std::filesystem::path& texture, std::uint32_t tile_triangles = kMinTileTriangles) {
  ingest_and_normals(input, work, tile_triangles);
  PlanOptions o;
  o.work_dir = work;
  o.texture = texture;
  o.pixel_size_mm = kPixelMm;
  auto bins = parse_bin_spec("latlong:4x8");
  ASSERT_TRUE(bins.ok());
  o.label.bins = bins.value();
  o.loops = 7;
  o.blend_loops = 2;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  auto planned = plan_quilting(o);
  ASSERT_TRUE(planned.ok()) << planned.error().message;
}

ApplyOptions apply_options(const std::filesystem::path& work, double depth, std::optional<double> draft_rule) {
  ApplyOptions o;
  o.work_dir = work;
  o.rule.depth_mm = depth;
  o.rule.draft_deg_per_mm = draft_rule;
  o.memory_budget_bytes = kMinApplyMemoryBytes;
  return o;
}

ApplyReport apply(const ApplyOptions& o, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  auto report = apply_displacement(o);
  EXPECT_TRUE(report.ok()) << report.error().message;
  return report.ok() ? report.value() : ApplyReport{};
}

MergeReport merge(const std::filesystem::path& work, const std::filesystem::path& output) {
  MergeOptions o;
  o.work_dir = work;
  o.output = output;
  auto format = export_format_for(output);
  EXPECT_TRUE(format.ok());
  o.format = format.value();
  auto report = merge_applied(o);
  EXPECT_TRUE(report.ok()) << report.error().message;
  return report.ok() ? report.value() : MergeReport{};
}

Tile read_applied(const std::filesystem::path& work, TileId id) {
  auto tile = read_tile_file(applied_tile_path(work, id));
  EXPECT_TRUE(tile.ok()) << tile.error().message;
  return tile.ok() ? std::move(tile).value() : Tile{};
}

// Each owned vertex of the planned folder with its displaced copy, and the plan's height there.
struct VertexSample {
  Vec3f before, after, normal;
  double height = 0;
  float offset = 0;
};

std::vector<VertexSample> samples(const std::filesystem::path& work) {
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  auto plan = read_plan(work);
  EXPECT_TRUE(plan.ok());
  auto texture = read_plan_texture(work, plan.value());
  EXPECT_TRUE(texture.ok()) << texture.error().message;
  std::vector<VertexSample> out;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto loaded = store.value().tile(id);
    const Tile& t = *loaded.value();
    const Tile d = read_applied(work, id);
    const auto normals = t.vertex_attribute<Vec3f>(kSmoothedNormalStream);
    const auto regions = t.vertex_attribute<std::int32_t>(kPlanRegionStream);
    const auto overrides = t.sparse_vertex_attribute(kHeightOverrideStream);
    const auto offsets = d.vertex_attribute<float>(kDisplacementStream);
    EXPECT_TRUE(normals && regions && overrides && offsets);
    std::vector<std::optional<float>> override_of(t.owned_count());
    for (const IndexedFloat& e : *overrides) override_of[e.index] = e.value;
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      const double h = plan_height(plan.value(), texture.value(), static_cast<std::uint32_t>((*regions)[v]),
                                   override_of[v], t.owned_positions[v]);
      out.push_back({t.owned_positions[v], d.owned_positions[v], (*normals)[v], h, (*offsets)[v]});
    }
  }
  return out;
}

class ApplyParts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir();
    texture_ = write_test_texture(dir_->path(), 256, kPixelMm);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::filesystem::path path(const std::string& name) { return dir_->path() / name; }
  static ScratchDir* dir_;
  static std::filesystem::path texture_;
};
ScratchDir* ApplyParts::dir_ = nullptr;
std::filesystem::path ApplyParts::texture_;

TEST_F(ApplyParts, OnAFlatPlateEveryVertexSitsExactlyDepthTimesHeightMinusBaseAbove) {
  write_stl(path("plate.stl"), flat_grid(48, 40, 0.5f));
  prepare(path("plate.stl"), path("plate"), texture_);
  for (const GrainBase base : {GrainBase::Raise, GrainBase::Center}) {
    ApplyOptions o = apply_options(path("plate"), 0.2, std::nullopt);
    o.rule.base = base;
    const ApplyReport r = apply(o);
    EXPECT_EQ(r.tiles_already_done, 0u);
    const double b = grain_base_value(base);
    double worst = 0, sum = 0;
    const std::vector<VertexSample> all = samples(path("plate"));
    for (const VertexSample& s : all) {
      ASSERT_EQ(s.normal, (Vec3f{0, 0, 1}));
      EXPECT_EQ(s.after.x, s.before.x);
      EXPECT_EQ(s.after.y, s.before.y);
      worst = std::max(worst, std::abs(static_cast<double>(s.after.z) - 0.2 * (s.height - b)));
      sum += 0.2 * (s.height - b);
    }
    EXPECT_LT(worst, 1e-7);  // float rounding of the result only
    EXPECT_EQ(r.figures.vertices, all.size());
    EXPECT_NEAR(r.figures.offset_mean_mm(), sum / static_cast<double>(all.size()), 1e-7);
    EXPECT_EQ(r.figures.reduced_vertices, 0u);
  }
}

TEST_F(ApplyParts, OnThePanelTheMeanOffsetIsTheTexturesMeanTimesTheDepth) {
  write_demo_part(path("panel.stl"), DemoShape::Panel, 1.0);
  prepare(path("panel.stl"), path("panel"), texture_);
  const ApplyReport r = apply(apply_options(path("panel"), 0.1, std::nullopt));
  auto texture = io::read_height_map(texture_);
  ASSERT_TRUE(texture.ok());
  double sum = 0;
  for (const float h : texture.value().map.samples()) sum += h;
  const double mean = sum / static_cast<double>(texture.value().map.pixel_count());
  EXPECT_NEAR(r.figures.offset_mean_mm(), 0.1 * mean, 0.02 * 0.1 * mean);
}

TEST_F(ApplyParts, InvertUsesOneMinusTheHeight) {
  write_stl(path("plate_i.stl"), flat_grid(20, 20, 0.5f));
  prepare(path("plate_i.stl"), path("plate_i"), texture_);
  ApplyOptions o = apply_options(path("plate_i"), 0.1, std::nullopt);
  o.rule.invert = true;
  apply(o);
  for (const VertexSample& s : samples(path("plate_i"))) EXPECT_NEAR(s.after.z, 0.1 * (1.0 - s.height), 1e-7);
}

TEST_F(ApplyParts, ABoxGetsNoDepthOnItsVerticalWallsAndFullDepthOnTop) {
  write_demo_part(path("box.stl"), DemoShape::Box, 1.0);
  prepare(path("box.stl"), path("box"), texture_);
  const ApplyReport r = apply(apply_options(path("box"), 0.1, kDefaultDraftDegPerMm));
  std::uint64_t walls = 0, near_walls = 0, tops = 0;
  for (const VertexSample& s : samples(path("box"))) {
    const double nz = std::abs(static_cast<double>(s.normal.z));
    if (nz == 0) {
      ++walls;
      EXPECT_EQ(s.offset, 0.0f) << "a vertical wall vertex moved";
      EXPECT_EQ(s.after, s.before);
    } else if (nz < 1e-3) {
      ++near_walls;  // draft asin(nz): at most 0.057°, so at most 0.001 mm
      EXPECT_LE(std::abs(s.offset), std::asin(nz) * 180 / std::numbers::pi / 60 + 1e-9);
    } else if (nz > 1 - 1e-9) {
      ++tops;
      EXPECT_NEAR(s.offset, 0.1 * s.height, 1e-6);
    }
  }
  EXPECT_GT(walls, 50u);  // beyond the smoothing's reach of the fillets
  EXPECT_GT(walls + near_walls, 1000u);
  EXPECT_GT(tops, 1000u);
  EXPECT_GT(r.figures.reduced_area_mm2, 0.3 * r.figures.area_mm2);  // the walls are 4200 of 10 800 mm² ...
  EXPECT_LT(r.figures.reduced_area_mm2, 0.7 * r.figures.area_mm2);  // ... plus part of the fillets
}

// A plate tilted 3° off the ejection direction: its normal is (cos 3°, 0, sin 3°).
std::vector<Triangle> draft_wall(double draft_deg) {
  const double a = draft_deg * std::numbers::pi / 180.0;
  std::vector<Triangle> out = flat_grid(40, 40, 0.5f);
  for (Triangle& t : out) {
    for (Vec3f& p : t.v) {
      // (x, y) on the plate -> y along (0, 1, 0), x along (-sin a, 0, cos a)
      p = vec_cast<float>(Vec3d{-std::sin(a) * p.x, p.y, std::cos(a) * p.x});
    }
    std::swap(t.v[1], t.v[2]);  // keep the normal on the +x side
  }
  return out;
}

TEST_F(ApplyParts, AThreeDegreeWallGetsAtMostThreeSixtiethsOfAMillimetre) {
  write_stl(path("wall.stl"), draft_wall(3.0));
  prepare(path("wall.stl"), path("wall"), texture_);
  const ApplyReport r = apply(apply_options(path("wall"), 0.2, kDefaultDraftDegPerMm));
  double largest = 0;
  for (const VertexSample& s : samples(path("wall"))) {
    EXPECT_NEAR(s.normal.z, std::sin(3.0 * std::numbers::pi / 180.0), 1e-5);
    EXPECT_LE(s.offset, 3.0 / 60.0 + 1e-6);
    EXPECT_NEAR(s.offset, 3.0 / 60.0 * s.height, 1e-4);
    largest = std::max(largest, static_cast<double>(s.offset));
  }
  EXPECT_GT(largest, 0.9 * 3.0 / 60.0);  // the texture reaches near 1 somewhere
  EXPECT_EQ(r.figures.reduced_vertices, r.figures.vertices);
  EXPECT_NEAR(r.figures.reduced_area_mm2, r.figures.area_mm2, 1e-9 * r.figures.area_mm2);
  // With the rule off, the full 0.2 mm.
  const ApplyReport off = apply(apply_options(path("wall"), 0.2, std::nullopt));
  EXPECT_GT(off.figures.offset_max_mm, 0.15);
  EXPECT_EQ(off.figures.reduced_vertices, 0u);
}

// Every ghost of every displaced tile is a bitwise copy of its owner's displaced vertex.
void expect_ghosts_match_owners(const std::filesystem::path& work, std::uint32_t tiles) {
  std::vector<Tile> applied;
  for (TileId id = 0; id < tiles; ++id) applied.push_back(read_applied(work, id));
  std::uint64_t ghosts = 0;
  for (const Tile& t : applied) {
    for (std::uint32_t g = 0; g < t.ghost_count(); ++g) {
      const Vec3f owner = applied[t.ghosts[g].owner].owned_positions[t.ghosts[g].owner_local];
      using Bits = std::array<std::uint32_t, 3>;
      ASSERT_EQ(std::bit_cast<Bits>(t.ghost_positions[g]), std::bit_cast<Bits>(owner));
      ++ghosts;
    }
  }
  EXPECT_GT(ghosts, 0u);
}

MeshStatistics weld_and_analyze(const std::filesystem::path& stl) {
  auto soup = test::read_all_triangles(stl);
  EXPECT_TRUE(soup.ok());
  const test::IndexedMesh mesh = test::index_triangles(soup.value());
  auto stats = analyze_mesh(mesh.vertices, mesh.faces);
  EXPECT_TRUE(stats.ok());
  return stats.ok() ? stats.value() : MeshStatistics{};
}

// OpenMesh's reader welds an STL by position and refuses faces that would make an edge non-manifold.
void expect_openmesh_closed(const std::filesystem::path& stl, std::uint64_t triangles) {
  OpenMesh::TriMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, stl.string(), options));
  EXPECT_EQ(mesh.n_faces(), triangles);
  std::uint64_t boundary = 0;
  for (const auto h : mesh.halfedges()) boundary += mesh.is_boundary(h) ? 1 : 0;
  EXPECT_EQ(boundary, 0u);
}

TEST_F(ApplyParts, AClosedBoxStaysClosedAndManifoldAndGhostsMatchTheirOwners) {
  write_demo_part(path("box2.stl"), DemoShape::Box, 1.5);
  prepare(path("box2.stl"), path("box2"), texture_);
  apply(apply_options(path("box2"), 0.1, kDefaultDraftDegPerMm));
  auto store = TileStore::open(path("box2"), 64 << 20);
  ASSERT_TRUE(store.ok());
  ASSERT_GT(store.value().tile_count(), 4u);
  EXPECT_TRUE(store.value().manifest().is_stage_done(std::string(kApplyStage)));
  expect_ghosts_match_owners(path("box2"), store.value().tile_count());
  const MergeReport m = merge(path("box2"), path("box2_out.stl"));
  const MeshStatistics s = weld_and_analyze(path("box2_out.stl"));
  EXPECT_EQ(s.triangle_count, m.written.triangles);
  EXPECT_EQ(s.vertex_count, store.value().manifest().counts.vertices);
  EXPECT_TRUE(s.is_closed_manifold());
  EXPECT_EQ(s.euler_characteristic(), 2);
  expect_openmesh_closed(path("box2_out.stl"), m.written.triangles);
}

TEST_F(ApplyParts, AnOpenPlateKeepsExactlyItsBoundary) {
  write_stl(path("open.stl"), flat_grid(30, 24, 0.5f));
  prepare(path("open.stl"), path("open"), texture_);
  apply(apply_options(path("open"), 0.1, std::nullopt));
  merge(path("open"), path("open_out.stl"));
  const MeshStatistics before = weld_and_analyze(path("open.stl"));
  const MeshStatistics after = weld_and_analyze(path("open_out.stl"));
  EXPECT_EQ(after.boundary_edge_count, before.boundary_edge_count);
  EXPECT_EQ(after.boundary_loop_count, 1u);
  EXPECT_EQ(after.non_manifold_edge_count, 0u);
  EXPECT_EQ(after.vertex_count, before.vertex_count);
}

std::vector<Triangle> sorted_triangles(const std::filesystem::path& stl) {
  auto soup = test::read_all_triangles(stl);
  EXPECT_TRUE(soup.ok());
  std::vector<Triangle> out = soup.value();
  // A triangle's corners rotated so the smallest (by bits) comes first, then the list sorted.
  const auto key = [](Vec3f p) { return std::bit_cast<std::array<std::uint32_t, 3>>(p); };
  for (Triangle& t : out) {
    const auto first = std::min_element(t.v.begin(), t.v.end(), [&](Vec3f a, Vec3f b) { return key(a) < key(b); });
    std::rotate(t.v.begin(), first, t.v.end());
  }
  std::sort(out.begin(), out.end(), [&](const Triangle& a, const Triangle& b) {
    for (int i = 0; i < 3; ++i) {
      if (key(a.v[i]) != key(b.v[i])) return key(a.v[i]) < key(b.v[i]);
    }
    return false;
  });
  return out;
}

TEST_F(ApplyParts, SameBytesAtAnyThreadCountSameTrianglesAtAnyTileSizeOrRangeSplit) {
  write_demo_part(path("oct.stl"), DemoShape::Octant, 0.8);
  prepare(path("oct.stl"), path("oct_small"), texture_);
  prepare(path("oct.stl"), path("oct_one"), texture_, kMaxTileTriangles);
  apply(apply_options(path("oct_small"), 0.1, kDefaultDraftDegPerMm), 1);
  merge(path("oct_small"), path("oct_1.stl"));
  apply(apply_options(path("oct_small"), 0.15, kDefaultDraftDegPerMm), 2);  // other parameters: all redone
  apply(apply_options(path("oct_small"), 0.1, kDefaultDraftDegPerMm), 2);
  merge(path("oct_small"), path("oct_2.stl"));
  EXPECT_EQ(test::read_bytes(path("oct_1.stl")), test::read_bytes(path("oct_2.stl")));
  apply(apply_options(path("oct_one"), 0.1, kDefaultDraftDegPerMm));
  merge(path("oct_one"), path("oct_one.stl"));
  EXPECT_EQ(sorted_triangles(path("oct_1.stl")), sorted_triangles(path("oct_one.stl")));
  // Ranges as separate jobs into a fresh folder give the same file.
  prepare(path("oct.stl"), path("oct_split"), texture_);
  auto store = TileStore::open(path("oct_split"), 64 << 20);
  ASSERT_TRUE(store.ok());
  const TileId tiles = store.value().tile_count();
  ASSERT_GE(tiles, 3u);
  ApplyOptions first = apply_options(path("oct_split"), 0.1, kDefaultDraftDegPerMm);
  first.tiles = TileRange{0, tiles / 2};
  EXPECT_EQ(apply(first).tiles_applied, tiles / 2 + 1);
  MergeOptions early;
  early.work_dir = path("oct_split");
  early.output = path("oct_early.stl");
  auto refused = merge_applied(early);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("not applied"), std::string::npos) << refused.error().message;
  EXPECT_EQ(refused.error().missing_stage, kApplyStage);
  EXPECT_FALSE(std::filesystem::exists(path("oct_early.stl")));
  ApplyOptions rest = first;
  rest.tiles = TileRange{tiles / 2 + 1, tiles - 1};
  apply(rest);
  const ApplyReport all = apply(apply_options(path("oct_split"), 0.1, kDefaultDraftDegPerMm));
  EXPECT_EQ(all.tiles_applied, 0u);
  EXPECT_EQ(all.tiles_already_done, tiles);
  merge(path("oct_split"), path("oct_split.stl"));
  EXPECT_EQ(test::read_bytes(path("oct_1.stl")), test::read_bytes(path("oct_split.stl")));
}

TEST_F(ApplyParts, PlyCarriesTheHeightAndRegionAttributes) {
  write_stl(path("ply.stl"), flat_grid(16, 16, 0.5f));
  prepare(path("ply.stl"), path("ply"), texture_);
  const ApplyReport r = apply(apply_options(path("ply"), 0.1, std::nullopt));
  MergeOptions o;
  o.work_dir = path("ply");
  o.output = path("ply_out.ply");
  o.format = ExportFormat::Ply;
  o.height_attribute = o.region_attribute = true;
  auto m = merge_applied(o);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_EQ(m.value().written.vertices, r.figures.vertices);
  const std::string bytes = test::read_bytes(path("ply_out.ply"));
  EXPECT_NE(bytes.find("property float height\n"), std::string::npos);
  EXPECT_NE(bytes.find("property int region\n"), std::string::npos);
  OpenMesh::TriMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, path("ply_out.ply").string(), options));
  EXPECT_EQ(mesh.n_faces(), m.value().written.triangles);
  // STL cannot carry them, and nothing is written.
  o.output = path("ply_out.stl");
  o.format = ExportFormat::Stl;
  auto refused = merge_applied(o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(path("ply_out.stl")));
}

TEST_F(ApplyParts, RefusesBadOptionsAnUnplannedFolderAndAnotherTexture) {
  write_stl(path("bad.stl"), flat_grid(8, 8, 0.5f));
  ingest_and_normals(path("bad.stl"), path("bad"));
  auto unplanned = apply_displacement(apply_options(path("bad"), 0.1, std::nullopt));
  ASSERT_FALSE(unplanned.ok());
  EXPECT_NE(unplanned.error().message.find("the plan stage has not finished"), std::string::npos);
  EXPECT_EQ(unplanned.error().missing_stage, kPlanStage);
  prepare(path("bad.stl"), path("bad_planned"), texture_);
  for (const double depth : {0.0, -1.0, std::nan("")}) {
    auto r = apply_displacement(apply_options(path("bad_planned"), depth, std::nullopt));
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("`depth_mm`"), std::string::npos);
  }
  auto rule = apply_displacement(apply_options(path("bad_planned"), 0.1, -5.0));
  ASSERT_FALSE(rule.ok());
  EXPECT_NE(rule.error().message.find("`draft_deg_per_mm`"), std::string::npos);
  ApplyOptions range = apply_options(path("bad_planned"), 0.1, std::nullopt);
  range.tiles = TileRange{0, 999};
  auto beyond = apply_displacement(range);
  ASSERT_FALSE(beyond.ok());
  EXPECT_NE(beyond.error().message.find("`tiles`"), std::string::npos);
  // Another image than the plan's.
  auto other = HeightMap::create(256, 256, kPixelMm, 0.5f);
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE(io::write_height_map(path("other.exr"), other.value()).ok());
  ApplyOptions moved = apply_options(path("bad_planned"), 0.1, std::nullopt);
  moved.texture = path("other.exr");
  auto wrong = apply_displacement(moved);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().code, ErrorCode::Malformed);
  EXPECT_NE(wrong.error().message.find("other.exr"), std::string::npos);
}

TEST_F(ApplyParts, TheTileRecordsAreReadStrictlyNamingTheFileAndKeyAndABrokenOneIsRedone) {
  write_stl(path("strict.stl"), flat_grid(8, 8, 0.5f));
  prepare(path("strict.stl"), path("strict"), texture_);
  apply(apply_options(path("strict"), 0.1, std::nullopt));
  const std::filesystem::path record = applied_tile_path(path("strict"), 0).replace_extension(".json");
  const std::string good = test::read_bytes(record);
  ASSERT_TRUE(read_applied_record(path("strict"), 0).ok());
  // Each edit breaks one key; the reader must refuse it and name the key (the corpus of malformed records).
  const RecordEdit edits[] = {{"\"version\": 5", "\"version\": 7", "version"},
                              {"\"tile\": 0", "\"tile\": 3", "tile"},
                              {"\"plan_hash\": \"", "\"plan_hash\": \"q", "plan_hash"},
                              {"\"base\": \"", "\"base\": \"x", "base"},
                              {"\"eject\": [", "\"eject\": [1, ", "eject"},
                              {"\"vertices\": ", "\"vertices\": -", "vertices"},
                              {"\"offset_sum_mm\": ", "\"offset_sum_mm\": \"x\", \"y\": ", "offset_sum_mm"},
                              {"\"invert\": ", "\"invert\": 0, \"x\": ", "invert"},
                              {"\"border_edges\": ", "\"border_edges\": -", "border_edges"},
                              {"\"seam\": {", "\"seam\": 3, \"s\": {", "seam"},
                              {"\"elements_hash\": \"", "\"elements_hash\": \"q", "elements_hash"},
                              {"\"element_blend\": \"", "\"element_blend\": \"x", "element_blend"},
                              {"\"element_vertices\": ", "\"element_vertices\": -", "element_vertices"},
                              {"{", "[", "invalid JSON"}};
  expect_each_edit_refused(record, good, edits, "000000.json", [&] { return read_applied_record(path("strict"), 0); });
  // A broken record means the tile is not done: apply does it again.
  const ApplyReport again = apply(apply_options(path("strict"), 0.1, std::nullopt));
  EXPECT_EQ(again.tiles_applied, 1u);
  EXPECT_EQ(test::read_bytes(record), good);
}

TEST(TileRangeText, ParsesRangesAndSingleIdsAndRefusesTheRest) {
  auto r = parse_tile_range("3-17");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value().first, 3u);
  EXPECT_EQ(r.value().last, 17u);
  auto one = parse_tile_range("5");
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one.value().first, 5u);
  EXPECT_EQ(one.value().last, 5u);
  for (const char* bad : {"", "-", "5-", "-3", "9-2", "a-b", "1-2-3", "1 - 2"}) {
    EXPECT_FALSE(parse_tile_range(bad).ok()) << bad;
  }
}

TEST(TilePartText, PartsCoverEveryTileOnceInOrderAndSomeAreEmptyWhenTheyOutnumberTheTiles) {
  auto part = parse_tile_part("2/5");
  ASSERT_TRUE(part.ok());
  EXPECT_EQ(part.value().index, 2u);
  EXPECT_EQ(part.value().count, 5u);
  for (const char* bad : {"", "/", "3/3", "4/2", "1/", "/4", "a/b", "1/2/3", "-1/4", "1-2"}) {
    EXPECT_FALSE(parse_tile_part(bad).ok()) << bad;
  }
  for (std::uint32_t tiles : {1u, 3u, 7u, 64u, 4000000000u}) {
    for (std::uint32_t count : {1u, 2u, 5u, 9u}) {
      std::uint64_t next = 0, empty = 0;
      for (std::uint32_t k = 0; k < count; ++k) {
        const auto range = tiles_of_part({k, count}, tiles);
        if (!range) {
          ++empty;
          continue;
        }
        EXPECT_EQ(range->first, next) << k << "/" << count << " of " << tiles;
        EXPECT_LE(range->last - range->first, tiles / count) << "as equal as can be";
        next = std::uint64_t{range->last} + 1;
      }
      EXPECT_EQ(next, tiles) << count << " parts of " << tiles;
      EXPECT_EQ(empty, count > tiles ? count - tiles : 0u);
    }
  }
}

// The crease field is found once and kept in the folder (so each task of a split apply reads it, not the whole mesh);
// a damaged, truncated or foreign file is found anew: the displaced tiles and their records stay the same bytes.
TEST_F(ApplyParts, AKeptCreaseFieldGivesTheSameTilesAndADamagedOneIsFoundAnew) {
  write_demo_part(path("kept.stl"), DemoShape::Box, 2.0);
  const std::filesystem::path work = path("kept");
  prepare(path("kept.stl"), work, texture_);
  apply(apply_options(work, 0.1, std::nullopt));
  const std::filesystem::path kept = crease_field_path(work);
  ASSERT_TRUE(std::filesystem::exists(kept));
  const std::string field = test::read_bytes(kept);
  std::vector<std::string> reference;
  auto store = TileStore::open(work, 16 << 20);
  ASSERT_TRUE(store.ok());
  const auto applied_files = [&] {
    std::vector<std::string> files;
    for (TileId id = 0; id < store.value().tile_count(); ++id) {
      files.push_back(test::read_bytes(applied_tile_path(work, id)));
      files.push_back(test::read_bytes(applied_dir(work) / (tile_number(id) + ".json")));
    }
    return files;
  };
  reference = applied_files();
  std::string damaged = field;
  damaged[damaged.size() / 2] ^= 0x10;
  for (const std::string& bytes : {field, damaged, field.substr(0, field.size() - 9), std::string("GRCF")}) {
    std::filesystem::remove_all(applied_dir(work));
    test::write_bytes(kept, bytes);
    apply(apply_options(work, 0.1, std::nullopt));
    EXPECT_EQ(applied_files(), reference) << bytes.size() << " bytes of crease field";
    EXPECT_EQ(test::read_bytes(kept), field) << "found anew and written back";
  }
}

// What analyze_mesh gives of `output` welded by exact position, beside check_merged_output's figures.
void expect_check_matches_the_weld(const std::filesystem::path& work, const std::filesystem::path& output) {
  auto checked = check_merged_output({.work_dir = work, .output = output, .memory_budget_bytes = kMinApplyMemoryBytes,
                                      .on_progress = {}, .is_cancelled = {}});
  ASSERT_TRUE(checked.ok()) << checked.error().message;
  auto soup = test::read_all_triangles(output);
  ASSERT_TRUE(soup.ok());
  auto welder = MeshWelder::create({});
  ASSERT_TRUE(welder.ok());
  ASSERT_TRUE(welder.value().add(soup.value()).ok());
  const WeldedMesh mesh = welder.value().release();
  auto weld = analyze_mesh(mesh.positions, mesh.triangles);
  ASSERT_TRUE(weld.ok());
  const MeshStatistics& c = checked.value();
  const MeshStatistics& w = weld.value();
  EXPECT_EQ(c.triangle_count, w.triangle_count);
  EXPECT_EQ(c.vertex_count, w.vertex_count);
  EXPECT_EQ(c.edge_count, w.edge_count);
  EXPECT_EQ(c.boundary_edge_count, w.boundary_edge_count);
  EXPECT_EQ(c.non_manifold_edge_count, w.non_manifold_edge_count);
  EXPECT_EQ(c.orientation_inconsistent_edge_count, w.orientation_inconsistent_edge_count);
  EXPECT_EQ(c.boundary_loop_count, w.boundary_loop_count);
  EXPECT_EQ(c.component_count, w.component_count);
  EXPECT_EQ(c.collapsed_triangle_count, w.collapsed_triangle_count);
}

// run --check's out-of-core check measures the merged file as its in-memory weld does: on an open panel, on the
// closed box, and once two vertices of different tiles are moved onto one position (a weld the tiles' numbers do not
// know); a ghost away from its owner, a truncated file and a changed triangle are refused.
TEST_F(ApplyParts, TheOutOfCoreCheckMeasuresTheMergedFileAsItsWeldDoes) {
  write_demo_part(path("check_panel.stl"), DemoShape::Panel, 2.0);
  write_demo_part(path("check_box.stl"), DemoShape::Box, 2.0);
  for (const char* name : {"check_panel", "check_box"}) {
    const std::filesystem::path work = path(name);
    prepare(path(std::string(name) + ".stl"), work, texture_);
    apply(apply_options(work, 0.1, std::nullopt));
    merge(work, path(std::string(name) + "_out.stl"));
    expect_check_matches_the_weld(work, path(std::string(name) + "_out.stl"));
  }
  // The panel's vertex 0 of the last tile onto tile 0's vertex 0, with every ghost copy of it.
  const std::filesystem::path work = path("check_panel");
  auto store = TileStore::open(work, 16 << 20);
  ASSERT_TRUE(store.ok());
  const TileId last = store.value().tile_count() - 1;
  ASSERT_GT(last, 0u);
  const Vec3f target = read_applied(work, 0).owned_positions[0];
  for (TileId id = 0; id <= last; ++id) {
    Tile t = read_applied(work, id);
    if (id == last) t.owned_positions[0] = target;
    for (std::uint32_t g = 0; g < t.ghost_count(); ++g) {
      if (t.ghosts[g].owner == last && t.ghosts[g].owner_local == 0) t.ghost_positions[g] = target;
    }
    ASSERT_TRUE(write_tile_file(applied_tile_path(work, id), t).ok());
  }
  merge(work, path("moved.stl"));
  expect_check_matches_the_weld(work, path("moved.stl"));
  auto moved = check_merged_output({.work_dir = work, .output = path("moved.stl"),
                                    .memory_budget_bytes = kMinApplyMemoryBytes, .on_progress = {},
                                    .is_cancelled = {}});
  ASSERT_TRUE(moved.ok());
  EXPECT_EQ(moved.value().vertex_count + 1, store.value().manifest().counts.vertices);

  const auto refused = [&](const std::filesystem::path& output, const std::string& says) {
    auto r = check_merged_output({.work_dir = work, .output = output, .memory_budget_bytes = kMinApplyMemoryBytes,
                                  .on_progress = {}, .is_cancelled = {}});
    ASSERT_FALSE(r.ok()) << says;
    EXPECT_EQ(r.error().code, ErrorCode::Malformed);
    EXPECT_NE(r.error().message.find(says), std::string::npos) << r.error().message;
  };
  std::string bytes = test::read_bytes(path("moved.stl"));
  std::string shorter = bytes.substr(0, bytes.size() - 50);
  const std::uint32_t fewer = static_cast<std::uint32_t>((shorter.size() - 84) / 50);
  std::memcpy(shorter.data() + 80, &fewer, 4);
  test::write_bytes(path("short.stl"), shorter);
  refused(path("short.stl"), "ends after");
  bytes[84 + 12 + 3] ^= 0x40;  // the first triangle's first corner's x
  test::write_bytes(path("changed.stl"), bytes);
  refused(path("changed.stl"), "triangle 0 is not tile 0's triangle 0");
  Tile t = read_applied(work, 1);
  ASSERT_GT(t.ghost_count(), 0u);
  t.ghost_positions[0].z += 1.0f;
  ASSERT_TRUE(write_tile_file(applied_tile_path(work, 1), t).ok());
  refused(path("moved.stl"), "is not at its owner's position");
}

// Real closed parts from ../shared/data: the grained output welds closed and manifold, as the input does.
TEST_F(ApplyParts, RealClosedPartsStayClosed) {
  for (const char* name : {"bwb_ascii.stl", "fandisk.obj"}) {
    const auto input = test::shared_data_file(std::string("meshes/") + name);
    if (!input) GTEST_SKIP() << "../shared/data is not here";
    const std::filesystem::path work = path(std::string("real_") + name);
    prepare(*input, work, texture_);
    apply(apply_options(work, 0.1, kDefaultDraftDegPerMm));
    const std::filesystem::path out = path(std::string("real_") + name + ".stl");
    const MergeReport m = merge(work, out);
    const MeshStatistics s = weld_and_analyze(out);
    EXPECT_EQ(s.boundary_edge_count, 0u) << name;
    EXPECT_EQ(s.non_manifold_edge_count, 0u) << name;
    expect_openmesh_closed(out, m.written.triangles);
  }
}

}  // namespace
}  // namespace grain::streaming
