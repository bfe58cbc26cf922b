// DIR/tiles/plan.json: the plan's parameters, the label parameters it was made on, per region its frame, texture
// offset, order and figures, and the totals; written atomically, read strictly (apply's input).
#include <cmath>
#include <string>

#include "grain/streaming/label_record.hpp"
#include "grain/streaming/records.hpp"
#include "plan_internal.hpp"

namespace grain::streaming {

namespace {

// 2: the tiled texture (tiled_texture, texture_tiles), sampled with wrap-around, and charts (label's regions_mode,
// max_elongation_percent, crease_angle_deg; per region cone and border figures); a version-1 plan sampled clamped.
// 3: grain_angle_deg and grain_scale, and the label's eject_auto_draft_deg.
// 4: several grains (parameters' grains, depth_mm, height_base, grain_lines; grain_textures; per region its grain).
constexpr std::uint32_t kPlanVersion = 4;
using detail::hex64;
using detail::optional_json;
using detail::ordered_json;
using detail::vec_json;
using Reader = detail::JsonReader;
using detail::TwoNumbers;

ordered_json pair_json(const std::array<double, 2>& a) { return ordered_json::array({a[0], a[1]}); }

ordered_json region_json(const PlannedRegion& r) {
  return {{"id", r.id},
          {"bin", r.bin},
          {"part", r.part},
          {"grain", r.grain},
          {"area_mm2", r.area_mm2},
          {"triangles", r.triangles},
          {"normal", vec_json(r.normal)},
          {"u", vec_json(r.u)},
          {"v", vec_json(r.v)},
          {"origin_mm", pair_json(r.origin_mm)},
          {"extent_mm", pair_json(r.extent_mm)},
          {"offset_px", pair_json(r.offset_px)},
          {"order", r.order},
          {"initial", r.initial},
          {"elongation_bound_percent", optional_json(r.elongation_bound_percent)},
          {"elongation_bound2_percent", optional_json(r.elongation_bound2_percent)},
          {"elongation_max_percent", optional_json(r.elongation_max_percent)},
          {"elongation_mean_percent", optional_json(r.elongation_mean_percent)},
          {"cone_angle_deg", optional_json(r.cone_angle_deg)},
          {"border_length_mm", r.border_length_mm},
          {"crease_border_length_mm", r.crease_border_length_mm},
          {"band_vertices", r.band_vertices},
          {"excluded_vertices", r.excluded_vertices},
          {"placement_candidates", r.placement_candidates},
          {"placement_rms", optional_json(r.placement_rms)},
          {"seam_rms_before", optional_json(r.seam_rms_before)},
          {"seam_rms_after", optional_json(r.seam_rms_after)},
          {"seam_edges", r.seam_edges},
          {"overrides", r.overrides},
          {"band_fallback", r.band_fallback},
          {"no_band", r.no_band},
          {"seam_fallback", r.seam_fallback},
          {"band_rings", r.band_rings},
          {"tiles_touched", r.tiles_touched}};
}

ordered_json grains_json(const PlanParameters& p) {
  ordered_json out = ordered_json::array();
  for (const PlanGrain& g : p.grains) {
    out.push_back({{"texture", g.texture_path},
                   {"texture_hash", hex64(g.texture_hash)},
                   {"texture_size", ordered_json::array({g.texture_width, g.texture_height})},
                   {"tiled_size", ordered_json::array({g.tiled_width, g.tiled_height})},
                   {"pixel_size_mm", g.pixel_size_mm},
                   {"depth_mm", g.depth_mm}});
  }
  return out;
}

Result<std::array<std::int32_t, 2>> read_size(const Reader& in, const ordered_json& j, const std::string& at,
                                               const char* key) {
  auto size = in.numbers<2>(j, at, key);
  GRAIN_TRY(size);
  for (const double side : size.value()) {
    if (!(side >= 1 && side <= 65536) || side != std::floor(side)) return in.bad(at + "." + key, "is out of range");
  }
  return std::array<std::int32_t, 2>{static_cast<std::int32_t>(size.value()[0]), static_cast<std::int32_t>(size.value()[1])};
}

// A texture sample's file, hash and size (the main texture's in parameters, or a grain's).
Status read_sample(const Reader& in, const ordered_json& j, const std::string& at, PlanGrain& g) {
  auto texture = in.text(j, at, "texture");
  GRAIN_TRY(texture);
  g.texture_path = texture.value();
  auto hash = in.hash(j, at, "texture_hash");
  GRAIN_TRY(hash);
  g.texture_hash = hash.value();
  auto size = read_size(in, j, at, "texture_size");
  GRAIN_TRY(size);
  g.texture_width = size.value()[0], g.texture_height = size.value()[1];
  return {};
}

Status read_grains(const Reader& in, const ordered_json& j, PlanParameters& p) {
  auto grains = in.member(j, "parameters", "grains");
  GRAIN_TRY(grains);
  if (!grains.value()->is_array()) return in.bad("parameters.grains", "must be an array");
  for (std::size_t k = 0; k < grains.value()->size(); ++k) {
    const ordered_json& g = (*grains.value())[k];
    const std::string at = "parameters.grains[" + std::to_string(k) + "]";
    PlanGrain out;
    GRAIN_TRY(read_sample(in, g, at, out));
    auto tiled = read_size(in, g, at, "tiled_size");
    GRAIN_TRY(tiled);
    out.tiled_width = tiled.value()[0], out.tiled_height = tiled.value()[1];
    GRAIN_TRY(in.fields<double>(g, at, {{"pixel_size_mm", &out.pixel_size_mm}, {"depth_mm", &out.depth_mm}}));
    if (!(out.pixel_size_mm > 0) || !(out.depth_mm > 0)) return in.bad(at, "needs a pixel size and a depth > 0");
    p.grains.push_back(std::move(out));
  }
  GRAIN_TRY(in.fields<double>(j, "parameters", {{"depth_mm", &p.depth_mm}, {"height_base", &p.height_base}}));
  GRAIN_TRY(in.fields<bool>(j, "parameters", {{"grain_lines", &p.grain_lines}}));
  return {};
}

ordered_json parameters_json(const PlanParameters& p) {
  return {{"texture", p.texture_path},
          {"texture_hash", hex64(p.texture_hash)},
          {"texture_size", ordered_json::array({p.texture_width, p.texture_height})},
          {"texture_tiles", p.texture_tiles},
          {"pixel_size_mm", p.pixel_size_mm},
          {"grain_angle_deg", p.grain_angle_deg},
          {"grain_scale", p.grain_scale},
          {"loops", p.loops},
          {"blend_loops", p.blend_loops},
          {"band", std::string(band_mode_name(p.band))},
          {"seam", std::string(seam_mode_name(p.seam))},
          {"tolerance", p.tolerance},
          {"seed", p.seed},
          {"crease_angle_deg", p.crease_angle_deg},
          {"grains", grains_json(p)},
          {"depth_mm", p.depth_mm},
          {"height_base", p.height_base},
          {"grain_lines", p.grain_lines}};
}

// Grain k's tiled texture: its file, period, hash, how it was made.
ordered_json tiled_entry_json(const PlanRecord& r, std::uint32_t k) {
  const TiledTexture& t = k == 0 ? r.tiled : r.grain_tiled[k - 1];
  return {{"file", plan_texture_path("", k).filename().string()},
          {"period_mm", pair_json(plan_texture_period_mm(plan_grain(r.parameters, k)))},
          {"hash", hex64(t.hash)},
          {"quilted", t.quilted},
          {"seconds", t.seconds}};
}

Status read_tiled_entry(const Reader& in, const ordered_json& j, const std::string& at, std::uint32_t k,
                        TiledTexture& t) {
  auto period = in.numbers<2>(j, at, "period_mm");
  GRAIN_TRY(period);
  auto hash = in.hash(j, at, "hash");
  GRAIN_TRY(hash);
  t.hash = hash.value();
  GRAIN_TRY(in.fields<bool>(j, at, {{"quilted", &t.quilted}}));
  GRAIN_TRY(in.fields<double>(j, at, {{"seconds", &t.seconds}}));
  auto file = in.text(j, at, "file");
  GRAIN_TRY(file);
  const std::string expected = plan_texture_path("", k).filename().string();
  if (file.value() != expected) return in.bad(at + ".file", "is not " + expected);
  return {};
}

// The tiled textures of grains 1.. (grain 0's is tiled_texture).
ordered_json grain_textures_json(const PlanRecord& r) {
  ordered_json out = ordered_json::array();
  for (std::uint32_t k = 1; k <= r.grain_tiled.size(); ++k) out.push_back(tiled_entry_json(r, k));
  return out;
}

Status read_grain_textures(const Reader& in, const ordered_json& root, PlanRecord& r) {
  auto list = in.member(root, "", "grain_textures");
  GRAIN_TRY(list);
  if (!list.value()->is_array() || list.value()->size() != r.parameters.grains.size()) {
    return in.bad("grain_textures", "must be an array of one entry per grain beside the first");
  }
  r.grain_tiled.resize(list.value()->size());
  for (std::size_t k = 0; k < list.value()->size(); ++k) {
    GRAIN_TRY(read_tiled_entry(in, (*list.value())[k], "grain_textures[" + std::to_string(k) + "]",
                               static_cast<std::uint32_t>(k + 1), r.grain_tiled[k]));
  }
  return {};
}

// The tiled texture the plan samples (its size is a parameter of the plan, read back into PlanParameters).
ordered_json tiled_json(const PlanRecord& r) {
  ordered_json j = tiled_entry_json(r, 0);
  j["size"] = ordered_json::array({r.parameters.tiled_width, r.parameters.tiled_height});
  return j;
}

Status read_tiled(const Reader& in, const ordered_json& root, PlanRecord& r) {
  auto tiled = in.member(root, "", "tiled_texture");
  GRAIN_TRY(tiled);
  const std::string at = "tiled_texture";
  auto size = read_size(in, *tiled.value(), at, "size");
  GRAIN_TRY(size);
  r.parameters.tiled_width = size.value()[0];
  r.parameters.tiled_height = size.value()[1];
  return read_tiled_entry(in, *tiled.value(), at, 0, r.tiled);
}

ordered_json label_json(const LabelParameters& l) {
  ordered_json j = ordered_json::object();
  add_label_parameters_json(j, l);
  return j;
}

Status read_parameters(const Reader& in, const ordered_json& root, PlanParameters& p) {
  auto params = in.member(root, "", "parameters");
  GRAIN_TRY(params);
  const ordered_json& j = *params.value();
  const std::string at = "parameters";
  PlanGrain sample;
  GRAIN_TRY(read_sample(in, j, at, sample));
  p.texture_path = sample.texture_path;
  p.texture_hash = sample.texture_hash;
  p.texture_width = sample.texture_width;
  p.texture_height = sample.texture_height;
  GRAIN_TRY(in.fields<double>(j, at, {
      {"pixel_size_mm", &p.pixel_size_mm}, {"tolerance", &p.tolerance}, {"crease_angle_deg", &p.crease_angle_deg},
      {"grain_angle_deg", &p.grain_angle_deg}, {"grain_scale", &p.grain_scale}}));
  const std::pair<const char*, std::int32_t*> loops[] = {{"loops", &p.loops}, {"blend_loops", &p.blend_loops}};
  for (const auto& [key, out] : loops) {
    auto v = in.u64(j, at, key);
    GRAIN_TRY(v);
    if (v.value() > 1000) return in.bad(at + "." + key, "is out of range");
    *out = static_cast<std::int32_t>(v.value());
  }
  auto seed = in.u64(j, at, "seed");
  GRAIN_TRY(seed);
  p.seed = seed.value();
  auto tiles = in.boolean(j, at, "texture_tiles");
  GRAIN_TRY(tiles);
  p.texture_tiles = tiles.value();
  auto band = in.text(j, at, "band");
  GRAIN_TRY(band);
  auto band_mode = parse_band_mode(band.value());
  if (!band_mode.ok()) return in.bad(at + ".band", "is not a band mode");
  p.band = band_mode.value();
  auto seam = in.text(j, at, "seam");
  GRAIN_TRY(seam);
  auto seam_mode = parse_seam_mode(seam.value());
  if (!seam_mode.ok()) return in.bad(at + ".seam", "is not a seam mode");
  p.seam = seam_mode.value();
  return read_grains(in, j, p);
}

Status read_label(const Reader& in, const ordered_json& root, PlanRecord& r) {
  auto label = in.member(root, "", "label");
  GRAIN_TRY(label);
  auto parameters = read_label_parameters(in, *label.value(), "label");
  GRAIN_TRY(parameters);
  r.label = parameters.value();
  r.bins = bin_spec_name(r.label.bins);
  return {};
}

Result<PlannedRegion> read_region(const Reader& in, const ordered_json& j, const std::string& at, std::size_t count) {
  PlannedRegion r;
  auto id = in.u64(j, at, "id");
  GRAIN_TRY(id);
  r.id = static_cast<std::uint32_t>(id.value());
  auto bin = in.i64(j, at, "bin");
  GRAIN_TRY(bin);
  r.bin = static_cast<std::int32_t>(bin.value());
  GRAIN_TRY(in.fields<std::uint64_t>(j, at, {
      {"triangles", &r.triangles}, {"band_vertices", &r.band_vertices}, {"excluded_vertices", &r.excluded_vertices},
      {"placement_candidates", &r.placement_candidates}, {"seam_edges", &r.seam_edges}, {"overrides", &r.overrides}}));
  GRAIN_TRY(in.fields<std::uint32_t>(j, at, {
      {"part", &r.part}, {"grain", &r.grain}, {"order", &r.order}, {"band_rings", &r.band_rings},
      {"tiles_touched", &r.tiles_touched}}));
  if (r.order >= count) return in.bad(at + ".order", "is not below the number of regions");
  auto area = in.number(j, at, "area_mm2");
  GRAIN_TRY(area);
  r.area_mm2 = area.value();
  GRAIN_TRY(in.fields<Vec3d>(j, at, {{"normal", &r.normal}, {"u", &r.u}, {"v", &r.v}}));
  GRAIN_TRY(in.fields<TwoNumbers>(j, at, {
      {"origin_mm", &r.origin_mm}, {"extent_mm", &r.extent_mm}, {"offset_px", &r.offset_px}}));
  GRAIN_TRY(in.fields<bool>(j, at, {
      {"initial", &r.initial}, {"band_fallback", &r.band_fallback}, {"no_band", &r.no_band},
      {"seam_fallback", &r.seam_fallback}}));
  GRAIN_TRY(in.fields<std::optional<double>>(j, at, {
      {"elongation_bound_percent", &r.elongation_bound_percent},
      {"elongation_bound2_percent", &r.elongation_bound2_percent},
      {"elongation_max_percent", &r.elongation_max_percent}, {"elongation_mean_percent", &r.elongation_mean_percent},
      {"cone_angle_deg", &r.cone_angle_deg}, {"placement_rms", &r.placement_rms},
      {"seam_rms_before", &r.seam_rms_before}, {"seam_rms_after", &r.seam_rms_after}}));
  GRAIN_TRY(in.fields<double>(j, at, {
      {"border_length_mm", &r.border_length_mm}, {"crease_border_length_mm", &r.crease_border_length_mm}}));
  return r;
}

Status read_totals(const Reader& in, const ordered_json& root, PlanTotals& t) {
  GRAIN_TRY(in.fields<std::uint64_t>(root, "", {
      {"parts", &t.parts}, {"initial_regions", &t.initial_regions}, {"overrides", &t.overrides},
      {"band_fallbacks", &t.band_fallbacks}, {"seam_fallbacks", &t.seam_fallbacks},
      {"regions_without_band", &t.regions_without_band}, {"regions_with_narrow_band", &t.regions_with_narrow_band},
      {"tiles_paged", &t.tiles_paged}, {"max_regions_in_flight", &t.max_regions_in_flight},
      {"peak_rss_bytes", &t.peak_rss_bytes}, {"seam_edges_within_grain", &t.seam_edges_within_grain},
      {"seam_edges_across_grains", &t.seam_edges_across_grains}}));
  GRAIN_TRY(in.fields<std::optional<double>>(root, "", {
      {"seam_rms_before", &t.seam_rms_before}, {"seam_rms_after", &t.seam_rms_after},
      {"seam_rms_within_grain_mm", &t.seam_rms_within_grain_mm},
      {"seam_rms_across_grains_mm", &t.seam_rms_across_grains_mm}}));
  auto areas = in.member(root, "", "grain_area_mm2");
  GRAIN_TRY(areas);
  if (!areas.value()->is_array()) return in.bad("grain_area_mm2", "must be an array of numbers");
  for (const ordered_json& a : *areas.value()) {
    if (!a.is_number()) return in.bad("grain_area_mm2", "must be an array of numbers");
    t.grain_area_mm2.push_back(a.get<double>());
  }
  GRAIN_TRY(in.fields<double>(root, "", {{"area_without_band_mm2", &t.area_without_band_mm2},
                                               {"area_with_narrow_band_mm2", &t.area_with_narrow_band_mm2},
                                               {"typical_edge_mm", &t.typical_edge_mm},
                                               {"seconds", &t.seconds}}));
  return {};
}

}  // namespace


namespace plan_detail {

Status write_plan_record(const std::filesystem::path& work_dir, const PlanRecord& r) {
  ordered_json regions = ordered_json::array();
  for (const PlannedRegion& region : r.regions) regions.push_back(region_json(region));
  const PlanTotals& t = r.totals;
  const ordered_json root = {{"version", kPlanVersion},
                             {"bins", r.bins},
                             {"parameters", parameters_json(r.parameters)},
                             {"tiled_texture", tiled_json(r)},
                             {"grain_textures", grain_textures_json(r)},
                             {"label", label_json(r.label)},
                             {"regions_count", t.regions},
                             {"parts", t.parts},
                             {"initial_regions", t.initial_regions},
                             {"overrides", t.overrides},
                             {"band_fallbacks", t.band_fallbacks},
                             {"regions_without_band", t.regions_without_band},
                             {"regions_with_narrow_band", t.regions_with_narrow_band},
                             {"area_with_narrow_band_mm2", t.area_with_narrow_band_mm2},
                             {"area_without_band_mm2", t.area_without_band_mm2},
                             {"seam_fallbacks", t.seam_fallbacks},
                             {"seam_rms_before", optional_json(t.seam_rms_before)},
                             {"seam_rms_after", optional_json(t.seam_rms_after)},
                             {"grain_area_mm2", t.grain_area_mm2},
                             {"seam_rms_within_grain_mm", optional_json(t.seam_rms_within_grain_mm)},
                             {"seam_rms_across_grains_mm", optional_json(t.seam_rms_across_grains_mm)},
                             {"seam_edges_within_grain", t.seam_edges_within_grain},
                             {"seam_edges_across_grains", t.seam_edges_across_grains},
                             {"peak_rss_bytes", t.peak_rss_bytes},
                             {"tiles_paged", t.tiles_paged},
                             {"max_regions_in_flight", t.max_regions_in_flight},
                             {"typical_edge_mm", t.typical_edge_mm},
                             {"seconds", t.seconds},
                             {"phases", detail::phase_seconds_json(r.phase_seconds)},
                             {"regions", regions}};
  return detail::write_json_record(plan_path(work_dir), root);
}

}  // namespace plan_detail

Result<PlanRecord> read_plan(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = plan_path(work_dir);
  auto parsed = detail::read_versioned_record(path, "the plan", kPlanVersion);
  GRAIN_TRY(parsed);
  const ordered_json& root = parsed.value();
  const Reader in(path);
  PlanRecord r;
  GRAIN_TRY(read_parameters(in, root, r.parameters));
  GRAIN_TRY(read_tiled(in, root, r));
  GRAIN_TRY(read_grain_textures(in, root, r));
  GRAIN_TRY(read_label(in, root, r));
  auto regions_count = in.u64(root, "", "regions_count");
  GRAIN_TRY(regions_count);
  GRAIN_TRY(read_totals(in, root, r.totals));
  r.totals.regions = regions_count.value();
  auto phases = detail::read_phase_seconds(in, root);
  GRAIN_TRY(phases);
  r.phase_seconds = std::move(phases).value();
  auto regions = in.member(root, "", "regions");
  GRAIN_TRY(regions);
  if (!regions.value()->is_array()) return in.bad("regions", "must be an array");
  const std::size_t count = regions.value()->size();
  if (count != r.totals.regions) return in.bad("regions_count", "differs from the number of regions");
  for (std::size_t i = 0; i < count; ++i) {
    const std::string at = "regions[" + std::to_string(i) + "]";
    auto region = read_region(in, (*regions.value())[i], at, count);
    GRAIN_TRY(region);
    if (region.value().id != i) return in.bad(at + ".id", "must be " + std::to_string(i));
    if (region.value().grain >= grain_count(r.parameters)) return in.bad(at + ".grain", "names no grain of the plan");
    r.regions.push_back(std::move(region).value());
  }
  return r;
}

}  // namespace grain::streaming
