// `grain quilt-elements SWATCH -o OUT.ply --size WxH`: planar mesh quilting of a swatch's elements (Zhou 2006 §4).
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <string>

#include "command.hpp"
#include "grain/core/element_quilting.hpp"
#include "grain/core/swatch.hpp"
#include "grain/io/atomic_file.hpp"
#include "grain/io/swatch_io.hpp"

namespace grain::tools {

namespace {

struct QuiltElementsArgs {
  std::string swatch;
  std::string output;
  std::string size;
  double cell_mm = 0.0;
  double tolerance = 0.1;
  std::uint64_t seed = 1;
  std::string report;
  int threads = 0;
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
          {"census", {{"copied", r.copied}, {"replaced", r.replaced}, {"kept", r.kept}, {"merged", r.merged},
                      {"dropped", r.dropped}}},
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

int run_quilt_elements(const QuiltElementsArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto threads = limit_threads(args.threads);
  auto size = parse_size_mm(args.size, "--size");
  if (!size.ok()) return report_error(size.error());
  auto swatch = io::read_swatch(args.swatch);
  if (!swatch.ok()) return report_error(swatch.error());
  auto result = quilt_elements(swatch.value(), {.size = {size.value().first, size.value().second},
                                                .cell_mm = args.cell_mm,
                                                .tolerance = args.tolerance,
                                                .seed = args.seed,
                                                .is_cancelled = stop_requested});
  if (!result.ok()) return report_error(result.error());
  Swatch out{{}, {0, 0}, {size.value().first, size.value().second}};
  for (QuiltedElement& e : result.value().elements) out.elements.push_back(std::move(e.mesh));
  char made[200];
  std::snprintf(made, sizeof made, "grain quilt-elements --size %.17gx%.17g --seed %llu", out.size.x, out.size.y,
                static_cast<unsigned long long>(args.seed));
  if (Status s = io::write_swatch(args.output, out, {made}); !s.ok()) return report_error(s.error());
  for (std::size_t k = 0; k < out.elements.size(); ++k) result.value().elements[k].mesh = std::move(out.elements[k]);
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
      "Quilt a swatch's geometric elements over a plane rectangle (mesh quilting, Zhou et al. 2006 §4): every element "
      "kept whole, a rigid copy or a recorded merge of two");
  cmd->add_option("swatch", args->swatch, "Swatch mesh: elements (connected components) standing on z = 0, mm")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output PLY of the quilted elements")->required();
  cmd->add_option("--size", args->size, "Output rectangle WxH (or N) in mm")->required();
  cmd->add_option("--cell", args->cell_mm, "Grid cell in mm (0: 1.5 x the swatch's element spacing)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "Draw the translation at random among those within (1 + T) x the least mismatch")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed; the same seed gives the same bytes")->capture_default_str();
  cmd->add_option("--report", args->report,
                  "JSON report: mismatches of the chosen and of random translations, the element census, densities, "
                  "each element's sources");
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->callback([args, &action] { action = [args] { return run_quilt_elements(*args); }; });
}

}  // namespace grain::tools
