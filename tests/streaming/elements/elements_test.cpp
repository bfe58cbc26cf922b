// The elements stage and its bake: a closed box grained with studs stays watertight and its top carries the studs
// whole (offsets the higher of grain and stud), walls without draft get none, the same files at any thread count and
// the same elements at any tile size, resuming, and refusals (a swatch that is not a height field, damaged files,
// apply asking for elements the folder has not got).
#include "grain/streaming/elements.hpp"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <set>
#include <tuple>

#include "grain/core/mesh_analysis.hpp"
#include "grain/io/swatch_io.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/merge.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "grain/streaming/work_folder.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/mesh_files.hpp"
#include "support/sanitizers.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

void prepare(const std::filesystem::path& input, const std::filesystem::path& work,
             const std::filesystem::path& texture, std::uint32_t tile_triangles = kMinTileTriangles) {
  ingest_and_normals(input, work, tile_triangles);
  PlanOptions o;
  o.work_dir = work;
  o.texture = texture;
  o.pixel_size_mm = 0.2;
  o.loops = 5;
  o.blend_loops = 2;
  o.memory_budget_bytes = kMinPlanMemoryBytes;
  auto planned = plan_quilting(o);
  ASSERT_TRUE(planned.ok()) << planned.error().message;
}

ElementsOptions elements_options(const std::filesystem::path& work, const std::filesystem::path& swatch) {
  ElementsOptions o;
  o.work_dir = work;
  o.swatch = swatch;
  o.memory_budget_bytes = kMinElementsMemoryBytes;
  return o;
}

ElementsReport quilt(const ElementsOptions& o, int threads = 2) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  auto r = quilt_die_elements(o);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : ElementsReport{};
}

ApplyOptions apply_options(const std::filesystem::path& work) {
  ApplyOptions o;
  o.work_dir = work;
  o.rule.depth_mm = 0.1;
  o.elements = true;
  o.memory_budget_bytes = kMinApplyMemoryBytes;
  return o;
}

std::vector<std::byte> bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(c.size());
  std::memcpy(out.data(), c.data(), c.size());
  return out;
}

// Every element of the folder once, whatever tiles hold it.
std::set<std::tuple<std::uint32_t, std::uint32_t, double, double>> all_elements(const std::filesystem::path& work) {
  auto store = TileStore::open(work, 64 << 20);
  EXPECT_TRUE(store.ok());
  std::set<std::tuple<std::uint32_t, std::uint32_t, double, double>> out;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto list = read_tile_elements(work, id);
    EXPECT_TRUE(list.ok()) << list.error().message;
    for (const ElementInstance& e : list.value()) out.insert({e.chart, e.shape, e.tx, e.ty});
  }
  return out;
}

class ElementsStage : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir();
    texture_ = write_test_texture(dir_->path(), 256, 0.2);
    // Under the sanitizers, 4 times fewer studs (the synthesis is most of the time).
    const double pitch = test::kUnderAddressSanitizer ? 8.0 : 4.0;
    auto swatch = make_swatch({.kind = SwatchKind::Studs, .pitch_mm = pitch, .jitter = 0.25, .seed = 2});
    ASSERT_TRUE(swatch.ok());
    for (const SwatchElement& e : swatch.value().elements) tallest_ = std::max(tallest_, measure_element(e).height_mm);
    swatch_ = dir_->path() / "studs.ply";
    ASSERT_TRUE(io::write_swatch(swatch_, swatch.value()).ok());
    write_demo_part(path("box.stl"), DemoShape::Box, test::kUnderAddressSanitizer ? 2.0 : 1.0);
    prepare(path("box.stl"), path("box"), texture_);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::filesystem::path path(const std::string& name) { return dir_->path() / name; }
  static ScratchDir* dir_;
  static std::filesystem::path texture_, swatch_;
  static inline double tallest_ = 0;
};
ScratchDir* ElementsStage::dir_ = nullptr;
std::filesystem::path ElementsStage::texture_, ElementsStage::swatch_;

TEST_F(ElementsStage, AClosedBoxCarriesWholeStudsOnItsTopStaysClosedAndItsWallsGetNone) {
  const ElementsReport r = quilt(elements_options(path("box"), swatch_));
  const ElementsFigures& f = r.record.figures;
  // The top is 60 x 40 mm, a stud every 16 mm² (64 under the sanitizers), less the fillets' band.
  EXPECT_GT(f.quilting.placed, test::kUnderAddressSanitizer ? 6u : 60u);
  EXPECT_GT(f.quilting.refused_draft, 0u);     // the walls have no draft for a 0.8 mm stud
  EXPECT_LE(f.area_distortion_max, 0.05);
  EXPECT_GE(f.footprint_within_5pct, 0.99);
  EXPECT_EQ(f.swatch_elements, 144u);
  EXPECT_GT(tallest_, 0.5);
  auto applied = apply_displacement(apply_options(path("box")));
  ASSERT_TRUE(applied.ok()) << applied.error().message;
  EXPECT_GT(applied.value().figures.element_vertices, 0u);
  EXPECT_NE(applied.value().parameters.elements_hash, 0u);
  // Vertices: those on the top under a stud stand at the stud's height (over the grain's 0.1 mm), the walls' vertices
  // keep the grain's reduced depth.
  auto store = TileStore::open(path("box"), 64 << 20);
  ASSERT_TRUE(store.ok());
  std::uint64_t top_studs = 0;
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto loaded = store.value().tile(id);
    ASSERT_TRUE(loaded.ok());
    auto displaced = read_tile_file(applied_tile_path(path("box"), id));
    ASSERT_TRUE(displaced.ok());
    const auto normals = loaded.value()->vertex_attribute<Vec3f>(kSmoothedNormalStream);
    const auto offsets = displaced.value().vertex_attribute<float>(kDisplacementStream);
    for (std::uint32_t v = 0; v < loaded.value()->owned_count(); ++v) {
      const Vec3f n = (*normals)[v];
      const float offset = (*offsets)[v];
      EXPECT_LE(offset, tallest_ + 1e-5);
      if (std::abs(n.z) < 0.05f) {
        EXPECT_LE(offset, 0.1f);  // a wall: draft 0-3 deg allows at most 0.05 mm
      }
      if (n.z > 0.999f && offset > 0.3f) ++top_studs;
    }
  }
  EXPECT_GE(top_studs, f.quilting.placed);  // a vertex or more under each stud (1 mm edges, studs 3 mm across)
  MergeOptions m;
  m.work_dir = path("box");
  m.output = path("box_out.stl");
  m.format = ExportFormat::Stl;
  auto merged = merge_applied(m);
  ASSERT_TRUE(merged.ok()) << merged.error().message;
  auto soup = test::read_all_triangles(path("box_out.stl"));
  ASSERT_TRUE(soup.ok());
  const test::IndexedMesh mesh = test::index_triangles(soup.value());
  auto stats = analyze_mesh(mesh.vertices, mesh.faces);
  ASSERT_TRUE(stats.ok());
  EXPECT_TRUE(stats.value().is_closed_manifold());
  EXPECT_EQ(stats.value().vertex_count, store.value().manifest().counts.vertices);
  // Again with the same parameters: done; apply's records name the elements, so they are reused too.
  EXPECT_TRUE(quilt(elements_options(path("box"), swatch_)).already_done);
  auto again = apply_displacement(apply_options(path("box")));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again.value().tiles_applied, 0u);
}

TEST_F(ElementsStage, GivesTheSameFilesAtAnyThreadCountAndTheSameElementsAtAnyTileSize) {
  if (test::kUnderAddressSanitizer) GTEST_SKIP() << "three whole stages; the Release suite runs it";
  prepare(path("box.stl"), path("box_b"), texture_);
  prepare(path("box.stl"), path("box_c"), texture_, 1u << 20);
  quilt(elements_options(path("box_b"), swatch_), 1);
  quilt(elements_options(path("box_c"), swatch_), 2);
  auto store = TileStore::open(path("box_b"), 64 << 20);
  ASSERT_TRUE(store.ok());
  quilt(elements_options(path("box"), swatch_), 2);  // done by the test before, or now
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    const std::string name = "tiles/elements/" + tile_number(id) + ".bin";
    EXPECT_EQ(bytes_of(path("box") / name), bytes_of(path("box_b") / name)) << name;
  }
  EXPECT_EQ(bytes_of(path("box") / "tiles/elements/shapes.bin"), bytes_of(path("box_b") / "tiles/elements/shapes.bin"));
  const auto many = all_elements(path("box_b")), one = all_elements(path("box_c"));
  EXPECT_GT(many.size(), 60u);
  EXPECT_EQ(many, one);
}

TEST_F(ElementsStage, RefusesASwatchElementThatIsNotAHeightFieldNamingIt) {
  // Element 1 floats 0.5 mm over the base.
  auto swatch = make_swatch({.kind = SwatchKind::Domes, .pitch_mm = 4.0, .seed = 1});
  ASSERT_TRUE(swatch.ok());
  for (Vec3f& p : swatch.value().elements[1].positions) p.z += 0.5f;
  const std::filesystem::path bad = path("floating.ply");
  ASSERT_TRUE(io::write_swatch(bad, swatch.value()).ok());
  auto r = quilt_die_elements(elements_options(path("box"), bad));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("floating.ply"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("element 1 "), std::string::npos) << r.error().message;
}

TEST_F(ElementsStage, RefusesElementsTooSmallForTheMesh) {
  ElementsOptions o = elements_options(path("box"), swatch_);
  o.scale = 0.05;  // studs 0.2 mm apart on a mesh of 1 mm edges (2 mm under the sanitizers)
  auto r = quilt_die_elements(o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
  EXPECT_NE(r.error().message.find("mesh edges"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("studs.ply"), std::string::npos) << r.error().message;
}

TEST_F(ElementsStage, ApplyRefusesElementsTheFolderHasNot) {
  ScratchDir dir;
  write_stl(dir / "plate.stl", flat_grid(20, 20, 1.0f));
  prepare(dir / "plate.stl", dir / "plate", texture_);
  auto r = apply_displacement(apply_options(dir / "plate"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("elements stage has not finished"), std::string::npos) << r.error().message;
}

TEST_F(ElementsStage, DamagedElementFilesAreRefusedWithTheFileAndOffset) {
  quilt(elements_options(path("box"), swatch_));
  ScratchDir dir;
  const std::filesystem::path tiles = path("box") / "tiles" / "elements";
  for (const std::string name : {"shapes.bin", "000000.bin"}) {
    const std::vector<std::byte> good = bytes_of(tiles / name);
    const std::filesystem::path copy = dir.path() / "tiles" / "elements" / name;
    std::filesystem::create_directories(copy.parent_path());
    const auto read = [&] {
      return name == "shapes.bin" ? read_element_shapes(dir.path()).status() : read_tile_elements(dir.path(), 0).status();
    };
    const auto write = [&](std::span<const std::byte> b) {
      std::ofstream out(copy, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    };
    write(good);
    ASSERT_TRUE(read().ok()) << name;
    for (std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{19}, good.size() / 2, good.size() - 1}) {
      write(std::span(good).first(cut));
      const Status s = read();
      ASSERT_FALSE(s.ok()) << name << " cut at " << cut;
      EXPECT_NE(s.error().message.find(name), std::string::npos) << s.error().message;
      EXPECT_NE(s.error().message.find("offset"), std::string::npos) << s.error().message;
    }
    std::vector<std::byte> flipped = good;
    flipped[flipped.size() / 2] ^= std::byte{0x40};
    write(flipped);
    const Status s = read();
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find("damaged"), std::string::npos) << s.error().message;
  }
}

}  // namespace
}  // namespace grain::streaming
