// DIR/tiles/applied/NNNNNN.json: the parameters a displaced tile was made with and its figures; written after the
// tile (so a record means the tile is complete), read strictly.
#include <cstdio>
#include <string>

#include "apply_internal.hpp"
#include "grain/streaming/records.hpp"

namespace grain::streaming {

namespace {

// 2: the seam edge counts (figures.seam). 3: the elements baked (parameters.elements_hash, element_blend;
// figures.element_vertices). 4: the mask (parameters.mask_hash). 5: the border edges between grains (figures.seam).
constexpr std::uint32_t kAppliedVersion = 5;
using detail::ordered_json;
using Reader = detail::JsonReader;

ordered_json parameters_json(const ApplyParameters& p) {
  return {{"depth_mm", p.depth_mm},
          {"base", std::string(grain_base_name(p.base))},
          {"invert", p.invert},
          {"draft_deg_per_mm", detail::optional_json(p.draft_deg_per_mm)},
          {"eject", detail::vec_json(p.eject)},
          {"plan_hash", detail::hex64(p.plan_hash)},
          {"elements_hash", detail::hex64(p.elements_hash)},
          {"element_blend", std::string(element_blend_name(p.element_blend))},
          {"mask_hash", detail::hex64(p.mask_hash)}};
}

ordered_json seam_json(const SeamEdgeCounts& c) {
  return {{"border_edges", c.border_edges},
          {"border_exceeding", c.border_exceeding},
          {"grain_border_edges", c.grain_border_edges},
          {"grain_border_exceeding", c.grain_border_exceeding},
          {"all_edges", c.all_edges},
          {"all_exceeding", c.all_exceeding},
          {"excluded_crease_edges", c.excluded_crease_edges}};
}

Result<SeamEdgeCounts> read_seam(const Reader& in, const ordered_json& figures) {
  auto member = in.member(figures, "figures", "seam");
  GRAIN_TRY(member);
  SeamEdgeCounts c;
  GRAIN_TRY(in.fields<std::uint64_t>(*member.value(), "figures.seam", {
      {"border_edges", &c.border_edges}, {"border_exceeding", &c.border_exceeding}, {"all_edges", &c.all_edges},
      {"all_exceeding", &c.all_exceeding}, {"excluded_crease_edges", &c.excluded_crease_edges},
      {"grain_border_edges", &c.grain_border_edges}, {"grain_border_exceeding", &c.grain_border_exceeding}}));
  return c;
}

ordered_json figures_json(const ApplyFigures& f) {
  return {{"vertices", f.vertices},
          {"triangles", f.triangles},
          {"offset_min_mm", f.offset_min_mm},
          {"offset_max_mm", f.offset_max_mm},
          {"offset_sum_mm", f.offset_sum_mm},
          {"reduced_vertices", f.reduced_vertices},
          {"element_vertices", f.element_vertices},
          {"element_reduced_vertices", f.element_reduced_vertices},
          {"area_mm2", f.area_mm2},
          {"reduced_area_mm2", f.reduced_area_mm2},
          {"seam", seam_json(f.seam)}};
}

Result<ApplyParameters> read_parameters(const Reader& in, const ordered_json& root) {
  auto member = in.member(root, "", "parameters");
  GRAIN_TRY(member);
  const ordered_json& j = *member.value();
  const std::string at = "parameters";
  ApplyParameters p;
  auto depth = in.number(j, at, "depth_mm");
  GRAIN_TRY(depth);
  p.depth_mm = depth.value();
  auto base_name = in.text(j, at, "base");
  GRAIN_TRY(base_name);
  auto base = parse_grain_base(base_name.value());
  if (!base.ok()) return in.bad(at + ".base", "is not raise, cut or center");
  p.base = base.value();
  auto invert = in.boolean(j, at, "invert");
  GRAIN_TRY(invert);
  p.invert = invert.value();
  auto rule = in.optional_number(j, at, "draft_deg_per_mm");
  GRAIN_TRY(rule);
  p.draft_deg_per_mm = rule.value();
  auto eject = in.vec(j, at, "eject");
  GRAIN_TRY(eject);
  p.eject = eject.value();
  auto hash = in.hash(j, at, "plan_hash");
  GRAIN_TRY(hash);
  p.plan_hash = hash.value();
  auto elements_hash = in.hash(j, at, "elements_hash");
  GRAIN_TRY(elements_hash);
  p.elements_hash = elements_hash.value();
  auto blend_name = in.text(j, at, "element_blend");
  GRAIN_TRY(blend_name);
  auto blend = parse_element_blend(blend_name.value());
  if (!blend.ok()) return in.bad(at + ".element_blend", "is not union or add");
  p.element_blend = blend.value();
  auto mask_hash = in.hash(j, at, "mask_hash");
  GRAIN_TRY(mask_hash);
  p.mask_hash = mask_hash.value();
  return p;
}

Result<ApplyFigures> read_figures(const Reader& in, const ordered_json& root) {
  auto member = in.member(root, "", "figures");
  GRAIN_TRY(member);
  const ordered_json& j = *member.value();
  const std::string at = "figures";
  ApplyFigures f;
  f.tiles = 1;
  GRAIN_TRY(in.fields<std::uint64_t>(j, at, {
      {"vertices", &f.vertices}, {"triangles", &f.triangles}, {"reduced_vertices", &f.reduced_vertices},
      {"element_vertices", &f.element_vertices}, {"element_reduced_vertices", &f.element_reduced_vertices}}));
  GRAIN_TRY(in.fields<double>(j, at, {
      {"offset_min_mm", &f.offset_min_mm}, {"offset_max_mm", &f.offset_max_mm}, {"offset_sum_mm", &f.offset_sum_mm},
      {"area_mm2", &f.area_mm2}, {"reduced_area_mm2", &f.reduced_area_mm2}}));
  auto seam = read_seam(in, j);
  GRAIN_TRY(seam);
  f.seam = seam.value();
  return f;
}

}  // namespace

namespace apply_detail {

std::filesystem::path applied_record_path(const std::filesystem::path& work_dir, TileId id) {
  return applied_tile_path(work_dir, id).replace_extension(".json");
}

Status write_applied_record(const std::filesystem::path& work_dir, const AppliedTileRecord& record) {
  const ordered_json root = {{"version", kAppliedVersion},
                             {"tile", record.tile},
                             {"parameters", parameters_json(record.parameters)},
                             {"figures", figures_json(record.figures)}};
  return detail::write_json_record(applied_record_path(work_dir, record.tile), root);
}

}  // namespace apply_detail

Result<AppliedTileRecord> read_applied_record(const std::filesystem::path& work_dir, TileId id) {
  const std::filesystem::path path = apply_detail::applied_record_path(work_dir, id);
  auto root = detail::read_versioned_record(path, "applied tile record", kAppliedVersion);
  GRAIN_TRY(root);
  const Reader in(path);
  AppliedTileRecord record;
  auto tile = in.u64(root.value(), "", "tile");
  GRAIN_TRY(tile);
  if (tile.value() != id) return in.bad("tile", "is " + std::to_string(tile.value()) + ", not " + std::to_string(id));
  record.tile = id;
  auto parameters = read_parameters(in, root.value());
  GRAIN_TRY(parameters);
  record.parameters = parameters.value();
  auto figures = read_figures(in, root.value());
  GRAIN_TRY(figures);
  record.figures = figures.value();
  return record;
}

}  // namespace grain::streaming
