// --quiet on every stage command: nothing on stderr but errors, the summary on stdout as before; without it, the
// progress lines of a log (stderr is no terminal here): whole lines, one start and one end per phase.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::test {
namespace {

struct Stage {
  std::string name;  ///< the prefix of its progress lines
  std::string args;
};

// The commands of a job from a fresh part to its export, in order, with the work folder `work`.
std::vector<Stage> job(const ScratchDir& dir, const std::filesystem::path& work) {
  const std::string w = " --work " + quoted(work);
  return {{"ingest", "ingest " + quoted(dir / "octant.stl") + w + " --tile-triangles 1024 --memory 64M"},
          {"normals", "normals" + w + " --memory 64M --smoothing-passes 2"},
          {"label", "label" + w + " --bins latlong:4x8 --memory 64M"},
          {"plan", "plan" + w + " --texture " + quoted(dir / "grain.png") +
                       " --pixel-size 0.2 --bins latlong:4x8 --loops 9 --blend-loops 2 --memory 64M"},
          {"export", "export" + w + " -o " + quoted(dir / "out.ply")}};
}

void make_inputs(const ScratchDir& dir) {
  for (const std::string& command : {"gen part --shape octant --edge 1.0 -o " + quoted(dir / "octant.stl"),
                                     "gen texture --size 256 --pitch 0.2 --cell 2 -o " + quoted(dir / "grain.png")}) {
    const auto out = run_grain(command);
    ASSERT_EQ(out.exit_code, 0) << command << ": " << out.output;
  }
}

TEST(QuietOption, StageCommandsPrintNothingOnStderrAndKeepTheirSummary) {
  ScratchDir dir;
  make_inputs(dir);
  for (const Stage& stage : job(dir, dir / "w")) {
    const auto quiet = run_grain_stderr(stage.args + " --quiet");
    EXPECT_EQ(quiet.exit_code, 0) << stage.args;
    EXPECT_EQ(quiet.output, "") << stage.args;
  }
  // The stages ran: each says so, quietly or not, on stdout.
  const auto again = run_grain_stdout("normals --work " + quoted(dir / "w") + " --smoothing-passes 2 -q");
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_NE(again.output.find("already done"), std::string::npos) << again.output;
  const auto fresh = run_grain_stdout("normals --work " + quoted(dir / "w") + " --smoothing-passes 3 --quiet");
  EXPECT_NE(fresh.output.find("smoothing passes 3"), std::string::npos) << fresh.output;
  EXPECT_NE(fresh.output.find("resources: wall"), std::string::npos) << fresh.output;
}

TEST(QuietOption, ErrorsStillGoToStderr) {
  ScratchDir dir;
  const auto out = run_grain_stderr("normals --work " + quoted(dir / "none") + " --quiet");
  EXPECT_NE(out.exit_code, 0);
  EXPECT_NE(out.output.find("grain: "), std::string::npos) << out.output;
}

TEST(QuietOption, WithoutItALogGetsWholeLinesForEveryPhaseOfEveryStage) {
  ScratchDir dir;
  make_inputs(dir);
  for (const Stage& stage : job(dir, dir / "w")) {
    const auto log = run_grain_stderr(stage.args);
    ASSERT_EQ(log.exit_code, 0) << stage.args << ": " << log.output;
    EXPECT_EQ(log.output.find('\r'), std::string::npos) << "no bar outside a terminal: " << log.output;
    ASSERT_FALSE(log.output.empty()) << stage.args;
    EXPECT_EQ(log.output.back(), '\n');
    std::size_t starts = 0, ends = 0;
    for (std::size_t begin = 0; begin < log.output.size();) {
      const std::size_t end = log.output.find('\n', begin);
      const std::string line = log.output.substr(begin, end - begin);
      begin = end + 1;
      // The plan command runs the label stage first and shows it as such.
      const bool ours =
          line.rfind(stage.name + ": ", 0) == 0 || (stage.name == "plan" && line.rfind("label: ", 0) == 0);
      EXPECT_TRUE(ours) << stage.name << ": " << line;
      starts += line.find(" to do") != std::string::npos ? 1 : 0;
      ends += line.find(" done in ") != std::string::npos ? 1 : 0;
    }
    EXPECT_GE(starts, 2u) << log.output;
    EXPECT_GE(ends, starts) << "every phase that starts ends: " << log.output;
  }
}

}  // namespace
}  // namespace grain::test
