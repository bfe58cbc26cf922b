// `grain gen swatch`, `grain inspect` of a swatch and `grain quilt-elements` end to end, as a user runs them.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>
#include <string>

#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

std::filesystem::path gen_swatch(const ScratchDir& dir, const std::string& kind, const std::string& extra = "") {
  const auto path = dir / (kind + ".ply");
  const auto out = run_grain("gen swatch --kind " + kind + " --pitch 2 " + extra + " -o " + quoted(path));
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return path;
}

nlohmann::json json_of(const std::string& args) {
  const auto out = run_grain_stdout(args);
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return nlohmann::json::parse(out.output, nullptr, /*allow_exceptions=*/false);
}

std::string bytes_of(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(GenSwatch, EveryKindIsASwatchOfClosedHeightFieldsThatInspectRecognises) {
  ScratchDir dir;
  for (const char* kind : {"studs", "domes", "hex", "knurl", "stitches"}) {
    // The default base (12 pitches) for one kind, a smaller one for the others to keep the suite fast.
    const bool is_default = std::string(kind) == "studs";
    const auto j = json_of("inspect --json " + quoted(gen_swatch(dir, kind, is_default ? "" : "--size 12x12")));
    EXPECT_EQ(j["kind"], "swatch") << kind;
    EXPECT_GT(j["elements"].get<int>(), is_default ? 100 : 20) << kind;
    EXPECT_EQ(j["closed"], j["elements"]) << kind;
    EXPECT_EQ(j["height_fields"], j["elements"]) << kind;
    EXPECT_EQ(j["standing_on_base"], j["elements"]) << kind;
    EXPECT_EQ(j["per_element"].size(), j["elements"].get<std::size_t>()) << kind;
    EXPECT_EQ(j["base_size"][0], is_default ? 24.0 : 12.0) << kind;  // 12 pitches by default
  }
}

TEST(GenSwatch, TheSameSeedGivesTheSameBytesAndAnotherSeedOthers) {
  ScratchDir dir;
  const std::string a = bytes_of(gen_swatch(dir, "domes", "--seed 4"));
  const std::string b = bytes_of(gen_swatch(dir, "domes", "--seed 4"));
  const std::string c = bytes_of(gen_swatch(dir, "domes", "--seed 5"));
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(GenSwatch, RefusesABaseSmallerThanTwoPitches) {
  ScratchDir dir;
  const auto out = run_grain("gen swatch --pitch 2 --size 3x30 -o " + quoted(dir / "s.ply"));
  EXPECT_NE(out.exit_code, 0);
  EXPECT_NE(out.output.find("size"), std::string::npos) << out.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "s.ply"));
}

TEST(InspectSwatch, NamesTheElementsThatAreNotHeightFieldsOnTheBase) {
  ScratchDir dir;
  // Two closed tetrahedra: one standing on z = 0, one floating at z = 1.
  const auto path = dir / "two.obj";
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.2 0.2 0.5\n"
                         "v 5 0 1\nv 6 0 1\nv 5 1 1\nv 5.2 0.2 1.5\n"
                         "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n"
                         "f 5 7 6\nf 5 6 8\nf 6 7 8\nf 7 5 8\n";
  const auto out = run_grain_stdout("inspect --swatch " + quoted(path));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  EXPECT_NE(out.output.find("swatch of 2 elements"), std::string::npos) << out.output;
  EXPECT_NE(out.output.find("element 1 at"), std::string::npos) << out.output;
  EXPECT_NE(out.output.find("not standing on z = 0"), std::string::npos) << out.output;
  EXPECT_EQ(out.output.find("element 0 at"), std::string::npos) << out.output;
}

TEST(QuiltElements, WritesWholeElementsAndAReportOfTheMatchingAndTheCensus) {
  ScratchDir dir;
  const auto swatch = gen_swatch(dir, "studs", "--seed 2");
  const auto output = dir / "q.ply";
  const auto report = dir / "q.json";
  const auto out = run_grain("quilt-elements " + quoted(swatch) + " -o " + quoted(output) + " --size 24x18 --report " +
                             quoted(report));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto mesh = json_of("inspect --json " + quoted(output));
  EXPECT_EQ(mesh["kind"], "swatch");
  EXPECT_EQ(mesh["closed"], mesh["elements"]);
  EXPECT_EQ(mesh["height_fields"], mesh["elements"]);
  EXPECT_EQ(mesh["base_size"][0], 24.0);
  const auto r = nlohmann::json::parse(bytes_of(report));
  EXPECT_EQ(r["elements"], mesh["elements"]);
  EXPECT_EQ(r["sources"].size(), r["elements"].get<std::size_t>());
  EXPECT_GT(r["census"]["copied"].get<int>(), 0);
  EXPECT_LE(r["mismatch"]["chosen_over_random"].get<double>(), 0.5);
  EXPECT_NEAR(r["density"]["output_over_swatch"].get<double>(), 1.0, 0.1);
}

TEST(QuiltElements, GivesTheSameBytesAtAnyThreadCount) {
  ScratchDir dir;
  const auto swatch = gen_swatch(dir, "domes", "--size 16x16");
  for (const char* threads : {"1", "2"}) {
    const auto out = run_grain("quilt-elements " + quoted(swatch) + " -o " + quoted(dir / (std::string(threads) + ".ply")) +
                               " --size 10x10 --seed 9 --threads " + threads);
    ASSERT_EQ(out.exit_code, 0) << out.output;
  }
  EXPECT_EQ(bytes_of(dir / "1.ply"), bytes_of(dir / "2.ply"));
}

TEST(QuiltElements, ABrokenSwatchIsNamedAndLeavesNoOutput) {
  ScratchDir dir;
  const std::string whole = bytes_of(gen_swatch(dir, "hex"));
  const auto cut = dir / "cut.ply";
  std::ofstream(cut, std::ios::binary) << whole.substr(0, whole.size() / 2);
  const auto out = run_grain("quilt-elements " + quoted(cut) + " -o " + quoted(dir / "q.ply") + " --size 10");
  EXPECT_EQ(out.exit_code, 3) << out.output;
  EXPECT_NE(out.output.find("cut.ply"), std::string::npos) << out.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "q.ply"));
}

TEST(QuiltElements, ACellTooLargeForTheSwatchIsABadCommandLine) {
  ScratchDir dir;
  const auto out = run_grain("quilt-elements " + quoted(gen_swatch(dir, "studs")) + " -o " + quoted(dir / "q.ply") +
                             " --size 10 --cell 12");
  EXPECT_EQ(out.exit_code, 2) << out.output;
  EXPECT_NE(out.output.find("3 cells"), std::string::npos) << out.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "q.ply"));
}

TEST(QuiltElements, OverAPartsSurfaceEmbedsClosedElementsAndReportsThePatchesAndTheKeptShapes) {
  ScratchDir dir;
  const auto part = dir / "octant.stl";
  ASSERT_EQ(run_grain("gen part --shape octant --edge 2 -o " + quoted(part)).exit_code, 0);
  const auto swatch = dir / "studs.ply";
  ASSERT_EQ(run_grain("gen swatch --kind studs --pitch 3 -o " + quoted(swatch)).exit_code, 0);
  const auto output = dir / "on_part.ply";
  const auto report = dir / "on_part.json";
  const auto out = run_grain("quilt-elements " + quoted(swatch) + " --surface " + quoted(part) + " -o " +
                             quoted(output) + " --report " + quoted(report));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto mesh = json_of("inspect --swatch --json " + quoted(output));
  EXPECT_GT(mesh["elements"].get<int>(), 30);
  EXPECT_EQ(mesh["closed"], mesh["elements"]);
  const auto r = nlohmann::json::parse(bytes_of(report));
  EXPECT_EQ(r["elements"]["placed"], mesh["elements"]);
  EXPECT_LE(r["patches"]["max_area_distortion"].get<double>(), 0.05);
  EXPECT_GE(r["footprint_area_ratio"]["within_5pct"].get<double>(), 0.99);
}

TEST(QuiltElements, SizeAndSurfaceExcludeEachOther) {
  ScratchDir dir;
  const auto out = run_grain("quilt-elements s.ply --surface p.stl --size 10 -o " + quoted(dir / "q.ply"));
  EXPECT_EQ(out.exit_code, 2) << out.output;
}

// The die's stage as a user runs it: grain run --swatch on the closed demo box grains it with studs on its top,
// stays closed, and the report gives the elements; grain elements refuses a swatch that is not a height field.
TEST(ElementsOnTheDie, RunWithASwatchBakesTheStudsAndTheOutputStaysClosed) {
  ScratchDir dir;
  ASSERT_EQ(run_grain("gen part --shape box --edge 2 -o " + quoted(dir / "box.stl")).exit_code, 0);
  const auto swatch = dir / "studs.ply";
  ASSERT_EQ(run_grain("gen swatch --kind studs --pitch 6 -o " + quoted(swatch)).exit_code, 0);
  // A small texture of its own: the elements are what is tested here, not the built-in leather (slow to make under
  // the sanitizers).
  ASSERT_EQ(run_grain("gen texture --size 128 --pitch 0.5 --cell 3 -o " + quoted(dir / "t.png")).exit_code, 0);
  const auto report = dir / "r.json";
  const auto out = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + " --swatch " +
                             quoted(swatch) + " --texture " + quoted(dir / "t.png") + " --pixel-size 0.5" +
                             " --edge 2 --bins latlong:4x8 --loops 7 --blend-loops 2 --memory 256M --tile-triangles 1024 "
                             "--check --report " +
                             quoted(report) + " --elements-out " + quoted(dir / "el.ply") + " -q");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto r = nlohmann::json::parse(bytes_of(report));
  const auto& f = r["elements"]["figures"];
  EXPECT_GT(f["placed"].get<int>(), 20);  // the top is 60 x 40 mm, a stud every 36 mm²
  EXPECT_GT(f["refused_draft"].get<int>(), 0);
  EXPECT_LE(f["area_distortion_max"].get<double>(), 0.05);
  EXPECT_TRUE(r["check"]["closed_manifold"].get<bool>());
  EXPECT_EQ(r["check"]["boundary_edges"], 0);
  EXPECT_GT(r["output"]["displacement_max_mm"].get<double>(), 0.5);  // a stud (1.2 mm tall) stands out
  const auto elements = json_of("inspect --swatch --json " + quoted(dir / "el.ply"));
  EXPECT_EQ(elements["elements"], f["placed"]);
  EXPECT_EQ(elements["closed"], elements["elements"]);
}

TEST(ElementsOnTheDie, ASwatchThatIsNotAHeightFieldIsRefusedNamingTheElement) {
  ScratchDir dir;
  ASSERT_EQ(run_grain("gen part --shape box --edge 4 -o " + quoted(dir / "box.stl")).exit_code, 0);
  // Two tetrahedra, the second floating 1 mm over the base.
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 8\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n5 0 1\n6 0 1\n5 1 1\n5 0 2\n"
      "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n3 4 6 5\n3 4 5 7\n3 5 6 7\n3 4 7 6\n";
  std::ofstream(dir / "bad.ply") << ply;
  const auto out = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + " --swatch " +
                             quoted(dir / "bad.ply") + " --edge 4 --memory 256M -q");
  EXPECT_EQ(out.exit_code, 2) << out.output;  // InvalidArgument: the swatch given does not fit the job
  EXPECT_NE(out.output.find("bad.ply"), std::string::npos) << out.output;
  EXPECT_NE(out.output.find("element 1 "), std::string::npos) << out.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));
}

}  // namespace
}  // namespace grain::test
