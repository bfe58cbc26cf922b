// The table from library names to the grain command's: backquoted fields become flags, a missing stage gets its
// command, every flag and command in the table is one the grain command has, and every name the libraries mark is
// in the table.
#include "tools/option_names.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "grain/streaming/normals.hpp"
#include "support/run_grain.hpp"
#include "support/test_paths.hpp"

namespace grain::tools {
namespace {

std::string printed(const std::string& message) { return command_line_message({ErrorCode::InvalidArgument, message}); }

TEST(OptionNames, MarkedFieldsBecomeTheirFlags) {
  EXPECT_EQ(printed("`memory_budget_bytes`: tiles need 90 MiB; raise `memory_budget_bytes` or lower `tile_triangles`"),
            "--memory: tiles need 90 MiB; raise --memory or lower --tile-triangles");
  EXPECT_EQ(printed("w: use a new `work_dir` folder"), "w: use a new --work folder");
  EXPECT_EQ(printed("`width x height`: 9000 x 9000 px is above the limit"), "--size: 9000 x 9000 px is above the limit");
}

TEST(OptionNames, WordsThatAreAlsoFieldsStayWordsUnlessMarked) {
  EXPECT_EQ(printed("`tiles`: 0-9 goes beyond the 4 tiles"), "--tiles: 0-9 goes beyond the 4 tiles");
  EXPECT_EQ(printed("the normals stage writes normals"), "the normals stage writes normals");
}

TEST(OptionNames, UnknownNamesAndStrayBackquotesAreKept) {
  EXPECT_EQ(printed("`no_such_field`: bad"), "`no_such_field`: bad");
  EXPECT_EQ(printed("a`b/part.stl: `units` is wrong"), "a`b/part.stl: --units is wrong");
  EXPECT_EQ(printed("ends with `units"), "ends with `units");
  EXPECT_EQ(printed(""), "");
}

TEST(OptionNames, AMissingStageGetsItsCommand) {
  const Error e = stage_missing_in(ErrorCode::InvalidArgument, "w", "the plan stage has not finished", "plan");
  EXPECT_EQ(e.message, "w: the plan stage has not finished");
  EXPECT_EQ(command_line_message(e), "w: the plan stage has not finished; run grain plan first");
  EXPECT_EQ(command_line_message(stage_missing_in(ErrorCode::Malformed, "t", "no stream", "texture")), "t: no stream")
      << "a stage without a command gets no advice";
}

TEST(OptionNames, FieldsAreUniqueAndFlagsAreLongOptions) {
  std::set<std::string_view> fields;
  for (const OptionFlag& o : option_flags()) {
    EXPECT_TRUE(fields.insert(o.field).second) << o.field;
    EXPECT_EQ(o.flag.substr(0, 2), "--") << o.field;
    EXPECT_EQ(flag_for(o.field), o.flag);
  }
  EXPECT_EQ(flag_for("memory_budget_bytes"), "--memory");
  EXPECT_EQ(flag_for("memory"), "");
}

TEST(OptionNames, ALibraryErrorAboutTheBudgetSaysMemoryWhenTheToolPrintsIt) {
  streaming::NormalsOptions o;
  o.work_dir = "unused";
  o.memory_budget_bytes = streaming::kMinNormalsMemoryBytes - 1;
  const auto refused = streaming::compute_normals(o);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().message, "`memory_budget_bytes`: must be at least 64 MiB for the normals stage");
  EXPECT_EQ(command_line_message(refused.error()), "--memory: must be at least 64 MiB for the normals stage");
  test::ScratchDir dir;
  const auto out = test::run_grain("normals --work " + test::quoted(dir / "w") + " --memory 32M");
  EXPECT_EQ(out.exit_code, 2) << out.output;
  EXPECT_NE(out.output.find("grain: --memory: must be at least 64 MiB for the normals stage\n"), std::string::npos)
      << out.output;
}

// The flag as an option of some subcommand's help: followed by a space, a comma or a line end (so "--blend" is not
// found in "--blend-loops").
bool names_option(const std::string& help, std::string_view flag) {
  for (std::size_t at = help.find(flag); at != std::string::npos; at = help.find(flag, at + 1)) {
    const std::size_t end = at + flag.size();
    if (end == help.size() || help[end] == ' ' || help[end] == ',' || help[end] == '\n') return true;
  }
  return false;
}

TEST(OptionNames, EveryFlagAndCommandIsTheGrainCommands) {
  std::string help;
  for (const char* command : {"gen part", "gen texture", "inspect", "ingest", "export", "normals", "label", "plan",
                              "apply", "merge", "run", "synth", "gen swatch", "quilt-elements", "elements"}) {
    const auto out = test::run_grain(std::string(command) + " --help");
    ASSERT_EQ(out.exit_code, 0) << command << ": " << out.output;
    help += out.output;
  }
  for (const OptionFlag& o : option_flags()) EXPECT_TRUE(names_option(help, o.flag)) << o.field << " " << o.flag;
  for (const StageCommand& s : stage_commands()) {
    const auto out = test::run_grain(std::string(s.command.substr(s.command.find(' ') + 1)) + " --help");
    EXPECT_EQ(out.exit_code, 0) << s.command << ": " << out.output;
  }
}

// What the libraries' sources put between backquotes outside // comments: the names their messages mark. A mark split
// over two lines (an odd count on a line) is reported as "<unpaired>".
std::set<std::string> names_marked_in_the_libraries() {
  std::set<std::string> names;
  for (const char* folder : {"core", "io", "streaming"}) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(std::filesystem::path(GRAIN_SOURCE_DIR) /
                                                                           folder)) {
      if (entry.path().extension() != ".cpp" && entry.path().extension() != ".hpp") continue;
      std::ifstream in(entry.path());
      for (std::string line; std::getline(in, line);) {
        line = line.substr(0, line.find("//"));
        for (std::size_t open = line.find('`'); open != std::string::npos; open = line.find('`', open)) {
          const std::size_t close = line.find('`', open + 1);
          if (close == std::string::npos) {
            names.insert("<unpaired>");
            break;
          }
          names.insert(line.substr(open + 1, close - open - 1));
          open = close + 1;
        }
      }
    }
  }
  return names;
}

TEST(OptionNames, TheTableHoldsExactlyTheNamesTheLibrariesMark) {
  const std::set<std::string> marked = names_marked_in_the_libraries();
  std::set<std::string> fields;
  for (const OptionFlag& o : option_flags()) fields.insert(std::string(o.field));
  for (const std::string& name : marked) EXPECT_TRUE(fields.count(name)) << "marked but without a flag: " << name;
  for (const std::string& field : fields) EXPECT_TRUE(marked.count(field)) << "in the table, marked nowhere: " << field;
}

}  // namespace
}  // namespace grain::tools
