// The seam_excess figures of an apply (streaming/apply.hpp) as the commands print them and as the run report
// gives them.
#pragma once

#include <nlohmann/json.hpp>

#include "grain/streaming/apply.hpp"

namespace grain::tools {

/// {border, all (null for an empty set), the edge counts, crease_edges, quantile_table {quantile, step_px,
/// values}}.
nlohmann::ordered_json seam_excess_json(const streaming::SeamExcess& seam);
/// One line on stdout: "  seam_excess: B at region borders (N edges), A over all edges (M; K near creases left
/// out)".
void print_seam_excess(const streaming::SeamExcess& seam);

}  // namespace grain::tools
