// seam_excess as JSON and as a line of a command's summary.
#include "seam_report.hpp"

#include <cstdio>
#include <string>

namespace grain::tools {

namespace {

nlohmann::ordered_json optional_number(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
}

std::string figure(const std::optional<double>& v) {
  if (!v) return "none";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", *v);
  return text;
}

}  // namespace

nlohmann::ordered_json seam_excess_json(const streaming::SeamExcess& seam) {
  const streaming::SeamEdgeCounts& c = seam.counts;
  return {{"border", optional_number(seam.border)},
          {"all", optional_number(seam.all)},
          {"interior", optional_number(seam.interior)},
          {"across_grains", optional_number(seam.across_grains)},
          {"within_grain", optional_number(seam.within_grain)},
          {"border_edges", c.border_edges},
          {"border_exceeding", c.border_exceeding},
          {"grain_border_edges", c.grain_border_edges},
          {"grain_border_exceeding", c.grain_border_exceeding},
          {"all_edges", c.all_edges},
          {"all_exceeding", c.all_exceeding},
          {"excluded_crease_edges", c.excluded_crease_edges},
          {"crease_edges", seam.crease_edges},
          {"quantile_table",
           {{"quantile", seam.quantiles.quantile},
            {"step_px", seam.quantiles.step_px},
            {"values", seam.quantiles.values}}}};
}

void print_seam_excess(const streaming::SeamExcess& seam) {
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const streaming::SeamEdgeCounts& c = seam.counts;
  std::printf("  seam_excess: %s at region borders (%llu edges), %s over all edges (%llu; %llu near creases left "
              "out), %s inside regions away from seams (the part's own baseline; 1 = as seamless as the texture)\n",
              figure(seam.border).c_str(), u(c.border_edges), figure(seam.all).c_str(), u(c.all_edges),
              u(c.excluded_crease_edges), figure(seam.interior).c_str());
  if (c.grain_border_edges > 0) {
    std::printf("  seam_excess between grains: %s across grain borders (%llu edges), %s at the other region borders\n",
                figure(seam.across_grains).c_str(), u(c.grain_border_edges), figure(seam.within_grain).c_str());
  }
}

}  // namespace grain::tools
