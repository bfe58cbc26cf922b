// `grain plan` end to end: plans once and says so the second time, writes plan.json with the keys, and
// refuses bad options with exit code 2 and a message naming the option.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

// An octant part ingested into `work` with smoothed normals, and a procedural texture.
void prepare(const ScratchDir& dir, const std::filesystem::path& work) {
  const auto part = dir / "octant.stl";
  for (const std::string& command :
       {"gen part --shape octant --edge 1.0 -o " + quoted(part),
        "ingest " + quoted(part) + " --work " + quoted(work) + " --tile-triangles 1024 --memory 64M",
        "normals --work " + quoted(work) + " --memory 64M",
        "gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png")}) {
    const auto out = run_grain(command);
    ASSERT_EQ(out.exit_code, 0) << command << ": " << out.output;
  }
}

TEST(PlanCommand, PlansOnceAndWritesThePlan) {
  ScratchDir dir;
  const auto work = dir / "w";
  prepare(dir, work);
  const std::string base = "plan --work " + quoted(work) + " --texture " + quoted(dir / "grain.png") +
                           " --pixel-size 0.2 --regions bins --bins latlong:4x8 --loops 9 --blend-loops 2 --memory 64M";
  const auto first = run_grain(base + " --threads 2");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("planned"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("plan: bands"), std::string::npos) << "one progress line per phase";
  // The 256 px sample made tileable at twice its side: 512 px of 0.2 mm.
  EXPECT_NE(first.output.find("tileable texture 512 x 512 px quilted from the 256 x 256 px sample"), std::string::npos)
      << first.output;
  EXPECT_NE(first.output.find("repeats every 102.4 x 102.4 mm"), std::string::npos) << first.output;
  const auto second = run_grain(base);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("already planned"), std::string::npos) << second.output;
  // The user's texture as it is: another plan (then kept), on the sample's own 256 px.
  const auto tiles = run_grain(base + " --texture-tiles");
  ASSERT_EQ(tiles.exit_code, 0) << tiles.output;
  EXPECT_NE(tiles.output.find("texture 256 x 256 px as it is (it tiles), repeats every 51.2 x 51.2 mm"),
            std::string::npos)
      << tiles.output;
  EXPECT_NE(run_grain(base + " --texture-tiles").output.find("already planned"), std::string::npos);

  const auto inspect = run_grain("inspect " + quoted(work));
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("plan                 7 regions, band rings, seam graphcut"), std::string::npos)
      << inspect.output;
  EXPECT_NE(inspect.output.find("plan texture         texture 256 x 256 px as it is"), std::string::npos)
      << inspect.output;
  // New labels make the plan meaningless: relabelling removes it.
  const auto relabel = run_grain("label --work " + quoted(work) + " --regions bins --bins latlong:12x12 --memory 64M");
  ASSERT_EQ(relabel.exit_code, 0) << relabel.output;
  EXPECT_FALSE(std::filesystem::exists(work / "tiles" / "plan.json"));
  ASSERT_EQ(run_grain(base).exit_code, 0);

  std::ifstream file(work / "tiles" / "plan.json");
  const nlohmann::json j = nlohmann::json::parse(file, nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j.at("bins"), "latlong:4x8");
  EXPECT_FALSE(j.at("parameters").at("texture_tiles").get<bool>());
  EXPECT_EQ(j.at("tiled_texture").at("size"), nlohmann::json::array({512, 512}));
  EXPECT_EQ(j.at("tiled_texture").at("period_mm"), nlohmann::json::array({102.4, 102.4}));
  EXPECT_TRUE(std::filesystem::exists(work / "tiles" / "plan_texture.f32"));
  for (const char* key : {"seam_rms_before", "seam_rms_after", "peak_rss_bytes", "tiles_paged", "regions"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_EQ(j.at("regions").size(), 7u);
  for (const char* key : {"id", "bin", "area_mm2", "triangles", "normal", "offset_px", "order", "initial",
                          "elongation_bound_percent", "elongation_bound2_percent", "elongation_max_percent",
                          "elongation_mean_percent", "placement_rms", "seam_rms_before", "seam_rms_after"}) {
    EXPECT_TRUE(j.at("regions")[0].contains(key)) << key;
  }
}

TEST(PlanCommand, BadOptionsExitWithCode2AndNameTheOption) {
  ScratchDir dir;
  const auto work = dir / "w";
  prepare(dir, work);
  const std::string base = "plan --work " + quoted(work) + " --texture " + quoted(dir / "grain.png");
  const std::pair<const char*, const char*> bad[] = {{" --pixel-size 0", "--pixel-size"},
                                                     {" --pixel-size 0.2 --band loops", "--band"},
                                                     {" --pixel-size 0.2 --seam dp", "--seam"},
                                                     {" --pixel-size 0.2 --seam paper", "--seam"},
                                                     {" --pixel-size 0.2 --loops 2", "--loops"},
                                                     {" --pixel-size 0.2 --blend-loops 11", "--blend-loops"},
                                                     {" --pixel-size 0.2 --crease-angle 0", "--crease-angle"},
                                                     {" --pixel-size 0.2 --bins cube:4", "--bins"},
                                                     {" --pixel-size 0.2 --memory 1M", "--memory"}};
  for (const auto& [option, name] : bad) {
    const auto out = run_grain(base + option);
    EXPECT_EQ(out.exit_code, 2) << option << ": " << out.output;
    EXPECT_NE(out.output.find(name), std::string::npos) << option << ": " << out.output;
  }
  const auto missing = run_grain("plan --work " + quoted(work) + " --texture " + quoted(dir / "none.png") +
                                 " --pixel-size 0.2");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.output.find("none.png"), std::string::npos) << missing.output;
  EXPECT_FALSE(std::filesystem::exists(work / "tiles" / "plan.json"));
}

}  // namespace
}  // namespace grain::test
