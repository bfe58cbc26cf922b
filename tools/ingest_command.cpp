// `grain ingest INPUT --work DIR`: a mesh file into a work folder of tiles (streaming/ingest.hpp).

#include <cctype>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "command.hpp"
#include "stage_options.hpp"
#include "grain/streaming/ingest.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"

namespace grain::tools {

namespace {

struct IngestCommandArgs {
  std::string input;
  std::string work;
  IngestArgs ingest;
  std::string memory = "1G";
  int threads = 0;
  bool quiet = false;
};

int run_ingest(const IngestCommandArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  const auto threads = limit_threads(args.threads);
  streaming::IngestOptions options = ingest_options(args.ingest);
  options.input = args.input;
  options.work_dir = args.work;
  options.memory_budget_bytes = memory.value();
  ProgressDisplay display("ingest", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  options.on_pass_done = display.phase_done_callback();
  const StageMeter meter("ingest");
  auto report = streaming::ingest_mesh(options);
  const StageFigures figures = meter.stop();
  display.close();
  if (!report.ok()) return report_error(report.error());
  const streaming::WorkManifest& m = report.value().manifest;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  if (report.value().already_done) {
    std::printf("work folder %s: ingest of %s already done (same input and parameters); nothing to do\n",
                args.work.c_str(), args.input.c_str());
    return kExitOk;
  }
  std::uint64_t bytes = 0;
  for (const auto& t : m.tiles) bytes += t.bytes;
  const double seconds = m.stages.at("ingest").seconds;
  std::printf("ingested %s into %s: %llu triangles (%llu read, %llu collapsed and %llu non-finite dropped), %llu "
              "vertices (%llu corners merged), %zu tiles, %llu bytes (%.2f B/triangle), %.2f s (%.0f triangles/s)\n",
              args.input.c_str(), args.work.c_str(), u(m.counts.triangles), u(m.counts.input_triangles),
              u(m.counts.collapsed_dropped), u(m.counts.nonfinite_dropped), u(m.counts.vertices),
              u(m.counts.merged_corners), m.tiles.size(), u(bytes),
              m.counts.triangles ? static_cast<double>(bytes) / static_cast<double>(m.counts.triangles) : 0.0, seconds,
              seconds > 0 ? static_cast<double>(m.counts.triangles) / seconds : 0.0);
  std::printf("  resources: %s\n", describe(figures).c_str());
  return kExitOk;
}

}  // namespace

void register_ingest(CLI::App& app, Action& action) {
  auto args = std::make_shared<IngestCommandArgs>();
  CLI::App* cmd = app.add_subcommand("ingest", "Split a mesh (STL, PLY, OBJ) into a work folder of welded tiles");
  cmd->add_option("input", args->input,
                  "The mesh file (STL, PLY, OBJ), or a body list (.bodies: a line NAME=PATH per body, the part in "
                  "separate files; group:NAME masks select a body)")
      ->required();
  cmd->add_option("--work", args->work, "Work folder (created; resumed when it holds a finished ingest)")->required();
  add_ingest_options(cmd, args->ingest);
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_ingest(*args); }; });
}

}  // namespace grain::tools
