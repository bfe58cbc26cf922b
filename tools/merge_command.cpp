// `grain merge --work DIR -o OUT.stl|OUT.ply`: the displaced tiles of an applied work folder as one mesh file
// (streaming/apply.hpp).
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/merge.hpp"
#include "preview_output.hpp"
#include "progress.hpp"
#include "stage_options.hpp"

namespace grain::tools {

namespace {

struct MergeArgs {
  std::string work, output;
  std::vector<std::string> attributes;
  PreviewArgs preview;
  bool quiet = false;
};

int run_merge(const MergeArgs& args) {
  auto format = streaming::export_format_for(args.output);
  if (!format.ok()) return report_error(format.error());
  streaming::MergeOptions options;
  options.work_dir = args.work;
  options.output = args.output;
  options.format = format.value();
  if (Status s = parse_attributes(args.attributes, options); !s.ok()) return report_error(s.error());
  std::optional<PreviewOutput> preview;
  if (!args.preview.path.empty()) {
    auto made = make_preview(args.preview, args.work);
    if (!made.ok()) return report_error(made.error());
    preview.emplace(std::move(made).value());
    options.on_tile = [&preview](const streaming::Tile& tile) { preview->draw_tile(tile); };
  }
  ProgressDisplay display("merge", progress_mode(args.quiet));
  options.on_progress = display.callback();
  options.is_cancelled = stop_requested;
  auto report = streaming::merge_applied(options);
  display.close();
  if (!report.ok()) return report_error(report.error());
  if (preview) {
    if (Status s = preview->write(args.preview.path); !s.ok()) return report_error(s.error());
  }
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::MergeReport& r = report.value();
  std::printf("wrote %s: %llu triangles", args.output.c_str(), u(r.written.triangles));
  if (format.value() == streaming::ExportFormat::Ply) std::printf(", %llu vertices", u(r.written.vertices));
  std::printf(", offsets %.4f to %.4f mm (mean %.4f), %.2f s\n", r.figures.offset_min_mm, r.figures.offset_max_mm,
              r.figures.offset_mean_mm(), r.seconds);
  if (preview) {
    std::printf("wrote %s: %d x %d px preview\n", args.preview.path.c_str(), preview->width_px(), preview->height_px());
  }
  return kExitOk;
}

}  // namespace

void register_merge(CLI::App& app, Action& action) {
  auto args = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand("merge", "Write an applied work folder's displaced tiles as one STL or PLY file");
  cmd->add_option("--work", args->work, "The work folder (every tile applied: grain apply)")->required();
  cmd->add_option("-o,--output", args->output, "Output file: .stl (binary) or .ply (binary, indexed)")->required();
  add_attributes_option(cmd, args->attributes);
  add_preview_options(cmd, args->preview);
  add_quiet_option(cmd, args->quiet);
  cmd->callback([args, &action] { action = [args] { return run_merge(*args); }; });
}

}  // namespace grain::tools
