// `grain label` end to end: labels once and says so the second time, shows in `grain inspect DIR`, writes the
// table, and refuses bad options with exit code 2 and a message naming the option.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

// An octant part ingested into `work`, with smoothed normals when `normals`.
void prepare(const ScratchDir& dir, const std::filesystem::path& work, bool normals) {
  const auto part = dir / "octant.stl";
  auto out = run_grain("gen part --shape octant --edge 1.0 -o " + quoted(part));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  out = run_grain("ingest " + quoted(part) + " --work " + quoted(work) + " --tile-triangles 1024 --memory 64M");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  if (!normals) return;
  out = run_grain("normals --work " + quoted(work) + " --memory 64M");
  ASSERT_EQ(out.exit_code, 0) << out.output;
}

TEST(LabelCommand, LabelsOnceShowsInInspectAndWritesTheTable) {
  ScratchDir dir;
  const auto work = dir / "w";
  prepare(dir, work, true);
  const std::string base = "label --work " + quoted(work) + " --regions bins --bins latlong:4x8 --projection paper";
  const auto first = run_grain(base + " --eject 0,0,2 --memory 64M --threads 2");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("labelled"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("7 regions"), std::string::npos) << first.output;
  EXPECT_NE(first.output.find("label: write"), std::string::npos) << "one progress line per phase";
  const auto second = run_grain(base);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("already labelled"), std::string::npos) << second.output;

  const auto inspect = run_grain("inspect " + quoted(work));
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("label"), std::string::npos) << inspect.output;
  EXPECT_NE(inspect.output.find("7 in 1 parts (bins latlong:4x8, projection paper)"), std::string::npos)
      << inspect.output;

  std::ifstream table(work / "tiles" / "regions.json");
  const nlohmann::json j = nlohmann::json::parse(table, nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j.at("bins"), "latlong:4x8");
  EXPECT_EQ(j.at("projection"), "paper");
  EXPECT_EQ(j.at("eject"), nlohmann::json::array({0.0, 0.0, 1.0}));
  ASSERT_EQ(j.at("regions").size(), 7u);
  for (const char* key : {"id", "bin", "part", "area_mm2", "triangles", "normal", "u", "v", "elongation_bound_percent",
                          "elongation_bound2_percent", "elongation_max_percent", "elongation_mean_percent",
                          "neighbours"}) {
    EXPECT_TRUE(j.at("regions")[0].contains(key)) << key;
  }
  for (const char* key : {"regions", "non_manifold_edges", "degenerate_triangles", "peak_rss_bytes", "seconds"}) {
    EXPECT_TRUE(j.at("totals").contains(key)) << key;
  }
}

// `grain run --eject auto` takes the draft from --depth and --draft-rule (0.03 mm x 60 = 1.8 degrees, which the
// panel's 3-10 degree walls all have along +z), labels along what it found and records it with the draft classes.
TEST(LabelCommand, RunWithEjectAutoFindsThePanelsPullAndReportsIt) {
  ScratchDir dir;
  const auto part = dir / "panel.stl";
  auto out = run_grain("gen part --shape panel --edge 3 -o " + quoted(part));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const std::string run = "run " + quoted(part) + " -o " + quoted(dir / "out.stl") + " --work " + quoted(dir / "w") +
                          " --edge 2 --eject auto --depth 0.03 --memory 256M --stage ";
  for (const char* stage : {"ingest", "normals", "label"}) {
    out = run_grain(run + stage);
    ASSERT_EQ(out.exit_code, 0) << out.output;
  }
  EXPECT_NE(out.output.find("--eject auto for 1.8 deg of draft: pull"), std::string::npos) << out.output;
  std::ifstream table(dir / "w" / "tiles" / "regions.json");
  const nlohmann::json regions = nlohmann::json::parse(table, nullptr, false);
  ASSERT_FALSE(regions.is_discarded());
  const nlohmann::json& pull = regions.at("pull");
  EXPECT_DOUBLE_EQ(pull.at("required_draft_deg").get<double>(), 1.8);
  const nlohmann::json& best = pull.at("scored")[0];
  EXPECT_GT(best.at("direction")[2].get<double>(), std::cos(2.0 * 3.14159265358979 / 180));
  EXPECT_EQ(pull.at("draft_classes").size(), 8u);
  EXPECT_DOUBLE_EQ(regions.at("eject_auto_draft_deg").get<double>(), 1.8);
  EXPECT_EQ(regions.at("eject"), best.at("direction"));
}

TEST(LabelCommand, BadOptionsExitWithCode2AndNameTheOption) {
  ScratchDir dir;
  const auto work = dir / "w";
  prepare(dir, work, false);
  const std::string base = "label --work " + quoted(work);
  const auto no_normals = run_grain(base);
  EXPECT_EQ(no_normals.exit_code, 2) << no_normals.output;
  EXPECT_NE(no_normals.output.find("the normals stage has not finished; run grain normals first"), std::string::npos)
      << no_normals.output;
  const std::pair<const char*, const char*> bad[] = {{" --bins latlong:1x8", "--bins"},
                                                     {" --bins healpix:0", "--bins"},
                                                     {" --bins cube:4", "--bins"},
                                                     {" --eject 0,0,0", "--eject"},
                                                     {" --eject 1,2", "--eject"},
                                                     {" --eject-draft 5", "--eject-draft"},
                                                     {" --eject auto --eject-draft 95", "--eject-draft"},
                                                     {" --projection central", "--projection"},
                                                     {" --min-region-area -1", "--min-region-area"},
                                                     {" --max-extent 0", "--max-extent"},
                                                     {" --memory 1M", "--memory"},
                                                     {" --threads -3", "--threads"}};
  for (const auto& [option, name] : bad) {
    const auto out = run_grain(base + option);
    EXPECT_EQ(out.exit_code, 2) << option << ": " << out.output;
    EXPECT_NE(out.output.find(name), std::string::npos) << option << ": " << out.output;
  }
  const auto absent = run_grain("label --work " + quoted(dir / "none"));
  EXPECT_NE(absent.exit_code, 0) << absent.output;
}

}  // namespace
}  // namespace grain::test
