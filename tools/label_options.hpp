// The label stage's options, shared by `grain label` and the commands that run it underneath (plan).
#pragma once

#include <optional>
#include <string>

#include "command.hpp"
#include "grain/streaming/label.hpp"

namespace grain::tools {

struct LabelArgs {
  std::string regions{streaming::region_mode_name(streaming::kDefaultRegionMode)};
  double max_elongation_percent = streaming::kDefaultMaxElongationPercent;
  std::string bins = "latlong:12x12";
  std::string eject = "0,0,1";                ///< X,Y,Z or auto
  std::optional<double> eject_draft_deg;      ///< --eject auto: the draft the grain needs (degrees)
  std::string projection{streaming::projection_rule_name(streaming::kDefaultProjection)};
  double min_region_area_mm2 = streaming::kDefaultMinRegionAreaMm2;
  std::optional<double> max_extent_mm;
};

/// --regions, --max-elongation, --bins, --eject, --eject-draft, --projection, --min-region-area and --max-extent (described by `max_extent_help`).
void add_label_options(CLI::App* cmd, LabelArgs& args, const std::string& max_extent_help);

/// --eject auto's draft when --eject-draft is not given to `grain label` or `grain plan`: the default depth
/// (0.1 mm) under the default draft rule (60 deg/mm). `grain run` uses its own --depth × --draft-rule instead.
inline constexpr double kDefaultEjectDraftDeg = 6.0;

/// The stage options these arguments give (work folder and memory left to the caller).
/// Errors: InvalidArgument naming the option.
Result<streaming::LabelOptions> label_options(const LabelArgs& args);

/// "pull direction (x, y, z) by search: reduced depth on A mm² (P %), undercut U mm²; runner-up ...; best axis ...".
std::string describe_pull(const streaming::PullSearchRecord& pull);

}  // namespace grain::tools
