// `grain export --work DIR -o FILE.stl|FILE.ply`: a work folder's tiles as one mesh file (streaming/export.hpp).
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"
#include "grain/streaming/export.hpp"
#include "progress.hpp"
#include "stage_meter.hpp"

namespace grain::tools {

namespace {

struct ExportArgs {
  std::string work;
  std::string output;
  bool normals = false;
  bool quiet = false;
};

// Export reads each tile once per pass in order, so the cache needs to hold little more than one tile.
constexpr std::uint64_t kExportCacheBytes = std::uint64_t{64} << 20;

int run_export(const ExportArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  auto format = streaming::export_format_for(args.output);
  if (!format.ok()) return report_error(format.error());
  auto store = streaming::TileStore::open(args.work, kExportCacheBytes);
  if (!store.ok()) return report_error(store.error());
  ProgressDisplay display("export", progress_mode(args.quiet));
  const StageMeter meter("export");
  auto report = streaming::export_mesh(store.value(), {.output = args.output,
                                                       .format = format.value(),
                                                       .normals = args.normals,
                                                       .on_progress = display.callback(),
                                                       .is_cancelled = stop_requested});
  const StageFigures figures = meter.stop();
  display.close();
  if (!report.ok()) return report_error(report.error());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %llu triangles", args.output.c_str(), static_cast<unsigned long long>(report.value().triangles));
  if (format.value() == streaming::ExportFormat::Ply) {
    std::printf(", %llu vertices", static_cast<unsigned long long>(report.value().vertices));
  }
  if (report.value().normal_stream != nullptr) std::printf(", normals from '%s'", report.value().normal_stream);
  std::printf(", %.2f s\n  resources: %s\n", seconds, describe(figures).c_str());
  return kExitOk;
}

}  // namespace

void register_export(CLI::App& app, Action& action) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand("export", "Write a work folder's tiles as one binary STL or PLY file");
  cmd->add_option("--work", args->work, "The work folder (made by grain ingest)")->required();
  cmd->add_option("-o,--output", args->output, "Output file: .stl (binary) or .ply (binary, indexed)")->required();
  cmd->add_flag("--normals", args->normals,
                "PLY: add nx ny nz from the tiles' smoothed_normal (or normal) vertex stream");
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_export(*args); }; });
}

}  // namespace grain::tools
