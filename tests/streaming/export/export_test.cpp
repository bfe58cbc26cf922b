// export_mesh and TileStore: STL and PLY carry the ingested triangles, PLY indices are the prefix-sum global ids,
// normals travel as nx ny nz, the store writes tiles back and records stages, and bad requests fail by name.
#include "grain/streaming/export.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "grain/streaming/normals.hpp"
#include "grain/streaming/tile_codec.hpp"
#include "streaming/ingest_test_util.hpp"
#include "support/test_paths.hpp"

namespace grain::streaming {
namespace {

using test::ScratchDir;
using namespace test_util;

class ExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    input_ = dir_ / "octant.stl";
    write_demo_part(input_, DemoShape::Octant, 1.0);
    auto report = ingest_mesh(small_options(input_, dir_ / "w"));
    ASSERT_TRUE(report.ok()) << report.error().message;
    ASSERT_GT(report.value().manifest.tiles.size(), 1u);
  }

  TileStore open_store() {
    auto store = TileStore::open(dir_ / "w", 16 << 20);
    EXPECT_TRUE(store.ok());
    return std::move(store).value();
  }

  ScratchDir dir_;
  std::filesystem::path input_;
};

// A stop asked between tiles leaves nothing at the output path, nor a temporary beside it, in either format.
TEST_F(ExportTest, ACancelledExportLeavesNoFile) {
  TileStore store = open_store();
  for (const ExportFormat format : {ExportFormat::Stl, ExportFormat::Ply}) {
    int asked = 0;
    auto stopped = export_mesh(store, {.output = dir_ / "stopped.out", .format = format, .normals = false,
                                       .on_progress = {}, .is_cancelled = [&] { return ++asked > 1; }});
    ASSERT_FALSE(stopped.ok());
    EXPECT_EQ(stopped.error().code, ErrorCode::Cancelled) << stopped.error().message;
    EXPECT_GT(asked, 1);
    for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
      EXPECT_EQ(entry.path().filename().string().find("stopped"), std::string::npos) << entry.path();
    }
  }
}

TEST_F(ExportTest, PlyHoldsTheSameTrianglesAsStlWithEveryVertexOnce) {
  TileStore store = open_store();
  auto ply = export_mesh(store, {.output = dir_ / "out.ply", .format = ExportFormat::Ply,
                                 .normals = false, .on_progress = {}, .is_cancelled = {}});
  ASSERT_TRUE(ply.ok()) << ply.error().message;
  EXPECT_EQ(ply.value().vertices, store.manifest().counts.vertices);
  auto from_ply = test::read_all_triangles(dir_ / "out.ply");
  ASSERT_TRUE(from_ply.ok()) << from_ply.error().message;
  auto original = test::read_all_triangles(input_);
  ASSERT_TRUE(original.ok());
  EXPECT_EQ(sorted_bits(from_ply.value(), false), sorted_bits(original.value()));
}

// The vertex records of a binary PLY written by PlyWriter with float x y z nx ny nz.
std::vector<float> ply_vertex_floats(const std::string& bytes, std::size_t vertices) {
  const std::size_t header_end = bytes.find("end_header\n");
  EXPECT_NE(header_end, std::string::npos);
  std::vector<float> values(vertices * 6);
  std::memcpy(values.data(), bytes.data() + header_end + 11, values.size() * 4);
  return values;
}

TEST_F(ExportTest, PlyCarriesTheTilesNormalsWrittenBackThroughTheStore) {
  TileStore store = open_store();
  for (TileId id = 0; id < store.tile_count(); ++id) {
    auto tile = store.tile(id);
    ASSERT_TRUE(tile.ok());
    Tile t = *tile.value();
    std::vector<Vec3f> normals;
    for (const Vec3f& p : t.owned_positions) normals.push_back(normalized(p));
    t.set_vertex_attribute("normal", std::move(normals));
    ASSERT_TRUE(store.write_tile(t).ok());
  }
  ASSERT_TRUE(store.mark_stage_done("normals", {.done = true, .seconds = 0.5, .peak_rss_bytes = 1}).ok());
  auto reopened = TileStore::open(dir_ / "w", 16 << 20);
  ASSERT_TRUE(reopened.ok());
  EXPECT_TRUE(reopened.value().manifest().is_stage_done("normals"));
  EXPECT_EQ(reopened.value().manifest().tiles, store.manifest().tiles) << "tile byte counts persisted";

  auto ply = export_mesh(reopened.value(), {.output = dir_ / "n.ply", .format = ExportFormat::Ply,
                                            .normals = true, .on_progress = {}, .is_cancelled = {}});
  ASSERT_TRUE(ply.ok()) << ply.error().message;
  EXPECT_STREQ(ply.value().normal_stream, "normal");
  const std::string bytes = test::read_bytes(dir_ / "n.ply");
  EXPECT_NE(bytes.find("property float nx\nproperty float ny\nproperty float nz\n"), std::string::npos);
  const auto values = ply_vertex_floats(bytes, ply.value().vertices);
  for (std::size_t v = 0; v < ply.value().vertices; ++v) {
    const Vec3f p{values[6 * v], values[6 * v + 1], values[6 * v + 2]};
    const Vec3f n{values[6 * v + 3], values[6 * v + 4], values[6 * v + 5]};
    ASSERT_EQ(n, normalized(p)) << "vertex " << v;
  }
}

TEST_F(ExportTest, NormalsNeedAPlyOutputAndANormalStream) {
  TileStore store = open_store();
  auto stl = export_mesh(store, {.output = dir_ / "n.stl", .format = ExportFormat::Stl,
                                 .normals = true, .on_progress = {}, .is_cancelled = {}});
  ASSERT_FALSE(stl.ok());
  EXPECT_EQ(stl.error().code, ErrorCode::InvalidArgument);
  auto ply = export_mesh(store, {.output = dir_ / "n.ply", .format = ExportFormat::Ply,
                                 .normals = true, .on_progress = {}, .is_cancelled = {}});
  ASSERT_FALSE(ply.ok());
  EXPECT_NE(ply.error().message.find("made by the normals stage"), std::string::npos) << ply.error().message;
  EXPECT_EQ(ply.error().missing_stage, kNormalsStage);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "n.ply")) << "no partial output";
}

TEST_F(ExportTest, FormatComesFromTheExtension) {
  EXPECT_EQ(export_format_for("a/B.STL").value(), ExportFormat::Stl);
  EXPECT_EQ(export_format_for("x.ply").value(), ExportFormat::Ply);
  EXPECT_FALSE(export_format_for("x.obj").ok());
}

TEST_F(ExportTest, StoreRefusesGeometryChangesAndUnknownTiles) {
  TileStore store = open_store();
  auto tile = store.tile(0);
  ASSERT_TRUE(tile.ok());
  Tile t = *tile.value();
  t.triangles.pop_back();
  EXPECT_EQ(store.write_tile(t).error().code, ErrorCode::InvalidArgument);
  EXPECT_FALSE(store.tile(store.tile_count()).ok());
  EXPECT_FALSE(store.mark_stage_done("ingest", {}).ok());
}

TEST_F(ExportTest, StoreNamesACorruptTileFile) {
  TileStore store = open_store();
  const auto path = store.tile_path(1);
  std::string bytes = test::read_bytes(path);
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x55);
  test::write_bytes(path, bytes);
  auto tile = store.tile(1);
  ASSERT_FALSE(tile.ok());
  EXPECT_NE(tile.error().message.find(path.string()), std::string::npos) << tile.error().message;
}

TEST_F(ExportTest, StoreRefusesAFolderWithoutAFinishedIngest) {
  std::filesystem::remove(manifest_path(dir_ / "w"));
  auto store = TileStore::open(dir_ / "w", 1 << 20);
  ASSERT_FALSE(store.ok());
  EXPECT_NE(store.error().message.find("manifest.json"), std::string::npos);
}

}  // namespace
}  // namespace grain::streaming
