// The preview picture of a grained mesh: a streaming software rasterizer that keeps per-pixel buffers, never the
// triangles, and resolves them into a Lambert-shaded grey image with optional region borders and seam tint.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "grain/core/geometry.hpp"
#include "grain/core/status.hpp"

namespace grain {

/// Where the preview camera looks from. Both views are orthographic.
enum class PreviewView {
  Eject,  ///< from the +eject side, looking along -eject (the view a mould maker checks seams in)
  Iso,    ///< isometric: azimuth 45°, elevation 35.26° (atan(1/sqrt 2)) above the plane perpendicular to eject
};

/// What the preview draws and how large.
struct PreviewOptions {
  /// Image width in pixels, kMinWidthPx .. kMaxWidthPx. The height follows from the aspect of the projected bounds,
  /// at most kMaxAspect * width (a taller part is scaled down to fit, leaving margins at the sides).
  std::int32_t width_px = 2000;
  /// Ejection direction (any length > 0, finite; normalised by create).
  Vec3d eject{0, 0, 1};
  PreviewView view = PreviewView::Eject;
  /// Draw region borders and tint seam triangles; also allocates the region and seam buffers (see PreviewRenderer).
  bool overlay = false;
  /// Tint triangles marked kHeldMark green and kFadeMark amber: where masks keep the surface smooth and where the
  /// grain fades in. Allocates the mark buffer.
  bool mask_overlay = false;

  static constexpr std::int32_t kMinWidthPx = 16;
  static constexpr std::int32_t kMaxWidthPx = 16384;
  static constexpr std::int32_t kMaxAspect = 4;
};

/// An 8-bit RGB image: row-major, top row first, 3 bytes (R, G, B) a pixel, so rgb.size() == 3 * width * height.
struct RgbImage {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::vector<std::uint8_t> rgb;
};

/// Renders triangles that arrive in chunks into a shaded preview image.
///
/// Projection: orthographic onto the view plane, scaled so the bounds given to create fill the image less a margin
/// of width / 64 pixels on each side, and centred. Screen right and up are fixed by the eject direction alone, so the
/// same part always comes out the same way round: in the Eject view up is world +y projected onto the view plane
/// (+z when eject is within 26° of ±y), so eject +z gives +x right, +y up; in the Iso view up is eject projected.
/// Coverage: a pixel is covered when its centre lies inside the projected triangle, with a half-open rule on the
/// edges evaluated exactly (corners snapped to 1/256 pixel), so triangles sharing an edge neither overlap nor leave
/// gaps. A triangle that covers no pixel centre (smaller than a pixel, or seen edge-on) still writes the pixel that
/// holds its centroid, so small isolated pieces do not vanish. The nearest surface wins (z-buffer); on equal depth
/// the triangle drawn first keeps the pixel, so the picture is a pure function of the draw calls and their order.
/// Shading: Lambert of each triangle's geometric normal (double precision cross product), turned toward the camera
/// (two-sided), lit from the upper left at 45° off the view direction, plus 10% ambient; grey on a flat light
/// blue-grey background.
/// Memory: 6 bytes a pixel (float depth, uint16 shade), 11 with overlay (plus uint32 region id, uint8 seam flag);
/// 24 MB (44 MB with overlay) at 2000 x 2000. finish() allocates the 3-byte-a-pixel image on top.
/// Not thread-safe: one thread draws at a time; different renderers are independent.
class PreviewRenderer {
 public:
  /// The flags of draw()'s `marks`.
  static constexpr std::uint8_t kSeamMark = 1;  ///< in a blended seam band (overlay)
  static constexpr std::uint8_t kFadeMark = 2;  ///< in a mask's fade (mask_overlay)
  static constexpr std::uint8_t kHeldMark = 4;  ///< kept smooth by a mask (mask_overlay)
  /// Region id of triangles drawn without regions; such pixels take part in no border.
  static constexpr std::uint32_t kNoRegion = 0xffffffffu;

  /// A renderer for everything inside the box [bounds_min, bounds_max] (mm). The box may be flat (a plane part) but
  /// must not project to a single point.
  /// Errors: InvalidArgument for a width outside [kMinWidthPx, kMaxWidthPx], a non-finite or zero eject
  /// direction, non-finite bounds, bounds_min > bounds_max in any axis, or bounds that project to a point;
  /// TooLarge when the pixel buffers cannot be allocated.
  static Result<PreviewRenderer> create(const PreviewOptions& options, Vec3d bounds_min, Vec3d bounds_max);

  /// Draws `triangles` (mm, any winding). `regions` is empty (every triangle gets kNoRegion) or holds one region id
  /// per triangle; `marks` is empty (no marks) or holds the flags of each triangle (kSeamMark, used with
  /// options.overlay; kFadeMark and kHeldMark, with options.mask_overlay). A size other than 0 or triangles.size() is a bug
  /// (asserted). Triangles with a non-finite corner or a zero normal are skipped; parts outside the bounds given to
  /// create are clipped to the image, and a triangle reaching more than 2^20 pixels beyond the image is skipped.
  /// Cost: O(triangles + covered pixels); no allocation.
  void draw(std::span<const Triangle> triangles, std::span<const std::uint32_t> regions = {},
            std::span<const std::uint8_t> marks = {});

  /// Triangles rasterized so far (whether or not they won a pixel): those given to draw less the skipped ones.
  std::uint64_t triangles_drawn() const { return triangles_drawn_; }
  /// Image size in pixels, fixed by create.
  std::int32_t width_px() const { return width_; }
  std::int32_t height_px() const { return height_; }
  /// Size of a pixel in mm in the view plane.
  double pixel_size_mm() const { return 1.0 / pixels_per_mm_; }

  /// The picture so far: covered pixels grey by their shade, others the background colour. With overlay, a covered
  /// pixel whose 4-neighbour is covered by another region (both not kNoRegion) at a depth within 4 pixel sizes is a
  /// dark red border pixel (a line 2 pixels wide, one on each side), and other seam-flagged pixels are blended
  /// 40% toward blue, keeping their shading visible; with mask_overlay, held pixels 40% toward green and fading
  /// ones toward amber. Does not change the renderer; can be called at any time.
  /// Errors: none (allocation failure throws std::bad_alloc like any vector).
  RgbImage finish() const;

 private:
  // Unit vectors of the view: screen right and up, toward the camera, toward the light.
  struct Frame {
    Vec3d right, up, toward_camera, light;
  };
  PreviewRenderer() = default;
  static Frame make_frame(const PreviewOptions& options);
  void draw_one(const Triangle& triangle, std::uint32_t region, std::uint8_t seam);
  void write_pixel(std::size_t index, float depth, std::uint16_t shade, std::uint32_t region, std::uint8_t seam);
  bool is_border(std::int32_t x, std::int32_t y) const;
  std::size_t pixel_index(std::int64_t x, std::int64_t y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
  }

  PreviewOptions options_;
  Frame frame_;
  std::int32_t width_ = 0;
  std::int32_t height_ = 0;
  double pixels_per_mm_ = 1.0;
  double origin_x_px_ = 0.0;  // screen x of the view-plane origin
  double origin_y_px_ = 0.0;  // screen y (down) of the view-plane origin
  double depth_origin_mm_ = 0.0;
  std::uint64_t triangles_drawn_ = 0;
  std::vector<float> depth_;           // toward the camera, mm from depth_origin_mm_; -inf = uncovered
  std::vector<std::uint16_t> shade_;   // 0 .. 65535 Lambert + ambient
  std::vector<std::uint32_t> region_;  // overlay only
  std::vector<std::uint8_t> seam_;     // overlay only
};

}  // namespace grain
