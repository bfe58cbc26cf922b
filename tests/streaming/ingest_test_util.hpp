// Helpers of the ingest and export tests: writing demo parts, ingesting with small options, comparing triangle sets.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <filesystem>
#include <string>
#include <vector>

#include "grain/core/demo_parts.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/export.hpp"
#include "grain/streaming/ingest.hpp"
#include "support/mesh_files.hpp"

namespace grain::streaming::test_util {

/// A demo part written as binary STL with grain's StlWriter.
inline void write_demo_part(const std::filesystem::path& path, DemoShape shape, double edge_mm) {
  auto generator = DemoPartGenerator::create({.shape = shape, .edge_length_mm = edge_mm});
  ASSERT_TRUE(generator.ok());
  auto writer = io::StlWriter::create(path);
  ASSERT_TRUE(writer.ok());
  std::vector<Triangle> chunk(4096);
  while (const std::size_t n = generator.value().generate(chunk)) {
    ASSERT_TRUE(writer.value().write(std::span(chunk).first(n)).ok());
  }
  ASSERT_TRUE(writer.value().finish().ok());
}

/// SplitMix64's finaliser: a well-mixed hash of x.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// A demo part whose corners move by up to a fifth of `edge_mm` per axis, by a hash of their position bits: shared
/// corners move alike (the part still welds), and the coordinates lose the lattice structure that makes many float
/// sums exact, so a sum taken in another order would show in the bits.
inline void write_jittered_demo_part(const std::filesystem::path& path, DemoShape shape, double edge_mm) {
  write_demo_part(path, shape, edge_mm);
  auto soup = test::read_all_triangles(path);
  ASSERT_TRUE(soup.ok());
  for (Triangle& t : soup.value()) {
    for (Vec3f& p : t.v) {
      std::uint64_t h = mix((std::uint64_t{std::bit_cast<std::uint32_t>(p.x)} << 32 | std::bit_cast<std::uint32_t>(p.y)) ^
                            mix(std::bit_cast<std::uint32_t>(p.z)));
      for (int a = 0; a < 3; ++a) {
        h = mix(h);
        const double unit = static_cast<double>(h >> 11) / 9007199254740992.0 - 0.5;  // [-0.5, 0.5)
        p[a] = static_cast<float>(p[a] + 0.4 * edge_mm * unit);
      }
    }
  }
  auto writer = io::StlWriter::create(path);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer.value().write(soup.value()).ok());
  ASSERT_TRUE(writer.value().finish().ok());
}

inline IngestOptions small_options(const std::filesystem::path& input, const std::filesystem::path& work,
                                   std::uint32_t tile_triangles = kMinTileTriangles) {
  IngestOptions o;
  o.input = input;
  o.work_dir = work;
  o.tile_triangles = tile_triangles;
  o.memory_budget_bytes = kMinIngestMemoryBytes;
  return o;
}

using TriangleBits = std::array<std::uint32_t, 9>;

/// Corner bits with -0 as +0 (ingest's welded positions), triangles sorted: a multiset to compare.
inline std::vector<TriangleBits> sorted_bits(const std::vector<Triangle>& triangles, bool drop_collapsed = true) {
  std::vector<TriangleBits> out;
  for (const Triangle& t : triangles) {
    TriangleBits b{};
    for (int c = 0; c < 3; ++c) {
      for (int a = 0; a < 3; ++a) {
        const float v = t.v[c][a];
        b[3 * c + a] = std::bit_cast<std::uint32_t>(v == 0.0f ? 0.0f : v);
      }
    }
    const auto same = [&](int i, int j) {
      return b[3 * i] == b[3 * j] && b[3 * i + 1] == b[3 * j + 1] && b[3 * i + 2] == b[3 * j + 2];
    };
    if (drop_collapsed && (same(0, 1) || same(1, 2) || same(0, 2))) continue;
    out.push_back(b);
  }
  std::sort(out.begin(), out.end());
  return out;
}

/// Exports the work folder to STL and reads the triangles back.
inline std::vector<Triangle> exported_triangles(const std::filesystem::path& work, const std::filesystem::path& out) {
  auto store = TileStore::open(work, 16 << 20);
  EXPECT_TRUE(store.ok()) << (store.ok() ? "" : store.error().message);
  if (!store.ok()) return {};
  auto report = export_mesh(store.value(), {.output = out, .format = ExportFormat::Stl,
                                            .normals = false, .on_progress = {}, .is_cancelled = {}});
  EXPECT_TRUE(report.ok()) << (report.ok() ? "" : report.error().message);
  auto triangles = test::read_all_triangles(out);
  EXPECT_TRUE(triangles.ok());
  return triangles.ok() ? triangles.value() : std::vector<Triangle>{};
}

}  // namespace grain::streaming::test_util
