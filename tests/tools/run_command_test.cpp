// `grain run`, `grain apply` and `grain merge` end to end: the whole job with the built-in leather, its report, preview
// and check; resuming from the work folder; tile ranges; and refusals that name the option and write nothing.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "support/run_grain.hpp"
#include "support/sanitizers.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream file(path);
  return nlohmann::json::parse(file, nullptr, false);
}

std::string png_signature(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::string head(4, '\0');
  file.read(head.data(), 4);
  return head;
}

void make_box(const ScratchDir& dir) {
  const auto out = run_grain("gen part --shape box --edge 2 -o " + quoted(dir / "box.stl"));
  ASSERT_EQ(out.exit_code, 0) << out.output;
}

constexpr const char* kSmall =
    " --edge 2 --bins latlong:4x8 --loops 7 --blend-loops 2 --memory 64M --tile-triangles 1024";
// The built-in leather (2048 px) with its placement pyramid and the largest template on it needs 107 MiB, within
// half the budget.
constexpr const char* kSmallBuiltIn =
    " --edge 2 --bins latlong:4x8 --loops 7 --blend-loops 2 --memory 256M --tile-triangles 1024";

TEST(RunCommand, GrainsAClosedPartWithTheBuiltInLeatherAndReportsEveryStage) {
  ScratchDir dir;
  make_box(dir);
  const auto out_path = dir / "grained.stl";
  const auto result =
      run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(out_path) + kSmallBuiltIn + " --check --report " +
                quoted(dir / "report.json") + " --preview " + quoted(dir / "preview.png") + " --preview-width 400");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("grained"), std::string::npos) << result.output;
  EXPECT_TRUE(std::filesystem::exists(out_path));
  EXPECT_FALSE(std::filesystem::exists(dir / "grained.stl.grain-work")) << "the work folder is removed on success";
  EXPECT_EQ(png_signature(dir / "preview.png"), "\x89PNG");

  const nlohmann::json report = read_json(dir / "report.json");
  ASSERT_FALSE(report.is_discarded());
  std::vector<std::string> stages;
  for (const auto& s : report.at("stages")) {
    stages.push_back(s.at("stage"));
    for (const char* key : {"wall_seconds", "cpu_seconds", "peak_rss_bytes", "bytes_read", "bytes_written"}) {
      EXPECT_TRUE(s.contains(key)) << key;
    }
    EXPECT_FALSE(s.at("already_done").get<bool>());
  }
  EXPECT_EQ(stages, (std::vector<std::string>{"ingest", "texture", "normals", "label", "plan", "apply", "merge", "check"}));
  const auto& output = report.at("output");
  EXPECT_EQ(output.at("triangles"), report.at("check").at("triangles"));
  EXPECT_EQ(output.at("depth_mm"), 0.1);
  EXPECT_GT(output.at("displacement_max_mm").get<double>(), 0.05);
  EXPECT_LE(output.at("displacement_max_mm").get<double>(), 0.1 + 1e-6);
  EXPECT_GT(output.at("reduced_depth_area_mm2").get<double>(), 0.0) << "the box's walls are vertical";
  EXPECT_TRUE(report.at("check").at("closed_manifold").get<bool>());
  EXPECT_EQ(report.at("check").at("boundary_edges"), 0);
  EXPECT_GT(report.at("plan").at("regions").size(), 4u);
  EXPECT_EQ(report.at("texture").at("pixel_size_mm"), 0.05);
  // The built-in leather is periodic: planned as it is, repeating every 2048 px x 0.05 mm.
  EXPECT_TRUE(report.at("plan").at("parameters").at("texture_tiles").get<bool>());
  EXPECT_FALSE(report.at("plan").at("tiled_texture").at("quilted").get<bool>());
  EXPECT_EQ(report.at("plan").at("tiled_texture").at("period_mm"), nlohmann::json::array({102.4, 102.4}));
  EXPECT_NE(result.output.find("repeats every 102.4 x 102.4 mm"), std::string::npos) << result.output;
  EXPECT_EQ(report.at("edge_mm"), 2.0);
}

// A metrology scan as the grain: its pixel size comes from the file, --depth scan keeps its measured depth, and the
// grain's angle and scale are applied and reported.
TEST(RunCommand, AnX3pScanNeedsNoPixelSizeAndKeepsItsDepthTurnedAndScaled) {
  ScratchDir dir;
  make_box(dir);
  auto grain = make_procedural_grain({.size_px = 96, .pixel_pitch_mm = 0.2, .cell_size_mm = 3.0});
  ASSERT_TRUE(grain.ok());
  ASSERT_TRUE(io::write_height_map_x3p(dir / "scan.x3p", grain.value(), 0.06).ok());
  const double depth = (grain.value().max() - grain.value().min()) * 0.06;
  const std::string run = "run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + kSmall +
                          " --texture " + quoted(dir / "scan.x3p") + " --check --report " + quoted(dir / "r.json");
  const auto result = run_grain(run + " --depth scan --grain-angle 30 --grain-scale 1.5");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json report = read_json(dir / "r.json");
  ASSERT_FALSE(report.is_discarded());
  EXPECT_NEAR(report.at("output").at("depth_mm").get<double>(), depth, 1e-9);
  EXPECT_LE(report.at("output").at("displacement_max_mm").get<double>(), depth + 1e-6);
  EXPECT_DOUBLE_EQ(report.at("texture").at("pixel_size_mm").get<double>(), 0.2);
  EXPECT_EQ(report.at("texture").at("grain_angle_deg"), 30.0);
  EXPECT_EQ(report.at("texture").at("grain_scale"), 1.5);
  EXPECT_DOUBLE_EQ(report.at("plan").at("parameters").at("pixel_size_mm").get<double>(), 0.3);
  EXPECT_TRUE(report.at("check").at("closed_manifold").get<bool>());

  // --depth scan needs a scan: refused before any work for an image, and for the built-in leather.
  auto png = make_procedural_grain({.size_px = 32, .pixel_pitch_mm = 0.2});
  ASSERT_TRUE(png.ok());
  ASSERT_TRUE(io::write_height_map(dir / "grain.png", png.value()).ok());
  for (const std::string& texture : std::vector<std::string>{" --texture " + quoted(dir / "grain.png") + " --pixel-size 0.2", std::string()}) {
    const auto refused = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "no.stl") + kSmall +
                                   texture + " --depth scan");
    EXPECT_EQ(refused.exit_code, 2) << refused.output;
    EXPECT_NE(refused.output.find("--depth"), std::string::npos) << refused.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "no.stl.grain-work")) << refused.output;
  }
}

// Masks in a run: the box's walls (draft below 10 degrees) stay smooth, the grain fades in over 3 mm on the top and
// bottom; the output is still closed, and the report gives the masks' areas.
TEST(RunCommand, MasksKeepTheWallsSmoothAndTheOutputClosed) {
  ScratchDir dir;
  make_box(dir);
  auto texture = run_grain("gen texture --size 128 --pitch 0.5 --cell 3 -o " + quoted(dir / "t.png"));
  ASSERT_EQ(texture.exit_code, 0) << texture.output;
  const auto result = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + kSmall +
                                " --texture " + quoted(dir / "t.png") + " --pixel-size 0.5" +
                                " --no-grain draft-below:10 --grain-only box:-100,-100,-100,100,100,100 --mask-fade 3 "
                                "--check --report " + quoted(dir / "r.json"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("vertices held still"), std::string::npos) << result.output;
  const nlohmann::json report = read_json(dir / "r.json");
  ASSERT_FALSE(report.is_discarded());
  EXPECT_TRUE(report.at("check").at("closed_manifold").get<bool>());
  const nlohmann::json& mask = report.at("mask");
  const double area = mask.at("figures").at("area_mm2").get<double>();
  const double grained = mask.at("figures").at("grained_area_mm2").get<double>();
  // The box is 60 x 40 x 30 mm with 5 mm rounded edges: its top and bottom, less the fillets, are grained.
  EXPECT_GT(grained, 0.3 * area);
  EXPECT_LT(grained, 0.6 * area);
  EXPECT_EQ(mask.at("figures").at("masks").size(), 2u);
  EXPECT_GT(mask.at("figures").at("held_vertices").get<std::uint64_t>(), 0u);
  std::vector<std::string> stages;
  for (const auto& s : report.at("stages")) stages.push_back(s.at("stage"));
  EXPECT_NE(std::find(stages.begin(), stages.end(), "mask"), stages.end());
  const auto refused = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "no.stl") + kSmall +
                                 " --grain-only " + quoted(dir / "absent.stl"));
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("absent.stl"), std::string::npos) << refused.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "no.stl.grain-work"));
}

// Two grains in a run: the box's walls take a second texture at their own depth; the report gives the area per
// grain and the seams between grains; the output is closed. A bad --grain is refused before any work.
TEST(RunCommand, TwoGrainsMeetOnTheBoxAndTheReportGivesEach) {
  ScratchDir dir;
  make_box(dir);
  for (const char* made : {"gen texture --size 128 --pitch 0.5 --cell 3 -o ", "gen texture --kind cells --size 64 --pitch 0.4 --cell 2 -o "}) {
    const std::string name = std::string(made).find("cells") != std::string::npos ? "walls.exr" : "t.png";
    auto texture = run_grain(made + quoted(dir / name));
    ASSERT_EQ(texture.exit_code, 0) << texture.output;
  }
  const auto result = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + kSmall +
                                " --texture " + quoted(dir / "t.png") + " --pixel-size 0.5 --depth 0.2 --grain " +
                                quoted(std::filesystem::path("draft-below:10=" + (dir / "walls.exr").string() + ":file:0.05")) +
                                " --check --report " + quoted(dir / "r.json"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("seam_excess between grains"), std::string::npos) << result.output;
  const nlohmann::json report = read_json(dir / "r.json");
  ASSERT_FALSE(report.is_discarded());
  EXPECT_TRUE(report.at("check").at("closed_manifold").get<bool>());
  const nlohmann::json& plan = report.at("plan");
  ASSERT_EQ(plan.at("grain_area_mm2").size(), 2u);
  EXPECT_GT(plan.at("grain_area_mm2")[1].get<double>(), 0.2 * plan.at("grain_area_mm2")[0].get<double>());
  EXPECT_EQ(plan.at("parameters").at("grains")[0].at("depth_mm"), 0.05);
  EXPECT_DOUBLE_EQ(plan.at("parameters").at("grains")[0].at("pixel_size_mm").get<double>(), 0.4);
  EXPECT_GT(report.at("output").at("seam_excess").at("grain_border_edges").get<std::uint64_t>(), 0u);
  for (const std::string& bad : {std::string("draft-below:10=walls.exr:0.4"), std::string("draft-below:10=") +
                                     (dir / "walls.exr").string() + ":0.4:deep", std::string("--grain-border x")}) {
    const std::string option = bad.starts_with("--") ? " " + bad : " --grain " + quoted(std::filesystem::path(bad));
    const auto refused = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "no.stl") + kSmall + option);
    EXPECT_EQ(refused.exit_code, 2) << refused.output;
    EXPECT_NE(refused.output.find("--grain"), std::string::npos) << refused.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "no.stl.grain-work")) << refused.output;
  }
  const auto absent = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "no.stl") + kSmall +
                                " --grain " + quoted(std::filesystem::path("draft-below:10=" +
                                                                           (dir / "absent.exr").string() + ":0.4:0.05")));
  EXPECT_NE(absent.exit_code, 0);
  EXPECT_NE(absent.output.find("absent.exr"), std::string::npos) << absent.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "no.stl.grain-work")) << absent.output;
}

// A scan as the second grain: its pitch from the file (`file`) and its measured depth (`scan`), which the plan
// records; an image is refused as a scan before any work.
TEST(RunCommand, AScanGrainKeepsItsPitchAndMeasuredDepth) {
  ScratchDir dir;
  make_box(dir);
  auto grain = make_procedural_grain({.size_px = 64, .pixel_pitch_mm = 0.4, .cell_size_mm = 2.0});
  ASSERT_TRUE(grain.ok());
  ASSERT_TRUE(io::write_height_map_x3p(dir / "walls.x3p", grain.value(), 0.05).ok());
  const double depth = (grain.value().max() - grain.value().min()) * 0.05;
  ASSERT_TRUE(io::write_height_map(dir / "t.png", grain.value()).ok());  // grain 0: small, as the budget is shared
  const auto result = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "out.stl") + kSmall +
                                " --texture " + quoted(dir / "t.png") + " --pixel-size 0.4 --depth 0.2 --grain " +
                                quoted(std::filesystem::path("draft-below:10=" + (dir / "walls.x3p").string() +
                                                             ":file:scan")) +
                                " --report " + quoted(dir / "r.json"));
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json report = read_json(dir / "r.json");
  ASSERT_FALSE(report.is_discarded());
  const nlohmann::json& g = report.at("plan").at("parameters").at("grains")[0];
  EXPECT_NEAR(g.at("depth_mm").get<double>(), depth, 1e-9);
  EXPECT_NEAR(g.at("pixel_size_mm").get<double>(), 0.4, 1e-9);
  auto png = make_procedural_grain({.size_px = 32, .pixel_pitch_mm = 0.2});
  ASSERT_TRUE(png.ok());
  ASSERT_TRUE(io::write_height_map(dir / "image.png", png.value()).ok());
  const auto refused = run_grain("run " + quoted(dir / "box.stl") + " -o " + quoted(dir / "no.stl") + kSmall +
                                 " --grain " + quoted(std::filesystem::path("draft-below:10=" +
                                                                            (dir / "image.png").string() + ":0.2:scan")));
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("metrology scan"), std::string::npos) << refused.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "no.stl.grain-work")) << refused.output;
}

TEST(RunCommand, ResumesFromItsWorkFolderAndKeepsItWhenAsked) {
  ScratchDir dir;
  make_box(dir);
  const auto out_path = dir / "grained.ply";
  // A first job that stopped after ingest: its folder is the default one, beside the output.
  const auto ingest =
      run_grain("ingest " + quoted(dir / "box.stl") + " --work " + quoted(dir / "grained.ply.grain-work") +
                " --edge 2 --memory 64M --tile-triangles 1024");
  ASSERT_EQ(ingest.exit_code, 0) << ingest.output;
  const auto texture = run_grain("gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png"));
  ASSERT_EQ(texture.exit_code, 0) << texture.output;
  const std::string run = "run " + quoted(dir / "box.stl") + " -o " + quoted(out_path) + kSmall + " --texture " +
                          quoted(dir / "grain.png") + " --pixel-size 0.2 --keep-work --attributes height,region" +
                          " --report " + quoted(dir / "r.json");
  const auto first = run_grain(run);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  nlohmann::json report = read_json(dir / "r.json");
  EXPECT_TRUE(report.at("stages")[0].at("already_done").get<bool>()) << "ingest was done";
  EXPECT_FALSE(report.at("stages")[1].at("already_done").get<bool>());
  EXPECT_TRUE(std::filesystem::exists(dir / "grained.ply.grain-work" / "manifest.json"));
  const std::string bytes = [&] {
    std::ifstream f(out_path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  EXPECT_NE(bytes.find("property float height"), std::string::npos);
  EXPECT_NE(bytes.find("property int region"), std::string::npos);

  const auto second = run_grain(run);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  report = read_json(dir / "r.json");
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(report.at("stages")[i].at("already_done").get<bool>()) << i;
  const std::string again = [&] {
    std::ifstream f(out_path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  EXPECT_EQ(again, bytes);
}

TEST(RunCommand, RefusesBadOptionsBeforeAnyWorkAndWritesNothing) {
  ScratchDir dir;
  make_box(dir);
  const std::string input = quoted(dir / "box.stl");
  const std::pair<std::string, const char*> bad[] = {
      {"run " + input + " -o " + quoted(dir / "o.obj"), ".stl or .ply"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --depth 0", "--depth"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --draft-rule steep", "--draft-rule"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --base up", "--base"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --attributes height", "--attributes"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --band loops", "--band"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --preview p.png --view top", "--view"},
      {"run " + input + " -o " + quoted(dir / "o.stl") + " --texture " + quoted(dir / "box.stl"),
       "box.stl: not an OpenEXR, PNG, JPEG or TIFF image nor an X3P scan"},
  };
  for (const auto& [command, needle] : bad) {
    const auto out = run_grain(command);
    EXPECT_NE(out.exit_code, 0) << command;
    EXPECT_NE(out.output.find(needle), std::string::npos) << command << ": " << out.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "o.stl"));
  EXPECT_FALSE(std::filesystem::exists(dir / "o.stl.grain-work")) << "refused before the work folder was made";
  // A broken input: exit 3, naming the file; no output, and the work folder kept for nothing else.
  {
    std::ofstream broken(dir / "broken.stl", std::ios::binary);
    broken << "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n";
  }
  const auto broken = run_grain("run " + quoted(dir / "broken.stl") + " -o " + quoted(dir / "o.stl"));
  EXPECT_EQ(broken.exit_code, 3) << broken.output;
  EXPECT_NE(broken.output.find("broken.stl"), std::string::npos) << broken.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "o.stl"));
}

// counter_mm.stl (six closed shells, 120 mm CAD triangles) refined to 5 mm and grained: our weld (grain inspect) and
// OpenMesh's reader both find it closed. 120 k triangles: Release only, the sanitizer build stays fast.
TEST(RunCommand, ARealClosedCadPartComesOutClosed) {
  if (kUnderAddressSanitizer) GTEST_SKIP() << "a 120 k-triangle job: run in the Release suite";
  const auto input = shared_data_file("meshes/counter_mm.stl");
  if (!input) GTEST_SKIP() << "../shared/data is not here";
  ScratchDir dir;
  const auto texture = run_grain("gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png"));
  ASSERT_EQ(texture.exit_code, 0) << texture.output;
  const auto out = dir / "counter.stl";
  const auto result = run_grain("run " + quoted(*input) + " -o " + quoted(out) + " --edge 5 --texture " +
                                quoted(dir / "grain.png") + " --pixel-size 0.2 --bins latlong:4x8 --loops 7 " +
                                "--blend-loops 2 --memory 64M --check -q");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("check: 0 boundary edges, 0 non-manifold edges (closed manifold)"), std::string::npos)
      << result.output;
  const auto inspect = run_grain("inspect " + quoted(out));
  EXPECT_NE(inspect.output.find("closed manifold      yes"), std::string::npos) << inspect.output;
  EXPECT_NE(inspect.output.find("components           6"), std::string::npos) << inspect.output;
  OpenMesh::TriMesh_ArrayKernelT<> mesh;
  OpenMesh::IO::Options options;
  ASSERT_TRUE(OpenMesh::IO::read_mesh(mesh, out.string(), options));
  std::uint64_t boundary = 0;
  for (const auto h : mesh.halfedges()) boundary += mesh.is_boundary(h) ? 1 : 0;
  EXPECT_EQ(boundary, 0u);
  EXPECT_GT(mesh.n_faces(), 100000u);
}

TEST(ApplyMergeCommands, ApplyTileRangesThenMergeOnceAllAreDone) {
  ScratchDir dir;
  make_box(dir);
  const auto work = dir / "w";
  for (const std::string& command :
       {"ingest " + quoted(dir / "box.stl") + " --work " + quoted(work) + " --tile-triangles 1024 --memory 64M",
        "normals --work " + quoted(work) + " --memory 64M",
        "gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png"),
        "plan --work " + quoted(work) + " --texture " + quoted(dir / "grain.png") +
            " --pixel-size 0.2 --bins latlong:4x8 --loops 7 --blend-loops 2 --memory 64M"}) {
    const auto out = run_grain(command);
    ASSERT_EQ(out.exit_code, 0) << command << ": " << out.output;
  }
  const auto part = run_grain("apply --work " + quoted(work) + " --tiles 0-0 --depth 0.08 --memory 64M");
  ASSERT_EQ(part.exit_code, 0) << part.output;
  EXPECT_NE(part.output.find("1 tiles displaced"), std::string::npos) << part.output;
  const auto folder = run_grain("inspect " + quoted(work));
  EXPECT_NE(folder.output.find("applied              1 of "), std::string::npos) << folder.output;
  EXPECT_NE(folder.output.find("depth 0.08 mm, base raise, draft rule 60 deg/mm"), std::string::npos) << folder.output;
  const auto early = run_grain("merge --work " + quoted(work) + " -o " + quoted(dir / "out.stl"));
  EXPECT_EQ(early.exit_code, 2) << early.output;
  EXPECT_NE(early.output.find("not applied: the apply stage has not run for it; run grain apply first"),
            std::string::npos)
      << early.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.stl"));
  const auto rest = run_grain("apply --work " + quoted(work) + " --depth 0.08 --memory 64M");
  ASSERT_EQ(rest.exit_code, 0) << rest.output;
  EXPECT_NE(rest.output.find("1 already done"), std::string::npos) << rest.output;
  const auto merged = run_grain("merge --work " + quoted(work) + " -o " + quoted(dir / "out.stl") + " --preview " +
                                quoted(dir / "p.png") + " --view iso --preview-overlay --preview-width 300");
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(png_signature(dir / "p.png"), "\x89PNG");
  const auto inspect = run_grain("inspect " + quoted(dir / "out.stl"));
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("closed manifold      yes"), std::string::npos) << inspect.output;
  const auto bad_range = run_grain("apply --work " + quoted(work) + " --tiles 9-3");
  EXPECT_EQ(bad_range.exit_code, 2);
  EXPECT_NE(bad_range.output.find("--tiles"), std::string::npos) << bad_range.output;
  const auto attributes =
      run_grain("merge --work " + quoted(work) + " -o " + quoted(dir / "o.stl") + " --attributes height");
  EXPECT_EQ(attributes.exit_code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "o.stl"));
}

std::string read_file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What grain slurm's jobs do, one process per stage and apply in parts, gives grain run's bytes; a stage whose
// predecessor has not finished is refused, naming it.
TEST(RunCommand, StagesRunOneByOneInPartsGiveTheWholeRunsBytes) {
  ScratchDir dir;
  make_box(dir);
  const auto texture = run_grain("gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png"));
  ASSERT_EQ(texture.exit_code, 0) << texture.output;
  // A small texture of the user's: each of the eleven processes would otherwise make or load the 2048 px leather.
  const std::string options =
      std::string(kSmall) + " --texture " + quoted(dir / "grain.png") + " --pixel-size 0.2 --texture-tiles";
  const std::string input = quoted(dir / "box.stl");
  const auto whole = run_grain("run " + input + " -o " + quoted(dir / "whole.stl") + options +
                               " --threads 1 --keep-work --work " + quoted(dir / "whole"));
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  const std::string job = "run " + input + " -o " + quoted(dir / "staged.stl") + " --work " + quoted(dir / "w") +
                          options + " --keep-work";
  const auto early = run_grain(job + " --stage plan");
  EXPECT_EQ(early.exit_code, 2) << early.output;
  EXPECT_NE(early.output.find("--stage plan needs the label stage finished first"), std::string::npos) << early.output;
  const auto stray = run_grain(job + " --stage label --tiles 0/2");
  EXPECT_EQ(stray.exit_code, 2) << stray.output;
  EXPECT_NE(stray.output.find("--tiles: goes with --stage apply"), std::string::npos) << stray.output;
  for (const char* stage : {"ingest", "normals", "label", "plan"}) {
    const auto out = run_grain(job + " --stage " + stage);
    ASSERT_EQ(out.exit_code, 0) << stage << ": " << out.output;
    EXPECT_NE(out.output.find(std::string("stage ") + stage), std::string::npos) << out.output;
  }
  // Three parts of the tiles, out of order; merge refuses until every part is applied.
  for (const char* part : {"2/3", "0/3"}) {
    const auto out = run_grain(job + " --stage apply --tiles " + part);
    ASSERT_EQ(out.exit_code, 0) << part << ": " << out.output;
  }
  const auto too_early = run_grain(job + " --stage merge");
  EXPECT_EQ(too_early.exit_code, 2) << too_early.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "staged.stl"));
  const auto last = run_grain(job + " --stage apply --tiles 1/3");
  ASSERT_EQ(last.exit_code, 0) << last.output;
  const auto merged = run_grain(job + " --stage merge");
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(read_file_text(dir / "staged.stl"), read_file_text(dir / "whole.stl"));
  // The tiles too: every tile file, displaced tile and the plan's texture (the JSON records beside them carry
  // timings, and the displaced tiles' records the hash of plan.json, timings and all).
  std::size_t compared = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir / "whole" / "tiles")) {
    const std::filesystem::path relative = std::filesystem::relative(entry.path(), dir / "whole");
    const std::string ext = entry.path().extension().string();
    if (ext != ".tile" && ext != ".f32") continue;
    EXPECT_EQ(read_file_text(dir / "w" / relative), read_file_text(entry.path())) << relative;
    ++compared;
  }
  EXPECT_GT(compared, 6u);
  const std::string without_keep = job.substr(0, job.size() - std::string(" --keep-work").size());
  const auto cleaned = run_grain(without_keep + " --stage merge --quiet");
  ASSERT_EQ(cleaned.exit_code, 0) << cleaned.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "w")) << "the merge stage removes the work folder without --keep-work";
}

// grain slurm --dry-run writes the job scripts (the same options, --stage, the array's part) and submits nothing,
// so no Slurm is needed here; tests/slurm/slurm_test.sh runs the graph on a real one-node cluster.
TEST(SlurmCommand, ADryRunWritesOneScriptPerStageWithTheRunsOptions) {
  ScratchDir dir;
  make_box(dir);
  const auto out = run_grain("slurm " + quoted(dir / "box.stl") + " -o " + quoted(dir / "o.stl") + " --work " +
                             quoted(dir / "w") + kSmall + " --tasks 5 --max-running 2 --partition short --time 1:00:00" +
                             " --threads 3 --sbatch-arg=--qos=low --dry-run");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto scripts = dir / "w.slurm";
  for (const char* stage : {"ingest", "normals", "label", "plan", "apply", "merge"}) {
    const std::string script = read_file_text(scripts / (std::string(stage) + ".sh"));
    EXPECT_NE(script.find(std::string("--stage ") + stage), std::string::npos) << script;
    EXPECT_NE(script.find("'--bins=latlong:4x8'"), std::string::npos) << script;
    EXPECT_NE(script.find("'--memory=64M'"), std::string::npos) << script;
    EXPECT_NE(script.find("#SBATCH --mem=336M"), std::string::npos) << "64M x 5/4 + 256M: " << script;
    EXPECT_NE(script.find("#SBATCH --partition=short"), std::string::npos) << script;
    EXPECT_NE(script.find("#SBATCH --time=1:00:00"), std::string::npos) << script;
    EXPECT_NE(script.find("#SBATCH --cpus-per-task=3"), std::string::npos) << script;
    EXPECT_NE(script.find("#SBATCH --requeue"), std::string::npos) << script;
    EXPECT_EQ(script.find("--tasks"), std::string::npos) << "grain slurm's own options stay out: " << script;
    EXPECT_EQ(script.find("--dry-run"), std::string::npos) << script;
  }
  const std::string apply = read_file_text(scripts / "apply.sh");
  EXPECT_NE(apply.find("#SBATCH --array=0-4%2"), std::string::npos) << apply;
  EXPECT_NE(apply.find("--tiles \"$SLURM_ARRAY_TASK_ID/5\""), std::string::npos) << apply;
  EXPECT_NE(out.output.find("sbatch --parsable --dependency=afterok:$plan --kill-on-invalid-dep=yes --qos=low"),
            std::string::npos)
      << out.output;
  EXPECT_FALSE(std::filesystem::exists(scripts / "jobs.txt")) << "nothing was submitted";
  EXPECT_FALSE(std::filesystem::exists(dir / "w"));
  const auto bad = run_grain("slurm " + quoted(dir / "box.stl") + " -o " + quoted(dir / "o.xyz") + " --dry-run");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
}

}  // namespace
}  // namespace grain::test
