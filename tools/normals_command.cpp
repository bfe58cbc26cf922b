// `grain normals --work DIR`: area-weighted vertex normals and K smoothing passes into the tiles
// (streaming/normals.hpp).

#include <cctype>
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/normals.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"

namespace grain::tools {

namespace {

struct NormalsArgs {
  std::string work;
  std::uint32_t smoothing_passes = streaming::kDefaultSmoothingPasses;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};


int run_normals(const NormalsArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  const auto threads = limit_threads(args.threads);
  streaming::NormalsOptions options;
  options.work_dir = args.work;
  options.smoothing_passes = args.smoothing_passes;
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("normals", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_phase_done = display.phase_done_callback();
  const StageMeter meter("normals");
  auto report = streaming::compute_normals(options);
  const StageFigures figures = meter.stop();
  display.close();
  if (!report.ok()) return report_error(report.error());
  const streaming::NormalsRecord& r = report.value().record;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  if (report.value().already_done) {
    std::printf("work folder %s: normals with %u smoothing passes already done; nothing to do\n", args.work.c_str(),
                r.smoothing_passes);
    return kExitOk;
  }
  std::printf("normals of %s: %llu vertices, %llu triangles (%llu degenerate), %llu isolated and %llu cancelled "
              "vertices with zero normals, smoothing passes %u, %.2f s, peak RSS %.1f MB\n",
              args.work.c_str(), u(r.counts.vertices), u(r.counts.triangles), u(r.counts.degenerate_triangles),
              u(r.counts.isolated_vertices), u(r.counts.cancelled_vertices), r.smoothing_passes, r.seconds,
              static_cast<double>(r.peak_rss_bytes) / 1e6);
  std::printf("  resources: %s\n", describe(figures).c_str());
  return kExitOk;
}

}  // namespace

void register_normals(CLI::App& app, Action& action) {
  auto args = std::make_shared<NormalsArgs>();
  CLI::App* cmd = app.add_subcommand("normals", "Compute area-weighted and smoothed vertex normals of a work folder");
  cmd->add_option("--work", args->work, "The work folder (made by grain ingest)")->required();
  cmd->add_option("--smoothing-passes", args->smoothing_passes, "Laplacian smoothing passes of the normal field")
      ->check(CLI::Range(std::uint32_t{0}, streaming::kMaxSmoothingPasses))
      ->capture_default_str();
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_normals(*args); }; });
}

}  // namespace grain::tools
