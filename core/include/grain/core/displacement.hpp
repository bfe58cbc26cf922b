// Displacement of a surface vertex by the grain (DESIGN.md §2.5): along its smoothed normal by depth × (h − base),
// with the depth limited where the wall's draft against the ejection direction is too small for it.
#pragma once

#include <optional>
#include <string_view>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Where the grain sits relative to the surface: h = 0 stays on it (Raise: the grain stands out), h = 1 stays on it
/// (Cut: the grain is cut in), or h = 0.5 does (Center).
enum class GrainBase { Raise, Cut, Center };
std::string_view grain_base_name(GrainBase base);
/// Errors: InvalidArgument naming `base` and the accepted names.
Result<GrainBase> parse_grain_base(std::string_view name);
/// The base value b of depth × (h − b): 0, 1 or 0.5.
double grain_base_value(GrainBase base);
/// The texture height a rule keeps on the surface: the base's value, or 1 − it when inverted. A height h then makes
/// the relief depth × (h − this), up to its sign (what several grains are compared and blended by).
double surface_height(GrainBase base, bool invert);

/// The molders' rule of thumb: 1.5° of draft per 0.025 mm of grain depth, in degrees per mm.
inline constexpr double kDefaultDraftDegPerMm = 60.0;

/// How heights become offsets.
struct DisplacementRule {
  double depth_mm = 0.1;  ///< full grain depth, mm; > 0
  GrainBase base = GrainBase::Raise;
  bool invert = false;    ///< use 1 − h: the die is the negative of the grained part
  /// Degrees of draft each mm of depth needs; nullopt turns the draft limit off.
  std::optional<double> draft_deg_per_mm = kDefaultDraftDegPerMm;
  Vec3d eject{0, 0, 1};   ///< ejection direction, unit length
};

/// Errors: InvalidArgument naming `depth_mm` (not finite or ≤ 0), `draft_deg_per_mm` (not finite or ≤ 0) or the
/// ejection direction (not unit length within 1e-6).
Status validate(const DisplacementRule& rule);

/// The draft angle of a surface with normal `normal` against the unit direction `eject`, degrees in [0, 90]:
/// 90° − the angle between them, unsigned (asin |n̂ · d|). 0 on a wall parallel to the ejection, 90 on a face
/// across it. A zero normal has draft 90 (nothing to limit).
double draft_angle_deg(Vec3d normal, Vec3d eject);

/// The depth the rule allows at a vertex of normal `normal`: depth_mm, or draft / draft_deg_per_mm where that is
/// smaller. Continuous in the normal, so a fillet between a face and a wall tapers the depth smoothly.
double allowed_depth_mm(const DisplacementRule& rule, Vec3d normal);

/// One displaced vertex.
struct DisplacedVertex {
  Vec3f position;        ///< p + n̂ × offset, computed in double and rounded once
  float offset_mm = 0;   ///< the signed offset applied along n̂ (0 for a zero normal)
  bool reduced = false;  ///< the draft limit lowered the depth here
  bool element_reduced = false;  ///< it lowered an element's height here (displace_vertex_with_element)
};

/// Moves `position` along the unit direction of `normal` by allowed_depth × (h' − base), h' = invert ? 1 − h : h.
/// A zero (or non-finite) normal leaves the vertex where it is with offset 0. A pure function of its arguments: the
/// same vertex gives the same bits wherever it is computed (watertight output from tiles that share it).
DisplacedVertex displace_vertex(const DisplacementRule& rule, Vec3f position, Vec3f normal, double height);

/// How a quilted element's height (mesh quilting, baked into the displacement) meets the grain's.
enum class ElementBlend {
  Union,  ///< the higher of the two: the element stands out of the grain, which stays between the elements
  Add,    ///< the element on top of the grain: the grain runs over it
};
std::string_view element_blend_name(ElementBlend blend);
/// Errors: InvalidArgument naming `element_blend` and the accepted names.
Result<ElementBlend> parse_element_blend(std::string_view name);

/// displace_vertex() with an element of height `element_mm` (>= 0 mm over the surface; 0 off the elements) there.
/// The element's offset is +element_mm (−element_mm with rule.invert: the die is the part's negative), limited by
/// the draft rule alone (draft / draft_deg_per_mm, not depth_mm: an element is as tall as the swatch makes it), and
/// blended with the grain's offset. Where element_mm is 0 this is displace_vertex() exactly. `weight` (in [0, 1],
/// a mask's: streaming/mask) scales the whole offset; at 0 the vertex stays exactly where it is.
DisplacedVertex displace_vertex_with_element(const DisplacementRule& rule, Vec3f position, Vec3f normal, double height,
                                             double element_mm, ElementBlend blend, double weight = 1.0);

}  // namespace grain
