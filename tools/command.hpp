// How subcommands plug into the grain command: each registers its options and the action to run when chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "grain/core/status.hpp"

namespace grain::tools {

/// The chosen subcommand's work; returns the process exit code.
using Action = std::function<int()>;

/// Exit codes of the grain command (documented in README.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,       ///< internal error, cancelled
  kExitUsage = 2,         ///< bad command line (CLI11's own code as well)
  kExitBadInput = 3,      ///< malformed or unsupported input file
  kExitIo = 4,            ///< cannot read or write a file, disk full
  kExitTooLarge = 5,      ///< a size beyond a format's or the budget's limit
};

/// Subcommand registration, one per tools/*_command.cpp file.
void register_gen(CLI::App& app, Action& action);
void register_inspect(CLI::App& app, Action& action);
void register_ingest(CLI::App& app, Action& action);
void register_export(CLI::App& app, Action& action);
void register_normals(CLI::App& app, Action& action);
void register_label(CLI::App& app, Action& action);
void register_plan(CLI::App& app, Action& action);
void register_apply(CLI::App& app, Action& action);
void register_merge(CLI::App& app, Action& action);
void register_run(CLI::App& app, Action& action);
void register_slurm(CLI::App& app, Action& action);
void register_synth(CLI::App& app, Action& action);
void register_quilt_elements(CLI::App& app, Action& action);
void register_elements(CLI::App& app, Action& action);
void register_mask(CLI::App& app, Action& action);

/// A byte size as users write it for --memory: "1G", "512M", "64k", "2048" (binary units, K = 1024; an optional
/// trailing B). Errors: InvalidArgument naming --memory and the text.
Result<std::uint64_t> parse_byte_size(const std::string& text);

/// A rectangle's size in mm as users write it: "WxH" or "N" (N x N), positive finite decimals. Errors:
/// InvalidArgument naming `option` and the text.
Result<std::pair<double, double>> parse_size_mm(const std::string& text, const std::string& option);

/// For --threads N: caps TBB's worker threads at N while the returned object lives; N <= 0 leaves all cores.
std::unique_ptr<tbb::global_control> limit_threads(int threads);

/// Adds the stage commands' --quiet flag to `cmd`, setting `quiet`: no progress on stderr (errors still are; the
/// summary on stdout stays). With progress_mode(quiet) (progress.hpp) it picks how the progress is shown.
void add_quiet_option(CLI::App* cmd, bool& quiet);

/// Makes SIGINT and SIGTERM (what Slurm sends at a time limit or on preemption) ask the running stage to stop at
/// its next unit of work, through the stages' is_cancelled hooks (stop_requested); a second such signal ends the
/// process at once, as the signal's default action would.
void install_stop_handlers();
/// Whether SIGINT or SIGTERM has asked to stop: the stages' is_cancelled.
bool stop_requested();
/// The exit code of a run stopped by signal `number`: 128 + number, as a shell gives it (130 SIGINT, 143 SIGTERM).
constexpr int exit_code_for_signal(int number) { return 128 + number; }

/// Exit code for an error's code.
int exit_code_for(const Error& error);
/// Prints "grain: MESSAGE" on stderr, the message in flags (command_line_message), and returns exit_code_for(error).
int report_error(const Error& error);

}  // namespace grain::tools
