// The plan stage: the texturing order, each vertex's home region, overrides only inside bands, the tiles a band
// pages in, seam quality by mode, placement against random placement, parts, closed and narrow regions, regions
// larger than the texture (planned whole on the tileable texture, heights repeating with its period), a texture
// that tiles as it is, the stored texture, non-manifold edges, the same plan at any tile size and thread count,
// resuming.
#include "grain/streaming/plan.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>
#include <set>

#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

// ---- The order, on region tables made by hand ----

RegionRecord region(std::uint32_t id, std::int32_t bin, double area, std::uint32_t part = 0) {
  RegionRecord r;
  r.id = id;
  r.bin = bin;
  r.area_mm2 = area;
  r.part = part;
  return r;
}

void connect(std::vector<RegionRecord>& regions, std::uint32_t a, std::uint32_t b, double length) {
  regions[a].neighbours.push_back({b, length});
  regions[b].neighbours.push_back({a, length});
  for (RegionRecord* r : {&regions[a], &regions[b]}) {
    std::sort(r->neighbours.begin(), r->neighbours.end(),
              [](const RegionNeighbour& x, const RegionNeighbour& y) { return x.region < y.region; });
  }
}

TEST(PlanOrder, StartsAtTheLargestCapRegionThenFollowsTheLongestSharedBoundary) {
  std::vector<RegionRecord> r{region(0, 5, 100), region(1, 0, 10), region(2, 0, 20), region(3, 7, 50)};
  connect(r, 2, 0, 1.0);
  connect(r, 2, 3, 3.0);
  connect(r, 0, 1, 0.5);
  connect(r, 3, 1, 0.2);
  const RegionOrder order = plan_region_order(r);
  // Region 2 is the largest of bin 0; then 3 (3 mm shared) before 0 (1 mm); then 1 (0.5 + 0.2 mm).
  EXPECT_EQ(order.sequence, (std::vector<std::uint32_t>{2, 3, 0, 1}));
  EXPECT_EQ(order.initial, (std::vector<std::uint8_t>{0, 0, 1, 0}));
}

TEST(PlanOrder, TiesGoToTheLargerAreaThenTheLowerIdAndEveryPartStartsAgain) {
  std::vector<RegionRecord> r{region(0, 3, 5), region(1, 3, 9), region(2, 3, 9), region(3, 4, 1, 1),
                              region(4, 2, 2, 1)};
  connect(r, 0, 1, 1.0);
  connect(r, 0, 2, 1.0);
  connect(r, 3, 4, 1.0);
  const RegionOrder order = plan_region_order(r);
  // Part 0 has no cap region: the largest, 1 (ties with 2 by area: lower id), then 0, then 2; part 1 starts at 4.
  EXPECT_EQ(order.sequence, (std::vector<std::uint32_t>{1, 0, 2, 4, 3}));
  EXPECT_EQ(order.initial, (std::vector<std::uint8_t>{0, 1, 0, 0, 1}));
}

TEST(PlanOrder, ARegionSharingNothingWithTheTexturedSetStartsAgain) {
  std::vector<RegionRecord> r{region(0, 0, 5), region(1, 3, 9)};  // one part, but no shared boundary
  const RegionOrder order = plan_region_order(r);
  EXPECT_EQ(order.sequence, (std::vector<std::uint32_t>{0, 1}));
  EXPECT_EQ(order.initial, (std::vector<std::uint8_t>{1, 1}));
}

// ---- Planning small parts ----

constexpr double kPixelMm = 0.2;

std::filesystem::path write_texture(const ScratchDir& dir, std::int32_t size_px = 256) {
  return write_test_texture(dir.path(), size_px, kPixelMm);
}

PlanOptions plan_options(const std::filesystem::path& work, const std::filesystem::path& texture) {
  PlanOptions o;
  o.work_dir = work;
  o.texture = texture;
  o.pixel_size_mm = kPixelMm;
  auto bins = parse_bin_spec("latlong:4x8");
  EXPECT_TRUE(bins.ok());
  o.label.regions = RegionMode::Bins;  // small parts whose bins these tests were written for
  o.label.bins = bins.value();
  o.loops = 9;
  o.blend_loops = 2;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  return o;
}

Result<PlanReport> plan(const PlanOptions& o, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  return plan_quilting(o);
}

// The planned mesh in memory, by position: every vertex's streams and every triangle's region and tile.
using PositionBits = std::array<std::uint32_t, 3>;
PositionBits bits(Vec3f p) {
  return {std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y), std::bit_cast<std::uint32_t>(p.z)};
}

struct PlannedMesh {
  std::vector<Vec3f> position;
  std::vector<std::int32_t> home;             // plan_region stream
  std::vector<std::optional<float>> override_height;
  std::vector<TileId> owner;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<std::int32_t> region;
  std::vector<TileId> triangle_tile;
  std::map<PositionBits, std::uint32_t> index;
};

PlannedMesh read_planned(const std::filesystem::path& work) {
  PlannedMesh m;
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  std::map<std::uint64_t, std::uint32_t> of_global;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    EXPECT_TRUE(tile.ok());
    const Tile& t = *tile.value();
    auto home = t.vertex_attribute<std::int32_t>(kPlanRegionStream);
    const AttributeStream* overrides = t.find_attribute(kHeightOverrideStream, AttributeDomain::SparseVertex);
    EXPECT_TRUE(home && overrides);
    const std::size_t first = m.position.size();
    for (std::uint32_t v = 0; v < t.owned_count(); ++v) {
      of_global[make_global_id(id, v).value] = static_cast<std::uint32_t>(m.position.size());
      m.index[bits(t.owned_positions[v])] = static_cast<std::uint32_t>(m.position.size());
      m.position.push_back(t.owned_positions[v]);
      m.home.push_back((*home)[v]);
      m.override_height.emplace_back();
      m.owner.push_back(id);
    }
    const auto values = overrides->values<IndexedFloat>();  // kept: a range-for over *temporary would dangle
    for (const IndexedFloat& o : *values) m.override_height[first + o.index] = o.value;
  }
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto tile = store.value().tile(id);
    const Tile& t = *tile.value();
    auto region = t.triangle_attribute<std::int32_t>(kRegionStream);
    for (std::uint32_t i = 0; i < t.triangle_count(); ++i) {
      std::array<std::uint32_t, 3> c{};
      for (int k = 0; k < 3; ++k) c[static_cast<std::size_t>(k)] = of_global.at(t.global_id(t.triangles[i][static_cast<std::size_t>(k)]).value);
      m.triangles.push_back(c);
      m.region.push_back((*region)[i]);
      m.triangle_tile.push_back(id);
    }
  }
  return m;
}

// Mean of a region figure over the regions that have it.
double mean_of(const PlanRecord& r, std::optional<double> PlannedRegion::*field) {
  double sum = 0;
  int n = 0;
  for (const PlannedRegion& region : r.regions) {
    if (region.*field) {
      sum += *(region.*field);
      ++n;
    }
  }
  return n > 0 ? sum / n : NAN;
}

class PlanOctant : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir();
    write_demo_part(dir_->path() / "octant.stl", DemoShape::Octant, 0.5);
    texture_ = write_texture(*dir_);
  }
  static void TearDownTestSuite() { delete dir_; }
  // A fresh work folder of the octant (ingest and normals) with tiles of `tile_triangles`.
  std::filesystem::path work(const std::string& name, std::uint32_t tile_triangles = kMinTileTriangles) {
    const std::filesystem::path w = dir_->path() / name;
    if (!std::filesystem::exists(w)) ingest_and_normals(dir_->path() / "octant.stl", w, tile_triangles);
    return w;
  }
  static ScratchDir* dir_;
  static std::filesystem::path texture_;
};
ScratchDir* PlanOctant::dir_ = nullptr;
std::filesystem::path PlanOctant::texture_;

TEST_F(PlanOctant, EveryVertexTakesTheEarliestRegionOfItsTrianglesAndOverridesStayInTheBands) {
  const auto w = work("invariants");
  auto report = plan(plan_options(w, texture_));
  ASSERT_TRUE(report.ok()) << report.error().message;
  const PlanRecord& r = report.value().record;
  ASSERT_GE(r.regions.size(), 3u);
  EXPECT_EQ(r.totals.initial_regions, 1u);
  const PlannedMesh m = read_planned(w);
  std::vector<std::uint32_t> home_order(m.position.size(), UINT32_MAX);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    for (const std::uint32_t v : m.triangles[t]) {
      home_order[v] = std::min(home_order[v], r.regions[static_cast<std::size_t>(m.region[t])].order);
    }
  }
  for (std::size_t v = 0; v < m.position.size(); ++v) {
    ASSERT_GE(m.home[v], 0);
    EXPECT_EQ(r.regions[static_cast<std::size_t>(m.home[v])].order, home_order[v]) << "vertex " << v;
  }
  // Each region's band by brute force: textured vertices within `loops` edges of its triangles, walking textured
  // vertices only. Every override lies in some band; each region read exactly the tiles of its band's vertices
  // (their owners and the tiles of the triangles using them).
  std::vector<std::vector<std::uint32_t>> neighbours(m.position.size()), incident(m.position.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = m.triangles[t][static_cast<std::size_t>(k)], b = m.triangles[t][static_cast<std::size_t>((k + 1) % 3)];
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
      incident[a].push_back(t);
    }
  }
  std::vector<std::uint8_t> in_some_band(m.position.size(), 0);
  std::uint64_t overrides = 0;
  for (const PlannedRegion& region : r.regions) {
    if (region.initial) continue;
    std::vector<int> ring(m.position.size(), -1);
    std::vector<std::uint32_t> frontier;
    std::set<TileId> tiles;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      if (m.region[t] != static_cast<std::int32_t>(region.id)) continue;
      bool touches = false;
      for (const std::uint32_t v : m.triangles[t]) touches |= home_order[v] < region.order;
      if (!touches) continue;
      tiles.insert(m.triangle_tile[t]);
      for (const std::uint32_t v : m.triangles[t]) {
        if (ring[v] >= 0) continue;
        ring[v] = home_order[v] < region.order ? 1 : 0;
        if (ring[v] == 1) frontier.push_back(v);
      }
    }
    for (int k = 1; k < 9 && !frontier.empty(); ++k) {
      std::vector<std::uint32_t> next;
      for (const std::uint32_t v : frontier) {
        for (const std::uint32_t q : neighbours[v]) {
          if (ring[q] < 0 && home_order[q] < region.order) {
            ring[q] = k + 1;
            next.push_back(q);
          }
        }
      }
      frontier = std::move(next);
    }
    for (std::size_t v = 0; v < m.position.size(); ++v) {
      if (ring[v] < 0) continue;
      if (ring[v] >= 1) in_some_band[v] = 1;
      tiles.insert(m.owner[v]);
      for (const std::uint32_t t : incident[v]) tiles.insert(m.triangle_tile[t]);
    }
    EXPECT_EQ(region.tiles_touched, tiles.size()) << "region " << region.id;
  }
  for (std::size_t v = 0; v < m.position.size(); ++v) {
    if (!m.override_height[v]) continue;
    ++overrides;
    EXPECT_TRUE(in_some_band[v]) << "override outside every band at vertex " << v;
  }
  EXPECT_EQ(overrides, r.totals.overrides);
  EXPECT_GT(overrides, 0u);
}

TEST_F(PlanOctant, GraphCutSeamsAreSmootherThanHardCutsAndBestPlacementBeatsRandom) {
  const auto w = work("modes");
  PlanOptions o = plan_options(w, texture_);
  std::map<std::string, PlanRecord> runs;
  for (const SeamMode seam : {SeamMode::GraphCut, SeamMode::None}) {
    for (const double tolerance : {0.1, 1e12}) {
      o.seam = seam;
      o.tolerance = tolerance;
      auto report = plan(o);
      ASSERT_TRUE(report.ok()) << report.error().message;
      runs[std::string(seam_mode_name(seam)) + (tolerance > 1 ? "/random" : "/best")] = report.value().record;
    }
  }
  EXPECT_LT(*runs["graphcut/best"].totals.seam_rms_after, *runs["none/best"].totals.seam_rms_after);
  EXPECT_EQ(runs["none/best"].totals.overrides, 0u);
  EXPECT_LT(mean_of(runs["graphcut/best"], &PlannedRegion::placement_rms),
            mean_of(runs["graphcut/random"], &PlannedRegion::placement_rms));
  EXPECT_LT(mean_of(runs["none/best"], &PlannedRegion::placement_rms),
            mean_of(runs["none/random"], &PlannedRegion::placement_rms));
}

TEST_F(PlanOctant, ThePapersLoopsAndSeamPlanAndBeatTheHardSeam) {
  const auto w = work("paper");
  PlanOptions o = plan_options(w, texture_);
  o.band = BandMode::Paper;
  std::map<SeamMode, PlanRecord> runs;
  for (const SeamMode seam : {SeamMode::GraphCut, SeamMode::Paper, SeamMode::None}) {
    o.seam = seam;
    auto report = plan(o);
    ASSERT_TRUE(report.ok()) << report.error().message;
    runs[seam] = report.value().record;
    EXPECT_EQ(report.value().record.totals.band_fallbacks, 0u);
  }
  EXPECT_EQ(runs[SeamMode::Paper].totals.seam_fallbacks, 0u);
  // Both seams through the band beat the hard cut at the border. (Which of the two is lower depends on the part:
  // the cut minimises the summed mismatch on its edges, the figure is the RMS after blending; see docs/design.md.)
  EXPECT_LT(*runs[SeamMode::GraphCut].totals.seam_rms_after, *runs[SeamMode::None].totals.seam_rms_after);
  EXPECT_LT(*runs[SeamMode::Paper].totals.seam_rms_after, *runs[SeamMode::None].totals.seam_rms_after);
  o.band = BandMode::Rings;
  o.seam = SeamMode::Paper;
  EXPECT_EQ(plan(o).error().code, ErrorCode::InvalidArgument);  // the paper's seam needs the paper's loops
}

// Every vertex's height through the library call (on the plan's stored tiled texture), by position.
std::map<PositionBits, double> heights(const std::filesystem::path& work) {
  auto plan_record = read_plan(work);
  EXPECT_TRUE(plan_record.ok());
  auto map = read_plan_texture(work, plan_record.value());
  EXPECT_TRUE(map.ok()) << map.error().message;
  const PlannedMesh m = read_planned(work);
  std::map<PositionBits, double> out;
  for (std::size_t v = 0; v < m.position.size(); ++v) {
    out[bits(m.position[v])] = plan_height(plan_record.value(), map.value(), static_cast<std::uint32_t>(m.home[v]),
                                           m.override_height[v], m.position[v]);
  }
  return out;
}

TEST_F(PlanOctant, TheSamePlanAndHeightsAtAnyTileSizeAndThreadCount) {
  const auto small = work("tiles_small", kMinTileTriangles);
  const auto whole = work("tiles_whole", 1u << 20);
  auto a = plan(plan_options(small, texture_), 1);
  auto b = plan(plan_options(whole, texture_), 2);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a.value().record.regions.size(), b.value().record.regions.size());
  for (std::size_t i = 0; i < a.value().record.regions.size(); ++i) {
    EXPECT_EQ(a.value().record.regions[i].offset_px, b.value().record.regions[i].offset_px) << "region " << i;
    EXPECT_EQ(a.value().record.regions[i].order, b.value().record.regions[i].order);
    EXPECT_EQ(a.value().record.regions[i].overrides, b.value().record.regions[i].overrides);
  }
  EXPECT_EQ(heights(small), heights(whole));
  EXPECT_EQ(a.value().record.tiled.hash, b.value().record.tiled.hash);
  // And the same tile bytes and the same tiled texture at 1 and 2 threads on the same folder.
  const auto again = work("tiles_again", kMinTileTriangles);
  ASSERT_TRUE(plan(plan_options(again, texture_), 2).ok());
  EXPECT_EQ(test::read_bytes(plan_texture_path(small)), test::read_bytes(plan_texture_path(again)));
  for (TileId id = 0;; ++id) {
    const auto x = tile_file_path(small, id), y = tile_file_path(again, id);
    if (!std::filesystem::exists(x)) break;
    EXPECT_EQ(test::read_bytes(x), test::read_bytes(y)) << x;
  }
}

// Charts of the demo box: many regions, each planned once the earlier ones it meets are. One at a time, or side by
// side on 1, 2 or 4 threads, the same tile bytes and the same figures.
TEST(PlanWaves, TheSameBytesOneAtATimeAndSideBySideAtAnyThreadCount) {
  ScratchDir dir;
  write_demo_part(dir / "box.stl", DemoShape::Box, 1.5);
  const auto texture = write_texture(dir);
  struct Run {
    const char* name;
    std::uint32_t window;
    int threads;
  };
  const Run runs[] = {{"sequential", 1, 2}, {"t1", 64, 1}, {"t4", 64, 4}, {"narrow", 3, 2}};
  std::vector<PlanRecord> records;
  for (const Run& run : runs) {
    ingest_and_normals(dir / "box.stl", dir / run.name, 1u << 12);
    PlanOptions o = plan_options(dir / run.name, texture);
    o.label.regions = RegionMode::Charts;
    o.wave_window = run.window;
    auto r = plan(o, run.threads);
    ASSERT_TRUE(r.ok()) << r.error().message;
    records.push_back(r.value().record);
  }
  ASSERT_GT(records[0].regions.size(), 20u);
  EXPECT_EQ(records[0].totals.max_regions_in_flight, 1u) << "a window of one plans one region at a time";
  EXPECT_EQ(records[1].totals.max_regions_in_flight, 1u) << "one thread";
  for (std::size_t k = 1; k < std::size(runs); ++k) {
    for (TileId id = 0;; ++id) {
      const auto x = tile_file_path(dir / runs[0].name, id), y = tile_file_path(dir / runs[k].name, id);
      if (!std::filesystem::exists(x)) break;
      EXPECT_EQ(test::read_bytes(x), test::read_bytes(y)) << runs[k].name << " " << x;
    }
    EXPECT_EQ(records[k].totals.seam_rms_before, records[0].totals.seam_rms_before) << runs[k].name;
    EXPECT_EQ(records[k].totals.seam_rms_after, records[0].totals.seam_rms_after) << runs[k].name;
    for (std::size_t i = 0; i < records[0].regions.size(); ++i) {
      EXPECT_EQ(records[k].regions[i].offset_px, records[0].regions[i].offset_px) << runs[k].name << " region " << i;
      EXPECT_EQ(records[k].regions[i].seam_rms_after, records[0].regions[i].seam_rms_after);
    }
  }
}

// A cube's charts are its faces; every vertex a band could take from a neighbouring face is more than the crease
// angle off the face's normal, so no band can be built: said per region and in the totals, count and area.
TEST(PlanCube, RegionsWithoutABandAreCountedWithTheirArea) {
  ScratchDir dir;
  write_stl(dir / "cube.stl", test::box_triangles({0, 0, 0}, {10, 10, 10}));
  IngestOptions io = small_options(dir / "cube.stl", dir / "w");
  io.edge_length_mm = 0.5;
  ASSERT_TRUE(ingest_mesh(io).ok());
  NormalsOptions n;
  n.work_dir = dir / "w";
  ASSERT_TRUE(compute_normals(n).ok());
  PlanOptions o = plan_options(dir / "w", write_texture(dir));
  o.label.regions = RegionMode::Charts;
  auto r = plan(o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const PlanRecord& p = r.value().record;
  ASSERT_EQ(p.regions.size(), 6u);
  EXPECT_EQ(p.totals.initial_regions, 1u);
  EXPECT_EQ(p.totals.regions_without_band, 5u);
  EXPECT_NEAR(p.totals.area_without_band_mm2, 500.0, 1e-6);
  for (const PlannedRegion& g : p.regions) EXPECT_EQ(g.no_band, !g.initial) << "region " << g.id;
  auto again = read_plan(dir / "w");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().totals.regions_without_band, 5u);
  EXPECT_EQ(again.value().totals.area_without_band_mm2, p.totals.area_without_band_mm2);
}

TEST_F(PlanOctant, ResumesWhenNothingChangedAndRefusesBadOptions) {
  const auto w = work("resume");
  PlanOptions o = plan_options(w, texture_);
  auto first = plan(o);
  ASSERT_TRUE(first.ok());
  EXPECT_FALSE(first.value().already_done);
  auto second = plan(o);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second.value().already_done);
  o.seed = 7;
  auto third = plan(o);
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE(third.value().already_done);
  // The texture as it is instead of the quilted one: another plan; then kept again.
  o.texture_tiles = true;
  auto tiles = plan(o);
  ASSERT_TRUE(tiles.ok());
  EXPECT_FALSE(tiles.value().already_done);
  EXPECT_FALSE(tiles.value().record.tiled.quilted);
  EXPECT_TRUE(plan(o).value().already_done);
  // Without its stored texture a finished plan cannot be applied: planned again.
  std::filesystem::remove(plan_texture_path(w));
  auto restored = plan(o);
  ASSERT_TRUE(restored.ok());
  EXPECT_FALSE(restored.value().already_done);
  EXPECT_TRUE(std::filesystem::exists(plan_texture_path(w)));
  o.texture_tiles = false;
  EXPECT_FALSE(plan(o).value().already_done);
  PlanOptions bad = plan_options(w, texture_);
  bad.blend_loops = 5;  // 2 m + 1 > n = 9
  EXPECT_EQ(plan(bad).error().code, ErrorCode::InvalidArgument);
  bad = plan_options(w, texture_);
  bad.pixel_size_mm = -1;
  EXPECT_EQ(plan(bad).error().code, ErrorCode::InvalidArgument);
  // 0: the pitch the file stores (grain's EXR carries it), which is the plan's pitch.
  PlanOptions from_file = o;
  from_file.pixel_size_mm = 0;
  auto taken = plan(from_file);
  ASSERT_TRUE(taken.ok()) << taken.error().message;
  EXPECT_EQ(taken.value().record.parameters.pixel_size_mm, kPixelMm);
  EXPECT_TRUE(taken.value().already_done);  // the same plan as o's, which gave kPixelMm
  {  // 2900² pixels with their pyramid and template (224 MiB) are more than half of a 64 MiB budget
    auto flat = HeightMap::create(2900, 2900, kPixelMm, 0.5f);
    ASSERT_TRUE(flat.ok());
    const auto big = dir_->path() / "flat2900.png";
    ASSERT_TRUE(io::write_height_map(big, flat.value()).ok());
    auto too_large = plan(plan_options(w, big));
    ASSERT_FALSE(too_large.ok());
    EXPECT_EQ(too_large.error().code, ErrorCode::TooLarge);
    EXPECT_NE(too_large.error().message.find("`memory_budget_bytes`"), std::string::npos) << too_large.error().message;
  }
  bad = plan_options(w, dir_->path() / "missing.exr");
  auto missing = plan(bad);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("missing.exr"), std::string::npos);
}

TEST(PlanBandLoops, AutomaticLoopsKeepTheBandBetween21And42TexturePixels) {
  // Equilateral triangles of edge e have area √3/4 e²: the typical edge of 1000 of them is e again.
  const auto labels = [](double edge_mm) {
    RegionsRecord r;
    r.regions.push_back(region(0, 0, 1000 * std::sqrt(3.0) / 4 * edge_mm * edge_mm));
    r.regions[0].triangles = 1000;
    return r;
  };
  EXPECT_NEAR(plan_typical_edge_mm(labels(0.2)), 0.2, 1e-12);
  EXPECT_EQ(plan_typical_edge_mm(RegionsRecord{}), 0.0);
  PlanOptions o;
  o.pixel_size_mm = 0.05;
  // At the default edge of two pixels, the paper's 21 and 3; at twice that edge, half the loops.
  PlanOptions at_default = with_band_loops(o, labels(0.1));
  EXPECT_EQ(at_default.loops, 21);
  EXPECT_EQ(at_default.blend_loops, 3);
  PlanOptions coarse = with_band_loops(o, labels(0.2));
  EXPECT_EQ(coarse.loops, 11);  // 42 px × 0.05 mm / 0.2 mm = 10.5, rounded
  EXPECT_EQ(coarse.blend_loops, 2);
  // From one to two pixels an edge the paper's counts (the band 21 to 42 px); finer, the band stays 21 px wide.
  PlanOptions one_pixel = with_band_loops(o, labels(0.05));
  EXPECT_EQ(one_pixel.loops, 21);
  EXPECT_EQ(one_pixel.blend_loops, 3);
  PlanOptions fine = with_band_loops(o, labels(0.025));
  EXPECT_EQ(fine.loops, 42);
  EXPECT_EQ(fine.blend_loops, 6);
  // Never under 3 loops and 1 blend loop, the blend always leaving the seam a loop; given counts stay.
  PlanOptions sparse = with_band_loops(o, labels(5.0));
  EXPECT_EQ(sparse.loops, 3);
  EXPECT_EQ(sparse.blend_loops, 1);
  o.loops = 4;
  EXPECT_EQ(with_band_loops(o, labels(0.01)).blend_loops, 1);
  o.loops = 9;
  o.blend_loops = 0;
  const PlanOptions given = with_band_loops(o, labels(0.01));
  EXPECT_EQ(given.loops, 9);
  EXPECT_EQ(given.blend_loops, 0);
}

TEST_F(PlanOctant, AutomaticLoopsAreRecordedAndAGivenBlendMustLeaveTheSeamALoop) {
  const auto w = work("auto-loops");
  PlanOptions o = plan_options(w, texture_);
  o.loops = 0;
  o.blend_loops = -1;
  auto planned = plan(o);
  ASSERT_TRUE(planned.ok()) << planned.error().message;
  const PlanRecord& r = planned.value().record;
  EXPECT_GT(r.totals.typical_edge_mm, 0);
  EXPECT_EQ(r.parameters.loops, with_band_loops(o, read_regions(w).value()).loops);
  EXPECT_EQ(read_plan(w).value().totals.typical_edge_mm, r.totals.typical_edge_mm);
  o.blend_loops = r.parameters.loops;  // automatic loops, a blend wider than they allow
  auto refused = plan(o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(refused.error().message.find("`blend_loops`"), std::string::npos) << refused.error().message;
}

TEST_F(PlanOctant, ThePlanIsReadStrictlyNamingTheFileAndKey) {
  const auto w = work("strict");
  ASSERT_TRUE(plan(plan_options(w, texture_)).ok());
  const std::string good = test::read_bytes(plan_path(w));
  ASSERT_TRUE(read_plan(w).ok());
  // Each edit breaks one key; the reader must refuse it and name the key (the corpus of malformed plans).
  const RecordEdit edits[] = {{"\"version\": 4", "\"version\": 9", "version"},
                              {"\"texture_hash\": \"", "\"texture_hash\": \"z", "texture_hash"},
                              {"\"texture_tiles\": ", "\"texture_tiles\": 1, \"x\": ", "texture_tiles"},
                              {"\"size\": [", "\"size\": [0.5, ", "tiled_texture.size"},
                              {"\"hash\": \"", "\"hash\": \"Z", "tiled_texture.hash"},
                              {"\"quilted\": ", "\"quilted\": 1, \"x\": ", "tiled_texture.quilted"},
                              {"\"offset_px\": [", "\"offset_px\": [\"x\", ", "offset_px"},
                              {"\"order\": ", "\"order\": -", "order"},
                              {"\"seam\": \"", "\"seam\": \"x", "seam"},
                              {"\"regions_count\": ", "\"regions_count\": 1", "regions_count"},
                              {"\"initial\": ", "\"initial\": 1, \"x\": ", "initial"},
                              {"\"tolerance\": ", "\"tolerance\": 1e999, \"x\": ", "invalid JSON"},
                              {"{", "[", "invalid JSON"}};
  expect_each_edit_refused(plan_path(w), good, edits, "plan.json", [&] { return read_plan(w); });
}

TEST_F(PlanOctant, ARegionLargerThanTheTextureIsPlannedWholeOnTheTorus) {
  const auto w = work("small_texture");
  // A 32 px sample quilted into a 64 x 64 px tileable texture: 12.8 mm, smaller than the octant's regions.
  const std::filesystem::path texture = write_texture(*dir_, 32);
  auto report = plan(plan_options(w, texture));
  ASSERT_TRUE(report.ok()) << report.error().message;
  const PlanRecord& r = report.value().record;
  EXPECT_TRUE(r.tiled.quilted);
  EXPECT_EQ(r.parameters.tiled_width, 64);
  EXPECT_EQ(r.parameters.tiled_height, 64);
  EXPECT_EQ(plan_texture_period_mm(r.parameters), (std::array<double, 2>{64 * kPixelMm, 64 * kPixelMm}));
  EXPECT_FALSE(r.label.max_extent_mm.has_value()) << "regions are no longer cut to the texture";
  auto labels = read_regions(w);
  ASSERT_TRUE(labels.ok());
  EXPECT_EQ(labels.value().totals.split_regions, 0u);
  std::size_t larger = 0;
  for (const PlannedRegion& region : r.regions) {
    EXPECT_GE(region.offset_px[0], 0);
    EXPECT_LT(region.offset_px[0], 64);
    EXPECT_GE(region.offset_px[1], 0);
    EXPECT_LT(region.offset_px[1], 64);
    if (std::max(region.extent_mm[0], region.extent_mm[1]) <= 64 * kPixelMm) continue;
    ++larger;
    if (!region.initial) {
      EXPECT_TRUE(region.placement_rms.has_value()) << region.id;
    }
  }
  EXPECT_GE(larger, 2u);
  EXPECT_GT(r.totals.overrides, 0u);
}

TEST_F(PlanOctant, ATextureThatDoesNotTileIsPlannedAsItIsWhenTheUserSaysItTiles) {
  const auto w = work("texture_tiles");
  // A ramp: its wrap lines are a step from 1 to 0, it does not tile. Odd sides: only full-resolution placement.
  HeightMap ramp = HeightMap::create(201, 151, kPixelMm).value();
  for (std::int32_t y = 0; y < ramp.height(); ++y) {
    for (std::int32_t x = 0; x < ramp.width(); ++x) ramp.at(x, y) = static_cast<float>(x + y) / 350.0f;
  }
  const auto path = dir_->path() / "ramp.exr";
  ASSERT_TRUE(io::write_height_map(path, ramp).ok());
  PlanOptions o = plan_options(w, path);
  o.texture_tiles = true;
  auto report = plan(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const PlanRecord& r = report.value().record;
  EXPECT_FALSE(r.tiled.quilted);
  EXPECT_TRUE(r.parameters.texture_tiles);
  EXPECT_EQ(r.parameters.tiled_width, 201);
  EXPECT_EQ(r.parameters.tiled_height, 151);
  EXPECT_EQ(r.tiled.hash, r.parameters.texture_hash) << "the plan's texture is the sample itself";
  auto stored = read_plan_texture(w, r);
  ASSERT_TRUE(stored.ok()) << stored.error().message;
  EXPECT_EQ(plan_texture_hash(stored.value()), plan_texture_hash(ramp));
  EXPECT_GT(r.totals.overrides, 0u);
  for (const PlannedRegion& region : r.regions) {
    if (!region.initial && region.band_vertices > region.excluded_vertices) {
      EXPECT_TRUE(region.placement_rms.has_value()) << region.id;
    }
  }
}

TEST_F(PlanOctant, AStoredTextureThatDiffersFromThePlanIsRefused) {
  const auto w = work("stored_texture");
  ASSERT_TRUE(plan(plan_options(w, texture_)).ok());
  auto record = read_plan(w);
  ASSERT_TRUE(record.ok());
  ASSERT_TRUE(read_plan_texture(w, record.value()).ok());
  std::string bytes = test::read_bytes(plan_texture_path(w));
  bytes[bytes.size() - 2] = static_cast<char>(bytes[bytes.size() - 2] ^ 0x40);  // one sample changed
  test::write_bytes(plan_texture_path(w), bytes);
  auto changed = read_plan_texture(w, record.value());
  ASSERT_FALSE(changed.ok());
  EXPECT_EQ(changed.error().code, ErrorCode::Malformed);
  EXPECT_NE(changed.error().message.find("plan_texture.f32"), std::string::npos) << changed.error().message;
  test::write_bytes(plan_texture_path(w), bytes.substr(0, bytes.size() - 4));  // one sample short
  EXPECT_EQ(read_plan_texture(w, record.value()).error().code, ErrorCode::Malformed);
}

// ---- Plates whose binning normals the test sets ----

// A plate facing +z whose binning normals the test sets: `tilted` picks the points tilted 25° about x (the first
// latitude band of latlong:4x8, and within the crease angle of the plate's own normal).
// The work folder DIR/NAME with `triangles` ingested and their normals made.
std::filesystem::path ingested_plate(const ScratchDir& dir, const std::string& name,
                                     const std::vector<Triangle>& triangles) {
  const auto input = dir.path() / (name + ".stl");
  const auto w = dir.path() / name;
  write_stl(input, triangles);
  ingest_and_normals(input, w);
  return w;
}

void plan_plate(const ScratchDir& dir, const std::string& name, const std::vector<Triangle>& triangles,
                const std::function<bool(Vec3f)>& tilted, PlanRecord& out) {
  const auto w = ingested_plate(dir, name, triangles);
  const Vec3f tilt{0, -0.42261826f, 0.90630779f};
  set_smoothed_normals(w, [&](Vec3f p) { return tilted(p) ? tilt : Vec3f{0, 0, 1}; });
  PlanOptions o = plan_options(w, write_texture(dir));
  o.label.min_region_area_mm2 = 0;
  auto report = plan(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  out = report.value().record;
}

TEST(PlanPlate, AnIslandGetsAClosedSeamAndAStripNarrowerThanTheBandIsPlanned) {
  ScratchDir dir;
  PlanRecord r;
  // An island (a disc of radius 1.2 mm) in the middle and a strip 0.2 mm wide along one side.
  plan_plate(dir, "plate", flat_grid(60, 60, 0.1f),
             [](Vec3f p) {
               const float dx = p.x - 3, dy = p.y - 3;
               return dx * dx + dy * dy < 1.44f || p.x < 0.25f;
             },
             r);
  ASSERT_EQ(r.regions.size(), 3u);  // the plate, the island (about 4 mm²) and the strip (1.2 mm²)
  EXPECT_EQ(r.totals.initial_regions, 1u);
  for (const PlannedRegion& region : r.regions) {
    if (region.initial) continue;
    EXPECT_GT(region.band_vertices, 0u) << region.id;
    EXPECT_GT(region.seam_edges, 0u) << region.id;
    ASSERT_TRUE(region.seam_rms_after.has_value() && region.seam_rms_before.has_value()) << region.id;
    EXPECT_EQ(region.excluded_vertices, 0u) << region.id;
    EXPECT_EQ(region.band_rings, 9u) << region.id;  // the plate around them is wider than the band
  }
  EXPECT_EQ(r.totals.regions_with_narrow_band, 0u);
  // The island's seam closes around it: overridden vertices near it in all four quadrants.
  const PlannedMesh m = read_planned(dir.path() / "plate");
  std::set<int> quadrants;
  for (std::size_t v = 0; v < m.position.size(); ++v) {
    const float dx = m.position[v].x - 3, dy = m.position[v].y - 3;
    if (m.override_height[v] && dx * dx + dy * dy < 2.5f * 2.5f) quadrants.insert((dx > 0) + 2 * (dy > 0));
  }
  EXPECT_EQ(quadrants.size(), 4u);
}

// The first region is a strip three edges wide along the plate's side: the rest of the plate finds only that much
// textured surface for its band, and the plan says so.
TEST(PlanPlate, ABandClippedByANarrowTexturedSetIsCountedWithItsArea) {
  ScratchDir dir;
  PlanRecord r;
  plan_plate(dir, "strip", flat_grid(60, 60, 0.1f), [](Vec3f p) { return p.x > 0.35f; }, r);
  ASSERT_EQ(r.regions.size(), 2u);
  const PlannedRegion& rest = r.regions[0].initial ? r.regions[1] : r.regions[0];
  ASSERT_FALSE(rest.initial);
  EXPECT_FALSE(rest.no_band);
  EXPECT_GE(rest.band_rings, 3u);
  EXPECT_LE(rest.band_rings, 5u);  // the strip's columns, not the 9 loops asked
  EXPECT_EQ(r.totals.regions_with_narrow_band, 1u);
  EXPECT_DOUBLE_EQ(r.totals.area_with_narrow_band_mm2, rest.area_mm2);
  auto back = read_plan(dir.path() / "strip");
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back.value().totals.regions_with_narrow_band, 1u);
  EXPECT_EQ(back.value().regions[rest.id].band_rings, rest.band_rings);
}

TEST(PlanPlate, APlateLargerThanTheTextureIsOneRegionWhoseHeightsRepeatWithThePeriod) {
  ScratchDir dir;
  // A 32 mm plate, one region; a 32 px sample gives a 64 px = 12.8 mm tileable texture, 32 steps of the grid.
  const auto w = ingested_plate(dir, "plate", flat_grid(80, 80, 0.4f));
  PlanOptions o = plan_options(w, write_texture(dir, 32));
  auto report = plan(o);
  ASSERT_TRUE(report.ok()) << report.error().message;
  const PlanRecord& r = report.value().record;
  ASSERT_EQ(r.regions.size(), 1u);
  EXPECT_GT(r.regions[0].extent_mm[0], 2 * plan_texture_period_mm(r.parameters)[0]);
  const std::map<PositionBits, double> h = heights(w);
  const PlannedMesh m = read_planned(w);
  std::size_t compared = 0;
  for (std::size_t v = 0; v < m.position.size(); ++v) {
    const Vec3f p = m.position[v];
    const Vec3f q{0.4f * static_cast<float>(std::lround(p.x / 0.4f) + 32), p.y, p.z};  // one period along x
    const auto other = m.index.find(bits(q));
    if (other == m.index.end() || m.override_height[v] || m.override_height[other->second]) continue;
    EXPECT_NEAR(h.at(bits(p)), h.at(bits(q)), 1e-5) << p.x << ", " << p.y;
    ++compared;
  }
  EXPECT_GT(compared, 3000u);
}

TEST(PlanPlate, TheTiledTextureIsTheLargestSquareTheBudgetAllowsAndBigSamplesNeedTextureTiles) {
  ScratchDir dir;
  const auto w = ingested_plate(dir, "plate", flat_grid(8, 8, 0.5f));
  // A 600 px sample wants 2 x 600 = 1152 px (in steps of 64); at 64 MiB, 1152² px x 80/3 B = 35 MiB is more than
  // half the budget, 1088² (32 MiB) fits. 128 MiB takes the whole 1152.
  PlanOptions o = plan_options(w, write_texture(dir, 600));
  auto tight = plan(o);
  ASSERT_TRUE(tight.ok()) << tight.error().message;
  EXPECT_EQ(tight.value().record.parameters.tiled_width, 1088);
  EXPECT_EQ(tight.value().record.parameters.tiled_height, 1088);
  o.memory_budget_bytes = std::uint64_t{128} << 20;
  auto roomy = plan(o);
  ASSERT_TRUE(roomy.ok()) << roomy.error().message;
  EXPECT_FALSE(roomy.value().already_done) << "another tiled size is another plan";
  EXPECT_EQ(roomy.value().record.parameters.tiled_width, 1152);
  // More than 2D quilting takes (2048² px): refused unless the texture tiles as it is.
  auto flat = HeightMap::create(2100, 2000, kPixelMm, 0.5f);
  ASSERT_TRUE(flat.ok());
  const auto big = dir.path() / "flat2100.png";
  ASSERT_TRUE(io::write_height_map(big, flat.value()).ok());
  o = plan_options(w, big);
  o.memory_budget_bytes = std::uint64_t{256} << 20;
  auto refused = plan(o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::TooLarge);
  EXPECT_NE(refused.error().message.find("`texture_tiles`"), std::string::npos) << refused.error().message;
  o.texture_tiles = true;
  auto as_it_is = plan(o);
  ASSERT_TRUE(as_it_is.ok()) << as_it_is.error().message;
  EXPECT_EQ(as_it_is.value().record.parameters.tiled_width, 2100);
}

TEST(PlanPlate, SeveralPartsEachStartWithAnInitialRegionAndNonManifoldEdgesAreCounted) {
  ScratchDir dir;
  std::vector<Triangle> triangles = flat_grid(30, 30, 0.1f);
  const std::vector<Triangle> second = flat_grid(30, 30, 0.1f, 5.0f, 0.0f);
  triangles.insert(triangles.end(), second.begin(), second.end());
  // A fin on an edge of the first plate: that edge has three triangles.
  const float a = 0.1f * 10.0f, b = 0.1f * 11.0f;  // the grid's own coordinates (flat_grid's products)
  triangles.push_back({{Vec3f{a, a, 0.0f}, Vec3f{b, b, 0.0f}, Vec3f{1.05f, 1.05f, 0.5f}}});
  PlanRecord r;
  plan_plate(dir, "parts", triangles, [](Vec3f p) { return p.x > 1.5f && p.x < 2.2f; }, r);
  EXPECT_EQ(r.totals.parts, 2u + 1u);  // the two plates and the fin (non-manifold edges connect nothing)
  EXPECT_EQ(r.totals.initial_regions, r.totals.parts);
  auto labels = read_regions(dir.path() / "parts");
  ASSERT_TRUE(labels.ok());
  EXPECT_EQ(labels.value().totals.non_manifold_edges, 1u);
}

}  // namespace
}  // namespace grain::streaming
