// `--eject auto` over the tiles: the generated parts' pull directions, turned anywhere, are found; the choice does
// not depend on tiling or threads; a finished search is not redone.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>

#include "grain/core/demo_parts.hpp"
#include "grain/core/pull_direction.hpp"
#include "grain/streaming/label.hpp"
#include "streaming/ingest_test_util.hpp"
#include "streaming/stage_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

constexpr double kDegree = std::numbers::pi / 180.0;
const Vec3d kTurnAxis = normalized(Vec3d{1, 2, 3});
constexpr double kTurnDeg = 40;

Vec3d turned(Vec3d p) {
  const double c = std::cos(kTurnDeg * kDegree), s = std::sin(kTurnDeg * kDegree);
  return p * c + cross(kTurnAxis, p) * s + kTurnAxis * (dot(kTurnAxis, p) * (1 - c));
}

std::vector<Triangle> turned_part(DemoShape shape, double edge_mm) {
  auto generator = DemoPartGenerator::create({.shape = shape, .edge_length_mm = edge_mm});
  EXPECT_TRUE(generator.ok());
  std::vector<Triangle> out(generator.value().triangle_count());
  EXPECT_EQ(generator.value().generate(out), out.size());
  for (Triangle& t : out) {
    for (Vec3f& v : t.v) v = vec_cast<float>(turned(vec_cast<double>(v)));
  }
  return out;
}

LabelOptions auto_options(const std::filesystem::path& work, double draft_deg) {
  LabelOptions o;
  o.work_dir = work;
  o.eject_auto_draft_deg = draft_deg;
  o.memory_budget_bytes = kMinLabelMemoryBytes;
  return o;
}

double angle_deg(Vec3d a, Vec3d b) { return std::acos(std::min(1.0, std::abs(dot(a, b)))) / kDegree; }

// Each part's pull as a mold designer would set it: the panel's +z, where its walls (3-10 degrees) all have the
// 2 degrees of draft asked for, and the octant's axis of symmetry (35 degrees of draft everywhere). (The box has
// vertical walls: no direction is its true pull under a draft rule, and the search tilts the pull by about 3
// degrees so every wall gets 2.)
TEST(PullSearch, FindsTheGeneratedPartsPullDirectionsTurnedAnywhere) {
  const ScratchDir dir;
  for (const auto& [shape, pull] :
       {std::pair{DemoShape::Panel, Vec3d{0, 0, 1}}, std::pair{DemoShape::Octant, normalized(Vec3d{1, 1, 1})}}) {
    const std::string name(demo_shape_name(shape));
    write_stl(dir / (name + ".stl"), turned_part(shape, 2.0));
    ingest_and_normals(dir / (name + ".stl"), dir / name, kMinTileTriangles, 2);
    auto r = label_regions(auto_options(dir / name, 2.0));
    ASSERT_TRUE(r.ok()) << r.error().message;
    const RegionsRecord& record = r.value().record;
    ASSERT_TRUE(record.pull.has_value());
    const PullSearchRecord& p = *record.pull;
    EXPECT_LT(angle_deg(record.parameters.eject, turned(pull)), 2.0) << name;
    EXPECT_LT(angle_deg(record.parameters.eject, p.scored.front().direction), 1e-6);
    EXPECT_GE(p.scored.size(), 4u);  // at least one optimum and the three axes
    for (const PullScore& s : p.scored) EXPECT_LE(p.scored.front().score, s.score) << name;
    double classes = p.scored.front().undercut_mm2;
    for (const double a : p.class_area_mm2) classes += a;
    EXPECT_NEAR(classes, p.area_mm2, 1e-6 * p.area_mm2) << name;
    EXPECT_LT(p.scored.front().undercut_mm2, 1e-3 * p.area_mm2) << name;
  }
}

TEST(PullSearch, SameChoiceAtEveryTileSizeAndThreadCountAndNotRedone) {
  const ScratchDir dir;
  write_stl(dir / "panel.stl", turned_part(DemoShape::Panel, 3.0));
  std::optional<PullSearchRecord> first;
  for (const std::uint32_t tile : {kMinTileTriangles, 1u << 20}) {
    for (const int threads : {1, 2}) {
      const std::filesystem::path work = dir / ("w" + std::to_string(tile) + "_" + std::to_string(threads));
      const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      ingest_and_normals(dir / "panel.stl", work, tile, 2);
      auto r = label_regions(auto_options(work, 6.0));
      ASSERT_TRUE(r.ok()) << r.error().message;
      const PullSearchRecord& p = *r.value().record.pull;
      if (!first) {
        first = p;
        continue;
      }
      ASSERT_EQ(p.scored.size(), first->scored.size());
      for (std::size_t k = 0; k < p.scored.size(); ++k) {
        EXPECT_EQ(p.scored[k].direction, first->scored[k].direction);
        EXPECT_EQ(p.scored[k].reduced_mm2, first->scored[k].reduced_mm2);
        EXPECT_EQ(p.scored[k].undercut_mm2, first->scored[k].undercut_mm2);
      }
      EXPECT_EQ(p.class_area_mm2, first->class_area_mm2);
    }
  }
  const std::filesystem::path work = dir / ("w" + std::to_string(kMinTileTriangles) + "_1");
  auto again = label_regions(auto_options(work, 6.0));
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again.value().already_done);
  auto other = label_regions(auto_options(work, 3.0));  // another requirement is another search
  ASSERT_TRUE(other.ok());
  EXPECT_FALSE(other.value().already_done);
  LabelOptions manual = auto_options(work, 0);
  manual.eject_auto_draft_deg.reset();
  auto given = label_regions(manual);
  ASSERT_TRUE(given.ok());
  EXPECT_FALSE(given.value().already_done);
  EXPECT_FALSE(given.value().record.pull.has_value());
  EXPECT_EQ(given.value().record.parameters.eject, (Vec3d{0, 0, 1}));
}

TEST(PullSearch, RefusesADraftOutOfRange) {
  for (const double bad : {-1.0, 90.0, std::nan("")}) {
    auto r = label_regions(auto_options("/nonexistent", bad));
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("`eject_auto_draft_deg`"), std::string::npos);
  }
}

}  // namespace
}  // namespace grain::streaming
