// The one table from the libraries' names to the grain command's: options-struct fields to flags, stages to the
// commands that run them. The libraries know no flags; the command prints every error through this table.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "grain/core/status.hpp"

namespace grain::tools {

/// An option as library messages name it between backquotes (its field, e.g. "memory_budget_bytes"), and the flag
/// that sets it ("--memory").
struct OptionFlag {
  std::string_view field;
  std::string_view flag;
};

/// Every option library messages name, with its flag; fields are unique.
std::span<const OptionFlag> option_flags();

/// The flag that sets `field`, or empty when the table has none.
std::string_view flag_for(std::string_view field);

/// A stage (Error::missing_stage) and the command that runs it.
struct StageCommand {
  std::string_view stage;
  std::string_view command;
};

/// Every stage a library error may say is missing, with its command ("plan" -> "grain plan").
std::span<const StageCommand> stage_commands();

/// The message as the grain command prints it: each `field` the table knows replaced by its flag (other backquoted
/// text kept as it is), then "; run COMMAND first" when a stage with a command is missing.
std::string command_line_message(const Error& error);

}  // namespace grain::tools
