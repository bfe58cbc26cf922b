// `grain synth` end to end: the three modes' seam order on generated and real samples, tileable output, the same
// bytes at any --threads, precision kept, bad input refused without writing anything.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>

#include "grain/io/height_map_io.hpp"
#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

std::filesystem::path gen_texture(const ScratchDir& dir, const std::string& kind, int size, const std::string& ext) {
  const auto path = dir / (kind + std::to_string(size) + ext);
  const auto out = run_grain("gen texture --kind " + kind + " --size " + std::to_string(size) + " --seed 4 -o " +
                             quoted(path));
  EXPECT_EQ(out.exit_code, 0) << out.output;
  return path;
}

nlohmann::json read_json(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs all three modes (--compare) and returns seam RMS by mode name.
std::map<std::string, nlohmann::json> compare_modes(const ScratchDir& dir, const std::filesystem::path& sample,
                                                    const std::string& extra) {
  const auto report = dir / "report.json";
  const auto out = run_grain("synth " + quoted(sample) + " -o " + quoted(dir / "out.exr") +
                             " --compare --report " + quoted(report) + " " + extra);
  EXPECT_EQ(out.exit_code, 0) << out.output;
  std::map<std::string, nlohmann::json> runs;
  const nlohmann::json j = read_json(report);
  for (const auto& run : j["runs"]) runs[run["mode"].get<std::string>()] = run;
  EXPECT_EQ(runs.size(), 3u) << out.output;
  return runs;
}

void expect_mode_order(const std::map<std::string, nlohmann::json>& runs, const std::string& what) {
  const double random = runs.at("random")["seam_rms"].get<double>();
  const double overlap = runs.at("overlap")["seam_rms"].get<double>();
  const double cut = runs.at("cut")["seam_rms"].get<double>();
  EXPECT_GT(random, overlap) << what;
  EXPECT_GT(overlap, cut) << what;
  EXPECT_GT(cut, 0.0) << what;
}

TEST(Synth, ModesOrderTheSeamJumpOnGeneratedGrains) {
  ScratchDir dir;
  for (const std::string kind : {"leather", "cells"}) {
    const auto sample = gen_texture(dir, kind, 96, ".exr");
    expect_mode_order(compare_modes(dir, sample, "--size 160x144 --block 24 --overlap 5 --seed 2"), kind);
  }
}

TEST(Synth, ModesOrderTheSeamJumpOnRealSamples) {
  bool any = false;
  for (const std::string name : {"textures/gravel.png", "textures/caustics_gray.jpg"}) {
    const auto sample = shared_data_file(name);
    if (!sample) continue;
    any = true;
    ScratchDir dir;
    expect_mode_order(compare_modes(dir, *sample, "--size 128 --block 32 --overlap 6 --seed 1"), name);
  }
  if (!any) GTEST_SKIP() << "../shared/data/textures is absent";
}

TEST(Synth, TileableRealSampleIsNoRougherAcrossTheWrap) {
  const auto sample = shared_data_file("textures/gravel.png");
  if (!sample) GTEST_SKIP() << "../shared/data/textures is absent";
  ScratchDir dir;
  const auto report = dir / "r.json";
  const auto out = run_grain("synth " + quoted(*sample) + " -o " + quoted(dir / "o.exr") +
                             " --size 130x104 --block 32 --overlap 6 --tileable --report " + quoted(report));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto run = read_json(report)["runs"][0];
  EXPECT_LE(run["wrap"]["line_rms_max"].get<double>(), run["line_rms_max"].get<double>()) << out.output;
}

TEST(Synth, ReportAndSummaryGiveTheFigures) {
  ScratchDir dir;
  const auto sample = gen_texture(dir, "leather", 64, ".exr");
  const auto report = dir / "r.json";
  const auto out = run_grain("synth " + quoted(sample) + " -o " + quoted(dir / "o.png") +
                             " --size 114 --block 24 --overlap 5 --tileable --report " + quoted(report));
  ASSERT_EQ(out.exit_code, 0) << out.output;
  EXPECT_NE(out.output.find("seam RMS"), std::string::npos) << out.output;
  EXPECT_NE(out.output.find("wrap seam RMS"), std::string::npos) << out.output;
  const auto j = read_json(report);
  ASSERT_EQ(j["runs"].size(), 1u);
  const auto& run = j["runs"][0];
  EXPECT_EQ(run["mode"], "cut");
  EXPECT_TRUE(run["written"].get<bool>());
  EXPECT_GT(run["seam_pairs"].get<std::uint64_t>(), 0u);
  EXPECT_TRUE(run["wrap"].contains("seam_rms"));
  EXPECT_LE(run["wrap"]["line_rms_max"].get<double>(), run["line_rms_max"].get<double>());
  EXPECT_EQ(j["parameters"]["overlap"], 5);
  EXPECT_EQ(j["output"]["width"], 114);
}

TEST(Synth, SameBytesAtOneAndTwoThreads) {
  ScratchDir dir;
  const auto sample = gen_texture(dir, "cells", 72, ".exr");
  for (const std::string ext : {".exr", ".png"}) {
    std::string bytes[2];
    for (int t = 1; t <= 2; ++t) {
      std::string name = std::to_string(t);  // piecewise, as in quoted()
      name += ext;
      const auto output = dir / name;
      const auto out = run_grain("synth " + quoted(sample) + " -o " + quoted(output) +
                                 " --size 120x100 --block 20 --overlap 4 --seed 9 --blend 1 --threads " +
                                 std::to_string(t));
      ASSERT_EQ(out.exit_code, 0) << out.output;
      bytes[t - 1] = read_bytes(output);
    }
    EXPECT_FALSE(bytes[0].empty());
    EXPECT_EQ(bytes[0], bytes[1]) << ext;
  }
}

TEST(Synth, SixteenBitPngIsCopiedExactly) {
  ScratchDir dir;
  const auto sample = gen_texture(dir, "leather", 64, ".png");
  const auto output = dir / "o.png";
  const auto out = run_grain("synth " + quoted(sample) + " -o " + quoted(output) +
                             " --size 100 --block 20 --overlap 4 --mode cut");
  ASSERT_EQ(out.exit_code, 0) << out.output;
  const auto in = io::read_height_map(sample);
  const auto quilted = io::read_height_map(output);
  ASSERT_TRUE(in.ok() && quilted.ok());
  EXPECT_EQ(quilted.value().info.bits_per_sample, 16);
  const std::set<float> values(in.value().map.samples().begin(), in.value().map.samples().end());
  for (const float v : quilted.value().map.samples()) ASSERT_TRUE(values.count(v)) << v;
}

TEST(Synth, HelpGivesTheDefaults) {
  const auto out = run_grain("synth --help");
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_NE(out.output.find("block/6"), std::string::npos) << out.output;
  EXPECT_NE(out.output.find("--tileable"), std::string::npos);
}

struct BadRun {
  std::string args;  // after "synth SAMPLE -o OUT"
  int exit_code;  ///< -1: any non-zero code
  std::string message;
};

TEST(Synth, BadOptionsAreRefusedAndNothingIsWritten) {
  ScratchDir dir;
  const auto sample = gen_texture(dir, "cells", 48, ".exr");
  const auto output = dir / "out.exr";
  const std::vector<BadRun> runs{
      {"--size 100 --block 24 --overlap 13", 2, "--overlap"},
      {"--size 100 --block 64", 2, sample.filename().string()},
      {"--size 0x40", 2, "--size"},
      {"--size 12x", 2, "--size"},
      {"--size 9000x9000 --block 24", 5, "--size"},
      {"--size 20 --block 24 --overlap 4 --tileable", 2, "--tileable"},
      {"--size 100 --tolerance -1", -1, "tolerance"},  // -1: CLI11's own non-zero code
      {"--size 100 --mode best", -1, "mode"},
  };
  for (const BadRun& r : runs) {
    const auto out = run_grain("synth " + quoted(sample) + " -o " + quoted(output) + " " + r.args);
    if (r.exit_code < 0) {
      EXPECT_NE(out.exit_code, 0) << r.args << "\n" << out.output;
    } else {
      EXPECT_EQ(out.exit_code, r.exit_code) << r.args << "\n" << out.output;
    }
    EXPECT_NE(out.output.find(r.message), std::string::npos) << r.args << "\n" << out.output;
    EXPECT_FALSE(std::filesystem::exists(output)) << r.args;
  }
  const auto txt = run_grain("synth " + quoted(sample) + " -o " + quoted(dir / "out.txt") + " --size 50 --block 24");
  EXPECT_EQ(txt.exit_code, 2) << txt.output;
  EXPECT_NE(txt.output.find("out.txt"), std::string::npos);
}

TEST(Synth, BadSampleNamesTheFileAndWritesNothing) {
  ScratchDir dir;
  const auto output = dir / "out.png";
  const auto missing = run_grain("synth " + quoted(dir / "nope.exr") + " -o " + quoted(output) + " --size 64");
  EXPECT_EQ(missing.exit_code, 4) << missing.output;
  EXPECT_NE(missing.output.find("nope.exr"), std::string::npos) << missing.output;
  const auto garbage = dir / "garbage.png";
  std::ofstream(garbage) << "this is not an image";
  const auto bad = run_grain("synth " + quoted(garbage) + " -o " + quoted(output) + " --size 64");
  EXPECT_EQ(bad.exit_code, 3) << bad.output;
  EXPECT_NE(bad.output.find("garbage.png"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(output));
  const auto sample = gen_texture(dir, "cells", 48, ".exr");
  const auto no_folder = run_grain("synth " + quoted(sample) + " -o " + quoted(dir / "missing" / "o.exr") +
                                   " --size 64 --block 24 --overlap 4");
  EXPECT_EQ(no_folder.exit_code, 4) << no_folder.output;
  EXPECT_NE(no_folder.output.find("o.exr"), std::string::npos) << no_folder.output;
}

}  // namespace
}  // namespace grain::test
