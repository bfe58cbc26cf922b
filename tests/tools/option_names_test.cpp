// The table from library names to the grain command's: backquoted fields become flags, a missing stage gets its
// command, and every flag and command in the table is one the grain command has.
#include "tools/option_names.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

#include "support/run_grain.hpp"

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
                              "apply", "merge", "run", "synth"}) {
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

}  // namespace
}  // namespace grain::tools
