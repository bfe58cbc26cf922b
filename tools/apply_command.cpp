// `grain apply --work DIR [--tiles A-B|K/N] --depth D ...`: the grain's displacement of a planned work folder, tile by
// tile, into displaced tiles that `grain merge` assembles (streaming/apply.hpp).
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/apply.hpp"
#include "progress.hpp"
#include "seam_report.hpp"
#include "stage_meter.hpp"
#include "stage_options.hpp"

namespace grain::tools {

namespace {

struct ApplyCommandArgs {
  std::string work, texture, tiles;
  ApplyArgs apply;
  std::string memory = "1G";
  int threads = 0;
  bool elements = false, mask = false;
  bool quiet = false;
};

void print_summary(const std::string& work, const streaming::ApplyReport& r, const StageFigures& figures) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::ApplyFigures& f = r.figures;
  std::printf("applied %s: %llu tiles displaced, %llu already done; %llu vertices moved %.4f to %.4f mm (mean %.4f)\n",
              work.c_str(), u(r.tiles_applied), u(r.tiles_already_done), u(f.vertices), f.offset_min_mm,
              f.offset_max_mm, f.offset_mean_mm());
  if (r.parameters.draft_deg_per_mm) {
    std::printf("  draft rule %g deg/mm: depth reduced on %.2f of %.2f mm2 (%.2f %%), %llu vertices\n",
                *r.parameters.draft_deg_per_mm, f.reduced_area_mm2, f.area_mm2,
                f.area_mm2 > 0 ? 100.0 * f.reduced_area_mm2 / f.area_mm2 : 0.0, u(f.reduced_vertices));
  } else {
    std::printf("  draft rule off: full depth everywhere\n");
  }
  if (r.parameters.elements_hash != 0) {
    std::printf("  elements baked (%s): %llu vertices under elements, %llu of them lowered by the draft rule\n",
                std::string(element_blend_name(r.parameters.element_blend)).c_str(), u(f.element_vertices),
                u(f.element_reduced_vertices));
  }
  print_seam_excess(r.seam_excess);
  std::printf("  resources: %s\n", describe(figures).c_str());
}

int run_apply(const ApplyCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  std::filesystem::path texture = args.texture;
  if (texture.empty() && args.apply.depth == "scan") {  // the plan's texture, the scan the grain came from
    auto plan = streaming::read_plan(args.work);
    if (!plan.ok()) return report_error(plan.error());
    texture = plan.value().parameters.texture_path;
  }
  auto rule = displacement_rule(args.apply, texture);
  if (!rule.ok()) return report_error(rule.error());
  streaming::ApplyOptions options;
  options.work_dir = args.work;
  options.texture = args.texture;
  options.rule = rule.value();
  auto blend = element_blend(args.apply);
  if (!blend.ok()) return report_error(blend.error());
  options.elements = args.elements;
  options.masked = args.mask;
  options.element_blend = blend.value();
  options.memory_budget_bytes = memory.value();
  if (Status s = set_tile_selection(args.tiles, options); !s.ok()) return report_error(s.error());
  ProgressDisplay display("apply", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_phase_done = display.phase_done_callback();
  const auto threads = limit_threads(args.threads);
  const StageMeter meter("apply");
  auto report = streaming::apply_displacement(options);
  display.close();
  if (!report.ok()) return report_error(report.error());
  print_summary(args.work, report.value(), meter.stop());
  return kExitOk;
}

}  // namespace

void register_apply(CLI::App& app, Action& action) {
  auto args = std::make_shared<ApplyCommandArgs>();
  CLI::App* cmd = app.add_subcommand(
      "apply", "Displace a planned work folder's vertices by the grain, tile by tile (then: grain merge)");
  cmd->add_option("--work", args->work, "The work folder (planned: grain plan)")->required();
  cmd->add_option("--tiles", args->tiles, kTilesHelp);
  cmd->add_option("--texture", args->texture,
                  "The plan's tiled texture (default: the one the plan stored in the work folder, "
                  "tiles/plan_texture.f32; another file must hold the same samples)");
  add_apply_options(cmd, args->apply);
  cmd->add_flag("--elements", args->elements,
                "Bake the work folder's quilted elements (grain elements, on this plan) into the displacement");
  cmd->add_flag("--mask", args->mask,
                "Scale each vertex's offset by the work folder's mask (grain mask): none outside the grained set");
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_apply(*args); }; });
}

}  // namespace grain::tools
