// `grain ingest`, `grain export` and `grain inspect DIR` end to end, and the messages of refused runs.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

#include "support/mesh_files.hpp"
#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

std::filesystem::path gen_box(const ScratchDir& dir, const std::string& name, double edge) {
  const auto path = dir / name;
  const auto out = run_grain("gen part --shape box --edge " + std::to_string(edge) + " -o " + quoted(path));
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return path;
}

TEST(IngestCommand, IngestsExportsAndInspectsAWorkFolder) {
  ScratchDir dir;
  const auto input = gen_box(dir, "box.stl", 1.0);
  const auto work = dir / "w";
  const auto ingest = run_grain("ingest " + quoted(input) + " --work " + quoted(work) +
                                " --tile-triangles 1024 --memory 64M --threads 2");
  ASSERT_EQ(ingest.exit_code, 0) << ingest.output;
  EXPECT_NE(ingest.output.find("ingest: distribute"), std::string::npos) << "one progress line per pass";
  EXPECT_NE(ingest.output.find("ingested"), std::string::npos);

  const auto again = run_grain("ingest " + quoted(input) + " --work " + quoted(work) + " --tile-triangles 1024");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("already done"), std::string::npos) << again.output;

  const auto stl = dir / "out.stl";
  const auto exported = run_grain("export --work " + quoted(work) + " -o " + quoted(stl));
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  auto original = read_all_triangles(input);
  auto back = read_all_triangles(stl);
  ASSERT_TRUE(original.ok() && back.ok());
  EXPECT_EQ(back.value().size(), original.value().size());

  const auto ply = dir / "out.ply";
  ASSERT_EQ(run_grain("export --work " + quoted(work) + " -o " + quoted(ply)).exit_code, 0);
  const auto mesh = run_grain_stdout("inspect --json " + quoted(ply));
  ASSERT_EQ(mesh.exit_code, 0) << mesh.output;
  const auto mesh_json = nlohmann::json::parse(mesh.output);
  EXPECT_EQ(mesh_json["closed_manifold"], true) << "tiles joined without cracks";
  EXPECT_EQ(mesh_json["euler_characteristic"], 2);

  const auto folder = run_grain_stdout("inspect --json " + quoted(work));
  ASSERT_EQ(folder.exit_code, 0) << folder.output;
  const auto j = nlohmann::json::parse(folder.output);
  EXPECT_EQ(j["kind"], "work_folder");
  EXPECT_EQ(j["triangles"], mesh_json["triangles"]);
  EXPECT_EQ(j["vertices"], mesh_json["vertices"]);
  EXPECT_GT(j["tiles"].get<int>(), 5);
  EXPECT_GT(j["ghosts"].get<int>(), 0);
  EXPECT_EQ(j["stages_done"], nlohmann::json::array({"ingest"}));
  const auto text = run_grain("inspect " + quoted(work));
  EXPECT_NE(text.output.find("tile bytes on disk"), std::string::npos) << text.output;
}

TEST(IngestCommand, RefusesAnotherInputAndOtherParametersByName) {
  ScratchDir dir;
  const auto input = gen_box(dir, "a.stl", 3.0);
  const auto other = gen_box(dir, "b.stl", 2.0);
  const auto work = dir / "w";
  ASSERT_EQ(run_grain("ingest " + quoted(input) + " --work " + quoted(work)).exit_code, 0);
  const auto refused = run_grain("ingest " + quoted(other) + " --work " + quoted(work));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.output.find("was made from another input"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("use a new --work folder or delete it"), std::string::npos);
  const auto params = run_grain("ingest " + quoted(input) + " --work " + quoted(work) + " --units in");
  EXPECT_EQ(params.exit_code, 2);
  EXPECT_NE(params.output.find("--units differ"), std::string::npos) << params.output;
}

TEST(IngestCommand, ReportsBadInputAndBadOptions) {
  ScratchDir dir;
  write_bytes(dir / "bad.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n");
  const auto bad = run_grain("ingest " + quoted(dir / "bad.stl") + " --work " + quoted(dir / "w"));
  EXPECT_EQ(bad.exit_code, 3) << bad.output;
  EXPECT_NE(bad.output.find("bad.stl"), std::string::npos) << bad.output;
  const auto memory = run_grain("ingest " + quoted(dir / "bad.stl") + " --work " + quoted(dir / "w2") +
                                " --memory lots");
  EXPECT_EQ(memory.exit_code, 2);
  EXPECT_NE(memory.output.find("--memory"), std::string::npos) << memory.output;
  const auto no_store = run_grain("export --work " + quoted(dir / "nothing") + " -o " + quoted(dir / "x.stl"));
  EXPECT_EQ(no_store.exit_code, 4) << no_store.output;
  EXPECT_NE(no_store.output.find("manifest.json"), std::string::npos) << no_store.output;
  const auto wrong_ext = run_grain("export --work " + quoted(dir / "nothing") + " -o " + quoted(dir / "x.obj"));
  EXPECT_EQ(wrong_ext.exit_code, 2);
  EXPECT_NE(wrong_ext.output.find(".stl or .ply"), std::string::npos) << wrong_ext.output;
}

}  // namespace
}  // namespace grain::test
