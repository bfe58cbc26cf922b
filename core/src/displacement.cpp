// displace_vertex and the draft limit: a few lines of vector arithmetic in double, rounded to float once.
#include "grain/core/displacement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace grain {

std::string_view grain_base_name(GrainBase base) {
  switch (base) {
    case GrainBase::Raise: return "raise";
    case GrainBase::Cut: return "cut";
    case GrainBase::Center: return "center";
  }
  return "raise";
}

Result<GrainBase> parse_grain_base(std::string_view name) {
  for (const GrainBase b : {GrainBase::Raise, GrainBase::Cut, GrainBase::Center}) {
    if (name == grain_base_name(b)) return b;
  }
  std::string message(1, '\'');
  message.append(name).append("' is not one of raise, cut, center");
  return error_in(ErrorCode::InvalidArgument, "`base`", message);
}

double surface_height(GrainBase base, bool invert) {
  return invert ? 1.0 - grain_base_value(base) : grain_base_value(base);
}

double grain_base_value(GrainBase base) {
  switch (base) {
    case GrainBase::Raise: return 0.0;
    case GrainBase::Cut: return 1.0;
    case GrainBase::Center: return 0.5;
  }
  return 0.0;
}

Status validate(const DisplacementRule& rule) {
  if (!std::isfinite(rule.depth_mm) || rule.depth_mm <= 0) {
    return error_in(ErrorCode::InvalidArgument, "`depth_mm`", "must be a positive number of mm");
  }
  if (rule.draft_deg_per_mm && (!std::isfinite(*rule.draft_deg_per_mm) || *rule.draft_deg_per_mm <= 0)) {
    return error_in(ErrorCode::InvalidArgument, "`draft_deg_per_mm`",
                    "must be a positive number of degrees per mm, or off");
  }
  const double length = norm(rule.eject);
  if (!std::isfinite(length) || std::abs(length - 1.0) > 1e-6) {
    return error_in(ErrorCode::InvalidArgument, "ejection direction", "must be a unit vector");
  }
  return {};
}

double draft_angle_deg(Vec3d normal, Vec3d eject) {
  const double length = norm(normal);
  if (!(length > 0) || !std::isfinite(length)) return 90.0;
  const double c = std::min(1.0, std::abs(dot(normal, eject)) / length);
  return std::asin(c) * (180.0 / std::numbers::pi);
}

double allowed_depth_mm(const DisplacementRule& rule, Vec3d normal) {
  if (!rule.draft_deg_per_mm) return rule.depth_mm;
  return std::min(rule.depth_mm, draft_angle_deg(normal, rule.eject) / *rule.draft_deg_per_mm);
}

DisplacedVertex displace_vertex(const DisplacementRule& rule, Vec3f position, Vec3f normal, double height) {
  return displace_vertex_with_element(rule, position, normal, height, 0.0, ElementBlend::Union);
}

std::string_view element_blend_name(ElementBlend blend) { return blend == ElementBlend::Add ? "add" : "union"; }

Result<ElementBlend> parse_element_blend(std::string_view name) {
  for (const ElementBlend b : {ElementBlend::Union, ElementBlend::Add}) {
    if (name == element_blend_name(b)) return b;
  }
  std::string message(1, '\'');
  message.append(name).append("' is not one of union, add");
  return error_in(ErrorCode::InvalidArgument, "`element_blend`", message);
}

DisplacedVertex displace_vertex_with_element(const DisplacementRule& rule, Vec3f position, Vec3f normal, double height,
                                             double element_mm, ElementBlend blend, double weight) {
  const Vec3d n = normalized(vec_cast<double>(normal));
  if (!(norm(n) > 0) || !std::isfinite(n.x + n.y + n.z)) return {position, 0.0f, false};
  const double depth = allowed_depth_mm(rule, n);
  const double h = rule.invert ? 1.0 - height : height;
  double offset = depth * (h - grain_base_value(rule.base));
  bool element_reduced = false;
  if (element_mm > 0) {
    const double allowed = rule.draft_deg_per_mm ? draft_angle_deg(n, rule.eject) / *rule.draft_deg_per_mm
                                                 : std::numeric_limits<double>::infinity();
    element_reduced = allowed < element_mm;
    const double element = std::min(element_mm, allowed) * (rule.invert ? -1.0 : 1.0);
    if (blend == ElementBlend::Add) {
      offset += element;
    } else {
      offset = rule.invert ? std::min(offset, element) : std::max(offset, element);
    }
  }
  if (weight < 1) {
    if (!(weight > 0)) return {position, 0.0f, false, false};
    offset *= weight;
  }
  const Vec3d moved = vec_cast<double>(position) + n * offset;
  return {vec_cast<float>(moved), static_cast<float>(offset), depth < rule.depth_mm || element_reduced,
          element_reduced};
}

}  // namespace grain
