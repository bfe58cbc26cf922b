// Parsing the label stage's options.
#include "label_options.hpp"

#include <charconv>
#include <cstdio>

namespace grain::tools {

namespace {

// "X,Y,Z": three decimal numbers.
Result<Vec3d> parse_direction(const std::string& text) {
  const Error bad = error_in(ErrorCode::InvalidArgument, "--eject", "must be auto or three numbers X,Y,Z, not '" + text + "'");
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

}  // namespace

void add_label_options(CLI::App* cmd, LabelArgs& args, const std::string& max_extent_help) {
  cmd->add_option("--regions", args.regions,
                  "Regions: charts (follow the part, borders along creases, each within --max-elongation) or bins "
                  "(the paper's connected same-bin components of --bins)")
      ->capture_default_str();
  cmd->add_option("--max-elongation", args.max_elongation_percent,
                  "Charts: the largest stretch (percent) the projection may give any face; the charts' normals fit "
                  "in a cone of half angle arccos(1/(1 + e))")
      ->capture_default_str();
  cmd->add_option("--bins", args.bins, "Bins mode: normal bins, latlong:NLATxNLON or healpix:NSIDE")
      ->capture_default_str();
  cmd->add_option("--eject", args.eject,
                  "Ejection (pull) direction X,Y,Z, the pole of the bins; or auto: the direction that leaves the least "
                  "area needing reduced depth plus the least area in undercut (the report gives the runner-up and the "
                  "area per draft class)")
      ->capture_default_str();
  cmd->add_option("--eject-draft", args.eject_draft_deg,
                  "--eject auto: the draft (degrees) the grain needs (grain run: --depth x --draft-rule; else 6, "
                  "the default depth under the default rule)");
  cmd->add_option("--projection", args.projection,
                  "Bins mode: projection normal per region, paper, mean or minimax (charts always use minimax)")
      ->capture_default_str();
  cmd->add_option("--min-region-area", args.min_region_area_mm2,
                  "Bins mode: regions under this area (mm²) merge into their longest-boundary neighbour; 0: off")
      ->capture_default_str();
  cmd->add_option("--max-extent", args.max_extent_mm, max_extent_help);
}

Result<streaming::LabelOptions> label_options(const LabelArgs& args) {
  auto regions = streaming::parse_region_mode(args.regions);
  GRAIN_TRY(regions);
  auto bins = parse_bin_spec(args.bins);
  GRAIN_TRY(bins);
  const bool automatic = args.eject == "auto";
  if (args.eject_draft_deg && !automatic) {
    return error_in(ErrorCode::InvalidArgument, "--eject-draft", "is for --eject auto only");
  }
  auto eject = automatic ? Result<Vec3d>(Vec3d{0, 0, 1}) : parse_direction(args.eject);
  GRAIN_TRY(eject);
  auto projection = streaming::parse_projection_rule(args.projection);
  GRAIN_TRY(projection);
  streaming::LabelOptions options;
  options.regions = regions.value();
  options.max_elongation_percent = args.max_elongation_percent;
  options.bins = bins.value();
  options.eject = eject.value();
  if (automatic) options.eject_auto_draft_deg = args.eject_draft_deg.value_or(kDefaultEjectDraftDeg);
  options.projection = projection.value();
  options.min_region_area_mm2 = args.min_region_area_mm2;
  options.max_extent_mm = args.max_extent_mm;
  return options;
}

std::string describe_pull(const streaming::PullSearchRecord& pull) {
  const auto percent = [&](double a) { return pull.area_mm2 > 0 ? 100.0 * a / pull.area_mm2 : 0.0; };
  const auto one = [&](const char* what, const streaming::PullScore& s) {
    char text[200];
    std::snprintf(text, sizeof text, "%s (%.4f, %.4f, %.4f): reduced depth on %.1f mm2 (%.2f %%), undercut %.1f mm2",
                  what, s.direction.x, s.direction.y, s.direction.z, s.reduced_mm2, percent(s.reduced_mm2),
                  s.undercut_mm2);
    return std::string(text);
  };
  char head[96];
  std::snprintf(head, sizeof head, "--eject auto for %.3g deg of draft: ", pull.required_draft_deg);
  std::string out = head + one("pull", pull.scored.front());
  if (pull.scored.size() > 1) out += "; runner-up" + one("", pull.scored[1]);
  for (const streaming::PullScore& s : pull.scored) {
    if (s.axis) {
      out += "; best axis" + one("", s);
      break;
    }
  }
  return out;
}

}  // namespace grain::tools
