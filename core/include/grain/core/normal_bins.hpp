// Bins on the Gaussian sphere relative to the ejection direction (Miura 2011 §4.1): the polar-cap latitude/longitude
// scheme and HEALPix (Górski et al. 2005), each bin's centre and angular radius, the elongation of eq. 4.1, and the
// one global rule for longitude zero and for in-plane projection axes.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

enum class BinScheme { LatLong, Healpix };

/// A bin scheme as text names it: "latlong:NLATxNLON" or "healpix:NSIDE".
struct BinSpec {
  BinScheme scheme = BinScheme::LatLong;
  std::uint32_t latitudes = 12;   ///< LatLong: NLAT, the cap and every band are 90°/NLAT wide
  std::uint32_t longitudes = 12;  ///< LatLong: NLON cells per band
  std::uint32_t nside = 0;        ///< Healpix: 12·NSIDE² bins
  friend bool operator==(const BinSpec&, const BinSpec&) = default;
};

/// Limits of the schemes. NLAT >= 2 keeps the cap under a hemisphere; NLON >= 3 keeps every lat/long cell inside an
/// open hemisphere around its centre (finite elongation bound). The upper limits keep bins wider than ~0.1°.
inline constexpr std::uint32_t kMinLatitudes = 2;
inline constexpr std::uint32_t kMaxLatitudes = 900;
inline constexpr std::uint32_t kMinLongitudes = 3;
inline constexpr std::uint32_t kMaxLongitudes = 3600;
inline constexpr std::uint32_t kMaxHealpixNside = 1024;

/// Parses "latlong:4x8" or "healpix:16" (case-sensitive). Errors: InvalidArgument naming `bins`, the text and the
/// accepted form or range.
Result<BinSpec> parse_bin_spec(std::string_view text);
/// The text parse_bin_spec() reads back ("latlong:12x12", "healpix:8").
std::string bin_spec_name(const BinSpec& spec);

/// The frame of the Gaussian sphere: `pole` the unit ejection direction, `x` and `y` complete a right-handed
/// orthonormal frame. Global rule: x = normalize(r - (r·pole) pole) with r = +X, or r = +Y when |pole.x| > 0.9;
/// y = pole × x. Longitude is measured from x towards y. For the default pole +Z: x = +X, y = +Y.
struct SphereFrame {
  Vec3d pole{0, 0, 1};
  Vec3d x{1, 0, 0};
  Vec3d y{0, 1, 0};
};
/// Errors: InvalidArgument naming `eject` when `eject` is zero or not finite.
Result<SphereFrame> make_sphere_frame(Vec3d eject);

/// |n·r| above which the in-plane axes rule falls back to the second reference axis (25.8°).
inline constexpr double kAxisFallbackCos = 0.9;

/// In-plane axes of a projection plane with unit normal n, by one rule for every region, so the grain keeps its
/// direction from region to region: u = normalize(r - (r·n) n) with r = frame.x, or r = frame.y when
/// |n·frame.x| > kAxisFallbackCos (walls facing ±x turn the grain by 90° there: no rule avoids a turn somewhere on
/// a sphere); v = n × u. (u, v, n) is right-handed and orthonormal.
struct PlaneAxes {
  Vec3d u;
  Vec3d v;
};
PlaneAxes plane_axes(const SphereFrame& frame, Vec3d normal);

/// Miura 2011 eq. 4.1, one direction: (1/cos θ - 1)·100 %, θ the angle between a triangle's normal and the
/// projection direction; +infinity for θ >= 90° (the projection folds there).
double elongation_percent(double angle_rad);
/// Both directions: elongation_percent(θ)·√2 (eq. 4.1).
double elongation2_percent(double angle_rad);

/// The angle between two unit vectors in [0, π], accurate near 0 and π (atan2 of |a×b| and a·b).
double angle_between(Vec3d a, Vec3d b);

/// A bin scheme on the sphere around a frame's pole.
///
/// LatLong NLATxNLON, with w = 90°/NLAT and θ the angle from the pole:
///  - bin 0, the polar cap, θ < w; centre the pole, angular radius w;
///  - bands k = 1 .. 2·NLAT-2 (θ in [k·w, (k+1)·w)), each cut into NLON cells of longitude [j, j+1)·360°/NLON:
///    bin 1 + (k-1)·NLON + j. Past the equator the bands go on over the undercuts;
///  - the bottom cap θ >= (2·NLAT-1)·w, the last bin; centre -pole, radius w.
///  A cell's centre is on its central meridian at the colatitude that minimises the largest angle to the cell (the
///  smallest cap around the cell has its centre there by symmetry; the search is kept inside the cell). Its angular
///  radius is exact: for a centre on the central meridian the farthest point of the cell is a corner.
/// Healpix NSIDE: the HEALPix equal-area pixels (Górski et al. 2005) with the north pole on the frame's pole and
///  φ = 0 on frame.x, 12·NSIDE² bins. Numbering (not HEALPix's RING or NESTED): base pixel f (0-3 north, 4-7
///  equator, 8-11 south, each from φ = 0 eastwards), then NSIDE² pixels as i·NSIDE + j with i counted towards
///  the north-east and j towards the north-west edge of the base pixel. Centre: the HEALPix pixel centre; radius:
///  the largest angle to 256 points on each of the pixel's four edges plus the largest gap between neighbouring
///  samples (conservative).
///
/// Threads: const members are thread-safe. Memory: O(1); centres and radii are computed on demand.
class NormalBins {
 public:
  /// Errors: those of make_sphere_frame(); InvalidArgument naming `bins` for counts out of range.
  static Result<NormalBins> create(const BinSpec& spec, Vec3d eject);

  const BinSpec& spec() const { return spec_; }
  const SphereFrame& frame() const { return frame_; }
  std::uint32_t bin_count() const;

  /// The bin of direction `d` (any non-zero finite vector; it need not be unit). Every direction lands in exactly
  /// one bin; boundaries go to the bin above in colatitude / longitude (the floor of the coordinate).
  std::uint32_t bin_of(Vec3d d) const;
  /// The bin's centre direction (unit); bin_of(centre(b)) == b.
  Vec3d centre(std::uint32_t bin) const;
  /// θ_bin: the largest angle between centre(b) and any direction of bin b, radians (an upper bound for Healpix).
  double max_angle_rad(std::uint32_t bin) const;
  /// True for the LatLong polar caps (bin 0 and the bottom cap): the bins whose centre is their symmetry axis.
  bool is_cap(std::uint32_t bin) const;

 private:
  NormalBins(const BinSpec& spec, const SphereFrame& frame) : spec_(spec), frame_(frame) {}
  Vec3d to_world(double cos_theta, double sin_theta, double phi) const;

  BinSpec spec_;
  SphereFrame frame_;
};

}  // namespace grain
