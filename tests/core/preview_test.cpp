// Tests of the preview rasterizer: coverage, occlusion, shading that shows relief, the overlay, determinism, options.
#include "grain/core/preview.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <vector>

namespace grain {
namespace {

constexpr double kPi = 3.14159265358979323846;
using HeightField = std::function<double(double, double)>;
using Rgb = std::array<std::uint8_t, 3>;

// A cells x cells grid of squares over [x0, x1] x [y0, y1] at height z(x, y), each square split by a diagonal,
// facing +z.
std::vector<Triangle> grid(double x0, double y0, double x1, double y1, int cells, const HeightField& z) {
  std::vector<Triangle> out;
  out.reserve(2 * static_cast<std::size_t>(cells) * static_cast<std::size_t>(cells));
  const auto corner = [&](int i, int j) {
    const double x = x0 + (x1 - x0) * i / cells, y = y0 + (y1 - y0) * j / cells;
    return Vec3f{static_cast<float>(x), static_cast<float>(y), static_cast<float>(z(x, y))};
  };
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      const Vec3f a = corner(i, j), b = corner(i + 1, j), c = corner(i + 1, j + 1), d = corner(i, j + 1);
      out.push_back({{a, b, c}});
      out.push_back({{a, c, d}});
    }
  }
  return out;
}

HeightField flat(double z) {
  return [z](double, double) { return z; };
}

PreviewRenderer make_renderer(std::int32_t width, Vec3d lo, Vec3d hi, bool overlay = false,
                              PreviewView view = PreviewView::Eject) {
  PreviewOptions options;
  options.width_px = width;
  options.overlay = overlay;
  options.view = view;
  Result<PreviewRenderer> r = PreviewRenderer::create(options, lo, hi);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

Rgb pixel(const RgbImage& image, int x, int y) {
  const std::size_t k = 3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) + x);
  return {image.rgb[k], image.rgb[k + 1], image.rgb[k + 2]};
}

// The background colour, from a renderer that drew nothing.
Rgb background() {
  return pixel(make_renderer(16, {0, 0, 0}, {1, 1, 0}).finish(), 0, 0);
}

bool is_covered(const RgbImage& image, int x, int y) { return pixel(image, x, y) != background(); }

std::int64_t covered_count(const RgbImage& image) {
  const Rgb bg = background();
  std::int64_t n = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) n += pixel(image, x, y) != bg ? 1 : 0;
  }
  return n;
}

bool is_grey(Rgb c) { return c[0] == c[1] && c[1] == c[2]; }

// How many covered pixels have each red value (their grey, when there is no overlay).
std::map<std::uint8_t, std::int64_t> shade_histogram(const RgbImage& image) {
  const Rgb bg = background();
  std::map<std::uint8_t, std::int64_t> counts;
  for (std::size_t k = 0; k + 2 < image.rgb.size(); k += 3) {
    if (Rgb{image.rgb[k], image.rgb[k + 1], image.rgb[k + 2]} != bg) ++counts[image.rgb[k]];
  }
  return counts;
}

std::set<std::uint8_t> covered_shades(const RgbImage& image) {
  std::set<std::uint8_t> shades;
  for (const auto& [shade, count] : shade_histogram(image)) shades.insert(shade);
  return shades;
}

// A square of side 1 through the origin whose normal leans `degrees` from +z toward the direction (dx, dy).
std::vector<Triangle> tilted_square(double degrees, double dx, double dy) {
  const double length = std::hypot(dx, dy);
  if (length > 0) {
    dx /= length;
    dy /= length;
  }
  const double slope = std::tan(degrees * kPi / 180.0);
  return grid(-0.5, -0.5, 0.5, 0.5, 1, [=](double x, double y) { return -slope * (dx * x + dy * y); });
}

std::uint8_t centre_grey(const std::vector<Triangle>& mesh) {
  PreviewRenderer r = make_renderer(64, {-1, -1, -1}, {1, 1, 1});
  r.draw(mesh);
  const RgbImage image = r.finish();
  const Rgb c = pixel(image, image.width / 2, image.height / 2);
  EXPECT_TRUE(is_grey(c));
  return c[0];
}

// --- coverage and projection -------------------------------------------------------------------------------------

TEST(Preview, FlatSquareFromEjectCoversTheExpectedPixels) {
  PreviewRenderer r = make_renderer(200, {-10, -10, 0}, {10, 10, 0});
  ASSERT_EQ(r.width_px(), 200);
  ASSERT_EQ(r.height_px(), 200);
  const double square_px = 10.0 / r.pixel_size_mm();  // the square [-5, 5]^2
  r.draw(grid(-5, -5, 5, 5, 4, flat(0)));
  const RgbImage image = r.finish();
  ASSERT_EQ(image.rgb.size(), 3u * 200 * 200);
  const double expected = square_px * square_px;
  EXPECT_NEAR(static_cast<double>(covered_count(image)), expected, 2.0 * square_px);
  EXPECT_TRUE(is_covered(image, 100, 100));
  EXPECT_FALSE(is_covered(image, 10, 10));
  EXPECT_EQ(r.triangles_drawn(), 32u);
}

TEST(Preview, EjectViewShowsPlusXRightAndPlusYUp) {
  PreviewRenderer r = make_renderer(100, {0, 0, 0}, {10, 10, 0});
  r.draw(grid(8, 8, 10, 10, 1, flat(0)));  // the +x +y corner
  const RgbImage image = r.finish();
  EXPECT_TRUE(is_covered(image, 95, 4));
  EXPECT_FALSE(is_covered(image, 4, 95));
  EXPECT_FALSE(is_covered(image, 4, 4));
  EXPECT_FALSE(is_covered(image, 95, 95));
}

TEST(Preview, HeightFollowsTheAspectOfTheBounds) {
  EXPECT_EQ(make_renderer(128, {0, 0, 0}, {20, 10, 0}).height_px(), 2 + 62 + 2);  // margin 2, content 124 x 62
  // A part 100 times taller than wide is shrunk to the 4:1 limit.
  EXPECT_EQ(make_renderer(128, {0, 0, 0}, {1, 100, 0}).height_px(), 512);
  // Isometric: a flat square becomes a diamond sin(35.26°) = 1/sqrt(3) times as high as wide (margins 10 px).
  const PreviewRenderer iso = make_renderer(640, {0, 0, 0}, {10, 10, 0}, false, PreviewView::Iso);
  EXPECT_NEAR(iso.height_px() - 20, (640 - 20) / std::sqrt(3.0), 1.5);
}

TEST(Preview, IsoViewSeesTheTopAndTheSideOfABox) {
  // A 10 mm square at z = 10 (top) and the walls below its +x and +y edges, which the Eject view sees edge-on.
  std::vector<Triangle> box = grid(0, 0, 10, 10, 2, flat(10));
  const Vec3f a{0, 10, 0}, b{10, 10, 0}, c{10, 10, 10}, d{0, 10, 10};  // wall at y = 10, facing +y
  box.push_back({{a, c, b}});
  box.push_back({{a, d, c}});
  const Vec3f e{10, 0, 0}, f{10, 10, 0}, g{10, 10, 10}, h{10, 0, 10};  // wall at x = 10, facing +x
  box.push_back({{e, f, g}});
  box.push_back({{e, g, h}});
  PreviewRenderer eject = make_renderer(100, {0, 0, 0}, {10, 10, 10});
  PreviewRenderer iso = make_renderer(100, {0, 0, 0}, {10, 10, 10}, false, PreviewView::Iso);
  eject.draw(box);
  iso.draw(box);
  const RgbImage eject_image = eject.finish(), iso_image = iso.finish();
  // Eject: the top, and the walls seen edge-on write one centroid pixel a triangle at most (4 in all); Iso: the top
  // and both walls, each a large area.
  const std::map<std::uint8_t, std::int64_t> eject_shades = shade_histogram(eject_image);
  const std::map<std::uint8_t, std::int64_t> iso_shades = shade_histogram(iso_image);
  const std::int64_t eject_covered = covered_count(eject_image), iso_covered = covered_count(iso_image);
  ASSERT_LE(eject_shades.size(), 3u);
  for (const auto& [shade, count] : eject_shades) EXPECT_TRUE(count <= 4 || count >= eject_covered - 4);
  ASSERT_EQ(iso_shades.size(), 3u);
  for (const auto& [shade, count] : iso_shades) EXPECT_GT(count, iso_covered / 10) << int{shade};
}

TEST(Preview, SubPixelTrianglesOfADenseMeshLeaveNoHoles) {
  // 0.04 mm triangles on pixels of 10 / 62 = 0.16 mm; the grid lines fall anywhere between pixel centres.
  const auto ripple = [](double x, double y) { return 0.01 * std::sin(7 * x + 3 * y); };
  const std::vector<Triangle> mesh = grid(0, 0, 10, 10, 250, ripple);
  PreviewRenderer r = make_renderer(64, {0, 0, -1}, {10, 10, 1});
  r.draw(mesh);
  const RgbImage image = r.finish();
  for (int y = 1; y < 63; ++y) {
    for (int x = 1; x < 63; ++x) ASSERT_TRUE(is_covered(image, x, y)) << x << ", " << y;
  }
}

TEST(Preview, EdgesAndCornersThroughPixelCentresLeaveNoHoles) {
  // Bounds of 62 mm at 64 px: 1 px a mm, margin 1 px, so x = k + 0.5 mm is the centre of pixel column k + 1. Every
  // pixel centre of this 1 mm grid lies on a corner and each row of centres on edges: only the edge rule decides.
  const std::vector<Triangle> mesh = grid(0.5, 0.5, 61.5, 61.5, 61, flat(0));
  PreviewRenderer r = make_renderer(64, {0, 0, 0}, {62, 62, 0});
  ASSERT_DOUBLE_EQ(r.pixel_size_mm(), 1.0);
  r.draw(mesh);
  const RgbImage image = r.finish();
  for (int y = 2; y < 62; ++y) {
    for (int x = 2; x < 62; ++x) ASSERT_TRUE(is_covered(image, x, y)) << x << ", " << y;
  }
  EXPECT_FALSE(is_covered(image, 0, 0));
}

TEST(Preview, TriangleSmallerThanAPixelStillWritesItsCentroidPixel) {
  PreviewRenderer r = make_renderer(64, {0, 0, 0}, {62, 62, 0});  // 1 px a mm, pixel column k + 1 at x = k + 0.5
  // 0.2 mm across between pixel centres; centroid at x = 10.1, y = 20.1 mm: screen (11.1, 63 - 20.1 = 42.9) px.
  r.draw(std::vector<Triangle>{{{Vec3f{10.0f, 20.0f, 0}, Vec3f{10.2f, 20.0f, 0}, Vec3f{10.1f, 20.3f, 0}}}});
  const RgbImage image = r.finish();
  EXPECT_EQ(covered_count(image), 1);
  EXPECT_TRUE(is_covered(image, 11, 42));
}

TEST(Preview, SkipsNonFiniteAndDegenerateTriangles) {
  PreviewRenderer r = make_renderer(64, {0, 0, 0}, {1, 1, 0});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  r.draw(std::vector<Triangle>{{{Vec3f{0, 0, 0}, Vec3f{1, 0, 0}, Vec3f{nan, 1, 0}}},
                               {{Vec3f{0, 0, 0}, Vec3f{0.5f, 0.5f, 0}, Vec3f{1, 1, 0}}}});
  EXPECT_EQ(r.triangles_drawn(), 0u);
  EXPECT_EQ(covered_count(r.finish()), 0);
}

// --- depth -------------------------------------------------------------------------------------------------------

TEST(Preview, NearerTriangleOccludesFartherInEitherOrder) {
  const std::vector<Triangle> near = grid(-0.5, -0.5, 0.5, 0.5, 1, flat(0.5));  // toward the camera (+z)
  const std::vector<Triangle> far = tilted_square(30, 1, -1);                   // darker, at z about 0
  const std::uint8_t near_grey = centre_grey(near);
  ASSERT_NE(near_grey, centre_grey(far));
  for (const bool near_first : {true, false}) {
    PreviewRenderer r = make_renderer(64, {-1, -1, -1}, {1, 1, 1});
    r.draw(near_first ? near : far);
    r.draw(near_first ? far : near);
    const RgbImage image = r.finish();
    EXPECT_EQ(pixel(image, 32, 32)[0], near_grey) << near_first;
  }
}

TEST(Preview, EqualDepthKeepsTheFirstDrawn) {
  const std::vector<Triangle> square = grid(-0.5, -0.5, 0.5, 0.5, 1, flat(0));
  const std::vector<std::uint8_t> in_seam(square.size(), 1), not_in_seam(square.size(), 0);
  for (const bool seam_first : {true, false}) {
    PreviewRenderer r = make_renderer(64, {-1, -1, -1}, {1, 1, 1}, true);
    r.draw(square, {}, seam_first ? in_seam : not_in_seam);
    r.draw(square, {}, seam_first ? not_in_seam : in_seam);
    EXPECT_EQ(is_grey(pixel(r.finish(), 32, 32)), !seam_first);
  }
}

// --- shading -----------------------------------------------------------------------------------------------------

TEST(Preview, PlaneTiltedAwayFromTheLightIsDarker) {
  // The light comes from the upper left of the picture: -x, +y for eject +z.
  const std::uint8_t toward = centre_grey(tilted_square(30, -1, 1));
  const std::uint8_t facing = centre_grey(tilted_square(0, 0, 0));
  const std::uint8_t away = centre_grey(tilted_square(30, 1, -1));
  EXPECT_GT(toward, facing);
  EXPECT_GT(facing, away + 40);
}

TEST(Preview, ShadingIsTwoSided) {
  std::vector<Triangle> flipped = tilted_square(30, 1, -1);
  for (Triangle& t : flipped) std::swap(t.v[1], t.v[2]);
  EXPECT_EQ(centre_grey(flipped), centre_grey(tilted_square(30, 1, -1)));
}

TEST(Preview, ReliefGivesManyShadesAndAFlatPlaneOne) {
  // Leather-like scales: 0.05 mm bumps about 0.9 mm across plus finer ridges, 0.1 mm grid (20 000 triangles), 0.05 mm
  // pixels. The periods are not multiples of the grid, so the triangles' normals differ.
  const auto relief = [](double x, double y) {
    return 0.05 * std::sin(7.3 * x) * std::sin(6.1 * y) + 0.02 * std::sin(19.0 * x + 11.0 * y);
  };
  const auto shades_of = [](const std::vector<Triangle>& mesh) {
    PreviewRenderer r = make_renderer(204, {0, 0, -0.1}, {10, 10, 0.1});
    r.draw(mesh);
    const RgbImage image = r.finish();
    std::set<std::uint8_t> shades;
    for (int y = 4; y < image.height - 4; ++y) {  // inside the margin of 204 / 64 = 3 px
      for (int x = 4; x < image.width - 4; ++x) shades.insert(pixel(image, x, y)[0]);
    }
    return shades;
  };
  const std::set<std::uint8_t> relief_shades = shades_of(grid(0, 0, 10, 10, 100, relief));
  const std::set<std::uint8_t> flat_shades = shades_of(grid(0, 0, 10, 10, 100, flat(0)));
  EXPECT_EQ(flat_shades.size(), 1u);
  EXPECT_GT(relief_shades.size(), 60u);
  EXPECT_GT(*relief_shades.rbegin() - *relief_shades.begin(), 80);
}

// --- overlay -----------------------------------------------------------------------------------------------------

// The square [0, 62]^2 in 0.5 mm cells at 1 px a mm (x = k mm is the left edge of pixel column k + 1), region 1
// left of x = 31 mm and region 2 right of it.
struct TwoRegions {
  std::vector<Triangle> mesh = grid(0, 0, 62, 62, 124, flat(0));
  std::vector<std::uint32_t> regions;
  TwoRegions() {
    for (const Triangle& t : mesh) regions.push_back((t.v[0].x + t.v[1].x + t.v[2].x) / 3 < 31 ? 1u : 2u);
  }
};

bool is_border_colour(Rgb c) { return c != background() && !is_grey(c); }

TEST(PreviewOverlay, BorderRunsExactlyAlongTheLineBetweenTwoRegions) {
  const TwoRegions two;
  PreviewRenderer r = make_renderer(64, {0, 0, 0}, {62, 62, 0}, true);
  r.draw(two.mesh, two.regions);
  const RgbImage image = r.finish();
  for (int y = 1; y < 63; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool on_line = x == 31 || x == 32;  // the last column of region 1 and the first of region 2
      EXPECT_EQ(is_border_colour(pixel(image, x, y)), on_line) << x << ", " << y;
    }
  }
}

TEST(PreviewOverlay, NoBorderInsideOneRegionOrWithoutOverlay) {
  const TwoRegions two;
  const std::vector<std::uint32_t> one_region(two.mesh.size(), 7);
  PreviewRenderer single = make_renderer(64, {0, 0, 0}, {62, 62, 0}, true);
  single.draw(two.mesh, one_region);
  PreviewRenderer plain = make_renderer(64, {0, 0, 0}, {62, 62, 0}, false);
  plain.draw(two.mesh, two.regions);
  PreviewRenderer unlabelled = make_renderer(64, {0, 0, 0}, {62, 62, 0}, true);
  unlabelled.draw(two.mesh);
  for (const RgbImage& image : {single.finish(), plain.finish(), unlabelled.finish()}) {
    for (std::size_t k = 0; k < image.rgb.size(); k += 3) {
      ASSERT_FALSE(is_border_colour({image.rgb[k], image.rgb[k + 1], image.rgb[k + 2]})) << k / 3;
    }
  }
}

// Mask marks: held triangles tint green, fading ones amber, only with mask_overlay; unmarked ones stay grey.
TEST(PreviewOverlay, MaskMarksTintHeldGreenAndFadeAmberOnRequest) {
  const TwoRegions two;
  std::vector<std::uint8_t> marks;
  for (const std::uint32_t region : two.regions) {
    marks.push_back(region == 1 ? PreviewRenderer::kHeldMark : PreviewRenderer::kFadeMark);
  }
  marks[0] = 0;
  PreviewOptions options;
  options.width_px = 64;
  options.mask_overlay = true;
  auto masked = PreviewRenderer::create(options, {0, 0, 0}, {62, 62, 0});
  ASSERT_TRUE(masked.ok());
  masked.value().draw(two.mesh, {}, marks);
  const RgbImage image = masked.value().finish();
  const Rgb held = pixel(image, 10, 30), faded = pixel(image, 50, 30);
  EXPECT_GT(held[1], held[0]);   // green over red
  EXPECT_GT(faded[0], faded[2]);  // amber: red over blue
  EXPECT_FALSE(is_grey(held));
  EXPECT_FALSE(is_grey(faded));
  PreviewRenderer plain = make_renderer(64, {0, 0, 0}, {62, 62, 0}, true);
  plain.draw(two.mesh, {}, marks);
  EXPECT_TRUE(is_grey(pixel(plain.finish(), 10, 30)));  // the overlay alone draws no mask marks
}

TEST(PreviewOverlay, NoBorderAcrossADepthJump) {
  // Region 1 at z = 0 and region 2 at z = 20 mm meeting in the picture: a silhouette, not a region border.
  TwoRegions two;
  for (std::size_t i = 0; i < two.mesh.size(); ++i) {
    if (two.regions[i] == 2) {
      for (Vec3f& v : two.mesh[i].v) v.z = 20;
    }
  }
  PreviewRenderer r = make_renderer(64, {0, 0, 0}, {62, 62, 20}, true);
  r.draw(two.mesh, two.regions);
  EXPECT_EQ(r.pixel_size_mm(), 1.0);
  const RgbImage image = r.finish();
  for (std::size_t k = 0; k < image.rgb.size(); k += 3) {
    ASSERT_FALSE(is_border_colour({image.rgb[k], image.rgb[k + 1], image.rgb[k + 2]})) << k / 3;
  }
}

TEST(PreviewOverlay, SeamTintChangesOnlyFlaggedPixelsAndKeepsShading) {
  // A relief so the tinted pixels show whether the shading survives the tint.
  const auto relief = [](double x, double y) { return 0.3 * std::sin(x) * std::sin(y); };
  const std::vector<Triangle> mesh = grid(0, 0, 62, 62, 124, relief);
  std::vector<std::uint8_t> seam;
  for (const Triangle& t : mesh) seam.push_back((t.v[0].x + t.v[1].x + t.v[2].x) / 3 < 31 ? 1 : 0);
  PreviewRenderer tinted = make_renderer(64, {0, 0, -1}, {62, 62, 1}, true);
  tinted.draw(mesh, {}, seam);
  PreviewRenderer untinted = make_renderer(64, {0, 0, -1}, {62, 62, 1}, true);
  untinted.draw(mesh);
  const RgbImage a = tinted.finish(), b = untinted.finish();
  std::set<Rgb> tints;
  for (int y = 1; y < 63; ++y) {
    for (int x = 1; x < 63; ++x) {
      const bool flagged = x <= 31;
      EXPECT_EQ(pixel(a, x, y) != pixel(b, x, y), flagged) << x << ", " << y;
      if (flagged) {
        EXPECT_GT(pixel(a, x, y)[2], pixel(a, x, y)[0]);  // blue-ish
        tints.insert(pixel(a, x, y));
      }
    }
  }
  EXPECT_GT(tints.size(), 10u);
}

// --- determinism and options -------------------------------------------------------------------------------------

TEST(Preview, SameCallsGiveTheSameBytesAndChunkingDoesNotMatter) {
  const auto relief = [](double x, double y) { return 0.2 * std::sin(3 * x) * std::cos(2 * y); };
  const std::vector<Triangle> mesh = grid(0, 0, 10, 10, 60, relief);
  std::vector<std::uint32_t> regions;
  for (std::size_t i = 0; i < mesh.size(); ++i) regions.push_back(static_cast<std::uint32_t>(i / 700));
  const auto render = [&](std::size_t chunk) {
    PreviewRenderer r = make_renderer(150, {0, 0, -1}, {10, 10, 1}, true, PreviewView::Iso);
    for (std::size_t at = 0; at < mesh.size(); at += chunk) {
      const std::size_t n = std::min(chunk, mesh.size() - at);
      r.draw(std::span(mesh).subspan(at, n), std::span(regions).subspan(at, n));
    }
    return r.finish().rgb;
  };
  const std::vector<std::uint8_t> whole = render(mesh.size());
  EXPECT_EQ(render(mesh.size()), whole);
  EXPECT_EQ(render(97), whole);
}

TEST(Preview, RefusesBadOptions) {
  const auto code = [](PreviewOptions o, Vec3d lo, Vec3d hi) {
    const Result<PreviewRenderer> r = PreviewRenderer::create(o, lo, hi);
    return r.ok() ? std::optional<ErrorCode>() : std::optional<ErrorCode>(r.error().code);
  };
  const Vec3d lo{0, 0, 0}, hi{1, 1, 1};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  PreviewOptions o;
  o.width_px = 64;
  EXPECT_EQ(code(o, lo, hi), std::nullopt);
  o.width_px = 15;
  EXPECT_EQ(code(o, lo, hi), ErrorCode::InvalidArgument);
  o.width_px = 16385;
  EXPECT_EQ(code(o, lo, hi), ErrorCode::InvalidArgument);
  o.width_px = 16;
  EXPECT_EQ(code(o, lo, hi), std::nullopt);
  for (const Vec3d eject : {Vec3d{0, 0, 0}, Vec3d{nan, 0, 1}, Vec3d{0, inf, 1}, Vec3d{1e300, 1e300, 0}}) {
    o.eject = eject;
    EXPECT_EQ(code(o, lo, hi), ErrorCode::InvalidArgument);
  }
  o.eject = {0, 0, 1};
  EXPECT_EQ(code(o, {nan, 0, 0}, hi), ErrorCode::InvalidArgument);
  EXPECT_EQ(code(o, lo, {1, inf, 1}), ErrorCode::InvalidArgument);
  EXPECT_EQ(code(o, {0, 2, 0}, hi), ErrorCode::InvalidArgument);  // min > max
  EXPECT_EQ(code(o, {3, 3, 0}, {3, 3, 5}), ErrorCode::InvalidArgument);  // a point seen from eject
  o.view = PreviewView::Iso;
  EXPECT_EQ(code(o, {3, 3, 0}, {3, 3, 5}), std::nullopt);  // the same segment seen from the side
}

TEST(Preview, AnyEjectDirectionGivesAnOrthonormalView) {
  // A square perpendicular to eject, seen from eject, covers the same fraction for any direction.
  for (const Vec3d eject : {Vec3d{0, 0, 1}, Vec3d{0, 0, -1}, Vec3d{0, 1, 0}, Vec3d{0, -2, 0}, Vec3d{1, 1, 1},
                            Vec3d{-3, 0.5, 2}}) {
    const Vec3d e = normalized(eject);
    const Vec3d u = normalized(cross(std::abs(e.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0}, e));
    const Vec3d v = cross(e, u);
    const auto at = [&](double s, double t) { return vec_cast<float>(u * s + v * t); };
    std::vector<Triangle> square;
    for (int j = 0; j < 8; ++j) {
      for (int i = 0; i < 8; ++i) {
        const double s = i - 4.0, t = j - 4.0;
        square.push_back({{at(s, t), at(s + 1, t), at(s + 1, t + 1)}});
        square.push_back({{at(s, t), at(s + 1, t + 1), at(s, t + 1)}});
      }
    }
    PreviewOptions o;
    o.width_px = 100;
    o.eject = eject;
    Result<PreviewRenderer> r = PreviewRenderer::create(o, {-6, -6, -6}, {6, 6, 6});
    ASSERT_TRUE(r.ok());
    r.value().draw(square);
    const RgbImage image = r.value().finish();
    const double side_px = 8.0 / r.value().pixel_size_mm();
    EXPECT_NEAR(static_cast<double>(covered_count(image)), side_px * side_px, 2.0 * side_px) << e.x << e.y << e.z;
    EXPECT_EQ(covered_shades(image).size(), 1u);  // facing the camera: one shade
  }
}

}  // namespace
}  // namespace grain
