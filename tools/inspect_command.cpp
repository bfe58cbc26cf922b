// `grain inspect FILE`: what a mesh or a height-map file holds, as text or one JSON object.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "mesh_check.hpp"
#include "stage_options.hpp"
#include "grain/core/mesh_analysis.hpp"
#include "grain/core/swatch.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/io/mesh_reader.hpp"
#include "grain/io/swatch_io.hpp"
#include "grain/streaming/apply.hpp"
#include "grain/streaming/manifest.hpp"
#include "grain/streaming/plan.hpp"
#include "grain/streaming/label.hpp"

namespace grain::tools {

namespace {

struct InspectArgs {
  std::string path;
  std::string units = "mm";
  bool drop_nonfinite = false;
  double weld_tolerance_mm = 0.0;
  std::string channel;
  bool json = false;
  bool swatch = false;
};

using nlohmann::ordered_json;

ordered_json vec_json(Vec3f v) { return ordered_json::array({v.x, v.y, v.z}); }

// Image files are told apart from meshes by their magic bytes, as the height-map reader itself does.
bool looks_like_image(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 4> m{};
  in.read(reinterpret_cast<char*>(m.data()), m.size());
  if (in.gcount() < 4) return false;
  const bool exr = m[0] == 0x76 && m[1] == 0x2f && m[2] == 0x31 && m[3] == 0x01;
  const bool png = m[0] == 0x89 && m[1] == 'P' && m[2] == 'N' && m[3] == 'G';
  const bool jpeg = m[0] == 0xFF && m[1] == 0xD8 && m[2] == 0xFF;
  const bool tiff = (m[0] == 'I' && m[1] == 'I' && m[2] == 42 && m[3] == 0) ||
                    (m[0] == 'M' && m[1] == 'M' && m[2] == 0 && m[3] == 42);
  return exr || png || jpeg || tiff;
}

using MeshReport = MeshFileReport;

Result<MeshReport> analyze_mesh_file(const InspectArgs& args) {
  return tools::analyze_mesh_file(args.path, {.units = args.units, .drop_nonfinite = args.drop_nonfinite,
                                              .weld_tolerance_mm = args.weld_tolerance_mm});
}

ordered_json mesh_json(const std::string& path, const MeshReport& r) {
  const MeshStatistics& s = r.stats;
  return {{"file", path},
          {"kind", "mesh"},
          {"format", io::mesh_format_name(r.format)},
          {"triangles", s.triangle_count},
          {"vertices", s.vertex_count},
          {"merged_corners", r.merged_corners},
          {"bbox_min", vec_json(s.bbox_min)},
          {"bbox_max", vec_json(s.bbox_max)},
          {"area_mm2", s.total_area_mm2},
          {"edge_length_min_mm", s.edge_length_min_mm},
          {"edge_length_median_mm", s.edge_length_median_mm},
          {"edge_length_max_mm", s.edge_length_max_mm},
          {"smallest_angle_deg", s.smallest_angle_deg},
          {"degenerate_triangles", s.degenerate_triangle_count},
          {"nonfinite_dropped", r.read.nonfinite_dropped},
          {"polygons_triangulated", r.read.polygons_triangulated},
          {"edges", s.edge_count},
          {"boundary_edges", s.boundary_edge_count},
          {"boundary_loops", s.boundary_loop_count},
          {"nonmanifold_edges", s.non_manifold_edge_count},
          {"orientation_inconsistent_edges", s.orientation_inconsistent_edge_count},
          {"components", s.component_count},
          {"euler_characteristic", s.euler_characteristic()},
          {"closed_manifold", s.is_closed_manifold()}};
}

void print_mesh_text(const std::string& path, const MeshReport& r) {
  const MeshStatistics& s = r.stats;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("%s: %s mesh\n", path.c_str(), std::string(io::mesh_format_name(r.format)).c_str());
  std::printf("  triangles            %llu\n", u(s.triangle_count));
  std::printf("  vertices (welded)    %llu (%llu corners merged)\n", u(s.vertex_count), u(r.merged_corners));
  std::printf("  bounding box         [%.6g, %.6g, %.6g] - [%.6g, %.6g, %.6g] mm\n", s.bbox_min.x, s.bbox_min.y,
              s.bbox_min.z, s.bbox_max.x, s.bbox_max.y, s.bbox_max.z);
  std::printf("  area                 %.6g mm2\n", s.total_area_mm2);
  std::printf("  edge length          min %.6g, median %.6g, max %.6g mm\n", s.edge_length_min_mm,
              s.edge_length_median_mm, s.edge_length_max_mm);
  std::printf("  smallest angle       %.3f deg\n", s.smallest_angle_deg);
  std::printf("  degenerate triangles %llu\n", u(s.degenerate_triangle_count));
  std::printf("  non-finite dropped   %llu\n", u(r.read.nonfinite_dropped));
  std::printf("  boundary edges       %llu in %llu loops\n", u(s.boundary_edge_count), u(s.boundary_loop_count));
  std::printf("  non-manifold edges   %llu\n", u(s.non_manifold_edge_count));
  std::printf("  inconsistent edges   %llu (orientation)\n", u(s.orientation_inconsistent_edge_count));
  std::printf("  components           %llu\n", u(s.component_count));
  std::printf("  closed manifold      %s (Euler characteristic %lld)\n", s.is_closed_manifold() ? "yes" : "no",
              static_cast<long long>(s.euler_characteristic()));
}

int inspect_mesh(const InspectArgs& args) {
  auto report = analyze_mesh_file(args);
  if (!report.ok()) return report_error(report.error());
  if (args.json) {
    std::printf("%s\n", mesh_json(args.path, report.value()).dump(2).c_str());
  } else {
    print_mesh_text(args.path, report.value());
  }
  return kExitOk;
}

int inspect_height_map(const InspectArgs& args) {
  auto loaded = io::read_height_map(args.path, {.channel = args.channel});
  if (!loaded.ok()) return report_error(loaded.error());
  const HeightMap& map = loaded.value().map;
  const io::HeightMapInfo& info = loaded.value().info;
  const ordered_json j = {{"file", args.path},
                          {"kind", "height_map"},
                          {"format", io::image_format_name(info.format)},
                          {"width", map.width()},
                          {"height", map.height()},
                          {"channel", info.channel},
                          {"bits_per_sample", info.bits_per_sample},
                          {"sample_type", io::sample_type_name(info.sample_type)},
                          {"pixel_pitch_mm", map.pixel_pitch_mm()},
                          {"min", map.min()},
                          {"max", map.max()},
                          {"mean", map.mean()}};
  if (args.json) {
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf("%s: %s height map\n", args.path.c_str(), std::string(io::image_format_name(info.format)).c_str());
  std::printf("  size        %d x %d px\n", map.width(), map.height());
  std::printf("  channel     %s (%d-bit %s)\n", info.channel.c_str(), info.bits_per_sample,
              std::string(io::sample_type_name(info.sample_type)).c_str());
  if (map.pixel_pitch_mm() > 0) {
    std::printf("  pitch       %.6g mm/px (%.6g x %.6g mm, stored in the file)\n", map.pixel_pitch_mm(),
                map.width() * map.pixel_pitch_mm(), map.height() * map.pixel_pitch_mm());
  } else {
    std::printf("  pitch       not stored in the file (give --pixel-size when using it)\n");
  }
  std::printf("  values      min %.6g, max %.6g, mean %.6g\n", map.min(), map.max(), map.mean());
  return kExitOk;
}

// A swatch (Zhou 2006 §3): its elements, their sizes, and whether each is closed and a height field over the base.
ordered_json element_json(std::size_t index, const ElementShape& e) {
  return {{"element", index},
          {"triangles", e.triangle_count},
          {"centre", ordered_json::array({e.centre.x, e.centre.y})},
          {"footprint_area_mm2", e.footprint_area_mm2},
          {"base_area_mm2", e.base_area_mm2},
          {"width_mm", e.bbox_max.x - e.bbox_min.x},
          {"depth_mm", e.bbox_max.y - e.bbox_min.y},
          {"height_mm", e.height_mm},
          {"stands_on_base", e.stands_on_base},
          {"closed", e.is_closed},
          {"height_field", e.is_height_field}};
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>((v.size() - 1) / 2), v.end());
  return v[(v.size() - 1) / 2];
}

int inspect_swatch(const InspectArgs& args) {
  auto unit = io::parse_length_unit(args.units);
  auto swatch = io::read_swatch(args.path, {.unit = *unit});
  if (!swatch.ok()) return report_error(swatch.error());
  const Swatch& sw = swatch.value();
  std::vector<ElementShape> shapes;
  std::uint64_t triangles = 0, closed = 0, height_fields = 0, on_base = 0;
  std::vector<double> areas, heights;
  for (const SwatchElement& e : sw.elements) {
    shapes.push_back(measure_element(e));
    const ElementShape& s = shapes.back();
    triangles += s.triangle_count;
    closed += s.is_closed;
    height_fields += s.is_height_field;
    on_base += s.stands_on_base;
    areas.push_back(s.footprint_area_mm2);
    heights.push_back(s.height_mm);
  }
  const auto [area_min, area_max] = std::minmax_element(areas.begin(), areas.end());
  const auto [height_min, height_max] = std::minmax_element(heights.begin(), heights.end());
  if (args.json) {
    ordered_json elements = ordered_json::array();
    for (std::size_t k = 0; k < shapes.size(); ++k) elements.push_back(element_json(k, shapes[k]));
    const ordered_json j = {{"file", args.path},
                            {"kind", "swatch"},
                            {"elements", sw.elements.size()},
                            {"triangles", triangles},
                            {"base_min", ordered_json::array({sw.origin.x, sw.origin.y})},
                            {"base_size", ordered_json::array({sw.size.x, sw.size.y})},
                            {"spacing_mm", element_spacing_mm(sw)},
                            {"closed", closed},
                            {"height_fields", height_fields},
                            {"standing_on_base", on_base},
                            {"footprint_area_mm2", {{"min", *area_min}, {"median", median_of(areas)}, {"max", *area_max}}},
                            {"height_mm", {{"min", *height_min}, {"median", median_of(heights)}, {"max", *height_max}}},
                            {"per_element", elements}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const std::size_t n = sw.elements.size();
  std::printf("%s: swatch of %zu elements\n", args.path.c_str(), n);
  std::printf("  base                 [%.6g, %.6g] - [%.6g, %.6g] mm, spacing %.4g mm, %.4g elements/mm2\n", sw.origin.x,
              sw.origin.y, sw.origin.x + sw.size.x, sw.origin.y + sw.size.y, element_spacing_mm(sw),
              static_cast<double>(n) / (sw.size.x * sw.size.y));
  std::printf("  triangles            %llu\n", u(triangles));
  std::printf("  footprint area       min %.4g, median %.4g, max %.4g mm2\n", *area_min, median_of(areas), *area_max);
  std::printf("  height               min %.4g, median %.4g, max %.4g mm\n", *height_min, median_of(heights), *height_max);
  std::printf("  standing on z = 0    %llu of %zu\n", u(on_base), n);
  std::printf("  closed               %llu of %zu\n", u(closed), n);
  std::printf("  height fields        %llu of %zu (single-valued along the base normal)\n", u(height_fields), n);
  int listed = 0;
  for (std::size_t k = 0; k < n && listed < 20; ++k) {
    const ElementShape& s = shapes[k];
    if (s.is_height_field && s.stands_on_base) continue;
    std::printf("  element %zu at (%.4g, %.4g): %s%s%s\n", k, s.centre.x, s.centre.y, s.is_closed ? "" : "not closed; ",
                s.stands_on_base ? "" : "not standing on z = 0; ", s.is_height_field ? "" : "not a height field");
    ++listed;
  }
  return kExitOk;
}

// A work folder (a directory with manifest.json): what its manifest says, without decoding tiles.
// The displaced tiles so far: how many, with which rule, and their figures (tiles applied with other parameters than
// tile 0's are counted apart).
void print_applied(const std::string& dir, const streaming::WorkManifest& m) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::optional<streaming::ApplyParameters> first;
  streaming::ApplyFigures figures;
  std::uint64_t other = 0;
  for (streaming::TileId id = 0; id < m.tiles.size(); ++id) {
    auto record = streaming::read_applied_record(dir, id);
    if (!record.ok()) continue;
    if (!first) first = record.value().parameters;
    if (record.value().parameters == *first) {
      figures.add(record.value().figures);
    } else {
      ++other;
    }
  }
  if (!first) return;
  char draft[32] = "off";
  if (first->draft_deg_per_mm) std::snprintf(draft, sizeof draft, "%g deg/mm", *first->draft_deg_per_mm);
  std::printf("  applied              %llu of %zu tiles (depth %g mm, base %s%s, draft rule %s), offsets %.4g to %.4g "
              "mm, depth reduced on %.1f of %.1f mm2\n",
              u(figures.tiles), m.tiles.size(), first->depth_mm, std::string(grain_base_name(first->base)).c_str(),
              first->invert ? ", inverted" : "", draft, figures.offset_min_mm, figures.offset_max_mm,
              figures.reduced_area_mm2, figures.area_mm2);
  if (other > 0) std::printf("  applied otherwise    %llu tiles (other parameters or plan)\n", u(other));
}

int inspect_work_folder(const InspectArgs& args) {
  auto manifest = streaming::read_manifest(args.path);
  if (!manifest.ok()) return report_error(manifest.error());
  const streaming::WorkManifest& m = manifest.value();
  std::uint64_t tile_bytes = 0, ghosts = 0;
  for (const streaming::TileRecord& t : m.tiles) {
    tile_bytes += t.bytes;
    ghosts += t.ghosts;
  }
  const double per_triangle =
      m.counts.triangles ? static_cast<double>(tile_bytes) / static_cast<double>(m.counts.triangles) : 0.0;
  std::vector<std::string> stages;
  for (const auto& [name, stage] : m.stages) {
    if (stage.done) stages.push_back(name);
  }
  if (args.json) {
    const ordered_json j = {{"file", args.path},
                            {"kind", "work_folder"},
                            {"input", m.input.path},
                            {"tiles", m.tiles.size()},
                            {"triangles", m.counts.triangles},
                            {"vertices", m.counts.vertices},
                            {"ghosts", ghosts},
                            {"merged_corners", m.counts.merged_corners},
                            {"collapsed_dropped", m.counts.collapsed_dropped},
                            {"nonfinite_dropped", m.counts.nonfinite_dropped},
                            {"tile_bytes", tile_bytes},
                            {"bytes_per_triangle", per_triangle},
                            {"bbox_min", vec_json(m.bbox.min)},
                            {"bbox_max", vec_json(m.bbox.max)},
                            {"stages_done", stages}};
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::string done;
  for (const std::string& s : stages) done += (done.empty() ? "" : ", ") + s;
  std::printf("%s: grain work folder of %s\n", args.path.c_str(), m.input.path.c_str());
  std::printf("  tiles                %zu (target %u triangles each)\n", m.tiles.size(), m.parameters.tile_triangles);
  std::printf("  triangles            %llu (%llu read, %llu collapsed and %llu non-finite dropped)\n",
              u(m.counts.triangles), u(m.counts.input_triangles), u(m.counts.collapsed_dropped),
              u(m.counts.nonfinite_dropped));
  std::printf("  vertices             %llu (%llu corners merged)\n", u(m.counts.vertices), u(m.counts.merged_corners));
  std::printf("  ghosts               %llu\n", u(ghosts));
  std::printf("  bounding box         [%.6g, %.6g, %.6g] - [%.6g, %.6g, %.6g] mm\n", m.bbox.min.x, m.bbox.min.y,
              m.bbox.min.z, m.bbox.max.x, m.bbox.max.y, m.bbox.max.z);
  std::printf("  tile bytes on disk   %llu (%.2f B/triangle)\n", u(tile_bytes), per_triangle);
  std::printf("  stages done          %s\n", done.empty() ? "none" : done.c_str());
  if (m.is_stage_done(std::string(streaming::kLabelStage))) {
    auto regions = streaming::read_regions(args.path);
    if (!regions.ok()) return report_error(regions.error());
    const streaming::RegionsRecord& r = regions.value();
    std::printf("  regions              %llu in %llu parts (bins %s, projection %s)\n", u(r.totals.regions),
                u(r.totals.parts), bin_spec_name(r.parameters.bins).c_str(),
                std::string(streaming::projection_rule_name(r.parameters.projection)).c_str());
  }
  if (m.is_stage_done(std::string(streaming::kPlanStage)) && std::filesystem::exists(streaming::plan_path(args.path))) {
    auto plan = streaming::read_plan(args.path);
    if (!plan.ok()) return report_error(plan.error());
    const streaming::PlanRecord& p = plan.value();
    std::printf("  plan                 %llu regions, band %s, seam %s, %llu height overrides, seam RMS %.4g -> %.4g\n",
                u(p.totals.regions), std::string(streaming::band_mode_name(p.parameters.band)).c_str(),
                std::string(streaming::seam_mode_name(p.parameters.seam)).c_str(), u(p.totals.overrides),
                p.totals.seam_rms_before.value_or(0.0), p.totals.seam_rms_after.value_or(0.0));
    std::printf("  plan texture         %s\n", describe_tiled_texture(p).c_str());
  }
  print_applied(args.path, m);
  return kExitOk;
}

int run_inspect(const InspectArgs& args) {
  std::error_code ec;
  if (std::filesystem::is_directory(args.path, ec) && std::filesystem::exists(streaming::manifest_path(args.path), ec)) {
    return inspect_work_folder(args);
  }
  if (looks_like_image(args.path)) return inspect_height_map(args);
  return args.swatch || io::records_swatch_base(args.path) ? inspect_swatch(args) : inspect_mesh(args);
}

}  // namespace

void register_inspect(CLI::App& app, Action& action) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* cmd = app.add_subcommand("inspect", "Describe a mesh (STL, PLY, OBJ), a swatch of elements, a height map (EXR, PNG, JPEG, TIFF) or a work folder");
  cmd->add_option("file", args->path, "The file (or work folder) to inspect")->required();
  cmd->add_option("--units", args->units, "Length unit of a mesh file: mm, in or m (scaled to mm)")
      ->check(CLI::IsMember({"mm", "in", "m"}))
      ->capture_default_str();
  cmd->add_flag("--drop-nonfinite", args->drop_nonfinite,
                "Drop and count triangles with NaN/Inf coordinates instead of rejecting the file");
  cmd->add_option("--weld-tolerance", args->weld_tolerance_mm,
                  "Weld corners on a lattice of this step in mm (0: bitwise-equal positions only)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--channel", args->channel, "EXR channel to read (default Y, else R, else Z, else the only one)");
  cmd->add_flag("--swatch", args->swatch,
                "Describe the mesh as a swatch of elements (its connected components): sizes, closed, height field; "
                "the default for a PLY that records a swatch base, as `grain gen swatch` writes");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->callback([args, &action] { action = [args] { return run_inspect(*args); }; });
}

}  // namespace grain::tools
