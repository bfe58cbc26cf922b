// Registration and parsing of the stage options `grain run` shares with the stage commands.
#include "stage_options.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "grain/io/height_map_io.hpp"

namespace grain::tools {

void add_ingest_options(CLI::App* cmd, IngestArgs& args) {
  cmd->add_option("--edge", args.edge_mm, "Refine to triangle edges of at most this many mm")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--units", args.units, "Length unit of the input: mm, in or m (scaled to mm)")
      ->check(CLI::IsMember({"mm", "in", "m"}))
      ->capture_default_str();
  cmd->add_option("--weld-tolerance", args.weld_tolerance_mm,
                  "Snap corners to a lattice of this step in mm before welding (0: bitwise-equal positions only)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--tile-triangles", args.tile_triangles, "Target triangles per tile")
      ->check(CLI::Range(streaming::kMinTileTriangles, streaming::kMaxTileTriangles))
      ->capture_default_str();
  cmd->add_flag("--drop-nonfinite", args.drop_nonfinite,
                "Drop and count triangles with NaN/Inf coordinates instead of rejecting the file");
}

streaming::IngestOptions ingest_options(const IngestArgs& args) {
  streaming::IngestOptions options;
  options.edge_length_mm = args.edge_mm;
  options.units = args.units;
  options.weld_tolerance_mm = args.weld_tolerance_mm;
  options.tile_triangles = args.tile_triangles;
  options.drop_nonfinite = args.drop_nonfinite;
  return options;
}

void add_plan_options(CLI::App* cmd, PlanArgs& args, bool texture_required) {
  CLI::Option* texture =
      cmd->add_option("--texture", args.texture, "The grain height map (PNG, EXR, TIFF, JPEG) or metrology scan (X3P)");
  CLI::Option* pixel = cmd->add_option("--pixel-size", args.pixel_size_mm,
                                       "Size of one texture pixel on the part (mm; default: the file's own, which an "
                                       "X3P scan or a texture grain wrote stores)")
                           ->check(CLI::PositiveNumber);
  if (texture_required) texture->required();
  pixel->needs(texture);
  cmd->add_option("--grain-angle", args.grain_angle_deg,
                  "Turn the grain by this angle (degrees) in every region's plane, from the global in-plane axis "
                  "towards the second: the grain's direction on the part")
      ->capture_default_str();
  cmd->add_option("--grain-scale", args.grain_scale,
                  "Scale the grain on the part by this factor (its pixels are --pixel-size x this apart)")
      ->capture_default_str();
  cmd->add_flag("--texture-tiles", args.texture_tiles,
                "The texture tiles as it is: plan on it directly (default: plan on a tileable texture quilted from "
                "it, up to 2x its side and 4096 px as --memory allows; the plan reports its period in mm)");
  add_label_options(cmd, args.label,
                    "Split regions whose projection does not fit in a square of this side (mm; default: none, the "
                    "tileable texture is sampled with wrap-around so regions of any size fit)");
  cmd->add_option("--loops", args.loops,
                  "Loops of the overlap band (paper: 21; default: 21, fewer or more where 21 at the mesh's typical "
                  "edge would span more than 42 or less than 21 texture pixels)");
  cmd->add_option("--blend-loops", args.blend_loops,
                  "Loops blended on each side of the seam (paper: 3; default: 3, kept between 3 and 6 texture pixels "
                  "the same way)");
  cmd->add_option(
         "--band", args.band,
         "Overlap band: rings (graph-distance rings) or paper (the paper's loops; rings where they break down)")
      ->capture_default_str();
  cmd->add_option("--seam", args.seam,
                  "Seam: graphcut (minimum cut), paper (loop tracing; needs --band paper) or none (hard cut at the "
                  "region border)")
      ->capture_default_str();
  cmd->add_option("--tolerance", args.tolerance, "Placement: choose among offsets within (1 + t) x the best error")
      ->capture_default_str();
  cmd->add_option("--seed", args.seed, "Seed of the random choices")->capture_default_str();
  cmd->add_option("--grain", args.grains,
                  "Another grain, repeatable: MASK=TEXTURE:PIXEL_MM:DEPTH_MM. The faces MASK holds (a mesh file, "
                  "group:NAME, box:X0,Y0,Z0,X1,Y1,Z1 or draft-below:DEG, as --grain-only; the first --grain that holds "
                  "a face wins) take this texture at this pixel size (or 'file': the file's own) and depth (or "
                  "'scan': an X3P scan's measured depth); the rest take --texture at --depth. Regions end at grain borders; "
                  "the plan blends the grains' relief at --depth, --base and --invert, which apply must then use");
  cmd->add_option("--grain-border", args.grain_border,
                  "Where two grains meet: blend (the seam is placed like any region seam, comparing the grains' "
                  "relief in mm, and cross-fades over the whole overlap band) or line (a hard line along the border: "
                  "a styling line)")
      ->capture_default_str();
  cmd->add_option("--crease-angle", args.crease_angle_deg,
                  "Band vertices whose normal is further than this from the region's are left out; vertices where "
                  "faces meet at more than this are creases, where seams are cheap and chart borders go first (degrees)")
      ->capture_default_str();
}

Result<streaming::PlanOptions> plan_options(const PlanArgs& args) {
  auto label = label_options(args.label);
  GRAIN_TRY(label);
  auto band = streaming::parse_band_mode(args.band);
  GRAIN_TRY(band);
  auto seam = streaming::parse_seam_mode(args.seam);
  GRAIN_TRY(seam);
  streaming::PlanOptions options;
  options.texture = args.texture;
  options.pixel_size_mm = args.pixel_size_mm;
  options.grain_angle_deg = args.grain_angle_deg;
  options.grain_scale = args.grain_scale;
  options.label = std::move(label).value();
  options.loops = args.loops;
  options.blend_loops = args.blend_loops;
  options.band = band.value();
  options.seam = seam.value();
  options.tolerance = args.tolerance;
  options.seed = args.seed;
  options.crease_angle_deg = args.crease_angle_deg;
  options.label.crease_angle_deg = args.crease_angle_deg;  // one crease angle for chart borders and bands
  options.texture_tiles = args.texture_tiles;
  if (args.grain_border != "blend" && args.grain_border != "line") {
    return error_in(ErrorCode::InvalidArgument, "--grain-border", "must be blend or line, not '" + args.grain_border + "'");
  }
  options.grain_lines = args.grain_border == "line";
  for (const std::string& text : args.grains) {
    auto grain = parse_grain_spec(text, "--grain");
    GRAIN_TRY(grain);
    // Depth 0 (scan): the plan takes the scan's measured depth when it reads the texture.
    options.label.grain_masks.push_back(grain.value().mask);
    options.grains.push_back({grain.value().texture, grain.value().pixel_size_mm, grain.value().depth_mm.value_or(0)});
  }
  return options;
}

void set_grain_depth(streaming::PlanOptions& options, const DisplacementRule& rule) {
  if (options.grains.empty()) return;
  options.depth_mm = rule.depth_mm;
  options.height_base = surface_height(rule.base, rule.invert);
}

std::string describe_tiled_texture(const streaming::PlanRecord& plan) {
  const streaming::PlanParameters& p = plan.parameters;
  const std::array<double, 2> period = streaming::plan_texture_period_mm(p);
  char text[256];
  if (plan.tiled.quilted) {
    std::snprintf(text, sizeof text,
                  "tileable texture %d x %d px quilted from the %d x %d px sample in %.2f s, repeats every %.4g x "
                  "%.4g mm",
                  p.tiled_width, p.tiled_height, p.texture_width, p.texture_height, plan.tiled.seconds, period[0],
                  period[1]);
  } else {
    std::snprintf(text, sizeof text, "texture %d x %d px as it is (it tiles), repeats every %.4g x %.4g mm",
                  p.tiled_width, p.tiled_height, period[0], period[1]);
  }
  return text;
}

std::string describe_grains(const streaming::PlanRecord& plan) {
  const streaming::PlanParameters& p = plan.parameters;
  const streaming::PlanTotals& t = plan.totals;
  std::string out = p.grain_lines ? "grains (hard lines between them):" : "grains (blended seams between them):";
  char text[512];
  for (std::uint32_t k = 0; k < streaming::grain_count(p); ++k) {
    const streaming::PlanGrain g = streaming::plan_grain(p, k);
    std::snprintf(text, sizeof text, "%s %u %s %.4g mm2 (%.4g mm px, %.4g mm deep)", k == 0 ? "" : ";", k,
                  g.texture_path.c_str(), k < t.grain_area_mm2.size() ? t.grain_area_mm2[k] : 0.0, g.pixel_size_mm,
                  g.depth_mm);
    out += text;
  }
  const auto mm = [](const std::optional<double>& x) { return x ? std::to_string(*x * 1000.0) + " um" : std::string("-"); };
  std::snprintf(text, sizeof text, "; seam RMS relief jump %s over %llu edges within a grain, %s over %llu across grains",
                mm(t.seam_rms_within_grain_mm).c_str(), static_cast<unsigned long long>(t.seam_edges_within_grain),
                mm(t.seam_rms_across_grains_mm).c_str(), static_cast<unsigned long long>(t.seam_edges_across_grains));
  return out + text;
}

std::string describe_band(const streaming::PlanRecord& plan) {
  const streaming::PlanParameters& p = plan.parameters;
  const double edge = plan.totals.typical_edge_mm;
  char text[256];
  std::snprintf(text, sizeof text, "overlap band %d loops, blend %d (about %.3g and %.3g mm at the %.3g mm typical edge)",
                p.loops, p.blend_loops, p.loops * edge, p.blend_loops * edge, edge);
  return text;
}

void add_relief_options(CLI::App* cmd, ApplyArgs& args) {
  cmd->add_option("--depth", args.depth,
                  "Grain depth in mm (a height of 1 in the texture; a scan's heights span 0 to 1), or scan: a "
                  "metrology scan's (X3P) own height range, so the grain keeps its measured depth")
      ->capture_default_str();
  cmd->add_option("--base", args.base,
                  "Where the surface sits in the grain: raise (grain stands out), cut (grain cut in) or center")
      ->capture_default_str();
  cmd->add_flag("--invert", args.invert, "Use 1 - h: the die is the negative of the grained part");
}

void add_apply_options(CLI::App* cmd, ApplyArgs& args) {
  add_relief_options(cmd, args);
  cmd->add_option("--draft-rule", args.draft_rule,
                  "Degrees of draft each mm of depth needs (60 = 1.5 deg per 0.025 mm); walls with less draft get "
                  "less depth, vertical walls none; off to disable")
      ->capture_default_str();
  cmd->add_option("--element-blend", args.element_blend,
                  "Where quilted elements are baked (a swatch): union (the higher of element and grain: the elements "
                  "stand out of the grain) or add (the grain runs over the elements)")
      ->capture_default_str();
}

Result<double> scan_depth_mm(const std::filesystem::path& texture) {
  if (texture.empty()) {
    return error_in(ErrorCode::InvalidArgument, "--depth", "scan needs --texture, a metrology scan (X3P)");
  }
  auto loaded = io::read_height_map(texture);
  GRAIN_TRY(loaded);
  if (!(loaded.value().info.depth_mm > 0)) {
    return error_in(ErrorCode::InvalidArgument, "--depth",
                    "scan: " + texture.string() + " is not a metrology scan (X3P) with relief: give the depth in mm");
  }
  return loaded.value().info.depth_mm;
}

Result<double> texture_pitch_mm(const std::filesystem::path& texture) {
  auto loaded = io::read_height_map(texture);
  GRAIN_TRY(loaded);
  if (!loaded.value().info.pitch_from_file || !(loaded.value().map.pixel_pitch_mm() > 0)) {
    return error_in(ErrorCode::InvalidArgument, "--pixel-size",
                    "is needed: " + texture.string() + " stores no pixel size");
  }
  return loaded.value().map.pixel_pitch_mm();
}

Result<DisplacementRule> displacement_rule(const ApplyArgs& args, const std::filesystem::path& texture) {
  auto base = parse_grain_base(args.base);
  GRAIN_TRY(base);
  DisplacementRule rule;
  if (args.depth == "scan") {
    auto depth = scan_depth_mm(texture);
    GRAIN_TRY(depth);
    rule.depth_mm = depth.value();
  } else {
    const char* end = args.depth.data() + args.depth.size();
    const auto [ptr, ec] = std::from_chars(args.depth.data(), end, rule.depth_mm);
    if (ec != std::errc() || ptr != end || !(rule.depth_mm > 0) || !std::isfinite(rule.depth_mm)) {
      return error_in(ErrorCode::InvalidArgument, "--depth", "must be a depth > 0 mm or scan, not '" + args.depth + "'");
    }
  }
  rule.base = base.value();
  rule.invert = args.invert;
  if (args.draft_rule == "off") {
    rule.draft_deg_per_mm.reset();
  } else {
    double value = 0;
    const char* end = args.draft_rule.data() + args.draft_rule.size();
    const auto [ptr, ec] = std::from_chars(args.draft_rule.data(), end, value);
    if (ec != std::errc() || ptr != end) {
      std::string message("must be degrees per mm or off, not '");
      message.append(args.draft_rule).append("'");
      return error_in(ErrorCode::InvalidArgument, "--draft-rule", message);
    }
    rule.draft_deg_per_mm = value;
  }
  GRAIN_TRY(validate(rule));
  return rule;
}

void add_attributes_option(CLI::App* cmd, std::vector<std::string>& names) {
  cmd->add_option("--attributes", names,
                  "PLY: height (per-vertex offset applied, mm) and/or region (per-face label region)")
      ->delimiter(',');
}

Status parse_attributes(const std::vector<std::string>& names, streaming::MergeOptions& options) {
  for (const std::string& name : names) {
    if (name == "height") {
      options.height_attribute = true;
    } else if (name == "region") {
      options.region_attribute = true;
    } else {
      std::string message(1, '\'');
      message.append(name).append("' is not one of height, region");
      return error_in(ErrorCode::InvalidArgument, "--attributes", message);
    }
  }
  return {};
}

Status set_tile_selection(const std::string& text, streaming::ApplyOptions& options) {
  if (text.empty()) return {};
  if (text.find('/') != std::string::npos) {
    auto part = streaming::parse_tile_part(text);
    if (!part.ok()) return part.error();
    options.part = part.value();
    return {};
  }
  auto range = streaming::parse_tile_range(text);
  if (!range.ok()) return range.error();
  options.tiles = range.value();
  return {};
}

void add_elements_options(CLI::App* cmd, ElementsArgs& args, bool swatch_required) {
  CLI::Option* swatch = cmd->add_option(
      "--swatch", args.swatch,
      swatch_required ? "The swatch of elements (PLY/STL/OBJ in mm, each element a height field standing on z = 0: "
                        "grain gen swatch, grain inspect --swatch)"
                      : "Quilt this swatch's elements over the part between plan and apply and bake them into the "
                        "displacement (mesh quilting, Zhou et al. 2006; each element a height field on z = 0)");
  if (swatch_required) swatch->required();
  cmd->add_option(swatch_required ? "--scale" : "--swatch-scale", args.scale,
                  "Scale the swatch by this (lateral and height alike)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--patch-area", args.patch_area_mm2,
                  "The elements are quilted in square windows of this many mm2 over each chart (0: 100 element "
                  "spacings squared)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-area-distortion", args.max_area_distortion,
                  "Refuse elements where the chart's projection stretches the surface under them by more than this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--elements-out", args.elements_out,
                  "For review: also write the placed elements as closed meshes over the part (binary PLY)");
  cmd->add_flag("--deform", args.deform, kDeformHelp);
}

streaming::ElementsOptions elements_options(const ElementsArgs& args) {
  streaming::ElementsOptions o;
  o.swatch = args.swatch;
  o.scale = args.scale;
  o.patch_area_mm2 = args.patch_area_mm2;
  o.max_area_distortion = args.max_area_distortion;
  o.elements_out = args.elements_out;
  o.deform = args.deform;
  return o;
}

Result<ElementBlend> element_blend(const ApplyArgs& args) { return parse_element_blend(args.element_blend); }


void add_mask_options(CLI::App* cmd, MaskArgs& args) {
  const std::string kinds =
      "MASK is a mesh file (the part's faces that lie on it, within --mask-tolerance), group:NAME (the input's face "
      "group: OBJ g or usemtl, ASCII STL solid name, PLY face group number or colour as #rrggbb), box:X0,Y0,Z0,X1,Y1,Z1 (faces whose centroid is in the box, "
      "mm) or draft-below:DEG (faces with less draft than DEG against the pull)";
  cmd->add_option("--grain-only", args.grain_only,
                  "Grain only the faces this mask holds (repeatable: any of them); " + kinds);
  cmd->add_option("--no-grain", args.no_grain, "Keep the faces this mask holds smooth (repeatable; wins over --grain-only)");
  cmd->add_option("--mask-fade", args.fade_mm,
                  "Fade the depth in from the grained area's border over this distance along the surface (mm; 0: a "
                  "step at the border)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--mask-tolerance", args.tolerance_mm,
                  "Mesh and group masks: how close (mm) a face's corners and centroid must be to the mask's surface")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

streaming::MaskOptions mask_options(const MaskArgs& args) {
  streaming::MaskOptions o;
  o.grain_only = args.grain_only;
  o.no_grain = args.no_grain;
  o.fade_mm = args.fade_mm;
  o.mesh_tolerance_mm = args.tolerance_mm;
  return o;
}

std::string describe_mask(const streaming::MaskRecord& r) {
  const auto percent = [&](double a) { return r.area_mm2 > 0 ? 100.0 * a / r.area_mm2 : 0.0; };
  char text[256];
  std::snprintf(text, sizeof text, "grained %.1f of %.1f mm2 (%.1f %%)", r.grained_area_mm2, r.area_mm2,
                percent(r.grained_area_mm2));
  std::string out = text;
  for (const streaming::MaskArea& m : r.masks) {
    std::snprintf(text, sizeof text, "; %s %s: %.1f mm2", m.grain_only ? "grain-only" : "no-grain", m.mask.c_str(),
                  m.area_mm2);
    out += text;
  }
  std::snprintf(text, sizeof text, "; %llu vertices held still, %llu in the %.3g mm fade (%u rounds)",
                static_cast<unsigned long long>(r.held_vertices), static_cast<unsigned long long>(r.faded_vertices),
                r.parameters.fade_mm, r.fade_rounds);
  return out + text;
}

}  // namespace grain::tools
