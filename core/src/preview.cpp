// The preview rasterizer: camera frame, exact fixed-point coverage, z-buffer, Lambert shading, overlay resolve.
#include "grain/core/preview.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <new>

namespace grain {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kLightOffViewRad = 45.0 * kPi / 180.0;  // rakes enough for 0.05 mm relief to show
constexpr double kAmbient = 0.10;
constexpr double kBorderDepthPixels = 4.0;  // neighbours farther apart than this in depth are a silhouette
constexpr std::int64_t kSubpixel = 256;     // corners snap to 1/256 px: exact integer edge functions
constexpr double kGuardPx = 1048576.0;      // 2^20: keeps the fixed-point products below 2^60
constexpr float kUncovered = -std::numeric_limits<float>::infinity();

constexpr std::array<std::uint8_t, 3> kBackground{221, 227, 235};
constexpr std::array<std::uint8_t, 3> kBorder{170, 16, 16};
constexpr std::array<std::uint8_t, 3> kSeamTint{30, 100, 230};
constexpr std::array<std::uint8_t, 3> kHeldTint{40, 170, 70};
constexpr std::array<std::uint8_t, 3> kFadeTint{235, 165, 30};
constexpr int kSeamTintFifths = 2;  // 40% tint, 60% shading

Error invalid(const char* reason) { return error_in(ErrorCode::InvalidArgument, "preview", reason); }

bool is_finite(Vec3d v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Screen right and up for the Eject view: +y of the world projected onto the view plane (+z when eject is near y),
// so the eject direction alone fixes which way round the part comes out.
void eject_plane_axes(Vec3d eject, Vec3d* right, Vec3d* up) {
  const Vec3d reference = std::abs(eject.y) <= 0.9 ? Vec3d{0, 1, 0} : Vec3d{0, 0, 1};
  *right = normalized(cross(reference, eject));
  *up = cross(eject, *right);
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && (a < 0) != (b < 0)) ? q - 1 : q;
}
std::int64_t ceil_div(std::int64_t a, std::int64_t b) { return -floor_div(-a, b); }

struct FixedPoint {
  std::int64_t x = 0, y = 0;  // 1/kSubpixel px, y down
};

// Twice the signed area of (a, b, q) in fixed units: > 0 when q is on the inner side of a -> b for a triangle of
// positive area.
std::int64_t edge_value(FixedPoint a, FixedPoint b, FixedPoint q) {
  return (b.x - a.x) * (q.y - a.y) - (b.y - a.y) * (q.x - a.x);
}

// Half-open edge rule: a pixel centre exactly on an edge belongs to the triangle on one side only. An edge shared by
// two triangles runs in opposite directions in them, and exactly one of a direction and its reverse passes this test.
std::int64_t edge_bias(FixedPoint a, FixedPoint b) {
  const std::int64_t dx = b.x - a.x, dy = b.y - a.y;
  const bool owns_points_on_edge = dy < 0 || (dy == 0 && dx > 0);
  return owns_points_on_edge ? 0 : 1;  // covered iff edge_value >= bias
}

// A triangle in screen space: corners in fixed point, depths toward the camera in mm.
struct ScreenTriangle {
  std::array<FixedPoint, 3> p;
  std::array<double, 3> z;
};

// Calls write(x, y, depth) for every pixel whose centre the triangle covers (the half-open rule on its edges), with
// the depth interpolated there; returns whether there was any. Zero-area triangles cover nothing.
template <class Write>
bool cover_pixel_centres(ScreenTriangle t, std::int32_t width, std::int32_t height, Write&& write) {
  std::int64_t area2 = edge_value(t.p[0], t.p[1], t.p[2]);
  if (area2 == 0) return false;
  if (area2 < 0) {
    std::swap(t.p[1], t.p[2]);
    std::swap(t.z[1], t.z[2]);
    area2 = -area2;
  }
  const std::array<FixedPoint, 3>& p = t.p;
  // The pixels whose centres, at (i + 1/2) px, lie in the bounding box.
  const std::int64_t half = kSubpixel / 2;
  const auto first_centre = [&](std::int64_t lo) { return std::max<std::int64_t>(0, ceil_div(lo - half, kSubpixel)); };
  const auto last_centre = [&](std::int64_t hi, std::int32_t size) {
    return std::min<std::int64_t>(size - 1, floor_div(hi - half, kSubpixel));
  };
  const std::int64_t x0 = first_centre(std::min({p[0].x, p[1].x, p[2].x}));
  const std::int64_t x1 = last_centre(std::max({p[0].x, p[1].x, p[2].x}), width);
  const std::int64_t y0 = first_centre(std::min({p[0].y, p[1].y, p[2].y}));
  const std::int64_t y1 = last_centre(std::max({p[0].y, p[1].y, p[2].y}), height);
  const std::array<std::int64_t, 3> bias{edge_bias(p[1], p[2]), edge_bias(p[2], p[0]), edge_bias(p[0], p[1])};
  // Weights of corners 0, 1, 2 are the edge values opposite them, stepped exactly along a row.
  const std::array<std::int64_t, 3> step{-(p[2].y - p[1].y) * kSubpixel, -(p[0].y - p[2].y) * kSubpixel,
                                         -(p[1].y - p[0].y) * kSubpixel};
  const double inv_area2 = 1.0 / static_cast<double>(area2);
  bool covered_any = false;
  for (std::int64_t y = y0; y <= y1; ++y) {
    const FixedPoint start{x0 * kSubpixel + half, y * kSubpixel + half};
    std::array<std::int64_t, 3> w{edge_value(p[1], p[2], start), edge_value(p[2], p[0], start),
                                  edge_value(p[0], p[1], start)};
    for (std::int64_t x = x0; x <= x1; ++x) {
      if (w[0] >= bias[0] && w[1] >= bias[1] && w[2] >= bias[2]) {
        covered_any = true;
        const double weighted = static_cast<double>(w[0]) * t.z[0] + static_cast<double>(w[1]) * t.z[1] +
                                static_cast<double>(w[2]) * t.z[2];
        write(x, y, weighted * inv_area2);
      }
      for (int k = 0; k < 3; ++k) w[k] += step[k];
    }
  }
  return covered_any;
}

std::uint8_t blend_fifths(int shade, int tint) {
  return static_cast<std::uint8_t>((shade * (5 - kSeamTintFifths) + tint * kSeamTintFifths + 2) / 5);
}

}  // namespace

PreviewRenderer::Frame PreviewRenderer::make_frame(const PreviewOptions& options) {
  const Vec3d eject = normalized(options.eject);
  Frame f;
  eject_plane_axes(eject, &f.right, &f.up);
  if (options.view == PreviewView::Iso) {
    const double elevation = std::atan(1.0 / std::sqrt(2.0));
    const Vec3d azimuth = normalized(f.right + f.up);
    f.toward_camera = normalized(azimuth * std::cos(elevation) + eject * std::sin(elevation));
    f.up = normalized(eject - f.toward_camera * dot(eject, f.toward_camera));  // eject points up the picture
  } else {
    f.toward_camera = eject;
  }
  f.right = cross(f.up, f.toward_camera);
  f.light = normalized(f.toward_camera * std::cos(kLightOffViewRad) +
                       normalized(f.up - f.right) * std::sin(kLightOffViewRad));  // from the upper left
  return f;
}

Result<PreviewRenderer> PreviewRenderer::create(const PreviewOptions& options, Vec3d bounds_min, Vec3d bounds_max) {
  if (options.width_px < PreviewOptions::kMinWidthPx || options.width_px > PreviewOptions::kMaxWidthPx) {
    return invalid("image width must be in [16, 16384] pixels");
  }
  const double eject_length = norm(options.eject);
  if (!is_finite(options.eject) || !std::isfinite(eject_length) || !(eject_length > 0.0)) {
    return invalid("eject direction must be finite and non-zero");
  }
  if (!is_finite(bounds_min) || !is_finite(bounds_max)) return invalid("bounds must be finite");
  if (bounds_min.x > bounds_max.x || bounds_min.y > bounds_max.y || bounds_min.z > bounds_max.z) {
    return invalid("bounds are empty (min > max)");
  }

  PreviewRenderer r;
  r.options_ = options;
  r.frame_ = make_frame(options);
  const Frame& f = r.frame_;

  // The box's corners in view coordinates.
  Vec3d lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
           std::numeric_limits<double>::infinity()};
  Vec3d hi = lo * -1.0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3d p{(corner & 1) ? bounds_max.x : bounds_min.x, (corner & 2) ? bounds_max.y : bounds_min.y,
                  (corner & 4) ? bounds_max.z : bounds_min.z};
    const Vec3d view{dot(p, f.right), dot(p, f.up), dot(p, f.toward_camera)};
    lo = component_min(lo, view);
    hi = component_max(hi, view);
  }
  const double extent_x = hi.x - lo.x, extent_y = hi.y - lo.y;
  if (!(extent_x > 0.0 || extent_y > 0.0)) return invalid("bounds project to a single point");

  const std::int32_t width = options.width_px;
  const std::int32_t margin = width / 64;
  const std::int32_t max_height = PreviewOptions::kMaxAspect * width;
  const double inf = std::numeric_limits<double>::infinity();
  const double scale_for_width = extent_x > 0.0 ? (width - 2 * margin) / extent_x : inf;
  const double scale_for_height = extent_y > 0.0 ? (max_height - 2 * margin) / extent_y : inf;
  const double scale = std::min(scale_for_width, scale_for_height);
  const double content_height = std::ceil(extent_y * scale * (1.0 - 1e-12));
  r.width_ = width;
  r.height_ = std::clamp(static_cast<std::int32_t>(content_height) + 2 * margin, 1, max_height);
  r.pixels_per_mm_ = scale;
  // Content centred both ways: x right from the box's left side, y down from its top.
  r.origin_x_px_ = (width - extent_x * scale) / 2.0 - lo.x * scale;
  r.origin_y_px_ = (r.height_ - extent_y * scale) / 2.0 + hi.y * scale;
  r.depth_origin_mm_ = (lo.z + hi.z) / 2.0;

  const std::size_t pixels = static_cast<std::size_t>(r.width_) * static_cast<std::size_t>(r.height_);
  try {
    r.depth_.assign(pixels, kUncovered);
    r.shade_.assign(pixels, 0);
    if (options.overlay) r.region_.assign(pixels, kNoRegion);
    if (options.overlay || options.mask_overlay) r.seam_.assign(pixels, 0);
  } catch (const std::bad_alloc&) {
    return error_in(ErrorCode::TooLarge, "preview", "cannot allocate the pixel buffers");
  }
  return r;
}

void PreviewRenderer::draw(std::span<const Triangle> triangles, std::span<const std::uint32_t> regions,
                           std::span<const std::uint8_t> marks) {
  GRAIN_ASSERT(regions.empty() || regions.size() == triangles.size());
  GRAIN_ASSERT(marks.empty() || marks.size() == triangles.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    draw_one(triangles[i], regions.empty() ? kNoRegion : regions[i], marks.empty() ? std::uint8_t{0} : marks[i]);
  }
}

void PreviewRenderer::write_pixel(std::size_t index, float depth, std::uint16_t shade, std::uint32_t region,
                                  std::uint8_t seam) {
  if (!(depth > depth_[index])) return;  // equal depth: the first drawn keeps the pixel
  depth_[index] = depth;
  shade_[index] = shade;
  if (options_.overlay) region_[index] = region;
  if (!seam_.empty()) seam_[index] = seam;
}

void PreviewRenderer::draw_one(const Triangle& triangle, std::uint32_t region, std::uint8_t seam) {
  if (!grain::is_finite(triangle)) return;
  Vec3d normal = triangle_normal(triangle);
  if (normal == Vec3d{}) return;
  if (dot(normal, frame_.toward_camera) < 0.0) normal = normal * -1.0;  // two-sided
  const double lit = kAmbient + (1.0 - kAmbient) * std::max(0.0, dot(normal, frame_.light));
  const auto shade = static_cast<std::uint16_t>(std::lround(std::min(lit, 1.0) * 65535.0));

  ScreenTriangle screen;
  for (int k = 0; k < 3; ++k) {
    const Vec3d v = vec_cast<double>(triangle.v[k]);
    const double x = dot(v, frame_.right) * pixels_per_mm_ + origin_x_px_;
    const double y = origin_y_px_ - dot(v, frame_.up) * pixels_per_mm_;
    if (!(x > -kGuardPx && x < width_ + kGuardPx && y > -kGuardPx && y < height_ + kGuardPx)) return;
    screen.p[k] = {std::llround(x * kSubpixel), std::llround(y * kSubpixel)};
    screen.z[k] = dot(v, frame_.toward_camera) - depth_origin_mm_;
  }
  ++triangles_drawn_;

  const auto write = [&](std::int64_t x, std::int64_t y, double depth) {
    write_pixel(pixel_index(x, y), static_cast<float>(depth), shade, region, seam);
  };
  if (cover_pixel_centres(screen, width_, height_, write)) return;
  // No pixel centre inside (smaller than a pixel, or edge-on): the pixel holding the centroid, depth-tested.
  const std::array<FixedPoint, 3>& p = screen.p;
  const std::int64_t cx = floor_div(p[0].x + p[1].x + p[2].x, 3 * kSubpixel);
  const std::int64_t cy = floor_div(p[0].y + p[1].y + p[2].y, 3 * kSubpixel);
  if (cx >= 0 && cx < width_ && cy >= 0 && cy < height_) write(cx, cy, (screen.z[0] + screen.z[1] + screen.z[2]) / 3.0);
}

bool PreviewRenderer::is_border(std::int32_t x, std::int32_t y) const {
  const std::size_t index = pixel_index(x, y);
  const std::uint32_t region = region_[index];
  if (region == kNoRegion) return false;
  const float depth_tolerance = static_cast<float>(kBorderDepthPixels / pixels_per_mm_);
  const auto differs = [&](std::int32_t nx, std::int32_t ny) {
    if (nx < 0 || nx >= width_ || ny < 0 || ny >= height_) return false;
    const std::size_t n = pixel_index(nx, ny);
    return depth_[n] != kUncovered && region_[n] != kNoRegion && region_[n] != region &&
           std::abs(depth_[n] - depth_[index]) <= depth_tolerance;
  };
  return differs(x - 1, y) || differs(x + 1, y) || differs(x, y - 1) || differs(x, y + 1);
}

RgbImage PreviewRenderer::finish() const {
  RgbImage image;
  image.width = width_;
  image.height = height_;
  image.rgb.resize(3 * depth_.size());
  std::uint8_t* out = image.rgb.data();
  for (std::int32_t y = 0; y < height_; ++y) {
    for (std::int32_t x = 0; x < width_; ++x, out += 3) {
      const std::size_t index = pixel_index(x, y);
      if (depth_[index] == kUncovered) {
        std::copy(kBackground.begin(), kBackground.end(), out);
        continue;
      }
      const int grey = (shade_[index] * 255 + 32767) / 65535;
      if (options_.overlay && is_border(x, y)) {
        std::copy(kBorder.begin(), kBorder.end(), out);
      } else if (options_.overlay && (seam_[index] & kSeamMark) != 0) {
        for (int c = 0; c < 3; ++c) out[c] = blend_fifths(grey, kSeamTint[c]);
      } else if (options_.mask_overlay && (seam_[index] & (kHeldMark | kFadeMark)) != 0) {
        const auto& tint = (seam_[index] & kHeldMark) != 0 ? kHeldTint : kFadeTint;
        for (int c = 0; c < 3; ++c) out[c] = blend_fifths(grey, tint[c]);
      } else {
        std::fill(out, out + 3, static_cast<std::uint8_t>(grey));
      }
    }
  }
  return image;
}

}  // namespace grain
