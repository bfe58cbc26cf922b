// `grain quilt-elements SWATCH -o OUT.ply --size WxH`: planar mesh quilting of a swatch's elements (Zhou 2006 §4).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "stage_options.hpp"
#include "grain/core/element_quilting.hpp"
#include "grain/core/surface_quilting.hpp"
#include "grain/core/swatch.hpp"
#include "grain/io/atomic_file.hpp"
#include "grain/io/swatch_io.hpp"

namespace grain::tools {

namespace {

struct QuiltElementsArgs {
  std::string swatch;
  std::string output;
  std::string size;
  // The library's defaults, so --help shows what the options structs say.
  double cell_mm = ElementQuiltingOptions{}.cell_mm;
  double tolerance = ElementQuiltingOptions{}.tolerance;
  double normal_weight = ElementQuiltingOptions{}.normal_weight;
  std::uint64_t seed = ElementQuiltingOptions{}.seed;
  std::string report;
  int threads = 0;
  std::string surface;
  double patch_area_mm2 = SurfaceQuiltingOptions{}.patch_area_mm2;
  double max_area_distortion = SurfaceQuiltingOptions{}.max_area_distortion;
  double crease_angle_deg = SurfaceQuiltingOptions{}.crease_angle_deg;
  bool deform = false;
};

using nlohmann::ordered_json;

ordered_json report_json(const QuiltElementsArgs& args, const ElementQuiltingResult& result, double seconds) {
  const ElementQuiltingReport& r = result.report;
  ordered_json sources = ordered_json::array();
  for (const QuiltedElement& e : result.elements) {
    ordered_json list = ordered_json::array();
    for (const ElementSource& s : e.sources) list.push_back({s.element, s.translation.x, s.translation.y});
    sources.push_back(list);
  }
  const double ratio = r.random_mismatch_mean > 0 ? r.chosen_mismatch_mean / r.random_mismatch_mean : 0.0;
  const double density = r.swatch_density_per_mm2 > 0 ? r.output_density_per_mm2 / r.swatch_density_per_mm2 : 0.0;
  return {{"swatch", args.swatch},
          {"output", args.output},
          {"seed", args.seed},
          {"tolerance", args.tolerance},
          {"cell_mm", r.cell_mm},
          {"cells", {r.cells_x, r.cells_y}},
          {"swatch_cells", {r.swatch_cells_x, r.swatch_cells_y}},
          {"steps", r.steps},
          {"candidates_evaluated", r.candidates_evaluated},
          {"mismatch", {{"matched_steps", r.matched_steps},
                        {"chosen_mean", r.chosen_mismatch_mean},
                        {"random_mean", r.random_mismatch_mean},
                        {"chosen_over_random", ratio}}},
          {"deform", args.deform},
          {"census", {{"copied", r.copied}, {"replaced", r.replaced}, {"kept", r.kept}, {"merged", r.merged},
                      {"aligned", r.aligned}, {"dropped", r.dropped}}},
          {"elements", result.elements.size()},
          {"density", {{"swatch_per_mm2", r.swatch_density_per_mm2},
                       {"output_per_mm2", r.output_density_per_mm2},
                       {"output_over_swatch", density}}},
          {"seconds", seconds},
          {"elements_per_second", seconds > 0 ? static_cast<double>(result.elements.size()) / seconds : 0.0},
          {"sources", sources}};
}

Status write_report(const std::string& path, const ordered_json& report) {
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(report.dump(1) + "\n"));
  return file.value().commit();
}

ordered_json surface_report_json(const QuiltElementsArgs& args, const SurfaceQuiltingResult& result, double seconds) {
  const SurfaceQuiltingReport& r = result.report;
  std::uint64_t merges = 0;
  double footprint_min = result.elements.empty() ? 0 : 1e300, footprint_max = 0, height_min = footprint_min, height_max = 0;
  for (const SurfaceElement& e : result.elements) {
    merges += e.sources.size() > 1;
    footprint_min = std::min(footprint_min, e.footprint_area_ratio);
    footprint_max = std::max(footprint_max, e.footprint_area_ratio);
    height_min = std::min(height_min, e.height_ratio);
    height_max = std::max(height_max, e.height_ratio);
  }
  return {{"swatch", args.swatch},
          {"surface", args.surface},
          {"output", args.output},
          {"seed", args.seed},
          {"patches", {{"count", r.patches},
                       {"area_min_mm2", r.patch_area_min_mm2},
                       {"area_mean_mm2", r.patch_area_mean_mm2},
                       {"max_area_distortion", r.max_area_distortion},
                       {"bound", args.max_area_distortion},
                       {"shrink_steps", r.patch_shrink_steps}}},
          {"elements", {{"placed", r.placed},
                        {"planar", r.planar_elements},
                        {"outside_patch", r.outside_patch},
                        {"collided", r.collided},
                        {"merged", merges}}},
          {"footprint_area_ratio", {{"min", footprint_min}, {"max", footprint_max}, {"within_5pct", r.footprint_within_5pct}}},
          {"height_ratio", {{"min", height_min}, {"max", height_max}, {"within_5pct", r.height_within_5pct}}},
          {"seconds", seconds},
          {"elements_per_second", seconds > 0 ? static_cast<double>(result.elements.size()) / seconds : 0.0}};
}

// --surface: the elements embedded over a part held in memory (Zhou 2006 §5), written for review.
int run_on_surface(const QuiltElementsArgs& args, const Swatch& swatch, std::chrono::steady_clock::time_point start) {
  auto mesh = io::read_welded_mesh(args.surface);
  if (!mesh.ok()) return report_error(mesh.error());
  SurfaceMesh base;
  base.positions.reserve(mesh.value().positions.size());
  for (Vec3f p : mesh.value().positions) base.positions.push_back(vec_cast<double>(p));
  base.triangles = std::move(mesh.value().triangles);
  auto result = quilt_elements_on_surface(base, swatch, {.patch_area_mm2 = args.patch_area_mm2,
                                                         .max_area_distortion = args.max_area_distortion,
                                                         .crease_angle_deg = args.crease_angle_deg,
                                                         .cell_mm = args.cell_mm,
                                                         .tolerance = args.tolerance,
                                                         .normal_weight = args.normal_weight,
                                                         .seed = args.seed,
                                                         .deform = args.deform,
                                                         .is_cancelled = stop_requested});
  if (!result.ok()) return report_error(result.error());
  // The meshes move to the file (a copy would double the memory); the report needs only the measures.
  std::vector<SwatchElement> meshes;
  for (SurfaceElement& e : result.value().elements) meshes.push_back(std::move(e.mesh));
  char made[160];
  std::snprintf(made, sizeof made, "grain quilt-elements --surface --seed %llu", static_cast<unsigned long long>(args.seed));
  if (Status s = io::write_elements(args.output, meshes, {made}); !s.ok()) return report_error(s.error());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!args.report.empty()) {
    if (Status s = write_report(args.report, surface_report_json(args, result.value(), seconds)); !s.ok()) {
      return report_error(s.error());
    }
  }
  const SurfaceQuiltingReport& r = result.value().report;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("wrote %s: %llu elements over %s, %llu patches, %.2f s\n", args.output.c_str(), u(r.placed),
              args.surface.c_str(), u(r.patches), seconds);
  std::printf("  patches     area %.4g to mean %.4g mm2, area distortion at most %.4g (bound %.4g)\n",
              r.patch_area_min_mm2, r.patch_area_mean_mm2, r.max_area_distortion, args.max_area_distortion);
  std::printf("  elements    %llu placed of %llu quilted, %llu not wholly over their patch, %llu touching earlier ones\n",
              u(r.placed), u(r.planar_elements), u(r.outside_patch), u(r.collided));
  std::printf("  kept shape  footprint area within 5 %%: %.1f %%, height within 5 %%: %.1f %%\n",
              100 * r.footprint_within_5pct, 100 * r.height_within_5pct);
  return kExitOk;
}

int run_quilt_elements(const QuiltElementsArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto threads = limit_threads(args.threads);
  if (!args.surface.empty()) {
    auto swatch = io::read_swatch(args.swatch);
    if (!swatch.ok()) return report_error(swatch.error());
    return run_on_surface(args, swatch.value(), start);
  }
  if (args.size.empty()) return report_error(error_in(ErrorCode::InvalidArgument, "--size", "is needed without --surface"));
  auto size = parse_size_mm(args.size, "--size");
  if (!size.ok()) return report_error(size.error());
  auto swatch = io::read_swatch(args.swatch);
  if (!swatch.ok()) return report_error(swatch.error());
  auto result = quilt_elements(swatch.value(), {.size = {size.value().first, size.value().second},
                                                .cell_mm = args.cell_mm,
                                                .tolerance = args.tolerance,
                                                .normal_weight = args.normal_weight,
                                                .seed = args.seed,
                                                .deform = args.deform,
                                                .is_cancelled = stop_requested});
  if (!result.ok()) return report_error(result.error());
  Swatch out{{}, {0, 0}, {size.value().first, size.value().second}};
  // The meshes move to the file; the report needs only the sources.
  for (QuiltedElement& e : result.value().elements) out.elements.push_back(std::move(e.mesh));
  char made[200];
  std::snprintf(made, sizeof made, "grain quilt-elements --size %.17gx%.17g --seed %llu", out.size.x, out.size.y,
                static_cast<unsigned long long>(args.seed));
  if (Status s = io::write_swatch(args.output, out, {made}); !s.ok()) return report_error(s.error());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const ElementQuiltingReport& r = result.value().report;
  if (!args.report.empty()) {
    if (Status s = write_report(args.report, report_json(args, result.value(), seconds)); !s.ok()) {
      return report_error(s.error());
    }
  }
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::printf("wrote %s: %zu elements over %.4g x %.4g mm, %u x %u cells of %.4g mm, %.2f s\n", args.output.c_str(),
              result.value().elements.size(), out.size.x, out.size.y, r.cells_x, r.cells_y, r.cell_mm, seconds);
  std::printf("  mismatch    chosen %.4g, random %.4g (x%.3f) over %llu matched cells\n", r.chosen_mismatch_mean,
              r.random_mismatch_mean, r.random_mismatch_mean > 0 ? r.chosen_mismatch_mean / r.random_mismatch_mean : 0.0,
              u(r.matched_steps));
  std::printf("  census      %llu copied, %llu replaced, %llu kept, %llu merged, %llu dropped\n", u(r.copied),
              u(r.replaced), u(r.kept), u(r.merged), u(r.dropped));
  std::printf("  density     %.4g elements/mm2 (swatch %.4g, x%.3f)\n", r.output_density_per_mm2,
              r.swatch_density_per_mm2,
              r.swatch_density_per_mm2 > 0 ? r.output_density_per_mm2 / r.swatch_density_per_mm2 : 0.0);
  return kExitOk;
}

}  // namespace

void register_quilt_elements(CLI::App& app, Action& action) {
  auto args = std::make_shared<QuiltElementsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "quilt-elements",
      "Quilt a swatch's geometric elements over a plane rectangle (mesh quilting, Zhou et al. 2006 §4), or for review "
      "over a part's surface (--surface, §5): every element kept whole, a rigid copy or a recorded merge of two");
  cmd->footer(std::string(kDeformNote) + ". The die's stage is grain elements (or grain run --swatch).");
  cmd->add_option("swatch", args->swatch, "Swatch mesh: elements (connected components) standing on z = 0, mm")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output PLY of the quilted elements (a face property `element`)")->required();
  cmd->add_option("--size", args->size, "Output rectangle WxH (or N) in mm (the plane; not with --surface)");
  cmd->add_option("--surface", args->surface,
                  "Quilt over this part's surface instead (any mesh file, held in memory; Zhou 2006 §5): patches "
                  "flattened by the discrete conformal map, the elements embedded in the shell over it, written for "
                  "review (not yet baked into a die)")
      ->excludes("--size");
  cmd->add_option("--patch-area", args->patch_area_mm2, "With --surface: largest patch area in mm2 (0: 100 element spacings squared)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--max-area-distortion", args->max_area_distortion,
                  "With --surface: patches shrink until every triangle keeps its share of the area within this fraction")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--cell", args->cell_mm, "Grid cell in mm (0: 1.5 x the swatch's element spacing)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "Draw the translation at random among those within (1 + T) x the least mismatch")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--crease-angle", args->crease_angle_deg,
                  "With --surface: patches do not grow across edges whose faces turn by more than this, in degrees")
      ->check(CLI::Range(1e-6, 180.0))
      ->capture_default_str();
  cmd->add_option("--normal-weight", args->normal_weight,
                  "Weight of the normals' difference against the squared distance in the matching's mismatch")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed; the same seed gives the same bytes")->capture_default_str();
  cmd->add_flag("--deform", args->deform, kDeformHelp);
  cmd->add_option("--report", args->report,
                  "JSON report: mismatches of the chosen and of random translations, the element census, densities, "
                  "each element's sources");
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->callback([args, &action] { action = [args] { return run_quilt_elements(*args); }; });
}

}  // namespace grain::tools
