// Drawing displaced tiles into the preview and writing it.
#include "preview_output.hpp"

#include "grain/io/png_writer.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/label.hpp"

namespace grain::tools {

Result<PreviewOutput> PreviewOutput::create(const PreviewOptions& options, Vec3f box_min, Vec3f box_max,
                                            double depth_mm) {
  const Vec3d grow{depth_mm, depth_mm, depth_mm};
  auto renderer = PreviewRenderer::create(options, vec_cast<double>(box_min) - grow, vec_cast<double>(box_max) + grow);
  GRAIN_TRY(renderer);
  return PreviewOutput(std::move(renderer).value());
}

void PreviewOutput::draw_tile(const streaming::Tile& tile) {
  const auto regions = tile.triangle_attribute<std::int32_t>(streaming::kRegionStream);
  const auto seam = tile.triangle_attribute<std::int32_t>(streaming::kSeamBandStream);
  triangles_.clear();
  regions_.clear();
  seam_.clear();
  for (std::uint32_t i = 0; i < tile.triangle_count(); ++i) {
    const auto& refs = tile.triangles[i];
    triangles_.push_back({{tile.position(refs[0]), tile.position(refs[1]), tile.position(refs[2])}});
    regions_.push_back(regions && (*regions)[i] >= 0 ? static_cast<std::uint32_t>((*regions)[i])
                                                     : PreviewRenderer::kNoRegion);
    seam_.push_back(seam && (*seam)[i] != 0 ? 1 : 0);
  }
  renderer_.draw(triangles_, regions_, seam_);
}

Status PreviewOutput::write(const std::filesystem::path& path) const {
  return io::write_rgb_png(path, renderer_.finish());
}

Result<PreviewOutput> preview_of_work_folder(const std::filesystem::path& work_dir, PreviewOptions options) {
  auto manifest = streaming::read_manifest(work_dir);
  GRAIN_TRY(manifest);
  auto plan = streaming::read_plan(work_dir);
  GRAIN_TRY(plan);
  auto applied = streaming::read_applied_record(work_dir, 0);
  GRAIN_TRY(applied);
  options.eject = plan.value().label.eject;
  const auto& box = manifest.value().bbox;
  return PreviewOutput::create(options, box.min, box.max, applied.value().parameters.depth_mm);
}

Result<PreviewView> parse_preview_view(const std::string& name) {
  if (name == "eject") return PreviewView::Eject;
  if (name == "iso") return PreviewView::Iso;
  return error_in(ErrorCode::InvalidArgument, "--view", "must be eject or iso, not '" + name + "'");
}

void add_preview_options(CLI::App* cmd, PreviewArgs& args) {
  cmd->add_option("--preview", args.path,
                  "Also write a PNG of the grained surface, shaded so the grain shows (looking along -eject)");
  cmd->add_option("--view", args.view, "Preview view: eject (down the ejection direction) or iso")
      ->capture_default_str();
  cmd->add_flag("--preview-overlay", args.overlay, "Preview: draw region borders in red and tint the seam bands blue");
  cmd->add_option("--preview-width", args.width_px, "Preview width in pixels")
      ->check(CLI::Range(PreviewOptions::kMinWidthPx, PreviewOptions::kMaxWidthPx))
      ->capture_default_str();
}

Result<PreviewOutput> make_preview(const PreviewArgs& args, const std::filesystem::path& work_dir) {
  auto view = parse_preview_view(args.view);
  GRAIN_TRY(view);
  PreviewOptions options;
  options.width_px = args.width_px;
  options.view = view.value();
  options.overlay = args.overlay;
  return preview_of_work_folder(work_dir, options);
}

}  // namespace grain::tools
