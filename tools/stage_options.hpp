// The options of the ingest, plan and apply stages, shared by their own commands and by `grain run`, which chains
// them: one place for each option's name, help and parsing.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/core/displacement.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/elements.hpp"
#include "grain/streaming/mask.hpp"
#include "grain/streaming/merge.hpp"
#include "grain/streaming/ingest.hpp"
#include "grain/streaming/plan.hpp"
#include "label_options.hpp"

namespace grain::tools {

struct IngestArgs {
  std::optional<double> edge_mm;
  std::string units = "mm";
  double weld_tolerance_mm = 0.0;
  std::uint32_t tile_triangles = streaming::kDefaultTileTriangles;
  bool drop_nonfinite = false;
};
/// --edge, --units, --weld-tolerance, --tile-triangles, --drop-nonfinite.
void add_ingest_options(CLI::App* cmd, IngestArgs& args);
/// The stage options (input, work folder and memory left to the caller).
streaming::IngestOptions ingest_options(const IngestArgs& args);

struct PlanArgs {
  std::string texture;
  double pixel_size_mm = 0;
  double grain_angle_deg = 0, grain_scale = 1;
  LabelArgs label;
  std::int32_t loops = 0, blend_loops = -1;  // automatic (PlanOptions)
  std::string band = "rings", seam = "graphcut";
  double tolerance = 0.1, crease_angle_deg = 30;
  std::uint64_t seed = 1;
  bool texture_tiles = false;
  std::vector<std::string> grains;  ///< --grain MASK=TEX:PX:DEPTH, repeatable
  std::string grain_border = "blend";
};
/// --texture and --pixel-size (required when `texture_required`), --grain-angle, --grain-scale, --texture-tiles,
/// the label options, --loops,
/// --blend-loops, --band, --seam, --tolerance, --seed, --crease-angle.
void add_plan_options(CLI::App* cmd, PlanArgs& args, bool texture_required);
/// The stage options (work folder, memory and callbacks left to the caller; with --grain, the depth of grain 0 by
/// set_grain_depth(); a grain's `scan` depth is left 0, for the plan to take from the scan). Errors: InvalidArgument
/// naming the option. Reads no file.
Result<streaming::PlanOptions> plan_options(const PlanArgs& args);
/// With grains: grain 0's depth and the height on the surface from the displacement rule apply will use.
void set_grain_depth(streaming::PlanOptions& options, const DisplacementRule& rule);

/// One line on the plan's tiled texture: its size, how it was made and its repetition period in mm.
std::string describe_tiled_texture(const streaming::PlanRecord& plan);
/// "overlap band N loops, blend M (about W and B mm at the E mm typical edge)".
std::string describe_band(const streaming::PlanRecord& plan);
/// With several grains: each grain's area and texture, and the seams within and across grains in mm of relief.
std::string describe_grains(const streaming::PlanRecord& plan);

struct ApplyArgs {
  std::string depth = "0.1";  ///< mm, or scan
  std::string base = "raise";
  bool invert = false;
  std::string draft_rule = "60";
  std::string element_blend = "union";
};
/// --depth, --base, --invert, --draft-rule, --element-blend.
void add_apply_options(CLI::App* cmd, ApplyArgs& args);
/// --depth, --base and --invert alone, for `grain plan` with --grain (the plan blends grains as the relief apply makes).
void add_relief_options(CLI::App* cmd, ApplyArgs& args);
/// The displacement rule (its ejection direction is the plan's). `--depth scan` takes the depth of `texture`, a
/// metrology scan (scan_depth_mm()). Errors: InvalidArgument naming the option, those of scan_depth_mm().
Result<DisplacementRule> displacement_rule(const ApplyArgs& args, const std::filesystem::path& texture = {});
/// The true depth of a metrology scan (X3P): its height range in mm. Errors: InvalidArgument naming --depth when
/// `texture` is empty or is not such a scan; those of the reader.
Result<double> scan_depth_mm(const std::filesystem::path& texture);
/// The pixel size a texture file stores (an X3P scan's spacing, or grain's own EXR/PNG attribute). Errors:
/// InvalidArgument naming --pixel-size when it stores none; those of the reader.
Result<double> texture_pitch_mm(const std::filesystem::path& texture);
/// Errors: InvalidArgument naming `element_blend` (printed as --element-blend).
Result<ElementBlend> element_blend(const ApplyArgs& args);

struct MaskArgs {
  std::vector<std::string> grain_only, no_grain;
  double fade_mm = 0;
  double tolerance_mm = streaming::kDefaultMaskToleranceMm;
  bool any() const { return !grain_only.empty() || !no_grain.empty(); }
};
/// --grain-only, --no-grain (repeatable), --mask-fade, --mask-tolerance.
void add_mask_options(CLI::App* cmd, MaskArgs& args);
/// The stage options (work folder, memory and callbacks left to the caller).
streaming::MaskOptions mask_options(const MaskArgs& args);
/// "grained 1234.5 of 2000.0 mm2 (61.7 %); mask box:...: 300.0 mm2; ...; N vertices held, M in the fade".
std::string describe_mask(const streaming::MaskRecord& r);

struct ElementsArgs {
  std::string swatch;
  double scale = 1.0;
  double patch_area_mm2 = 0.0;
  double max_area_distortion = 0.05;
  std::string elements_out;
  bool deform = false;
};
/// --swatch (required when `swatch_required`), --scale (`grain run`: --swatch-scale), --patch-area,
/// --max-area-distortion, --elements-out and --deform.
void add_elements_options(CLI::App* cmd, ElementsArgs& args, bool swatch_required);
/// The stage options (work folder, memory, seed, draft rule and callbacks left to the caller).
streaming::ElementsOptions elements_options(const ElementsArgs& args);
/// One line on an elements stage's figures: placed, merged, refused by reason, distortion, mismatch, speed.
std::string describe_elements(const streaming::ElementsRecord& record);
/// The words --help and the README give the patent-claimed alignment step (Zhou 2006 §4.3), not built.
inline constexpr const char* kDeformNote =
    "--deform: Zhou et al.'s alignment of corresponding elements before they are merged is claimed by US 7,800,627 "
    "(filed 2007, probably in force until mid-2027), so it is off by default; without it corresponding elements are "
    "cut and merged as they lie, or one gives way";
/// The help of --deform.
inline constexpr const char* kDeformHelp =
    "Align corresponding elements before merging them (Zhou 2006 §4.3: here the patch element is moved and scaled so "
    "its footprint's centre and area match its partner's); claimed by US 7,800,627, off by default";

/// --tiles TEXT of apply and run: "A-B", "A" or a part "K/N" (streaming::parse_tile_part) into options.tiles or
/// options.part; empty text leaves all tiles. Errors: InvalidArgument naming `tiles`.
Status set_tile_selection(const std::string& text, streaming::ApplyOptions& options);
/// The help of --tiles.
inline constexpr const char* kTilesHelp =
    "Only these tiles: A-B (inclusive), one id, or K/N, part K (from 0) of N equal runs of ids (a job array "
    "task's share)";

/// --attributes NAME,...: the PLY output's extra properties, height and region.
void add_attributes_option(CLI::App* cmd, std::vector<std::string>& names);
/// Sets options.height_attribute and region_attribute from the names. Errors: InvalidArgument naming --attributes.
Status parse_attributes(const std::vector<std::string>& names, streaming::MergeOptions& options);

}  // namespace grain::tools
