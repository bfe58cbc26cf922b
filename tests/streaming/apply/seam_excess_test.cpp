// seam_excess of the apply stage: about 1 on a single-region plate (nothing but the texture), larger at the region
// borders with a hard cut than with the graph cut, the box's sharp edges left out, and the same counts at any
// thread count and tile size (the crease field and the edge ownership cross tile borders).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "grain/streaming/apply.hpp"
#include "grain/streaming/plan.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

constexpr double kPixelMm = 0.2;

// Ingest (refined to `edge_mm` when given), normals, a plan on coarse bins with `seam`: ready for apply.
void prepare(const std::filesystem::path& input, const std::filesystem::path& work,
             const std::filesystem::path& texture, SeamMode seam,
             std::uint32_t tile_triangles = kMinTileTriangles, std::optional<double> edge_mm = std::nullopt) {
  IngestOptions ingest = small_options(input, work, tile_triangles);
  if (edge_mm) ingest.edge_length_mm = *edge_mm;
  auto ingested = ingest_mesh(ingest);
  ASSERT_TRUE(ingested.ok()) << ingested.error().message;
  NormalsOptions normals;
  normals.work_dir = work;
  ASSERT_TRUE(compute_normals(normals).ok());
  PlanOptions o;
  o.work_dir = work;
  o.texture = texture;
  o.pixel_size_mm = kPixelMm;
  auto bins = parse_bin_spec("latlong:4x8");
  ASSERT_TRUE(bins.ok());
  o.label.bins = bins.value();
  o.loops = 7;
  o.blend_loops = 2;
  o.seam = seam;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  auto planned = plan_quilting(o);
  ASSERT_TRUE(planned.ok()) << planned.error().message;
}

ApplyReport apply(const std::filesystem::path& work, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  ApplyOptions o;
  o.work_dir = work;
  o.rule.depth_mm = 0.1;
  o.memory_budget_bytes = kMinApplyMemoryBytes;
  auto report = apply_displacement(o);
  EXPECT_TRUE(report.ok()) << report.error().message;
  return report.ok() ? report.value() : ApplyReport{};
}

class SeamExcessParts : public ::testing::Test {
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
ScratchDir* SeamExcessParts::dir_ = nullptr;
std::filesystem::path SeamExcessParts::texture_;

// One region, no overrides: every edge's jump is the texture's own, so about 0.5 % of them exceed the texture's
// 99.5 % quantile. About 24 000 edges: ~120 expected to exceed, Poisson noise ±9 %, and the table's own sampling
// (about 160 of 32 768 pairs above the quantile per bucket) ±8 %; the grid's axis and diagonal directions against
// the table's random ones on an isotropic leather: the band 0.5..2 is over 4 sigma wide.
TEST_F(SeamExcessParts, ASingleRegionPlateScoresAboutOneOverAllEdgesAndHasNoBorder) {
  write_stl(path("plate.stl"), flat_grid(80, 80, 0.25f));
  prepare(path("plate.stl"), path("plate"), texture_, SeamMode::GraphCut);
  auto plan = read_plan(path("plate"));
  ASSERT_TRUE(plan.ok());
  ASSERT_EQ(plan.value().regions.size(), 1u);
  const SeamExcess s = apply(path("plate")).seam_excess;
  EXPECT_EQ(s.counts.all_edges, 80u * 81u * 2u + 80u * 80u);
  EXPECT_EQ(s.counts.border_edges, 0u);
  EXPECT_FALSE(s.border.has_value());
  EXPECT_EQ(s.counts.excluded_crease_edges, 0u);
  EXPECT_EQ(s.crease_edges, 0u);
  ASSERT_TRUE(s.all.has_value());
  EXPECT_GT(*s.all, 0.5);
  EXPECT_LT(*s.all, 2.0);
  EXPECT_EQ(s.interior, s.all);  // no seam anywhere: every edge is interior
  EXPECT_EQ(s.quantiles.values.size(), 33u);
}

// A hard cut at the region border leaves the two textures' disagreement as a step there; the graph cut and blend
// hide it. Everything else (labels, order, placements) is the same plan.
TEST_F(SeamExcessParts, AHardCutShowsMoreAtTheBordersThanTheGraphCut) {
  write_demo_part(path("panel.stl"), DemoShape::Panel, 1.0);
  prepare(path("panel.stl"), path("panel_cut"), texture_, SeamMode::GraphCut);
  prepare(path("panel.stl"), path("panel_none"), texture_, SeamMode::None);
  const SeamExcess cut = apply(path("panel_cut")).seam_excess;
  const SeamExcess none = apply(path("panel_none")).seam_excess;
  ASSERT_TRUE(cut.border && none.border);
  EXPECT_GT(none.counts.border_edges, 100u);
  EXPECT_GT(*none.border, 1.5 * *cut.border) << "graph cut " << *cut.border << ", none " << *none.border;
  EXPECT_EQ(cut.counts.all_edges, none.counts.all_edges);
  EXPECT_EQ(cut.counts.excluded_crease_edges, none.counts.excluded_crease_edges);
  // interior: the edges of all that are not border ones.
  const SeamEdgeCounts& c = cut.counts;
  ASSERT_TRUE(cut.interior.has_value());
  EXPECT_DOUBLE_EQ(*cut.interior, static_cast<double>(c.all_exceeding - c.border_exceeding) /
                                      static_cast<double>(c.all_edges - c.border_edges) / kSeamExcessShare);
}

// The demo box made at 4 mm edges turns its 5 mm rounded edges in steps of about 40°: creases, as on a coarse CAD
// export; refined to 1 mm, their neighbourhoods are left out. The crease field crosses tile borders, and
// shared edges are counted once, so the counts are the same on one tile as on many, and at 1 and 2 threads.
TEST_F(SeamExcessParts, TheBoxsCreasesAreLeftOutAndTheCountsDoNotDependOnTilingOrThreads) {
  write_demo_part(path("box.stl"), DemoShape::Box, 4.0);
  prepare(path("box.stl"), path("box_small"), texture_, SeamMode::GraphCut, kMinTileTriangles, 1.0);
  prepare(path("box.stl"), path("box_one"), texture_, SeamMode::GraphCut, kMaxTileTriangles, 1.0);
  auto store = TileStore::open(path("box_small"), 64 << 20);
  ASSERT_TRUE(store.ok());
  ASSERT_GE(store.value().tile_count(), 4u);
  const SeamExcess small1 = apply(path("box_small"), 1).seam_excess;
  ASSERT_TRUE(std::filesystem::remove_all(applied_dir(path("box_small"))) > 0);
  const SeamExcess small2 = apply(path("box_small"), 2).seam_excess;
  const SeamExcess one = apply(path("box_one"), 2).seam_excess;
  EXPECT_GT(small1.crease_edges, 0u);
  EXPECT_GT(small1.counts.excluded_crease_edges, 0u);
  EXPECT_GT(small1.counts.all_edges, 0u);
  EXPECT_EQ(small1.counts, small2.counts);
  EXPECT_EQ(small1.counts, one.counts);
  EXPECT_EQ(small1.crease_edges, one.crease_edges);
  // A resumed apply sums the tiles' records: the same counts without finding the creases again.
  const ApplyReport resumed = apply(path("box_small"));
  EXPECT_EQ(resumed.tiles_applied, 0u);
  EXPECT_EQ(resumed.seam_excess.counts, small1.counts);
}

}  // namespace
}  // namespace grain::streaming
