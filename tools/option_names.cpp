// The table from options-struct fields to flags and from stages to commands, and the rewriting of library
// messages with it.
#include "option_names.hpp"

#include <algorithm>

namespace grain::tools {

namespace {

// Backquotes mark the names, rather than whole-word matching, because many fields are plain words that messages
// also use as words ("tiles", "normals", "band", "texture").
constexpr OptionFlag kOptionFlags[] = {
    // Shared by the stages (streaming/*.hpp options structs).
    {"work_dir", "--work"},
    {"memory_budget_bytes", "--memory"},
    // IngestOptions
    {"edge_length_mm", "--edge"},
    {"units", "--units"},
    {"weld_tolerance_mm", "--weld-tolerance"},
    {"tile_triangles", "--tile-triangles"},
    {"drop_nonfinite", "--drop-nonfinite"},
    // NormalsOptions
    {"smoothing_passes", "--smoothing-passes"},
    // LabelOptions (and core's normal bins)
    {"regions", "--regions"},
    {"max_elongation_percent", "--max-elongation"},
    {"bins", "--bins"},
    {"eject", "--eject"},
    {"eject_auto_draft_deg", "--eject-draft"},
    {"grain_angle_deg", "--grain-angle"},
    {"grain_scale", "--grain-scale"},
    {"grain_only", "--grain-only"},
    {"no_grain", "--no-grain"},
    {"fade_mm", "--mask-fade"},
    {"mesh_tolerance_mm", "--mask-tolerance"},
    {"projection", "--projection"},
    {"min_region_area_mm2", "--min-region-area"},
    {"max_extent_mm", "--max-extent"},
    // PlanOptions
    {"texture", "--texture"},
    {"pixel_size_mm", "--pixel-size"},
    {"texture_tiles", "--texture-tiles"},
    {"loops", "--loops"},
    {"blend_loops", "--blend-loops"},
    {"band", "--band"},
    {"seam", "--seam"},
    {"tolerance", "--tolerance"},
    {"crease_angle_deg", "--crease-angle"},
    {"grains", "--grain"},
    {"grain_masks", "--grain"},
    {"grain_mask_tolerance_mm", "--mask-tolerance"},
    {"height_base", "--base"},
    // ApplyOptions and core's DisplacementRule
    {"tiles", "--tiles"},
    {"part", "--tiles"},  // a part K/N is given as --tiles K/N
    {"depth_mm", "--depth"},
    {"base", "--base"},
    {"invert", "--invert"},
    {"draft_deg_per_mm", "--draft-rule"},
    // ExportOptions, MergeOptions
    {"normals", "--normals"},
    {"height_attribute", "--attributes"},
    {"region_attribute", "--attributes"},
    // core's ImageQuiltingOptions (grain synth); one flag gives both sides of the output.
    {"width x height", "--size"},
    {"block_px", "--block"},
    {"overlap_px", "--overlap"},
    {"blend_px", "--blend"},
    {"tileable", "--tileable"},
    // io's HeightMapReadOptions
    {"channel", "--channel"},
    // core's SwatchOptions (grain gen swatch) and the element quilting (grain quilt-elements)
    {"pitch_mm", "--pitch"},
    {"jitter", "--jitter"},
    {"height_mm", "--height"},
    {"size", "--size"},
    {"cell_mm", "--cell"},
    {"normal_weight", "--normal-weight"},
    {"patch_area_mm2", "--patch-area"},
    {"max_area_mm2", "--patch-area"},
    {"max_area_distortion", "--max-area-distortion"},
    // the elements stage (grain elements, grain run --swatch) and its bake (grain apply --elements)
    {"swatch", "--swatch"},
    {"scale", "--scale"},
    {"window_area_mm2", "--patch-area"},
    {"element_blend", "--element-blend"},
};

// Each stage has a command of its own name; the table keeps a stage without one from getting advice.
constexpr StageCommand kStageCommands[] = {
    {"ingest", "grain ingest"}, {"normals", "grain normals"}, {"label", "grain label"}, {"mask", "grain mask"},
    {"plan", "grain plan"},     {"elements", "grain elements"}, {"apply", "grain apply"},
};

}  // namespace

std::span<const OptionFlag> option_flags() { return kOptionFlags; }

std::span<const StageCommand> stage_commands() { return kStageCommands; }

std::string_view flag_for(std::string_view field) {
  const auto* found = std::find_if(std::begin(kOptionFlags), std::end(kOptionFlags),
                                   [field](const OptionFlag& o) { return o.field == field; });
  return found == std::end(kOptionFlags) ? std::string_view() : found->flag;
}

std::string command_line_message(const Error& error) {
  const std::string_view in = error.message;
  std::string out;
  std::size_t at = 0;
  for (std::size_t open = in.find('`'); open != std::string_view::npos; open = in.find('`', at)) {
    const std::size_t close = in.find('`', open + 1);
    if (close == std::string_view::npos) break;
    const std::string_view flag = flag_for(in.substr(open + 1, close - open - 1));
    out.append(in.substr(at, open - at));
    if (flag.empty()) {
      // Not a name we know (a backquote in a path, say): keep it, and let the closing one open the next pair.
      out.push_back('`');
      at = open + 1;
    } else {
      out.append(flag);
      at = close + 1;
    }
  }
  out.append(in.substr(at));
  for (const StageCommand& s : kStageCommands) {
    if (s.stage == error.missing_stage) out.append("; run ").append(s.command).append(" first");
  }
  return out;
}

}  // namespace grain::tools
