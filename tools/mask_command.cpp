// `grain mask --work DIR --grain-only MASK --no-grain MASK --mask-fade MM`: which vertices the grain may move, and
// how much of its depth, for `grain apply --mask` (streaming/mask.hpp).
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/mask.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"
#include "stage_options.hpp"

namespace grain::tools {

namespace {

struct MaskCommandArgs {
  std::string work;
  MaskArgs mask;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};

int run_mask(const MaskCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  streaming::MaskOptions options = mask_options(args.mask);
  options.work_dir = args.work;
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("mask", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  const auto threads = limit_threads(args.threads);
  const StageMeter meter("mask");
  auto report = streaming::mask_grain(options);
  display.close();
  if (!report.ok()) return report_error(report.error());
  if (report.value().already_done) {
    std::printf("work folder %s: masked with these masks already; nothing to do\n", args.work.c_str());
    return kExitOk;
  }
  std::printf("masked %s: %s\n", args.work.c_str(), describe_mask(report.value().record).c_str());
  std::printf("  resources: %s\n", describe(meter.stop()).c_str());
  return kExitOk;
}

}  // namespace

void register_mask(CLI::App& app, Action& action) {
  auto args = std::make_shared<MaskCommandArgs>();
  CLI::App* cmd = app.add_subcommand(
      "mask", "Choose where the grain goes on a labelled work folder (masks, a fade at their border), for grain apply "
              "--mask");
  cmd->add_option("--work", args->work, "The work folder (labelled: grain label or grain plan)")->required();
  add_mask_options(cmd, args->mask);
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_mask(*args); }; });
}

}  // namespace grain::tools
