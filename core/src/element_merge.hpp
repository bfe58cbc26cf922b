// Private to the element quilting: Zhou 2006 §4.3's merge of two corresponding elements that both reach out of the
// overlap, cut by a graph cut where they differ least and stitched into one closed element.
#pragma once

#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"

namespace grain::element_detail {

/// Merges two overlapping height-field elements (same coordinates; `old_element` already in the output, `new_element`
/// from the patch) into one: their tops are sampled on a pixel grid (`pixels_across` pixels over the smaller
/// element's extent), the pixels both cover are split by the minimum cut of |h_old - h_new| between the pixels next to
/// the old one's own part and those next to the new one's, and the merged top is meshed as a closed height field
/// over the union (vertical walls, flat bottom on z = 0). Errors: InvalidArgument when either is not a height field
/// or their footprints do not meet; those of the cut.
Result<SwatchElement> merge_elements(const SwatchElement& old_element, const SwatchElement& new_element,
                                     int pixels_across = 20);

/// `moving` aligned to `target` for the merge (Zhou 2006 §4.3's alignment, claimed by US 7,800,627; used only with
/// ElementQuiltingOptions::deform): moved and scaled in the plane about its footprint's centre so that centre and the
/// footprint's area become the target's; heights kept. An element without footprint area is returned as it is.
SwatchElement aligned_to(const SwatchElement& moving, const SwatchElement& target);

}  // namespace grain::element_detail
