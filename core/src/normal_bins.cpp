// The Gaussian-sphere bin schemes (Miura 2011 §4.1; HEALPix after Górski et al. 2005, ApJ 622:759, §4 and the
// projection of Calabretta & Roukema 2007), their centres and radii, and the elongation formulas (eq. 4.1).
#include "grain/core/normal_bins.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

namespace grain {

namespace {

constexpr double kPi = std::numbers::pi;

Error bad_bins(std::string_view text, std::string_view why) {
  std::string message = "'";
  message.append(text).append("' ").append(why);
  message.append(" (expected latlong:NLATxNLON with NLAT in 2..").append(std::to_string(kMaxLatitudes));
  message.append(" and NLON in 3..").append(std::to_string(kMaxLongitudes));
  message.append(", or healpix:NSIDE with NSIDE in 1..").append(std::to_string(kMaxHealpixNside)).append(")");
  return error_in(ErrorCode::InvalidArgument, "`bins`", message);
}

// A whole decimal number filling `text`, or nullopt.
std::optional<std::uint32_t> parse_count(std::string_view text) {
  if (text.empty() || text.size() > 9) return std::nullopt;
  std::uint32_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// ---- HEALPix through its plane projection ----
//
// The HEALPix projection (Calabretta & Roukema 2007, the equal-area map behind Górski et al. 2005's pixels) in
// units of π/4: X = φ/(π/4) in [0, 8), Y in [-2, 2]. Equatorial zone |z| <= 2/3: X = φ, Y = 1.5 z. Polar zones:
// σ = sqrt(3 (1 - |z|)), X = Xc + (φ - Xc) σ with Xc = 2k + 1 the centre of the facet k = floor(φ/(π/2)),
// Y = ±(2 - σ). The twelve base pixels are the squares |X - Xc| + |Y - Yc| <= 1 centred at (2k+1, 1) (north),
// (2k, 0) (equator) and (2k+1, -1) (south); HEALPix divides each into NSIDE x NSIDE equal squares along its edges,
// and the projection is equal-area, so all pixels have the area 4π / (12 NSIDE²).
struct PlanePoint {
  std::uint32_t face = 0;
  double p = 0;  // in [0, 1] towards the north-east edge of the base pixel
  double q = 0;  // in [0, 1] towards the north-west edge
};

struct FaceCentre {
  double x, y;
};

FaceCentre face_centre(std::uint32_t face) {
  const double k = static_cast<double>(face % 4);
  if (face < 4) return {2 * k + 1, 1};
  if (face < 8) return {2 * k, 0};
  return {2 * k + 1, -1};
}

PlanePoint healpix_plane_point(double z, double sin_theta, double phi) {
  const double tt = phi / (kPi / 2);  // [0, 4)
  const double abs_z = std::abs(z);
  double x = 0, y = 0;
  std::uint32_t face = 0;
  if (abs_z <= 2.0 / 3.0) {
    x = 2 * tt;
    y = 1.5 * z;
    const double m = std::floor(x / 2 + 0.5);  // nearest equatorial centre 2m, m in 0..4
    const double dx = x - 2 * m;
    if (std::abs(dx) + std::abs(y) <= 1.0) {
      face = 4 + static_cast<std::uint32_t>(m) % 4;
    } else {
      const std::uint32_t k = std::min<std::uint32_t>(3, static_cast<std::uint32_t>(std::floor(x / 2)));
      face = (y > 0 ? 0u : 8u) + k;
    }
  } else {
    // 1 - |z| from sin θ: no cancellation near the poles.
    const double one_minus = sin_theta * sin_theta / (1 + abs_z);
    const double sigma = std::sqrt(3 * one_minus);
    const std::uint32_t k = std::min<std::uint32_t>(3, static_cast<std::uint32_t>(std::floor(tt)));
    const double xc = 2.0 * k + 1;
    x = xc + (2 * tt - xc) * sigma;
    y = (z > 0 ? 1 : -1) * (2 - sigma);
    face = (z > 0 ? 0u : 8u) + k;
  }
  const FaceCentre c = face_centre(face);
  double dx = x - c.x;
  if (dx > 4) dx -= 8;  // face 4 straddles φ = 0
  const double dy = y - c.y;
  return {face, (dx + dy + 1) / 2, (dy - dx + 1) / 2};
}

struct SphereCoords {
  double cos_theta, sin_theta, phi;
};

// The inverse projection of point (p, q) of base pixel `face`.
SphereCoords healpix_sphere_point(std::uint32_t face, double p, double q) {
  const FaceCentre c = face_centre(face);
  const double x = c.x + (p - q);
  const double y = c.y + (p + q - 1);
  if (std::abs(y) <= 1.0) {
    const double z = y / 1.5;
    return {z, std::sqrt((1 - z) * (1 + z)), x * (kPi / 4)};
  }
  const double sigma = 2 - std::abs(y);
  const double one_minus = sigma * sigma / 3;  // 1 - |z|
  const double xc = 2.0 * (face % 4) + 1;
  const double phi_x = sigma > 0 ? xc + (x - xc) / sigma : xc;
  return {(y > 0 ? 1 : -1) * (1 - one_minus), std::sqrt(one_minus * (2 - one_minus)), phi_x * (kPi / 4)};
}

constexpr int kHealpixEdgeSamples = 256;

}  // namespace

Result<BinSpec> parse_bin_spec(std::string_view text) {
  BinSpec spec;
  if (text.rfind("latlong:", 0) == 0) {
    const std::string_view dims = text.substr(8);
    const std::size_t x = dims.find('x');
    if (x == std::string_view::npos) return bad_bins(text, "lacks the 'x' between NLAT and NLON");
    const auto lat = parse_count(dims.substr(0, x));
    const auto lon = parse_count(dims.substr(x + 1));
    if (!lat || !lon) return bad_bins(text, "does not give two whole numbers");
    if (*lat < kMinLatitudes || *lat > kMaxLatitudes) return bad_bins(text, "has NLAT out of range");
    if (*lon < kMinLongitudes || *lon > kMaxLongitudes) return bad_bins(text, "has NLON out of range");
    spec.scheme = BinScheme::LatLong;
    spec.latitudes = *lat;
    spec.longitudes = *lon;
    return spec;
  }
  if (text.rfind("healpix:", 0) == 0) {
    const auto nside = parse_count(text.substr(8));
    if (!nside) return bad_bins(text, "does not give a whole number");
    if (*nside < 1 || *nside > kMaxHealpixNside) return bad_bins(text, "has NSIDE out of range");
    spec.scheme = BinScheme::Healpix;
    spec.latitudes = 0;
    spec.longitudes = 0;
    spec.nside = *nside;
    return spec;
  }
  return bad_bins(text, "names no bin scheme");
}

std::string bin_spec_name(const BinSpec& spec) {
  if (spec.scheme == BinScheme::Healpix) return "healpix:" + std::to_string(spec.nside);
  return "latlong:" + std::to_string(spec.latitudes) + "x" + std::to_string(spec.longitudes);
}

Result<SphereFrame> make_sphere_frame(Vec3d eject) {
  const double length = norm(eject);
  if (!std::isfinite(length) || !(length > 0)) {
    return error_in(ErrorCode::InvalidArgument, "`eject`", "must be a finite non-zero direction X,Y,Z");
  }
  SphereFrame f;
  f.pole = eject / length;
  const Vec3d r = std::abs(f.pole.x) > kAxisFallbackCos ? Vec3d{0, 1, 0} : Vec3d{1, 0, 0};
  f.x = normalized(r - f.pole * dot(r, f.pole));
  f.y = cross(f.pole, f.x);
  return f;
}

PlaneAxes plane_axes(const SphereFrame& frame, Vec3d normal) {
  const Vec3d r = std::abs(dot(normal, frame.x)) > kAxisFallbackCos ? frame.y : frame.x;
  PlaneAxes axes;
  axes.u = normalized(r - normal * dot(r, normal));
  axes.v = cross(normal, axes.u);
  return axes;
}

double elongation_percent(double angle_rad) {
  if (!(angle_rad < kPi / 2)) return std::numeric_limits<double>::infinity();
  return (1 / std::cos(angle_rad) - 1) * 100;
}

double elongation2_percent(double angle_rad) { return elongation_percent(angle_rad) * std::numbers::sqrt2; }

double angle_between(Vec3d a, Vec3d b) { return std::atan2(norm(cross(a, b)), dot(a, b)); }

Result<NormalBins> NormalBins::create(const BinSpec& spec, Vec3d eject) {
  auto frame = make_sphere_frame(eject);
  GRAIN_TRY(frame);
  auto checked = parse_bin_spec(bin_spec_name(spec));  // one place for the ranges
  GRAIN_TRY(checked);
  return NormalBins(checked.value(), frame.value());
}

std::uint32_t NormalBins::bin_count() const {
  if (spec_.scheme == BinScheme::Healpix) return 12 * spec_.nside * spec_.nside;
  return 2 + (2 * spec_.latitudes - 2) * spec_.longitudes;
}

Vec3d NormalBins::to_world(double cos_theta, double sin_theta, double phi) const {
  return frame_.x * (sin_theta * std::cos(phi)) + frame_.y * (sin_theta * std::sin(phi)) + frame_.pole * cos_theta;
}

std::uint32_t NormalBins::bin_of(Vec3d d) const {
  const double lz = dot(d, frame_.pole), lx = dot(d, frame_.x), ly = dot(d, frame_.y);
  const double r = std::hypot(lx, ly);
  double phi = std::atan2(ly, lx);
  if (phi < 0) phi += 2 * kPi;
  if (phi >= 2 * kPi) phi = 0;  // -tiny + 2π rounds up to 2π
  if (spec_.scheme == BinScheme::Healpix) {
    const double length = std::hypot(r, lz);
    const PlanePoint pp = healpix_plane_point(lz / length, r / length, phi);
    const double n = spec_.nside;
    const auto cell = [&](double t) {
      return static_cast<std::uint32_t>(std::clamp(std::floor(t * n), 0.0, n - 1));
    };
    return pp.face * spec_.nside * spec_.nside + cell(pp.p) * spec_.nside + cell(pp.q);
  }
  const double width = (kPi / 2) / spec_.latitudes;
  const std::uint32_t last_band = 2 * spec_.latitudes - 1;
  const std::uint32_t band =
      static_cast<std::uint32_t>(std::clamp(std::floor(std::atan2(r, lz) / width), 0.0, double(last_band)));
  if (band == 0) return 0;
  if (band == last_band) return bin_count() - 1;
  const double step = 2 * kPi / spec_.longitudes;
  const std::uint32_t column =
      static_cast<std::uint32_t>(std::clamp(std::floor(phi / step), 0.0, double(spec_.longitudes - 1)));
  return 1 + (band - 1) * spec_.longitudes + column;
}

bool NormalBins::is_cap(std::uint32_t bin) const {
  return spec_.scheme == BinScheme::LatLong && (bin == 0 || bin == bin_count() - 1);
}

namespace {

// A lat/long cell: colatitudes [theta1, theta2), longitudes centred on phi_c with half-width half_phi.
struct LatLongCell {
  double theta1, theta2, phi_c, half_phi;
};

LatLongCell latlong_cell(const BinSpec& spec, std::uint32_t bin) {
  const double width = (kPi / 2) / spec.latitudes;
  const double step = 2 * kPi / spec.longitudes;
  const std::uint32_t band = 1 + (bin - 1) / spec.longitudes;
  const std::uint32_t column = (bin - 1) % spec.longitudes;
  return {band * width, (band + 1) * width, (column + 0.5) * step, step / 2};
}

}  // namespace

Vec3d NormalBins::centre(std::uint32_t bin) const {
  GRAIN_ASSERT(bin < bin_count());
  if (spec_.scheme == BinScheme::Healpix) {
    const std::uint32_t n2 = spec_.nside * spec_.nside;
    const double n = spec_.nside;
    const std::uint32_t in_face = bin % n2;
    const SphereCoords s =
        healpix_sphere_point(bin / n2, (in_face / spec_.nside + 0.5) / n, (in_face % spec_.nside + 0.5) / n);
    return to_world(s.cos_theta, s.sin_theta, s.phi);
  }
  if (bin == 0) return frame_.pole;
  if (bin == bin_count() - 1) return frame_.pole * -1.0;
  const LatLongCell c = latlong_cell(spec_, bin);
  const auto at = [&](double theta, double dphi) { return to_world(std::cos(theta), std::sin(theta), c.phi_c + dphi); };
  // The largest angle from (theta, phi_c) to the cell is its angle to the top or the bottom corner: the max of
  // two functions unimodal along the meridian, so a ternary search finds the minimax colatitude. The search stays
  // a hair inside the cell so that the centre bins back into it.
  const auto worst = [&](double theta) {
    const Vec3d p = at(theta, 0);
    return std::max(angle_between(p, at(c.theta1, c.half_phi)), angle_between(p, at(c.theta2, c.half_phi)));
  };
  const double margin = 1e-9 * (c.theta2 - c.theta1);
  double lo = c.theta1 + margin, hi = c.theta2 - margin;
  for (int i = 0; i < 200 && hi - lo > 1e-15; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (worst(m1) <= worst(m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return at((lo + hi) / 2, 0);
}

double NormalBins::max_angle_rad(std::uint32_t bin) const {
  GRAIN_ASSERT(bin < bin_count());
  const Vec3d c = centre(bin);
  if (spec_.scheme == BinScheme::Healpix) {
    const std::uint32_t n2 = spec_.nside * spec_.nside;
    const double n = spec_.nside;
    const std::uint32_t face = bin / n2, in_face = bin % n2;
    const double p0 = (in_face / spec_.nside) / n, q0 = (in_face % spec_.nside) / n, h = 1 / n;
    // The four edges, walked around the pixel: (p0,q0) -> (p0+h,q0) -> (p0+h,q0+h) -> (p0,q0+h) -> back.
    const std::array<std::array<double, 4>, 4> edges{{{p0, q0, h, 0}, {p0 + h, q0, 0, h}, {p0 + h, q0 + h, -h, 0},
                                                       {p0, q0 + h, 0, -h}}};
    double worst = 0, gap = 0;
    for (const auto& e : edges) {
      Vec3d previous{};
      for (int i = 0; i <= kHealpixEdgeSamples; ++i) {
        const double t = static_cast<double>(i) / kHealpixEdgeSamples;
        const SphereCoords s = healpix_sphere_point(face, e[0] + e[2] * t, e[1] + e[3] * t);
        const Vec3d d = to_world(s.cos_theta, s.sin_theta, s.phi);
        worst = std::max(worst, angle_between(c, d));
        if (i > 0) gap = std::max(gap, angle_between(previous, d));
        previous = d;
      }
    }
    return worst + gap;
  }
  const double width = (kPi / 2) / spec_.latitudes;
  if (is_cap(bin)) return width;
  const LatLongCell cell = latlong_cell(spec_, bin);
  double worst = 0;
  for (const double theta : {cell.theta1, cell.theta2}) {
    for (const double dphi : {-cell.half_phi, cell.half_phi}) {
      worst = std::max(worst, angle_between(c, to_world(std::cos(theta), std::sin(theta), cell.phi_c + dphi)));
    }
  }
  return worst;
}

}  // namespace grain
