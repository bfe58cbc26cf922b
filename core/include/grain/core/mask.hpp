// Where the grain goes (`--grain-only MASK`, `--no-grain MASK`): masks that select faces of the part by a box, by
// their draft against the pull direction, or by lying on a second mesh (the way a CAD user exports "the A-surface"
// on its own); the grained set they make; and the fade of the depth inside its border.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

enum class MaskKind {
  Box,         ///< "box:X0,Y0,Z0,X1,Y1,Z1": faces whose centroid lies in the box (mm)
  DraftBelow,  ///< "draft-below:DEG": faces whose draft against the pull is under DEG degrees
  Mesh,        ///< a mesh file: faces whose three corners and centroid lie within the tolerance of its surface
  Group,       ///< "group:NAME": faces that lie on the input's faces of group NAME (as Mesh, on those faces)
};

/// The default tolerance of mesh masks, mm: a face of the part lies on the mask mesh when its corners and centroid are
/// this close to it (a CAD export of the same surface at the same tessellation, or a finer one, is within it).
inline constexpr double kDefaultMaskToleranceMm = 0.01;

struct MaskSpec {
  MaskKind kind = MaskKind::Box;
  std::string text;                  ///< as given, for messages and records
  std::array<double, 6> box{};       ///< Box: low corner, high corner
  double draft_deg = 0;              ///< DraftBelow
  std::string mesh_path;             ///< Mesh
  std::string group;                 ///< Group
  /// Mesh and Group masks select faces by a surface (SurfaceProximity).
  bool by_surface() const { return kind == MaskKind::Mesh || kind == MaskKind::Group; }
};

/// "box:X0,Y0,Z0,X1,Y1,Z1" (X0 <= X1 ...), "draft-below:DEG" (0 < DEG <= 90), "group:NAME" (NAME may be empty: the
/// faces before any group), or anything else: a mesh file path.
/// Errors: InvalidArgument naming `option` and what is wrong.
Result<MaskSpec> parse_mask(std::string_view text, const char* option);

/// A grain beside the job's main one (`--grain MASK=TEX:PX:DEPTH`): the faces MASK holds take texture TEX at pixel
/// size PX mm and depth DEPTH mm. PX "file": the pitch the file stores; DEPTH "scan": a scan's measured depth.
struct GrainSpec {
  std::string mask;                ///< parse_mask()'s text
  std::string texture;             ///< a height map file
  double pixel_size_mm = 0;        ///< > 0, or 0: the file's own
  std::optional<double> depth_mm;  ///< > 0, or nullopt: the scan's (X3P) measured depth
};

/// "MASK=TEX:PX:DEPTH": MASK up to the first '=', DEPTH after the last ':', PX after the one before it. Errors:
/// InvalidArgument naming `option` and what is wrong (the mask's own errors included).
Result<GrainSpec> parse_grain_spec(std::string_view text, const char* option);

/// Which triangles lie on a surface: a uniform grid over that surface's triangles, for point-to-surface distance.
/// Memory: about 60 B a triangle.
class SurfaceProximity {
 public:
  /// `tolerance_mm` > 0: the distance within which a point counts as on the surface.
  SurfaceProximity(std::vector<Triangle> triangles, double tolerance_mm);
  /// Whether p lies within the tolerance of any triangle.
  bool near(Vec3d p) const;
  std::size_t triangle_count() const { return triangles_.size(); }

 private:
  std::array<std::int64_t, 3> cell_of(Vec3d p) const;
  static std::uint64_t key(std::array<std::int64_t, 3> c);

  std::vector<Triangle> triangles_;
  double tolerance_ = 0, cell_ = 1;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
};

/// The distance from p to the triangle (a, b, c), mm (exact closest point, degenerate triangles included).
double point_triangle_distance(Vec3d p, Vec3d a, Vec3d b, Vec3d c);

/// The masks of one job and the grained set they make: a face is grained when it is in one of the grain-only masks
/// (or there are none) and in none of the no-grain masks.
class GrainMasks {
 public:
  /// `surfaces[i]` is the proximity index of the i-th by_surface() mask in order of (grain_only, then no_grain).
  GrainMasks(std::vector<MaskSpec> grain_only, std::vector<MaskSpec> no_grain, Vec3d pull,
             std::vector<SurfaceProximity> surfaces);
  /// Whether mask `k` (grain_only first, then no_grain) holds the face.
  bool holds(std::size_t k, const Triangle& t) const;
  /// Whether a face that masks `holds[k]` (one per mask, in order) hold is grained.
  bool grained_by(std::span<const std::uint8_t> holds) const;
  std::size_t mask_count() const { return masks_.size(); }
  const MaskSpec& mask(std::size_t k) const { return masks_[k]; }
  bool is_grain_only(std::size_t k) const { return k < grain_only_; }

 private:
  std::vector<MaskSpec> masks_;
  std::size_t grain_only_ = 0;
  Vec3d pull_;
  std::vector<SurfaceProximity> surfaces_;
  std::vector<int> surface_of_;  // per mask: its index in surfaces_, or -1
};

/// The depth factor at graph distance `distance_mm` from the grained set's border, over a fade of `fade_mm`:
/// smoothstep, 0 at the border, 1 from the fade width on (1 everywhere when fade_mm is 0).
double fade_weight(double distance_mm, double fade_mm);

}  // namespace grain
