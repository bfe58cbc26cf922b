// `grain label --work DIR`: regions as charts or by normal bins (Miura 2011 §4.1) into the tiles' "region" streams and
// DIR/tiles/regions.json (grain/streaming/label.hpp).

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "command.hpp"
#include "grain/streaming/label.hpp"
#include "label_options.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"

namespace grain::tools {

namespace {

struct LabelCommandArgs {
  std::string work;
  LabelArgs label;
  double crease_angle_deg = streaming::kDefaultCreaseAngleDeg;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};

void print_summary(const LabelCommandArgs& args, const streaming::RegionsRecord& r) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::LabelTotals& t = r.totals;
  double worst_bound = 0, worst_max = 0;
  bool infinite = false;
  for (const streaming::RegionRecord& region : r.regions) {
    if (region.elongation_bound_percent) worst_bound = std::max(worst_bound, *region.elongation_bound_percent);
    if (region.elongation_max_percent) {
      worst_max = std::max(worst_max, *region.elongation_max_percent);
    } else if (region.bin >= 0) {
      infinite = true;
    }
  }
  const bool charts = r.parameters.regions == streaming::RegionMode::Charts;
  std::printf("labelled %s: %llu %s in %llu parts (%llu %s, %llu merged, %llu split), bins %s (%u), projection %s\n",
              args.work.c_str(), u(t.regions), charts ? "charts" : "regions", u(t.parts), u(t.bin_components),
              charts ? "atoms" : "same-bin components", u(t.merged_regions), u(t.split_regions),
              bin_spec_name(r.parameters.bins).c_str(), r.bin_count,
              std::string(streaming::projection_rule_name(r.parameters.projection)).c_str());
  if (r.pull) std::printf("  %s\n", describe_pull(*r.pull).c_str());
  std::printf("  borders %.1f mm, %.1f mm of it along creases (> %.0f°)\n", t.border_length_mm,
              t.crease_border_length_mm, r.parameters.crease_angle_deg);
  std::printf("  elongation (one direction): largest bound %.3f %%, largest measured %s\n", worst_bound,
              infinite ? "infinite (a triangle at 90° or more from its projection)"
                       : (std::to_string(worst_max) + " %").c_str());
  std::printf("  %llu triangles, %llu boundary and %llu non-manifold edges, %llu degenerate and %llu unbinned "
              "triangles; %.2f s, peak RSS %.1f MB\n",
              u(t.triangles), u(t.boundary_edges), u(t.non_manifold_edges), u(t.degenerate_triangles),
              u(t.unbinned_triangles), t.seconds, static_cast<double>(t.peak_rss_bytes) / 1e6);
}

int run_label(const LabelCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  auto label = label_options(args.label);
  if (!label.ok()) return report_error(label.error());
  const auto threads = limit_threads(args.threads);
  streaming::LabelOptions options = std::move(label).value();
  options.work_dir = args.work;
  options.crease_angle_deg = args.crease_angle_deg;
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("label", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_phase_done = display.phase_done_callback();
  const StageMeter meter("label");
  auto report = streaming::label_regions(options);
  const StageFigures figures = meter.stop();
  display.close();
  if (!report.ok()) return report_error(report.error());
  if (report.value().already_done) {
    std::printf("work folder %s: regions with these parameters already labelled (%llu regions); nothing to do\n",
                args.work.c_str(), static_cast<unsigned long long>(report.value().record.totals.regions));
    return kExitOk;
  }
  print_summary(args, report.value().record);
  std::printf("  resources: %s\n", describe(figures).c_str());
  return kExitOk;
}

}  // namespace

void register_label(CLI::App& app, Action& action) {
  auto args = std::make_shared<LabelCommandArgs>();
  CLI::App* cmd = app.add_subcommand("label", "Split a work folder's surface into regions: charts (default) or normal bins");
  cmd->add_option("--work", args->work, "The work folder (with smoothed normals: grain normals)")->required();
  add_label_options(cmd, args->label, "Split regions whose projection does not fit in a square of this side (mm)");
  cmd->add_option("--crease-angle", args->crease_angle_deg,
                  "Faces meeting at more than this make a crease (degrees): chart borders go there first")
      ->capture_default_str();
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_label(*args); }; });
}

}  // namespace grain::tools
