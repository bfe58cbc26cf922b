// `grain plan --work DIR --texture FILE --pixel-size P`: 3D image quilting (Miura 2011 §4.2-4.3): regions placed in
// the texture one after another, cut and blended along seams, written as DIR/tiles/plan.json and height overrides
// in the tiles (streaming/plan.hpp).

#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/plan.hpp"
#include "stage_options.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"

namespace grain::tools {

namespace {

struct PlanCommandArgs {
  std::string work;
  PlanArgs plan;
  ApplyArgs relief;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};

std::string percent_or_dash(const std::optional<double>& x) {
  if (!x) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4f", *x);
  return text;
}

void print_summary(const PlanCommandArgs& args, const streaming::PlanRecord& r) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::PlanTotals& t = r.totals;
  std::printf("planned %s: %llu regions in %llu parts (%llu initial), band %s, seam %s, %llu height overrides\n",
              args.work.c_str(), u(t.regions), u(t.parts), u(t.initial_regions),
              std::string(streaming::band_mode_name(r.parameters.band)).c_str(),
              std::string(streaming::seam_mode_name(r.parameters.seam)).c_str(), u(t.overrides));
  std::printf("  %s\n", describe_tiled_texture(r).c_str());
  std::printf("  %s\n", describe_band(r).c_str());
  if (!r.parameters.grains.empty()) std::printf("  %s\n", describe_grains(r).c_str());
  if (t.band_fallbacks > 0 || t.seam_fallbacks > 0) {
    std::printf("  fallbacks: %llu regions used rings where the paper's loops broke down, %llu the cut where the "
                "tracing found no circuit\n",
                u(t.band_fallbacks), u(t.seam_fallbacks));
  }
  if (t.regions_without_band > 0) {
    std::printf("  %llu regions (%.2f mm2) got no band (every neighbouring vertex left out by the crease angle): "
                "placed at random, a hard seam at their border\n",
                u(t.regions_without_band), t.area_without_band_mm2);
  }
  if (t.regions_with_narrow_band > 0) {
    std::printf("  %llu regions (%.2f mm2) got a band of fewer than %d rings (the textured set beside them is "
                "narrower): their seams had less room\n",
                u(t.regions_with_narrow_band), t.area_with_narrow_band_mm2, r.parameters.loops);
  }
  std::printf("  seam RMS height difference: %s over the bands before, %s across the seams after blending\n",
              percent_or_dash(t.seam_rms_before).c_str(), percent_or_dash(t.seam_rms_after).c_str());
  std::printf("  %llu tile loads, %.2f s, peak RSS %.1f MB; plan: %s\n", u(t.tiles_paged), t.seconds,
              static_cast<double>(t.peak_rss_bytes) / 1e6, streaming::plan_path(args.work).string().c_str());
}

int run_plan(const PlanCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  auto planned = plan_options(args.plan);
  if (!planned.ok()) return report_error(planned.error());
  const auto threads = limit_threads(args.threads);
  streaming::PlanOptions options = std::move(planned).value();
  if (!options.grains.empty()) {
    auto rule = displacement_rule(args.relief, args.plan.texture);
    if (!rule.ok()) return report_error(rule.error());
    set_grain_depth(options, rule.value());
  }
  options.work_dir = args.work;
  ProgressDisplay label_display("label", progress_mode(args.quiet));
  options.label.on_progress = label_display.callback();
  options.label.is_cancelled = stop_requested;
  options.label.on_phase_done = label_display.phase_done_callback();
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("plan", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_phase_done = display.phase_done_callback();
  const StageMeter meter("plan");  // the label stage it runs first included
  auto report = streaming::plan_quilting(options);
  const StageFigures figures = meter.stop();
  label_display.close();
  display.close();
  if (!report.ok()) return report_error(report.error());
  if (report.value().already_done) {
    std::printf("work folder %s: already planned with these parameters (%llu regions); nothing to do\n",
                args.work.c_str(), static_cast<unsigned long long>(report.value().record.totals.regions));
    return kExitOk;
  }
  print_summary(args, report.value().record);
  std::printf("  resources (label stage included): %s\n", describe(figures).c_str());
  return kExitOk;
}

}  // namespace

void register_plan(CLI::App& app, Action& action) {
  auto args = std::make_shared<PlanCommandArgs>();
  CLI::App* cmd = app.add_subcommand("plan", "Plan the texturing of a work folder: 3D image quilting region by region");
  cmd->add_option("--work", args->work, "The work folder (with smoothed normals: grain normals)")->required();
  add_plan_options(cmd, args->plan, true);
  add_relief_options(cmd, args->relief);
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_plan(*args); }; });
}

}  // namespace grain::tools
