// DIR/tiles/regions.json: the label stage's parameters, totals and region table, written atomically and read
// strictly (the planner's input).
#include <string>

#include "grain/core/pull_direction.hpp"

#include "grain/streaming/label_record.hpp"
#include "grain/streaming/records.hpp"
#include "label_internal.hpp"

namespace grain::streaming {

namespace {

// 4: per region its grain; the grain masks among the parameters.
constexpr std::uint32_t kRegionsVersion = 4;
using detail::optional_json;
using detail::ordered_json;
using detail::vec_json;
using Reader = detail::JsonReader;
using detail::TwoNumbers;

ordered_json region_json(const RegionRecord& r) {
  ordered_json neighbours = ordered_json::array();
  for (const RegionNeighbour& n : r.neighbours) {
    neighbours.push_back({{"region", n.region}, {"shared_length_mm", n.shared_length_mm}});
  }
  return {{"id", r.id},
          {"bin", r.bin},
          {"part", r.part},
          {"grain", r.grain},
          {"area_mm2", r.area_mm2},
          {"triangles", r.triangles},
          {"normal", vec_json(r.normal)},
          {"u", vec_json(r.u)},
          {"v", vec_json(r.v)},
          {"origin_mm", ordered_json::array({r.origin_mm[0], r.origin_mm[1]})},
          {"extent_mm", ordered_json::array({r.extent_mm[0], r.extent_mm[1]})},
          {"elongation_bound_percent", optional_json(r.elongation_bound_percent)},
          {"elongation_bound2_percent", optional_json(r.elongation_bound2_percent)},
          {"elongation_max_percent", optional_json(r.elongation_max_percent)},
          {"elongation_mean_percent", optional_json(r.elongation_mean_percent)},
          {"cone_angle_deg", optional_json(r.cone_angle_deg)},
          {"border_length_mm", r.border_length_mm},
          {"crease_border_length_mm", r.crease_border_length_mm},
          {"neighbours", neighbours}};
}

Status read_parameters(const Reader& in, const ordered_json& root, RegionsRecord& r) {
  auto parameters = read_label_parameters(in, root, "");
  GRAIN_TRY(parameters);
  r.parameters = parameters.value();
  auto bin_count = in.u64(root, "", "bin_count");
  GRAIN_TRY(bin_count);
  r.bin_count = static_cast<std::uint32_t>(bin_count.value());
  return {};
}

ordered_json pull_json(const std::optional<PullSearchRecord>& pull) {
  if (!pull) return nullptr;
  ordered_json scored = ordered_json::array();
  for (const PullScore& s : pull->scored) {
    scored.push_back({{"direction", vec_json(s.direction)},
                      {"axis", s.axis},
                      {"reduced_mm2", s.reduced_mm2},
                      {"undercut_mm2", s.undercut_mm2},
                      {"facing_mm2", s.facing_mm2},
                      {"score", s.score}});
  }
  ordered_json classes = ordered_json::array();
  for (std::size_t c = 0; c < pull->class_area_mm2.size(); ++c) {
    classes.push_back({{"from_deg", kDraftClassEdgesDeg[c]},
                       {"to_deg", kDraftClassEdgesDeg[c + 1]},
                       {"area_mm2", pull->class_area_mm2[c]}});
  }
  return {{"required_draft_deg", pull->required_draft_deg},
          {"area_mm2", pull->area_mm2},
          {"raster_cells", pull->raster_cells},
          {"seconds", pull->seconds},
          {"scored", scored},
          {"draft_classes", classes}};
}

Status read_pull(const Reader& in, const ordered_json& root, RegionsRecord& r) {
  auto pull = in.member(root, "", "pull");
  GRAIN_TRY(pull);
  const ordered_json& j = *pull.value();
  if (j.is_null()) return {};
  PullSearchRecord p;
  GRAIN_TRY(in.fields<double>(j, "pull", {{"required_draft_deg", &p.required_draft_deg}, {"area_mm2", &p.area_mm2},
                                          {"seconds", &p.seconds}}));
  auto cells = in.field<std::uint32_t>(j, "pull", "raster_cells");
  GRAIN_TRY(cells);
  p.raster_cells = cells.value();
  auto scored = in.member(j, "pull", "scored");
  GRAIN_TRY(scored);
  if (!scored.value()->is_array() || scored.value()->empty()) return in.bad("pull.scored", "must be a non-empty array");
  for (std::size_t k = 0; k < scored.value()->size(); ++k) {
    const std::string at = "pull.scored[" + std::to_string(k) + "]";
    PullScore s;
    const ordered_json& e = (*scored.value())[k];
    GRAIN_TRY(in.fields<double>(e, at, {{"reduced_mm2", &s.reduced_mm2}, {"undercut_mm2", &s.undercut_mm2},
                                        {"facing_mm2", &s.facing_mm2}, {"score", &s.score}}));
    GRAIN_TRY(in.fields<Vec3d>(e, at, {{"direction", &s.direction}}));
    GRAIN_TRY(in.fields<bool>(e, at, {{"axis", &s.axis}}));
    p.scored.push_back(s);
  }
  auto classes = in.member(j, "pull", "draft_classes");
  GRAIN_TRY(classes);
  if (!classes.value()->is_array() || classes.value()->size() + 1 != kDraftClassEdgesDeg.size()) {
    return in.bad("pull.draft_classes", "must be an array of " + std::to_string(kDraftClassEdgesDeg.size() - 1));
  }
  for (std::size_t c = 0; c < classes.value()->size(); ++c) {
    auto area = in.number((*classes.value())[c], "pull.draft_classes[" + std::to_string(c) + "]", "area_mm2");
    GRAIN_TRY(area);
    p.class_area_mm2.push_back(area.value());
  }
  r.pull = std::move(p);
  return {};
}

Status read_totals(const Reader& in, const ordered_json& root, RegionsRecord& r) {
  auto totals = in.member(root, "", "totals");
  GRAIN_TRY(totals);
  LabelTotals& t = r.totals;
  GRAIN_TRY(in.fields<std::uint64_t>(*totals.value(), "totals", {
      {"triangles", &t.triangles}, {"regions", &t.regions}, {"parts", &t.parts},
      {"bin_components", &t.bin_components}, {"merged_regions", &t.merged_regions},
      {"split_regions", &t.split_regions}, {"boundary_edges", &t.boundary_edges},
      {"non_manifold_edges", &t.non_manifold_edges}, {"degenerate_triangles", &t.degenerate_triangles},
      {"unbinned_triangles", &t.unbinned_triangles}, {"chart_merges_refused", &t.chart_merges_refused},
      {"peak_rss_bytes", &t.peak_rss_bytes}}));
  GRAIN_TRY(in.fields<double>(*totals.value(), "totals", {
      {"border_length_mm", &t.border_length_mm}, {"crease_border_length_mm", &t.crease_border_length_mm},
      {"seconds", &t.seconds}}));
  auto phases = detail::read_phase_seconds(in, root);
  GRAIN_TRY(phases);
  r.phase_seconds = std::move(phases).value();
  return {};
}

Result<RegionRecord> read_region(const Reader& in, const ordered_json& j, const std::string& at, std::size_t count) {
  RegionRecord r;
  auto id = in.u64(j, at, "id");
  GRAIN_TRY(id);
  auto part = in.u64(j, at, "part");
  GRAIN_TRY(part);
  auto triangles = in.u64(j, at, "triangles");
  GRAIN_TRY(triangles);
  auto bin = in.member(j, at, "bin");
  GRAIN_TRY(bin);
  if (!bin.value()->is_number_integer() || bin.value()->get<std::int64_t>() < -1 ||
      bin.value()->get<std::int64_t>() > std::numeric_limits<std::int32_t>::max()) {
    return in.bad(at + ".bin", "must be an integer >= -1");
  }
  r.id = static_cast<std::uint32_t>(id.value());
  r.part = static_cast<std::uint32_t>(part.value());
  r.triangles = triangles.value();
  r.bin = static_cast<std::int32_t>(bin.value()->get<std::int64_t>());
  GRAIN_TRY(in.fields<std::uint32_t>(j, at, {{"grain", &r.grain}}));
  auto area = in.number(j, at, "area_mm2");
  GRAIN_TRY(area);
  r.area_mm2 = area.value();
  GRAIN_TRY(in.fields<Vec3d>(j, at, {{"normal", &r.normal}, {"u", &r.u}, {"v", &r.v}}));
  GRAIN_TRY(in.fields<TwoNumbers>(j, at, {{"origin_mm", &r.origin_mm}, {"extent_mm", &r.extent_mm}}));
  GRAIN_TRY(in.fields<std::optional<double>>(j, at, {
      {"elongation_bound_percent", &r.elongation_bound_percent},
      {"elongation_bound2_percent", &r.elongation_bound2_percent},
      {"elongation_max_percent", &r.elongation_max_percent}, {"elongation_mean_percent", &r.elongation_mean_percent},
      {"cone_angle_deg", &r.cone_angle_deg}}));
  GRAIN_TRY(in.fields<double>(j, at, {
      {"border_length_mm", &r.border_length_mm}, {"crease_border_length_mm", &r.crease_border_length_mm}}));
  auto neighbours = in.member(j, at, "neighbours");
  GRAIN_TRY(neighbours);
  if (!neighbours.value()->is_array()) return in.bad(at + ".neighbours", "must be an array");
  for (std::size_t k = 0; k < neighbours.value()->size(); ++k) {
    const std::string where = at + ".neighbours[" + std::to_string(k) + "]";
    auto other = in.u64((*neighbours.value())[k], where, "region");
    GRAIN_TRY(other);
    if (other.value() >= count) return in.bad(where + ".region", "names no region");
    auto length = in.number((*neighbours.value())[k], where, "shared_length_mm");
    GRAIN_TRY(length);
    r.neighbours.push_back({static_cast<std::uint32_t>(other.value()), length.value()});
  }
  return r;
}

}  // namespace

void add_label_parameters_json(ordered_json& j, const LabelParameters& p) {
  j["regions_mode"] = std::string(region_mode_name(p.regions));
  j["max_elongation_percent"] = p.max_elongation_percent;
  j["crease_angle_deg"] = p.crease_angle_deg;
  j["bins"] = bin_spec_name(p.bins);
  j["eject"] = vec_json(p.eject);
  j["eject_auto_draft_deg"] = optional_json(p.eject_auto_draft_deg);
  j["projection"] = std::string(projection_rule_name(p.projection));
  j["min_region_area_mm2"] = p.min_region_area_mm2;
  j["max_extent_mm"] = optional_json(p.max_extent_mm);
  j["smoothing_passes"] = p.smoothing_passes;
  j["grain_masks"] = p.grain_masks;
  ordered_json hashes = ordered_json::array();
  for (const std::uint64_t h : p.grain_mask_hashes) hashes.push_back(detail::hex64(h));
  j["grain_mask_hashes"] = hashes;
  j["grain_mask_tolerance_mm"] = p.grain_mask_tolerance_mm;
}

Result<LabelParameters> read_label_parameters(const Reader& in, const ordered_json& j, const std::string& at) {
  LabelParameters p;
  auto mode = in.text(j, at, "regions_mode");
  GRAIN_TRY(mode);
  auto regions = parse_region_mode(mode.value());
  if (!regions.ok()) return in.bad(Reader::name(at, "regions_mode"), "is not a region mode (charts or bins)");
  p.regions = regions.value();
  GRAIN_TRY(in.fields<double>(j, at, {
      {"max_elongation_percent", &p.max_elongation_percent}, {"crease_angle_deg", &p.crease_angle_deg},
      {"min_region_area_mm2", &p.min_region_area_mm2}}));
  auto bins = in.text(j, at, "bins");
  GRAIN_TRY(bins);
  auto spec = parse_bin_spec(bins.value());
  if (!spec.ok()) return in.bad(Reader::name(at, "bins"), "is not a bin scheme: " + spec.error().message);
  p.bins = spec.value();
  auto eject = in.vec(j, at, "eject");
  GRAIN_TRY(eject);
  p.eject = eject.value();
  auto automatic = in.optional_number(j, at, "eject_auto_draft_deg");
  GRAIN_TRY(automatic);
  p.eject_auto_draft_deg = automatic.value();
  auto projection = in.text(j, at, "projection");
  GRAIN_TRY(projection);
  auto rule = parse_projection_rule(projection.value());
  if (!rule.ok()) return in.bad(Reader::name(at, "projection"), "is not a projection rule");
  p.projection = rule.value();
  auto extent = in.optional_number(j, at, "max_extent_mm");
  GRAIN_TRY(extent);
  p.max_extent_mm = extent.value();
  auto passes = in.u64(j, at, "smoothing_passes");
  GRAIN_TRY(passes);
  p.smoothing_passes = static_cast<std::uint32_t>(passes.value());
  auto masks = in.strings(j, at, "grain_masks");
  GRAIN_TRY(masks);
  p.grain_masks = masks.value();
  auto hashes = in.hashes(j, at, "grain_mask_hashes");
  GRAIN_TRY(hashes);
  p.grain_mask_hashes = hashes.value();
  GRAIN_TRY(in.fields<double>(j, at, {{"grain_mask_tolerance_mm", &p.grain_mask_tolerance_mm}}));
  return p;
}

namespace regions_detail {

Status write_regions_record(const std::filesystem::path& work_dir, const RegionsRecord& r) {
  const LabelTotals& t = r.totals;
  const ordered_json phases = detail::phase_seconds_json(r.phase_seconds);
  ordered_json regions = ordered_json::array();
  for (const RegionRecord& region : r.regions) regions.push_back(region_json(region));
  ordered_json root = {{"version", kRegionsVersion}};
  add_label_parameters_json(root, r.parameters);
  root["bin_count"] = r.bin_count;
  root["pull"] = pull_json(r.pull);
  root.update(ordered_json{
      {"totals",
       {{"triangles", t.triangles},
        {"regions", t.regions},
        {"parts", t.parts},
        {"bin_components", t.bin_components},
        {"merged_regions", t.merged_regions},
        {"split_regions", t.split_regions},
        {"boundary_edges", t.boundary_edges},
        {"non_manifold_edges", t.non_manifold_edges},
        {"degenerate_triangles", t.degenerate_triangles},
        {"unbinned_triangles", t.unbinned_triangles},
        {"chart_merges_refused", t.chart_merges_refused},
        {"border_length_mm", t.border_length_mm},
        {"crease_border_length_mm", t.crease_border_length_mm},
        {"peak_rss_bytes", t.peak_rss_bytes},
        {"seconds", t.seconds}}},
      {"phases", phases},
      {"regions", regions}});
  return detail::write_json_record(regions_path(work_dir), root);
}

}  // namespace regions_detail

Result<RegionsRecord> read_regions(const std::filesystem::path& work_dir) {
  const std::filesystem::path path = regions_path(work_dir);
  auto parsed = detail::read_versioned_record(path, "the region table", kRegionsVersion);
  GRAIN_TRY(parsed);
  const ordered_json& root = parsed.value();
  const Reader in(path);
  RegionsRecord r;
  GRAIN_TRY(read_parameters(in, root, r));
  GRAIN_TRY(read_totals(in, root, r));
  GRAIN_TRY(read_pull(in, root, r));
  auto regions = in.member(root, "", "regions");
  GRAIN_TRY(regions);
  if (!regions.value()->is_array()) return in.bad("regions", "must be an array");
  const std::size_t count = regions.value()->size();
  for (std::size_t i = 0; i < count; ++i) {
    const std::string at = "regions[" + std::to_string(i) + "]";
    auto region = read_region(in, (*regions.value())[i], at, count);
    GRAIN_TRY(region);
    if (region.value().id != i) return in.bad(at + ".id", "must be " + std::to_string(i));
    if (region.value().grain > r.parameters.grain_masks.size()) {
      return in.bad(at + ".grain", "names no grain (there are " + std::to_string(r.parameters.grain_masks.size() + 1) + ")");
    }
    r.regions.push_back(std::move(region).value());
  }
  if (r.totals.regions != count) return in.bad("totals.regions", "differs from the number of regions");
  return r;
}

}  // namespace grain::streaming
