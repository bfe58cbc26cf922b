// `grain elements --work DIR --swatch S.ply`: mesh quilting (Zhou et al. 2006) of a swatch's elements over a planned
// work folder, chart by chart, stored per tile for `grain apply --elements` to bake (streaming/elements.hpp).
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/elements.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"
#include "stage_options.hpp"

namespace grain::tools {

namespace {

struct ElementsCommandArgs {
  std::string work;
  ElementsArgs elements;
  ApplyArgs apply;  // only its draft rule: the elements must obey apply's
  double tolerance = 0.1, normal_weight = 0.5;
  std::uint64_t seed = 1;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};

}  // namespace

std::string describe_elements(const streaming::ElementsRecord& r) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::ElementsFigures& f = r.figures;
  const ChartQuiltingReport& q = f.quilting;
  const double matched = static_cast<double>(std::max<std::uint64_t>(1, q.matched_steps));
  char text[1024];
  std::snprintf(text, sizeof text,
                "%llu elements placed (%llu merges) on %llu of %llu charts (%llu smaller than a cell skipped), of %llu "
                "quilted; refused: %llu off the "
                "surface, %llu distortion, %llu draft, %llu uneven, %llu touching; max area distortion %.4f, "
                "footprint within 5 %%: %.1f %%; mismatch chosen %.3f vs random %.3f; %.0f elements/s",
                u(q.placed), u(q.merged), u(f.charts_with_elements), u(f.charts), u(f.charts_skipped), u(q.planar_elements),
                u(q.refused_outside), u(q.refused_distortion), u(q.refused_draft), u(q.refused_uneven),
                u(q.collided), f.area_distortion_max, 100 * f.footprint_within_5pct, q.chosen_mismatch_sum / matched,
                q.random_mismatch_sum / matched, f.elements_per_second);
  return text;
}

namespace {

int run_elements(const ElementsCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  auto rule = displacement_rule(args.apply);
  if (!rule.ok()) return report_error(rule.error());
  streaming::ElementsOptions options = elements_options(args.elements);
  options.work_dir = args.work;
  options.draft_deg_per_mm = rule.value().draft_deg_per_mm;
  options.tolerance = args.tolerance;
  options.normal_weight = args.normal_weight;
  options.seed = args.seed;
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("elements", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_phase_done = display.phase_done_callback();
  const auto threads = limit_threads(args.threads);
  const StageMeter meter("elements");
  auto report = streaming::quilt_die_elements(options);
  display.close();
  if (!report.ok()) return report_error(report.error());
  if (report.value().already_done) {
    std::printf("work folder %s: elements already quilted with these parameters; nothing to do\n", args.work.c_str());
    return kExitOk;
  }
  std::printf("quilted %s: %s\n", args.work.c_str(), describe_elements(report.value().record).c_str());
  std::printf("  resources: %s\n", describe(meter.stop()).c_str());
  return kExitOk;
}

}  // namespace

void register_elements(CLI::App& app, Action& action) {
  auto args = std::make_shared<ElementsCommandArgs>();
  CLI::App* cmd = app.add_subcommand(
      "elements",
      "Quilt a swatch's geometric elements over a planned work folder (mesh quilting, Zhou et al. 2006), chart by "
      "chart, for grain apply --elements to bake into the displacement");
  cmd->footer(std::string(kDeformNote) + ".");
  cmd->add_option("--work", args->work, "The work folder (planned: grain plan)")->required();
  add_elements_options(cmd, args->elements, true);
  cmd->add_option("--draft-rule", args->apply.draft_rule,
                  "The draft rule apply will use (degrees of draft per mm of height, or off): elements taller than "
                  "it allows under them are refused")
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "Matching: choose among translations within (1 + t) x the least mismatch")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--normal-weight", args->normal_weight, "Weight of the normal difference in the mismatch")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed; the same seed gives the same elements")->capture_default_str();
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_elements(*args); }; });
}

}  // namespace grain::tools
