// Several grains (`--grain MASK=TEX:PX:DEPTH`) on the generated panel, split at x = 0: every region holds faces of
// one grain, each grain displaces at its own depth, the seams between the grains are no worse than the region seams
// inside one (and a hard line when asked), the result does not depend on the tiling, and the records are strict.
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <map>

#include "grain/core/demo_parts.hpp"
#include "grain/core/mask.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/label_record.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/tile_store.hpp"
#include "streaming/ingest_test_util.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/sanitizers.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

const std::string kWestHalf = "box:-1000,-1000,-1000,0,1000,1000";  // grain 1: faces whose centroid has x <= 0
constexpr double kMainDepthMm = 0.2, kWestDepthMm = 0.05;
constexpr double kFarMm = 30;  // beyond any band's reach from the border (the band spans at most 42 px of 0.4 mm)

// A second leather, unlike the first: smaller cells, another seed.
std::filesystem::path write_second_texture(const std::filesystem::path& dir) {
  ProceduralGrainOptions o;
  o.size_px = 96;
  o.pixel_pitch_mm = 0.3;
  o.cell_size_mm = 1.0;
  o.seed = 7;
  auto map = make_procedural_grain(o);
  EXPECT_TRUE(map.ok());
  const auto path = dir / "second.exr";
  EXPECT_TRUE(io::write_height_map(path, map.value()).ok());
  return path;
}

PlanOptions grains_plan(const std::filesystem::path& work, const ScratchDir& dir, bool lines) {
  PlanOptions p;
  p.work_dir = work;
  p.texture = dir / "grain256.exr";
  p.pixel_size_mm = 0.4;
  p.texture_tiles = true;  // the procedural leather tiles; the second grain is quilted tileable all the same
  p.label.grain_masks = {kWestHalf};
  p.grains = {{dir / "second.exr", 0.3, kWestDepthMm}};
  p.depth_mm = kMainDepthMm;
  p.grain_lines = lines;
  p.memory_budget_bytes = std::uint64_t{128} << 20;
  return p;
}

ApplyOptions grains_apply(const std::filesystem::path& work) {
  ApplyOptions a;
  a.work_dir = work;
  a.rule.depth_mm = kMainDepthMm;
  a.memory_budget_bytes = std::uint64_t{128} << 20;
  return a;
}

struct Folder {
  std::filesystem::path work;
  PlanRecord plan;
  ApplyReport applied;
};

Folder planned_and_applied(const ScratchDir& dir, const std::string& name, std::uint32_t tile_triangles, bool lines) {
  const auto work = dir / name;
  ingest_and_normals(dir / "panel.stl", work, tile_triangles, 2);
  auto planned = plan_quilting(grains_plan(work, dir, lines));
  EXPECT_TRUE(planned.ok()) << planned.error().message;
  auto applied = apply_displacement(grains_apply(work));
  EXPECT_TRUE(applied.ok()) << applied.error().message;
  if (!planned.ok() || !applied.ok()) return {work, {}, {}};
  return {work, planned.value().record, applied.value()};
}

// Every vertex's displaced position by its position before.
std::map<std::array<float, 3>, Vec3f> displaced_by_position(const std::filesystem::path& work) {
  std::map<std::array<float, 3>, Vec3f> out;
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto before = store.value().tile(id);
    auto after = read_tile_file(applied_tile_path(work, id));
    EXPECT_TRUE(before.ok() && after.ok());
    if (!before.ok() || !after.ok()) continue;
    for (std::uint32_t v = 0; v < before.value()->owned_count(); ++v) {
      const Vec3f p = before.value()->owned_positions[v];
      out[{p.x, p.y, p.z}] = after.value().owned_positions[v];
    }
  }
  return out;
}

class SeveralGrains : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir;
    write_demo_part(*dir_ / "panel.stl", DemoShape::Panel, test::kUnderAddressSanitizer ? 3.0 : 1.5);
    write_test_texture(dir_->path(), 256, 0.4);
    write_second_texture(dir_->path());
    blended_ = new Folder(planned_and_applied(*dir_, "blend", kMinTileTriangles, false));
  }
  static void TearDownTestSuite() {
    delete blended_;
    delete dir_;
  }
  static ScratchDir* dir_;
  static Folder* blended_;
};
ScratchDir* SeveralGrains::dir_ = nullptr;
Folder* SeveralGrains::blended_ = nullptr;

TEST_F(SeveralGrains, EveryRegionHoldsTheFacesOfOneGrain) {
  auto labels = read_regions(blended_->work);
  ASSERT_TRUE(labels.ok()) << labels.error().message;
  EXPECT_EQ(labels.value().parameters.grain_masks, std::vector<std::string>{kWestHalf});
  auto store = TileStore::open(blended_->work, 64 << 20);
  ASSERT_TRUE(store.ok());
  std::array<std::uint64_t, 2> faces{0, 0};
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    ASSERT_TRUE(tile.ok());
    const auto regions = tile.value()->triangle_attribute<std::int32_t>(kRegionStream);
    ASSERT_TRUE(regions.has_value());
    for (std::uint32_t k = 0; k < tile.value()->triangle_count(); ++k) {
      const Triangle t = tile.value()->triangle(k);
      const double x = (double(t.v[0].x) + t.v[1].x + t.v[2].x) / 3.0;
      const std::uint32_t grain = x <= 0 ? 1 : 0;
      ASSERT_EQ(labels.value().regions[static_cast<std::size_t>((*regions)[k])].grain, grain) << "x " << x;
      ++faces[grain];
    }
  }
  EXPECT_GT(faces[0], 1000u);
  EXPECT_GT(faces[1], 1000u);
  // The plan's areas per grain are the labels'.
  const PlanTotals& t = blended_->plan.totals;
  ASSERT_EQ(t.grain_area_mm2.size(), 2u);
  double area = 0;
  for (const RegionRecord& r : labels.value().regions) area += r.area_mm2;
  EXPECT_NEAR(t.grain_area_mm2[0] + t.grain_area_mm2[1], area, 1e-6 * area);
  EXPECT_GT(t.grain_area_mm2[1], 0.3 * area);
}

TEST_F(SeveralGrains, EachGrainDisplacesAtItsOwnDepth) {
  std::array<double, 2> most{0, 0};
  for (const auto& [before, after] : displaced_by_position(blended_->work)) {
    const double offset = norm(vec_cast<double>(after) - Vec3d{before[0], before[1], before[2]});
    if (std::abs(before[0]) < kFarMm) continue;
    const int grain = before[0] < 0 ? 1 : 0;
    most[grain] = std::max(most[grain], offset);
  }
  EXPECT_LE(most[1], kWestDepthMm * (1 + 1e-5));
  EXPECT_GT(most[1], 0.5 * kWestDepthMm);
  EXPECT_GT(most[0], 2 * kWestDepthMm);
  EXPECT_LE(most[0], kMainDepthMm * (1 + 1e-5));
}

TEST_F(SeveralGrains, SeamsBetweenGrainsAreNoWorseThanWithinOneAndAHardLineOnRequest) {
  const SeamExcess& blend = blended_->applied.seam_excess;
  ASSERT_GT(blend.counts.grain_border_edges, 50u);
  ASSERT_TRUE(blend.across_grains && blend.within_grain);
  EXPECT_LE(*blend.across_grains, *blend.within_grain);
  ASSERT_TRUE(blended_->plan.totals.seam_rms_across_grains_mm);
  EXPECT_GT(blended_->plan.totals.seam_edges_across_grains, 0u);

  const Folder lines = planned_and_applied(*dir_, "lines", kMinTileTriangles, true);
  EXPECT_TRUE(lines.plan.parameters.grain_lines);
  ASSERT_TRUE(lines.applied.seam_excess.across_grains);
  EXPECT_GT(*lines.applied.seam_excess.across_grains, 2 * *blend.across_grains);
  // No band of a hard-lined region takes a vertex of the other grain: where a region meets only the other grain,
  // it has no band at all.
  std::uint64_t excluded_blend = 0, excluded_lines = 0;
  for (const PlannedRegion& r : blended_->plan.regions) excluded_blend += r.excluded_vertices;
  for (const PlannedRegion& r : lines.plan.regions) excluded_lines += r.excluded_vertices;
  EXPECT_GT(excluded_lines, excluded_blend);
}

TEST_F(SeveralGrains, TheResultDoesNotDependOnTheTilingOrTheThreads) {
  const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  const Folder other = planned_and_applied(*dir_, "large_tiles", 4 * kMinTileTriangles, false);
  EXPECT_EQ(displaced_by_position(other.work), displaced_by_position(blended_->work));
}

TEST_F(SeveralGrains, ApplyKeepsTheDepthAndBaseThePlanBlendedWith) {
  ApplyOptions a = grains_apply(blended_->work);
  a.rule.depth_mm = 0.1;
  auto deeper = apply_displacement(a);
  ASSERT_FALSE(deeper.ok());
  EXPECT_NE(deeper.error().message.find("`depth_mm`"), std::string::npos) << deeper.error().message;
  a = grains_apply(blended_->work);
  a.rule.base = GrainBase::Center;
  auto centred = apply_displacement(a);
  ASSERT_FALSE(centred.ok());
  EXPECT_NE(centred.error().message.find("`base`"), std::string::npos) << centred.error().message;
}

TEST_F(SeveralGrains, AFinishedPlanIsKeptAndAnotherGrainDepthPlansAgain) {
  PlanOptions p = grains_plan(blended_->work, *dir_, false);
  auto again = plan_quilting(p);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_TRUE(again.value().already_done);
  const Folder copy = planned_and_applied(*dir_, "depth", kMinTileTriangles, false);
  p = grains_plan(copy.work, *dir_, false);
  p.grains[0].depth_mm = 0.08;
  auto replanned = plan_quilting(p);
  ASSERT_TRUE(replanned.ok()) << replanned.error().message;
  EXPECT_FALSE(replanned.value().already_done);
  EXPECT_EQ(replanned.value().record.parameters.grains[0].depth_mm, 0.08);
}

TEST_F(SeveralGrains, TheRecordsOfGrainsAreReadStrictly) {
  const Folder copy = planned_and_applied(*dir_, "strict", kMinTileTriangles, false);
  const auto plan_file = plan_path(copy.work);
  const std::string plan_text = test::read_bytes(plan_file);
  const RecordEdit plan_edits[] = {
      {"\"file\": \"plan_texture_1.f32\"", "\"file\": \"plan_texture_2.f32\"", "grain_textures[0].file"},
      {"\"grain\": 1,", "\"grain\": 2,", ".grain"},
      {"\"depth_mm\": 0.05", "\"depth_mm\": -1", "parameters.grains[0]"},
      {"\"grain_textures\": [", "\"grain_textures\": [{},", "grain_textures"}};
  expect_each_edit_refused(plan_file, plan_text, plan_edits, plan_file.string(),
                           [&] { return read_plan(copy.work); });
  const auto regions_file = regions_path(copy.work);
  const std::string regions_text = test::read_bytes(regions_file);
  const RecordEdit region_edits[] = {{"\"grain\": 1,", "\"grain\": 2,", ".grain"},
                                     {"\"grain_masks\": [", "\"grain_masks\": [3,", "grain_masks"}};
  expect_each_edit_refused(regions_file, regions_text, region_edits, regions_file.string(),
                           [&] { return read_regions(copy.work); });
  // A grain's tiled texture that is not the plan's is refused by apply, naming the file.
  test::write_bytes(regions_file, regions_text);
  test::write_bytes(plan_file, plan_text);
  const auto texture_file = plan_texture_path(copy.work, 1);
  std::string bytes = test::read_bytes(texture_file);
  bytes[bytes.size() - 3] ^= 0x40;
  test::write_bytes(texture_file, bytes);
  auto plan = read_plan(copy.work);
  ASSERT_TRUE(plan.ok());
  auto texture = read_plan_texture(copy.work, plan.value(), 1);
  ASSERT_FALSE(texture.ok());
  EXPECT_NE(texture.error().message.find(texture_file.string()), std::string::npos) << texture.error().message;
}

TEST(GrainSpec, ParsesMaskTexturePixelAndDepth) {
  auto g = parse_grain_spec("box:0,0,0,1,1,1=leather.exr:0.05:0.12", "--grain");
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g.value().mask, "box:0,0,0,1,1,1");
  EXPECT_EQ(g.value().texture, "leather.exr");
  EXPECT_EQ(g.value().pixel_size_mm, 0.05);
  EXPECT_EQ(g.value().depth_mm, 0.12);
  auto scan = parse_grain_spec("group:A-surface=plaque.x3p:file:scan", "--grain");
  ASSERT_TRUE(scan.ok()) << scan.error().message;
  EXPECT_EQ(scan.value().mask, "group:A-surface");
  EXPECT_EQ(scan.value().pixel_size_mm, 0);
  EXPECT_FALSE(scan.value().depth_mm);
  for (const char* bad : {"leather.exr:0.05:0.12", "box:0,0,0,1,1,1=:0.05:0.1", "top.stl=a.exr:0:0.1",
                          "top.stl=a.exr:0.05:-1", "top.stl=a.exr:0.05", "box:1,0,0,0,1,1=a.exr:0.05:0.1"}) {
    auto r = parse_grain_spec(bad, "--grain");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.error().message.find("--grain"), std::string::npos) << r.error().message;
  }
}

}  // namespace
}  // namespace grain::streaming
