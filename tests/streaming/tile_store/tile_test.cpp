#include "grain/streaming/tile.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "streaming/tile_store/tile_samples.hpp"

namespace grain::streaming {
namespace {

std::string violation_of(const Tile& tile) {
  const Status s = validate(tile);
  if (s.ok()) return "";
  EXPECT_EQ(s.error().code, ErrorCode::InvalidArgument);
  return s.error().message;
}

TEST(GlobalVertexId, CombinesTileAndLocalIndexReversibly) {
  const GlobalVertexId id = make_global_id(0xfffffffeu, 0x12345678u);
  EXPECT_EQ(id.tile(), 0xfffffffeu);
  EXPECT_EQ(id.local(), 0x12345678u);
  EXPECT_EQ(id.value, 0xfffffffe12345678ull);
  EXPECT_LT(make_global_id(1, 0xffffffffu), make_global_id(2, 0));
}

TEST(Tile, LocalRefsAddressOwnedThenGhostVertices) {
  const Tile tile = test::tiny_tile();
  ASSERT_EQ(tile.owned_count(), 5u);
  EXPECT_EQ(tile.position(4), tile.owned_positions[4]);
  EXPECT_EQ(tile.position(5), tile.ghost_positions[0]);
  EXPECT_EQ(tile.global_id(3), make_global_id(12, 3));
  EXPECT_EQ(tile.global_id(6), make_global_id(tile.ghosts[1].owner, tile.ghosts[1].owner_local));
  EXPECT_FALSE(tile.is_ghost(4));
  EXPECT_TRUE(tile.is_ghost(5));
}

TEST(AttributeSet, KeepsStreamsSortedByNameAndReplacesByName) {
  Tile tile = test::tiny_tile();
  const auto streams = tile.attributes.streams();
  for (std::size_t i = 1; i < streams.size(); ++i) EXPECT_LT(streams[i - 1].name, streams[i].name);
  const std::size_t before = tile.attributes.size();
  tile.set_vertex_attribute("curvature", std::vector<float>(5, 1.5f));
  EXPECT_EQ(tile.attributes.size(), before);
  EXPECT_EQ((*tile.vertex_attribute<float>("curvature"))[4], 1.5f);
  EXPECT_TRUE(tile.attributes.erase("curvature"));
  EXPECT_FALSE(tile.attributes.erase("curvature"));
  EXPECT_EQ(tile.attributes.find("curvature"), nullptr);
}

TEST(Tile, TypedAccessorsAnswerOnlyForTheRightTypeAndDomain) {
  const Tile tile = test::tiny_tile();
  EXPECT_TRUE(tile.vertex_attribute<Vec3f>("normal").has_value());
  EXPECT_EQ(tile.vertex_attribute<Vec3f>("normal")->size(), 5u);
  EXPECT_FALSE(tile.vertex_attribute<float>("normal").has_value());      // wrong type
  EXPECT_FALSE(tile.triangle_attribute<Vec3f>("normal").has_value());    // wrong domain
  EXPECT_FALSE(tile.vertex_attribute<Vec3f>("missing").has_value());
  EXPECT_EQ(tile.triangle_attribute<std::uint32_t>("region")->size(), 4u);
  EXPECT_TRUE(tile.sparse_vertex_attribute("height_override").has_value());
}

TEST(Tile, ValidatesARandomTile) { EXPECT_EQ(violation_of(test::random_tile(3, 100, 20, 300, 1)), ""); }

TEST(Tile, ValidatesAnEmptyTile) { EXPECT_EQ(violation_of(Tile{}), ""); }

TEST(Tile, ValidateRejectsOutOfRangeTriangleRef) {
  Tile tile = test::tiny_tile();
  tile.triangles[2][1] = 7;  // 5 owned + 2 ghosts: refs 0..6
  EXPECT_EQ(violation_of(tile),
            "tile 12: triangle 2 corner 1 refers to vertex 7, the tile has 7 (5 owned + 2 ghosts)");
}

TEST(Tile, ValidateRejectsGhostOwnedByTheTileItself) {
  Tile tile = test::tiny_tile();
  tile.ghosts[1].owner = 12;
  EXPECT_EQ(violation_of(tile), "tile 12: ghost 1 is owned by the tile itself");
}

TEST(Tile, ValidateRejectsTheSameGhostTwice) {
  Tile tile = test::tiny_tile();
  tile.ghosts[1] = tile.ghosts[0];
  EXPECT_NE(violation_of(tile).find("appears twice"), std::string::npos);
}

TEST(Tile, ValidateRejectsGhostPositionsOfAnotherLength) {
  Tile tile = test::tiny_tile();
  tile.ghost_positions.pop_back();
  EXPECT_EQ(violation_of(tile), "tile 12: 2 ghosts but 1 ghost positions");
}

TEST(Tile, ValidateRejectsNonFinitePositionsAndBounds) {
  Tile tile = test::tiny_tile();
  tile.owned_positions[3].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(violation_of(tile), "tile 12: owned vertex 3 is not finite");
  tile = test::tiny_tile();
  tile.ghost_positions[0].z = std::numeric_limits<float>::infinity();
  EXPECT_EQ(violation_of(tile), "tile 12: ghost vertex 0 is not finite");
  tile = test::tiny_tile();
  tile.bounds_min.x = 11.0f;  // beyond bounds_max.x
  EXPECT_NE(violation_of(tile).find("not a finite box"), std::string::npos);
}

TEST(Tile, ValidateRejectsAttributeStreamOfTheWrongLength) {
  Tile tile = test::tiny_tile();
  tile.set_vertex_attribute("normal", std::vector<Vec3f>(4));
  EXPECT_EQ(violation_of(tile), "tile 12: stream 'normal': vertex stream has 4 elements, expected 5");
  tile = test::tiny_tile();
  tile.set_triangle_attribute("region", std::vector<std::uint32_t>(5));
  EXPECT_EQ(violation_of(tile), "tile 12: stream 'region': triangle stream has 5 elements, expected 4");
}

TEST(Tile, ValidateRejectsSparseStreamsOutOfOrderOrOutOfRange) {
  Tile tile = test::tiny_tile();
  tile.set_sparse_vertex_attribute("height_override", {{1, 0.5f}, {1, 0.25f}});
  EXPECT_NE(violation_of(tile).find("not strictly increasing"), std::string::npos);
  tile.set_sparse_vertex_attribute("height_override", {{0, 0.5f}, {5, 0.25f}});
  EXPECT_NE(violation_of(tile).find("refers to vertex 5, the tile owns 5"), std::string::npos);
  tile.set_vertex_attribute("height_override", std::vector<IndexedFloat>(5));
  EXPECT_NE(violation_of(tile).find("belong in a sparse stream"), std::string::npos);
}

TEST(Tile, ValidateRejectsBadStreamNames) {
  for (const char* name : {"", "Normal", "has space", "positions", "triangles"}) {
    Tile tile = test::tiny_tile();
    tile.set_vertex_attribute(name, std::vector<float>(5));
    EXPECT_NE(violation_of(tile).find("not a valid stream name"), std::string::npos) << name;
  }
  EXPECT_TRUE(is_valid_attribute_name("smoothed_normal.pass10"));
  EXPECT_FALSE(is_valid_attribute_name(std::string(65, 'a')));
}

TEST(Tile, MemoryBytesCountsEveryArrayCapacity) {
  Tile tile;
  const std::uint64_t empty = tile.memory_bytes();
  tile.owned_positions.reserve(1000);
  EXPECT_GE(tile.memory_bytes(), empty + 12000);
  tile.triangles.reserve(100);
  tile.set_vertex_attribute("curvature", std::vector<float>(1000));
  EXPECT_GE(tile.memory_bytes(), empty + 12000 + 1200 + 4000);
}

TEST(Tile, EqualityIsBitwise) {
  Tile a = test::tiny_tile();
  Tile b = a;
  EXPECT_TRUE(a == b);
  b.owned_positions[0].x = -b.owned_positions[0].x;
  EXPECT_FALSE(a == b);
  b = a;
  const std::span<const float> original = *a.vertex_attribute<float>("curvature");
  std::vector<float> curvature(original.begin(), original.end());
  ASSERT_TRUE(std::signbit(curvature[0]));
  curvature[0] = 0.0f;  // +0 == -0 as floats, but not as bits
  b.set_vertex_attribute("curvature", curvature);
  EXPECT_FALSE(a == b);
}

}  // namespace
}  // namespace grain::streaming
