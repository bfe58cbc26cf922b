// Helpers of the tests of the stages after ingest (label, plan, apply): small meshes and textures, running ingest and
// normals, controlling the binning normals, and checking that a record reader refuses broken keys.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/normals.hpp"
#include "grain/streaming/tile_store.hpp"
#include "streaming/ingest_test_util.hpp"

namespace grain::streaming::test_util {

/// A flat grid of nx x ny squares of side `pitch` at height z, from (x0, y0), two triangles a square facing +z.
inline std::vector<Triangle> flat_grid(int nx, int ny, float pitch, float x0 = 0, float y0 = 0, float z = 0) {
  std::vector<Triangle> out;
  const auto p = [&](int i, int j) { return Vec3f{x0 + pitch * static_cast<float>(i), y0 + pitch * static_cast<float>(j), z}; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      out.push_back({{p(i, j), p(i + 1, j), p(i + 1, j + 1)}});
      out.push_back({{p(i, j), p(i + 1, j + 1), p(i, j + 1)}});
    }
  }
  return out;
}

inline void write_stl(const std::filesystem::path& path, const std::vector<Triangle>& triangles) {
  auto writer = io::StlWriter::create(path);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(triangles).ok());
  ASSERT_TRUE(writer.value().finish().ok());
}

/// Ingests `input` into `work` with small tiles, then computes normals with `passes` smoothing passes.
inline void ingest_and_normals(const std::filesystem::path& input, const std::filesystem::path& work,
                               std::uint32_t tile_triangles = kMinTileTriangles, std::uint32_t passes = 10) {
  auto ingested = ingest_mesh(small_options(input, work, tile_triangles));
  ASSERT_TRUE(ingested.ok()) << ingested.error().message;
  NormalsOptions o;
  o.work_dir = work;
  o.smoothing_passes = passes;
  auto normals = compute_normals(o);
  ASSERT_TRUE(normals.ok()) << normals.error().message;
}

// Replaces every vertex's smoothed normal by normal_at(position): binning normals the test controls exactly.
inline void set_smoothed_normals(const std::filesystem::path& work, const std::function<Vec3f(Vec3f)>& normal_at) {
  auto store = TileStore::open(work, 64 << 20);
  ASSERT_TRUE(store.ok());
  for (TileId id = 0; id < store.value().tile_count(); ++id) {
    auto loaded = store.value().tile(id);
    ASSERT_TRUE(loaded.ok());
    Tile tile = *loaded.value();
    std::vector<Vec3f> n(tile.owned_count());
    for (std::uint32_t v = 0; v < n.size(); ++v) n[v] = normal_at(tile.owned_positions[v]);
    tile.set_vertex_attribute(std::string(kSmoothedNormalStream), std::move(n));
    ASSERT_TRUE(store.value().write_tile(tile).ok());
  }
}

/// A procedural leather of size_px² at pixel_mm a pixel with 2 mm cells, written to DIR/grainN.exr.
inline std::filesystem::path write_test_texture(const std::filesystem::path& dir, std::int32_t size_px = 256,
                                                double pixel_mm = 0.2) {
  ProceduralGrainOptions o;
  o.size_px = size_px;
  o.pixel_pitch_mm = pixel_mm;
  o.cell_size_mm = 2.0;
  auto map = make_procedural_grain(o);
  EXPECT_TRUE(map.ok());
  const std::filesystem::path path = dir / ("grain" + std::to_string(size_px) + ".exr");
  EXPECT_TRUE(io::write_height_map(path, map.value()).ok());
  return path;
}

/// One edit of a record's text: the first `from` becomes `to`, and the reader's message must name `key`.
struct RecordEdit {
  std::string from, to, key;
};

/// Writes each edit of `good` to `path` in turn and expects `read()` to refuse it, naming the key and `file_name`
/// (the corpus of malformed records); leaves the last edit at `path`.
template <class Read>
void expect_each_edit_refused(const std::filesystem::path& path, const std::string& good,
                              std::span<const RecordEdit> edits, const std::string& file_name, Read read) {
  for (const RecordEdit& edit : edits) {
    std::string text = good;
    const std::size_t at = text.find(edit.from);
    ASSERT_NE(at, std::string::npos) << edit.from;
    text.replace(at, edit.from.size(), edit.to);
    test::write_bytes(path, text);
    auto result = read();
    ASSERT_FALSE(result.ok()) << edit.to;
    EXPECT_NE(result.error().message.find(edit.key), std::string::npos) << result.error().message;
    EXPECT_NE(result.error().message.find(file_name), std::string::npos) << result.error().message;
  }
}

}  // namespace grain::streaming::test_util
