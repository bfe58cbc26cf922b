// Mesh quilting over a curved surface held in memory (Zhou 2006 §5): patches of the base mesh flattened by the
// conformal map, the planar synthesis in each patch's plane, and the elements embedded in the shell over the base.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "grain/core/conformal_map.hpp"
#include "grain/core/element_quilting.hpp"
#include "grain/core/status.hpp"
#include "grain/core/swatch.hpp"

namespace grain {

struct SurfaceQuiltingOptions {
  double patch_area_mm2 = 0.0;        ///< §5's area limit of a patch; 0 (default): 100 x the element spacing squared
  double max_area_distortion = 0.05;  ///< every patch is shrunk until its triangles are within; > 0
  /// Patches do not grow across edges whose faces turn by more than this (a die's sharp edges: no element may be
  /// bent over one); in (0, 180].
  double crease_angle_deg = 30.0;
  double cell_mm = 0.0;               ///< of the planar synthesis (ElementQuiltingOptions)
  double tolerance = 0.1;
  double normal_weight = 0.5;  ///< of the planar synthesis
  std::uint64_t seed = 1;
  bool deform = false;  ///< of the planar synthesis (ElementQuiltingOptions::deform; patent-claimed, off by default)
  std::function<bool()> is_cancelled{};  ///< asked once per patch
};

/// One element in the shell over the surface.
struct SurfaceElement {
  SwatchElement mesh;                 ///< embedded: every swatch vertex (u, v, h) at h along the base normal
  std::vector<ElementSource> sources; ///< in the plane of its patch (as ElementQuiltingResult gives them)
  std::uint32_t patch = 0;
  /// Embedded bottom area over the swatch element's bottom area, and the embedded height (the largest distance of a
  /// vertex from the base triangles under the element) over the planar height: 1 where the embedding keeps them; the
  /// height falls short where the surface curves tighter than the element is high (the offsets fold).
  double footprint_area_ratio = 1;
  double height_ratio = 1;
};

struct SurfaceQuiltingReport {
  std::uint64_t patches = 0;
  double patch_area_min_mm2 = 0, patch_area_mean_mm2 = 0;
  double max_area_distortion = 0;          ///< the largest of any patch's triangles
  std::uint64_t patch_shrink_steps = 0;
  std::uint64_t planar_elements = 0;       ///< made by the patches' planar syntheses
  std::uint64_t placed = 0;
  std::uint64_t outside_patch = 0;         ///< not wholly over their patch: left to a neighbouring patch
  std::uint64_t collided = 0;              ///< would touch an element of an earlier patch
  std::uint64_t merged = 0;                ///< placed elements that are merges
  double footprint_within_5pct = 0;        ///< fraction of placed elements with |footprint_area_ratio - 1| <= 0.05
  double height_within_5pct = 0;           ///< the same for height_ratio
};

struct SurfaceQuiltingResult {
  std::vector<SurfaceElement> elements;
  SurfaceQuiltingReport report;
};

/// Quilts `swatch`'s elements over `base` (a welded mesh, mm; open or closed). Patches are grown from the first
/// triangle no patch has covered yet, over covered triangles too (so a patch fills the border of those before it) but
/// never across a crease, embedded along normals of the patch's own faces,
/// flattened and shrunk to the distortion bound; each is quilted in its own plane (quilt_elements over the patch's
/// parameter rectangle), and every planar element whose footprint centre and vertices all lie over the patch and whose
/// footprint keeps clear of the elements already placed (mapped into the patch's plane) is embedded.
/// Deterministic at any thread count. Memory: the base mesh's adjacency and normals, the placed elements, and one
/// patch's synthesis at a time.
/// Errors: InvalidArgument (options, an empty base, a swatch of no element); those of grow_patch and quilt_elements;
/// Cancelled.
Result<SurfaceQuiltingResult> quilt_elements_on_surface(const SurfaceMesh& base, const Swatch& swatch,
                                                        const SurfaceQuiltingOptions& options);

}  // namespace grain
