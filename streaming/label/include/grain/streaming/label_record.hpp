// The label parameters as JSON: the same keys at the top of DIR/tiles/regions.json and under "label" in plan.json.
#pragma once

#include <string>

#include "grain/streaming/label.hpp"
#include "grain/streaming/records.hpp"

namespace grain::streaming {

/// Adds the keys of `p` to the object `j`, in a fixed order.
void add_label_parameters_json(detail::ordered_json& j, const LabelParameters& p);

/// Reads the keys add_label_parameters_json() writes from the object `j`, whose path in the file is `at` ("" at the
/// top). Errors: Malformed naming the file and the key.
Result<LabelParameters> read_label_parameters(const detail::JsonReader& in, const detail::ordered_json& j,
                                              const std::string& at);

}  // namespace grain::streaming
