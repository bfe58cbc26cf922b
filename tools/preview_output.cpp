// Drawing displaced tiles into the preview and writing it.
#include "preview_output.hpp"

#include "grain/io/png_writer.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/label.hpp"
#include "grain/streaming/mask.hpp"

#include <algorithm>
#include <map>

namespace grain::tools {

Result<PreviewOutput> PreviewOutput::create(const PreviewOptions& options, Vec3f box_min, Vec3f box_max,
                                            double depth_mm) {
  const Vec3d grow{depth_mm, depth_mm, depth_mm};
  auto renderer = PreviewRenderer::create(options, vec_cast<double>(box_min) - grow, vec_cast<double>(box_max) + grow);
  GRAIN_TRY(renderer);
  return PreviewOutput(std::move(renderer).value());
}

Result<std::vector<float>> PreviewOutput::vertex_weights(const streaming::Tile& tile) const {
  std::vector<float> w(tile.vertex_count(), 1.0f);
  auto own = streaming::read_tile_mask(mask_work_, tile.id);
  GRAIN_TRY(own);
  for (const streaming::IndexedFloat& e : own.value()) {
    if (e.index < tile.owned_count()) w[e.index] = e.value;
  }
  std::map<streaming::TileId, std::vector<streaming::IndexedFloat>> owners;
  for (std::uint32_t g = 0; g < tile.ghost_count(); ++g) {
    const streaming::GhostVertex ghost = tile.ghosts[g];
    auto it = owners.find(ghost.owner);
    if (it == owners.end()) {
      auto read = streaming::read_tile_mask(mask_work_, ghost.owner);
      GRAIN_TRY(read);
      it = owners.emplace(ghost.owner, std::move(read).value()).first;
    }
    const auto at = std::lower_bound(it->second.begin(), it->second.end(), ghost.owner_local,
                                     [](const streaming::IndexedFloat& e, std::uint32_t i) { return e.index < i; });
    if (at != it->second.end() && at->index == ghost.owner_local) w[tile.owned_count() + g] = at->value;
  }
  return w;
}

void PreviewOutput::draw_tile(const streaming::Tile& tile) {
  const auto regions = tile.triangle_attribute<std::int32_t>(streaming::kRegionStream);
  const auto seam = tile.triangle_attribute<std::int32_t>(streaming::kSeamBandStream);
  std::vector<float> weights;
  if (!mask_work_.empty() && failed_.ok()) {
    auto w = vertex_weights(tile);
    if (w.ok()) {
      weights = std::move(w).value();
    } else {
      failed_ = w.error();
    }
  }
  triangles_.clear();
  regions_.clear();
  seam_.clear();
  for (std::uint32_t i = 0; i < tile.triangle_count(); ++i) {
    const auto& refs = tile.triangles[i];
    triangles_.push_back({{tile.position(refs[0]), tile.position(refs[1]), tile.position(refs[2])}});
    regions_.push_back(regions && (*regions)[i] >= 0 ? static_cast<std::uint32_t>((*regions)[i])
                                                     : PreviewRenderer::kNoRegion);
    std::uint8_t marks = seam && (*seam)[i] != 0 ? PreviewRenderer::kSeamMark : 0;
    if (!weights.empty()) {
      const float hi = std::max({weights[refs[0]], weights[refs[1]], weights[refs[2]]});
      const float lo = std::min({weights[refs[0]], weights[refs[1]], weights[refs[2]]});
      marks |= hi == 0.0f ? PreviewRenderer::kHeldMark : (lo < 1.0f ? PreviewRenderer::kFadeMark : 0);
    }
    seam_.push_back(marks);
  }
  renderer_.draw(triangles_, regions_, seam_);
}

Status PreviewOutput::write(const std::filesystem::path& path) const {
  GRAIN_TRY(failed_);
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
  auto out = PreviewOutput::create(options, box.min, box.max, applied.value().parameters.depth_mm);
  GRAIN_TRY(out);
  if (options.mask_overlay) {
    if (applied.value().parameters.mask_hash == 0) {
      return error_in(ErrorCode::InvalidArgument, "--preview-mask", "the work folder was applied without a mask");
    }
    out.value().mark_masks_of(work_dir);
  }
  return out;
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
  cmd->add_flag("--preview-mask", args.mask,
                "Preview: tint what the masks keep smooth green and where the grain fades in amber");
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
  options.mask_overlay = args.mask;
  return preview_of_work_folder(work_dir, options);
}

}  // namespace grain::tools
