// Tests of the generated swatches: every element a closed height field on the base, inside it and apart from the
// others, the counts the lattices give, determinism, the defaults, refused options, and the weld round trip.
#include "grain/core/swatch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "grain/core/mesh_welder.hpp"

namespace grain {
namespace {

constexpr double kPitch = 2.0;

SwatchOptions options_for(SwatchKind kind, double jitter = 0.25, std::uint64_t seed = 1) {
  SwatchOptions o;
  o.kind = kind;
  o.pitch_mm = kPitch;
  o.jitter = jitter;
  o.seed = seed;
  return o;
}

Swatch make(const SwatchOptions& options) {
  Result<Swatch> made = make_swatch(options);
  EXPECT_TRUE(made.ok()) << (made.ok() ? "" : made.error().message);
  return made.ok() ? std::move(made).value() : Swatch();
}

std::vector<ElementShape> shapes_of(const Swatch& swatch) {
  std::vector<ElementShape> shapes;
  for (const SwatchElement& e : swatch.elements) shapes.push_back(measure_element(e));
  return shapes;
}

// A swatch of the default size and its measured elements, made once per kind and jitter: measuring is the slow
// part under the sanitizers.
struct Measured {
  Swatch swatch;
  std::vector<ElementShape> shapes;
};

const Measured& measured(SwatchKind kind, double jitter = 0.25) {
  static std::map<std::pair<SwatchKind, double>, Measured> cache;
  auto [it, is_new] = cache.try_emplace({kind, jitter});
  if (is_new) {
    it->second.swatch = make(options_for(kind, jitter));
    it->second.shapes = shapes_of(it->second.swatch);
  }
  return it->second;
}

bool same_bytes(const Swatch& a, const Swatch& b) {
  if (a.elements.size() != b.elements.size() || !(a.size == b.size) || !(a.origin == b.origin)) return false;
  for (std::size_t i = 0; i < a.elements.size(); ++i) {
    const SwatchElement &x = a.elements[i], &y = b.elements[i];
    if (x.positions.size() != y.positions.size() || x.triangles != y.triangles) return false;
    if (std::memcmp(x.positions.data(), y.positions.data(), x.positions.size() * sizeof(Vec3f)) != 0) return false;
  }
  return true;
}

std::string message_of(const SwatchOptions& options) {
  Result<Swatch> made = make_swatch(options);
  EXPECT_FALSE(made.ok());
  if (made.ok()) return {};
  EXPECT_EQ(made.error().code, ErrorCode::InvalidArgument);
  return made.error().message;
}

// Elements per mm² of the infinite lattice each kind uses (pitch p): square 1/p², hexagonal 2/(sqrt(3) p²), the
// square lattice turned 45 degrees 1/p², stitches a pitch apart in rows 1.2 pitches apart 1/(1.2 p²).
double lattice_density(SwatchKind kind) {
  switch (kind) {
    case SwatchKind::Studs: return 1 / (kPitch * kPitch);
    case SwatchKind::Domes:
    case SwatchKind::Hex: return 2 / (std::sqrt(3.0) * kPitch * kPitch);
    case SwatchKind::Knurl: return 1 / (kPitch * kPitch);
    case SwatchKind::Stitches: return 1 / (1.2 * kPitch * kPitch);
  }
  return 0;
}

class MakeSwatchKind : public ::testing::TestWithParam<SwatchKind> {};

TEST_P(MakeSwatchKind, MakesClosedHeightFieldsStandingOnTheBase) {
  const std::vector<ElementShape>& shapes = measured(GetParam()).shapes;
  ASSERT_FALSE(shapes.empty());
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const ElementShape& s = shapes[i];
    EXPECT_TRUE(s.is_closed) << "element " << i;
    EXPECT_TRUE(s.is_height_field) << "element " << i;
    EXPECT_TRUE(s.stands_on_base) << "element " << i;
    EXPECT_GE(s.triangle_count, 150u);
    EXPECT_LE(s.triangle_count, 500u);
  }
}

TEST_P(MakeSwatchKind, HasNoDegenerateTrianglesNorRepeatedVertices) {
  for (const SwatchElement& e : measured(GetParam()).swatch.elements) {
    std::vector<Vec3f> sorted = e.positions;
    std::sort(sorted.begin(), sorted.end(), [](Vec3f a, Vec3f b) {
      return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
    });
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
    for (const TriangleIds& t : e.triangles) {
      const Triangle tri{{e.positions[t[0]], e.positions[t[1]], e.positions[t[2]]}};
      EXPECT_GT(triangle_area(tri), 0.0);
    }
  }
}

TEST_P(MakeSwatchKind, KeepsEveryFootprintInsideTheBase) {
  const Measured& m = measured(GetParam());
  const Swatch& swatch = m.swatch;
  for (const ElementShape& s : m.shapes) {
    EXPECT_GE(s.bbox_min.x, swatch.origin.x);
    EXPECT_GE(s.bbox_min.y, swatch.origin.y);
    EXPECT_LE(s.bbox_max.x, swatch.origin.x + swatch.size.x);
    EXPECT_LE(s.bbox_max.y, swatch.origin.y + swatch.size.y);
  }
}

TEST_P(MakeSwatchKind, KeepsFootprintsAPitchOverTwentyApart) {
  for (const double jitter : {0.25, 0.5}) {
    const std::vector<ElementShape>& shapes = measured(GetParam(), jitter).shapes;
    const double clearance = kPitch / 20 - 1e-6;
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      for (std::size_t j = i + 1; j < shapes.size(); ++j) {
        const ElementShape &a = shapes[i], &b = shapes[j];
        if (a.bbox_max.x + clearance < b.bbox_min.x || b.bbox_max.x + clearance < a.bbox_min.x ||
            a.bbox_max.y + clearance < b.bbox_min.y || b.bbox_max.y + clearance < a.bbox_min.y) {
          continue;
        }
        EXPECT_FALSE(convex_polygons_overlap(a.footprint, b.footprint, clearance))
            << "elements " << i << " and " << j << " at jitter " << jitter;
      }
    }
  }
}

// The count is the lattice's density times the base, less the border (an element keeps clear of it) and the few
// elements jitter drops: within 75% to 100% of the infinite lattice on a 12 x 12 pitch base.
TEST_P(MakeSwatchKind, HasAboutAsManyElementsAsTheLattice) {
  for (const double jitter : {0.0, 0.25, 0.5}) {
    const Swatch swatch = make(options_for(GetParam(), jitter));
    const double lattice = lattice_density(GetParam()) * swatch.size.x * swatch.size.y;
    EXPECT_GE(static_cast<double>(swatch.elements.size()), 0.75 * lattice) << "jitter " << jitter;
    EXPECT_LE(static_cast<double>(swatch.elements.size()), lattice) << "jitter " << jitter;
  }
}

TEST_P(MakeSwatchKind, GivesTheSameBytesForTheSameSeed) {
  EXPECT_TRUE(same_bytes(make(options_for(GetParam(), 0.25, 7)), make(options_for(GetParam(), 0.25, 7))));
}

TEST_P(MakeSwatchKind, GivesOtherElementsForAnotherSeed) {
  EXPECT_FALSE(same_bytes(make(options_for(GetParam(), 0.25, 7)), make(options_for(GetParam(), 0.25, 8))));
}

TEST_P(MakeSwatchKind, JitterChangesTheElements) {
  EXPECT_FALSE(same_bytes(make(options_for(GetParam(), 0.0)), make(options_for(GetParam(), 0.3))));
}

// With jitter no element is a translate of another: heights and footprint areas all differ, so shifting the
// swatch by a lattice step does not map it onto itself.
TEST_P(MakeSwatchKind, JitteredElementsDifferFromEachOther) {
  const std::vector<ElementShape>& shapes = measured(GetParam()).shapes;
  std::vector<double> heights, areas;
  for (const ElementShape& s : shapes) {
    heights.push_back(s.height_mm);
    areas.push_back(s.footprint_area_mm2);
  }
  for (std::vector<double>* v : {&heights, &areas}) {
    std::sort(v->begin(), v->end());
    EXPECT_EQ(std::unique(v->begin(), v->end()), v->end());
  }
}

TEST_P(MakeSwatchKind, KeepsHeightsWithinTheJitter) {
  const double jitter = 0.5, height = kPitch / 5;
  for (const ElementShape& s : measured(GetParam(), jitter).shapes) {
    EXPECT_GE(s.height_mm, height * (1 - jitter / 2) - 1e-6);
    EXPECT_LE(s.height_mm, height * (1 + jitter / 2) + 1e-6);
  }
}

TEST_P(MakeSwatchKind, WeldsBackIntoTheSameElements) {
  const Swatch& swatch = measured(GetParam()).swatch;
  const WeldedMesh mesh = swatch_mesh(swatch);
  std::vector<Triangle> soup;
  for (const TriangleIds& t : mesh.triangles) {
    soup.push_back({{mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]}});
  }
  Result<MeshWelder> welder = MeshWelder::create();
  ASSERT_TRUE(welder.ok());
  ASSERT_TRUE(welder.value().add(soup).ok());
  EXPECT_EQ(welder.value().vertex_count(), mesh.positions.size());
  Result<Swatch> back = swatch_from_mesh(welder.value().release());
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back.value().elements.size(), swatch.elements.size());
  for (std::size_t i = 0; i < swatch.elements.size(); ++i) {
    EXPECT_EQ(back.value().elements[i].triangles.size(), swatch.elements[i].triangles.size());
    EXPECT_EQ(back.value().elements[i].positions.size(), swatch.elements[i].positions.size());
  }
}

INSTANTIATE_TEST_SUITE_P(MakeSwatch, MakeSwatchKind,
                         ::testing::Values(SwatchKind::Studs, SwatchKind::Domes, SwatchKind::Hex, SwatchKind::Knurl,
                                           SwatchKind::Stitches),
                         [](const ::testing::TestParamInfo<SwatchKind>& param_info) {
                           return std::string(swatch_kind_name(param_info.param));
                         });

TEST(MakeSwatch, DefaultsToTwelvePitchesSquareAndAFifthOfThePitchHigh) {
  const Measured& m = measured(SwatchKind::Studs, 0.0);
  EXPECT_EQ(m.swatch.origin, (Vec2d{0, 0}));
  EXPECT_EQ(m.swatch.size, (Vec2d{12 * kPitch, 12 * kPitch}));
  for (const ElementShape& s : m.shapes) EXPECT_NEAR(s.height_mm, kPitch / 5, 1e-6);
}

TEST(MakeSwatch, UsesTheGivenSizeAndHeight) {
  SwatchOptions o = options_for(SwatchKind::Domes, 0.0);
  o.size = {30, 10};
  o.height_mm = 0.5;
  const Swatch swatch = make(o);
  EXPECT_EQ(swatch.size, (Vec2d{30, 10}));
  ASSERT_FALSE(swatch.elements.empty());
  for (const ElementShape& s : shapes_of(swatch)) {
    EXPECT_NEAR(s.height_mm, 0.5, 1e-6);
    EXPECT_LE(s.bbox_max.x, 30.0);
    EXPECT_LE(s.bbox_max.y, 10.0);
  }
}

TEST(MakeSwatch, OrdersElementsRowByRow) {
  const std::vector<ElementShape>& shapes = measured(SwatchKind::Studs, 0.0).shapes;
  for (std::size_t i = 1; i < shapes.size(); ++i) {
    const Vec2d a = shapes[i - 1].centre, b = shapes[i].centre;
    EXPECT_TRUE(b.y > a.y + kPitch / 2 || (std::abs(b.y - a.y) < 1e-3 && b.x > a.x)) << "element " << i;
  }
}

TEST(MakeSwatch, RefusesABadPitch) {
  for (const double pitch : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    SwatchOptions o = options_for(SwatchKind::Studs);
    o.pitch_mm = pitch;
    EXPECT_NE(message_of(o).find("`pitch_mm`"), std::string::npos) << pitch;
  }
}

TEST(MakeSwatch, RefusesJitterOutsideZeroToAHalf) {
  for (const double jitter : {-0.01, 0.51, std::nan("")}) {
    EXPECT_NE(message_of(options_for(SwatchKind::Hex, jitter)).find("`jitter`"), std::string::npos) << jitter;
  }
}

TEST(MakeSwatch, RefusesABadSize) {
  for (const Vec2d size : {Vec2d{-24, 24}, Vec2d{24, std::nan("")}, Vec2d{3.9, 24}, Vec2d{24, 0},
                           Vec2d{std::numeric_limits<double>::infinity(), 24}}) {
    SwatchOptions o = options_for(SwatchKind::Knurl);
    o.size = size;
    EXPECT_NE(message_of(o).find("`size`"), std::string::npos) << size.x << " x " << size.y;
  }
}

TEST(MakeSwatch, AcceptsTwoPitches) {
  SwatchOptions o = options_for(SwatchKind::Stitches);
  o.size = {2 * kPitch, 2 * kPitch};
  EXPECT_TRUE(make_swatch(o).ok());
}

TEST(MakeSwatch, RefusesABadHeight) {
  for (const double height : {-0.1, std::numeric_limits<double>::infinity(), std::nan("")}) {
    SwatchOptions o = options_for(SwatchKind::Domes);
    o.height_mm = height;
    EXPECT_NE(message_of(o).find("`height_mm`"), std::string::npos) << height;
  }
}

TEST(MakeSwatch, RefusesMoreThanAMillionElements) {
  SwatchOptions o = options_for(SwatchKind::Studs);
  o.size = {2000 * kPitch, 2000 * kPitch};
  EXPECT_NE(message_of(o).find("`size`"), std::string::npos);
}

TEST(SwatchKindName, RoundTripsEveryKind) {
  for (const SwatchKind kind :
       {SwatchKind::Studs, SwatchKind::Domes, SwatchKind::Hex, SwatchKind::Knurl, SwatchKind::Stitches}) {
    EXPECT_EQ(parse_swatch_kind(swatch_kind_name(kind)), kind);
  }
  EXPECT_EQ(parse_swatch_kind("bumps"), std::nullopt);
  EXPECT_EQ(parse_swatch_kind(""), std::nullopt);
}

}  // namespace
}  // namespace grain
