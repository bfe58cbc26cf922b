// The preview PNG of a grained work folder, drawn from the displaced tiles as merge writes them.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "grain/core/preview.hpp"
#include "grain/streaming/tile.hpp"

namespace grain::tools {

/// A PreviewRenderer sized to a work folder's box (grown by the grain depth) that draws displaced tiles with
/// their label regions and seam-band flags.
class PreviewOutput {
 public:
  /// `box_min`/`box_max`: the folder's bounding box before displacement, mm. Errors: those of PreviewRenderer.
  static Result<PreviewOutput> create(const PreviewOptions& options, Vec3f box_min, Vec3f box_max, double depth_mm);
  /// Draws every triangle of a displaced tile (its "region" and "seam_band" triangle streams for the overlay; with
  /// mask_overlay, the work folder's mask weights of its vertices and its ghosts' owners'). A mask file that cannot
  /// be read is remembered and reported by write().
  void draw_tile(const streaming::Tile& tile);
  /// Writes the picture as an 8-bit RGB PNG, atomically. Errors: the first of draw_tile(), those of
  /// io::write_rgb_png, naming the path.
  Status write(const std::filesystem::path& path) const;
  /// Marks triangles by the mask weights of `work_dir` (with options.mask_overlay).
  void mark_masks_of(std::filesystem::path work_dir) { mask_work_ = std::move(work_dir); }
  std::int32_t width_px() const { return renderer_.width_px(); }
  std::int32_t height_px() const { return renderer_.height_px(); }

 private:
  explicit PreviewOutput(PreviewRenderer renderer) : renderer_(std::move(renderer)) {}
  // Each local vertex's mask weight (1 where none): the tile's own and its ghosts' owners'.
  Result<std::vector<float>> vertex_weights(const streaming::Tile& tile) const;
  PreviewRenderer renderer_;
  std::filesystem::path mask_work_;  // set for mask_overlay
  Status failed_;
  std::vector<Triangle> triangles_;
  std::vector<std::uint32_t> regions_;
  std::vector<std::uint8_t> seam_;
};

/// The preview of an applied work folder: its box from the manifest, the ejection direction from its plan and
/// the depth from its tile 0 record (options.eject is replaced); with mask_overlay, the folder's mask marks its
/// triangles. Errors: those of the readers and of create(); InvalidArgument when mask_overlay finds no mask.
Result<PreviewOutput> preview_of_work_folder(const std::filesystem::path& work_dir, PreviewOptions options);

/// "eject" or "iso". Errors: InvalidArgument naming --view.
Result<PreviewView> parse_preview_view(const std::string& name);

/// The preview options of `grain merge` and `grain run`.
struct PreviewArgs {
  std::string path;  ///< empty: no preview
  std::string view = "eject";
  bool overlay = false, mask = false;
  std::int32_t width_px = 2000;
};
/// --preview, --view, --preview-overlay, --preview-mask, --preview-width.
void add_preview_options(CLI::App* cmd, PreviewArgs& args);
/// The preview of an applied work folder for these arguments. Errors: InvalidArgument naming the option, then as
/// preview_of_work_folder().
Result<PreviewOutput> make_preview(const PreviewArgs& args, const std::filesystem::path& work_dir);

}  // namespace grain::tools
