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
  std::string eject = "0,0,1";
  std::string projection{streaming::projection_rule_name(streaming::kDefaultProjection)};
  double min_region_area_mm2 = streaming::kDefaultMinRegionAreaMm2;
  std::optional<double> max_extent_mm;
};

/// --regions, --max-elongation, --bins, --eject, --projection, --min-region-area and --max-extent (described by `max_extent_help`).
void add_label_options(CLI::App* cmd, LabelArgs& args, const std::string& max_extent_help);

/// The stage options these arguments give (work folder and memory left to the caller).
/// Errors: InvalidArgument naming the option.
Result<streaming::LabelOptions> label_options(const LabelArgs& args);

}  // namespace grain::tools
