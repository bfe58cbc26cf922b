// `grain label --work DIR`: regions by normal bins (Miura 2011 §4.1) into the tiles' "region" streams and
// DIR/tiles/regions.json (streaming/regions.hpp).

#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "command.hpp"
#include "grain/streaming/regions.hpp"

namespace grain::tools {

namespace {

struct LabelArgs {
  std::string work;
  std::string bins = "latlong:12x12";
  std::string eject = "0,0,1";
  std::string projection{streaming::projection_rule_name(streaming::kDefaultProjection)};
  double min_region_area_mm2 = streaming::kDefaultMinRegionAreaMm2;
  std::optional<double> max_extent_mm;
  std::string memory = "1G";
  int threads = 0;
};

// "X,Y,Z": three decimal numbers.
Result<Vec3d> parse_direction(const std::string& text) {
  const Error bad = error_in(ErrorCode::InvalidArgument, "--eject", "must be three numbers X,Y,Z, not '" + text + "'");
  Vec3d out;
  std::size_t at = 0;
  for (int i = 0; i < 3; ++i) {
    const std::size_t end = i < 2 ? text.find(',', at) : text.size();
    if (end == std::string::npos || end == at) return bad;
    double value = 0;
    const auto [ptr, ec] = std::from_chars(text.data() + at, text.data() + end, value);
    if (ec != std::errc() || ptr != text.data() + end) return bad;
    out[i] = value;
    at = end + 1;
  }
  return out;
}

void print_summary(const LabelArgs& args, const streaming::RegionsRecord& r) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::LabelTotals& t = r.totals;
  double worst_bound = 0, worst_max = 0;
  bool infinite = false;
  for (const streaming::RegionRecord& region : r.regions) {
    if (region.elongation_bound_percent) worst_bound = std::max(worst_bound, *region.elongation_bound_percent);
    if (region.elongation_max_percent) {
      worst_max = std::max(worst_max, *region.elongation_max_percent);
    } else if (region.bin >= 0) {
      infinite = true;
    }
  }
  std::printf("labelled %s: %llu regions in %llu parts (%llu same-bin components, %llu merged, %llu split), bins %s "
              "(%u), projection %s\n",
              args.work.c_str(), u(t.regions), u(t.parts), u(t.bin_components), u(t.merged_regions),
              u(t.split_regions), bin_spec_name(r.parameters.bins).c_str(), r.bin_count,
              std::string(streaming::projection_rule_name(r.parameters.projection)).c_str());
  std::printf("  elongation (one direction): largest bin bound %.3f %%, largest measured %s\n", worst_bound,
              infinite ? "infinite (a triangle at 90° or more from its projection)"
                       : (std::to_string(worst_max) + " %").c_str());
  std::printf("  %llu triangles, %llu boundary and %llu non-manifold edges, %llu degenerate and %llu unbinned "
              "triangles; %.2f s, peak RSS %.1f MB\n",
              u(t.triangles), u(t.boundary_edges), u(t.non_manifold_edges), u(t.degenerate_triangles),
              u(t.unbinned_triangles), t.seconds, static_cast<double>(t.peak_rss_bytes) / 1e6);
}

int run_label(const LabelArgs& args) {
  auto memory = parse_byte_size(args.memory);
  if (!memory.ok()) return report_error(memory.error());
  auto bins = parse_bin_spec(args.bins);
  if (!bins.ok()) return report_error(bins.error());
  auto eject = parse_direction(args.eject);
  if (!eject.ok()) return report_error(eject.error());
  auto projection = streaming::parse_projection_rule(args.projection);
  if (!projection.ok()) return report_error(projection.error());
  const auto threads = limit_threads(args.threads);
  streaming::LabelOptions options;
  options.work_dir = args.work;
  options.bins = bins.value();
  options.eject = eject.value();
  options.projection = projection.value();
  options.min_region_area_mm2 = args.min_region_area_mm2;
  options.max_extent_mm = args.max_extent_mm;
  options.memory_budget_bytes = memory.value();
  options.on_phase_done = [](std::string_view phase, double seconds) {
    std::fprintf(stderr, "label: %-8s %8.2f s\n", std::string(phase).c_str(), seconds);
  };
  auto report = streaming::label_regions(options);
  if (!report.ok()) return report_error(report.error());
  if (report.value().already_done) {
    std::printf("work folder %s: regions with these parameters already labelled (%llu regions); nothing to do\n",
                args.work.c_str(), static_cast<unsigned long long>(report.value().record.totals.regions));
    return kExitOk;
  }
  print_summary(args, report.value().record);
  return kExitOk;
}

}  // namespace

void register_label(CLI::App& app, Action& action) {
  auto args = std::make_shared<LabelArgs>();
  CLI::App* cmd = app.add_subcommand("label", "Split a work folder's surface into regions by normal bins");
  cmd->add_option("--work", args->work, "The work folder (with smoothed normals: grain normals)")->required();
  cmd->add_option("--bins", args->bins, "Normal bins: latlong:NLATxNLON or healpix:NSIDE")->capture_default_str();
  cmd->add_option("--eject", args->eject, "Ejection direction X,Y,Z (the pole of the bins)")->capture_default_str();
  cmd->add_option("--projection", args->projection, "Projection normal per region: paper, mean or minimax")
      ->capture_default_str();
  cmd->add_option("--min-region-area", args->min_region_area_mm2,
                  "Regions under this area (mm²) merge into their longest-boundary neighbour; 0: off")
      ->capture_default_str();
  cmd->add_option("--max-extent", args->max_extent_mm,
                  "Split regions whose projection does not fit in a square of this side (mm)");
  cmd->add_option("--memory", args->memory, "Memory budget, e.g. 512M or 2G (at least 64M)")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->callback([args, &action] { action = [args] { return run_label(*args); }; });
}

}  // namespace grain::tools
