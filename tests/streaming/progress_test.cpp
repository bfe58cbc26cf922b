// Progress reports of the stages (progress.hpp): every phase starts at 0 and ends at its total, in strictly
// increasing steps, never from two threads at once; a cancelled phase gets no end; and a stage writes the same
// bytes with a callback as without.
#include "grain/streaming/progress.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/streaming/export.hpp"
#include "grain/streaming/plan.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

struct Call {
  std::string phase;
  std::uint64_t done = 0, total = 0;
  std::string unit;
};

// Keeps every report, and notes when two arrive at once (which progress.hpp rules out).
class Recorder {
 public:
  ProgressCallback callback() {
    return [this](const StageProgress& p) {
      if (inside_.exchange(true)) overlapped_ = true;
      {
        const std::lock_guard lock(mutex_);
        calls_.push_back({std::string(p.phase), p.done, p.total, std::string(p.unit)});
      }
      inside_ = false;
    };
  }
  const std::vector<Call>& calls() const { return calls_; }
  bool overlapped() const { return overlapped_; }

 private:
  std::mutex mutex_;
  std::vector<Call> calls_;
  std::atomic<bool> inside_{false}, overlapped_{false};
};

struct Phase {
  std::string name, unit;
  std::uint64_t total = 0;
  bool ended = false;
};

// The phases of a run in order, checking the contract on the way: within a phase the calls are consecutive, the
// first has done 0, each later one a larger done, the total and unit never change, and done == total only last.
std::vector<Phase> phases_of(const Recorder& recorder) {
  EXPECT_FALSE(recorder.overlapped()) << "two reports at once";
  std::vector<Phase> phases;
  std::set<std::string> seen;
  std::uint64_t last_done = 0;
  for (const Call& c : recorder.calls()) {
    if (phases.empty() || phases.back().ended || c.phase != phases.back().name) {
      EXPECT_TRUE(phases.empty() || phases.back().ended) << phases.back().name << " ended without done == total";
      EXPECT_TRUE(seen.insert(c.phase).second) << c.phase << " reported twice";
      EXPECT_EQ(c.done, 0u) << c.phase << ": the first report is the start";
      phases.push_back({c.phase, c.unit, c.total, false});
      last_done = 0;
      continue;
    }
    Phase& p = phases.back();
    EXPECT_EQ(c.total, p.total) << c.phase;
    EXPECT_EQ(c.unit, p.unit) << c.phase;
    EXPECT_GT(c.done, last_done) << c.phase << ": done must increase";
    EXPECT_LE(c.done, c.total) << c.phase;
    last_done = c.done;
    p.ended = c.done == c.total;
  }
  return phases;
}

std::vector<std::string> names(const std::vector<Phase>& phases) {
  std::vector<std::string> out;
  for (const Phase& p : phases) out.push_back(p.name);
  return out;
}

std::uint32_t tile_count(const std::filesystem::path& work) {
  auto store = TileStore::open(work, 16 << 20);
  EXPECT_TRUE(store.ok());
  return store.ok() ? store.value().tile_count() : 0;
}

// Every tile file of two work folders, byte for byte.
void expect_same_tiles(const std::filesystem::path& a, const std::filesystem::path& b) {
  const std::uint32_t tiles = tile_count(a);
  ASSERT_EQ(tiles, tile_count(b));
  ASSERT_GT(tiles, 1u);
  for (TileId id = 0; id < tiles; ++id) {
    const std::string bytes = test::read_bytes(tile_file_path(a, id));
    ASSERT_FALSE(bytes.empty());
    EXPECT_EQ(bytes, test::read_bytes(tile_file_path(b, id))) << "tile " << id;
  }
}

TEST(StageProgress, IngestReportsItsInputInBytesAndItsTilesAndWritesTheSameTiles) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.6);
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  ASSERT_TRUE(ingest_mesh(small_options(dir / "octant.stl", dir / "plain")).ok());
  Recorder recorder;
  IngestOptions o = small_options(dir / "octant.stl", dir / "reported");
  o.on_progress = recorder.callback();
  ASSERT_TRUE(ingest_mesh(o).ok());

  const std::vector<Phase> phases = phases_of(recorder);
  ASSERT_EQ(names(phases), (std::vector<std::string>{"scan", "distribute", "weld", "encode"}));
  const std::uint64_t file_bytes = std::filesystem::file_size(dir / "octant.stl");
  const std::uint32_t tiles = tile_count(dir / "reported");
  for (const Phase& p : phases) {
    EXPECT_TRUE(p.ended) << p.name;
    EXPECT_EQ(p.unit, p.name == "scan" || p.name == "distribute" ? "bytes" : "tiles") << p.name;
    EXPECT_EQ(p.total, p.unit == "bytes" ? file_bytes : tiles) << p.name;
  }
  expect_same_tiles(dir / "plain", dir / "reported");
}

TEST(StageProgress, IngestReportsTheInputAsItReadsIt) {
  ScratchDir dir;
  // Three batches of the stream (kStreamBatchTriangles = 32768 triangles each), so the reading reports as it goes.
  write_stl(dir / "grid.stl", flat_grid(190, 190, 0.1f));
  Recorder recorder;
  IngestOptions o = small_options(dir / "grid.stl", dir / "w", 1 << 15);
  o.on_progress = recorder.callback();
  ASSERT_TRUE(ingest_mesh(o).ok());
  const std::uint64_t file_bytes = std::filesystem::file_size(dir / "grid.stl");
  for (const char* phase : {"scan", "distribute"}) {
    std::vector<std::uint64_t> done;
    for (const Call& c : recorder.calls()) {
      if (c.phase == phase) done.push_back(c.done);
    }
    // Start, after the first and the second batch, end; a batch of 32768 triangles is 50 B each in the file.
    EXPECT_EQ(done, (std::vector<std::uint64_t>{0, 84 + 50 * 32768, 84 + 50 * 65536, file_bytes})) << phase;
  }
  EXPECT_EQ(names(phases_of(recorder)), (std::vector<std::string>{"scan", "distribute", "weld", "encode"}));
}

TEST(StageProgress, NormalsReportsEveryPassInTilesAndWritesTheSameTiles) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.6);
  for (const char* work : {"plain", "reported"}) {
    ASSERT_TRUE(ingest_mesh(small_options(dir / "octant.stl", dir / work)).ok());
  }
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  NormalsOptions o;
  o.work_dir = dir / "plain";
  o.smoothing_passes = 3;
  o.memory_budget_bytes = kMinNormalsMemoryBytes;
  ASSERT_TRUE(compute_normals(o).ok());
  Recorder recorder;
  o.work_dir = dir / "reported";
  o.on_progress = recorder.callback();
  ASSERT_TRUE(compute_normals(o).ok());

  const std::vector<Phase> phases = phases_of(recorder);
  EXPECT_EQ(names(phases),
            (std::vector<std::string>{"spill", "area", "smooth 1", "smooth 2", "smooth 3", "write"}));
  const std::uint32_t tiles = tile_count(dir / "reported");
  std::uint64_t reports = 0;
  for (const Phase& p : phases) {
    EXPECT_TRUE(p.ended) << p.name;
    EXPECT_EQ(p.unit, "tiles");
    EXPECT_EQ(p.total, tiles) << p.name;
  }
  for (const Call& c : recorder.calls()) reports += c.phase == "area" ? 1 : 0;
  EXPECT_EQ(reports, tiles + 1u) << "one report per tile and the start";
  expect_same_tiles(dir / "plain", dir / "reported");
}

TEST(StageProgress, LabelAndPlanReportTheirPassesAndTheBandsInRegionsAndWriteTheSameTiles) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  for (const char* work : {"plain", "reported"}) ingest_and_normals(dir / "octant.stl", dir / work);
  const std::filesystem::path texture = write_test_texture(dir.path());
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  PlanOptions o;
  o.texture = texture;
  o.pixel_size_mm = 0.2;
  auto bins = parse_bin_spec("latlong:4x8");
  ASSERT_TRUE(bins.ok());
  o.label.bins = bins.value();
  o.loops = 9;
  o.blend_loops = 2;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  o.work_dir = dir / "plain";
  ASSERT_TRUE(plan_quilting(o).ok());
  Recorder label, plan;
  o.work_dir = dir / "reported";
  o.label.on_progress = label.callback();
  o.on_progress = plan.callback();
  auto report = plan_quilting(o);
  ASSERT_TRUE(report.ok()) << report.error().message;

  const std::uint32_t tiles = tile_count(dir / "reported");
  const std::vector<Phase> label_phases = phases_of(label);
  // The plan gives the label stage no maximum extent (the texture tiles, regions of any size fit it), so there are
  // no "extent" and "split" passes.
  EXPECT_EQ(names(label_phases), (std::vector<std::string>{"ghosts", "shared", "label", "cones", "write"}));
  for (const Phase& p : label_phases) {
    EXPECT_TRUE(p.ended) << p.name;
    if (p.name != "cones") {
      EXPECT_EQ(p.total, tiles) << p.name;
    }
  }
  const std::vector<Phase> plan_phases = phases_of(plan);
  ASSERT_EQ(names(plan_phases), (std::vector<std::string>{"index", "seeds", "bands", "write"}));
  for (const Phase& p : plan_phases) {
    EXPECT_TRUE(p.ended) << p.name;
    EXPECT_EQ(p.unit, p.name == "bands" ? "regions" : "tiles") << p.name;
    EXPECT_EQ(p.total, p.name == "bands" ? report.value().record.regions.size() : tiles) << p.name;
  }
  expect_same_tiles(dir / "plain", dir / "reported");
}

TEST(StageProgress, ExportReportsEachPassAndWritesTheSameFile) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 1.0);
  ASSERT_TRUE(ingest_mesh(small_options(dir / "octant.stl", dir / "w")).ok());
  auto store = TileStore::open(dir / "w", 16 << 20);
  ASSERT_TRUE(store.ok());
  ASSERT_TRUE(export_mesh(store.value(), {.output = dir / "plain.ply", .format = ExportFormat::Ply, .normals = false,
                                          .on_progress = {}, .is_cancelled = {}})
                  .ok());
  Recorder recorder;
  ASSERT_TRUE(export_mesh(store.value(), {.output = dir / "reported.ply",
                                          .format = ExportFormat::Ply,
                                          .normals = false,
                                          .on_progress = recorder.callback(),
                                          .is_cancelled = {}})
                  .ok());
  const std::vector<Phase> phases = phases_of(recorder);
  ASSERT_EQ(names(phases), (std::vector<std::string>{"vertices", "faces"}));
  for (const Phase& p : phases) {
    EXPECT_TRUE(p.ended);
    EXPECT_EQ(p.total, store.value().tile_count());
  }
  EXPECT_EQ(test::read_bytes(dir / "plain.ply"), test::read_bytes(dir / "reported.ply"));
}

TEST(StageProgress, ACancelledPhaseGetsNoEnd) {
  ScratchDir dir;
  write_demo_part(dir / "octant.stl", DemoShape::Octant, 0.6);
  ASSERT_TRUE(ingest_mesh(small_options(dir / "octant.stl", dir / "w")).ok());
  const std::uint32_t tiles = tile_count(dir / "w");
  const tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
  Recorder recorder;
  NormalsOptions o;
  o.work_dir = dir / "w";
  o.smoothing_passes = 2;
  std::uint32_t asked = 0;
  o.is_cancelled = [&] { return ++asked > tiles + 2; };  // the third tile of phase "area"
  o.on_progress = recorder.callback();
  auto cancelled = compute_normals(o);
  ASSERT_FALSE(cancelled.ok());
  ASSERT_EQ(cancelled.error().code, ErrorCode::Cancelled);
  const std::vector<Phase> phases = phases_of(recorder);
  ASSERT_EQ(names(phases), (std::vector<std::string>{"spill", "area"}));
  EXPECT_TRUE(phases[0].ended);
  EXPECT_FALSE(phases[1].ended);
  EXPECT_EQ(recorder.calls().back().done, 2u) << "two tiles of phase area finished";
}

}  // namespace
}  // namespace grain::streaming
