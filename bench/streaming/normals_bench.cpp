// Benchmarks of the normals stage's kernels on one tile of 2^17 triangles (a wavy 256 x 256 quad grid): the
// smoothing sweep of a pass, and the area-weighted normals of every vertex.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "grain/streaming/normals.hpp"

namespace {

using grain::Vec3d;
using grain::Vec3f;
using namespace grain::streaming;

constexpr int kQuads = 256;  // 2 * 256^2 = 2^17 triangles
constexpr int kSide = kQuads + 1;

struct GridTile {
  std::vector<Vec3f> positions;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  NormalRing ring;
  std::vector<Vec3f> normals;
};

Vec3f grid_point(int i, int j) {
  const float x = 0.05f * static_cast<float>(i), y = 0.05f * static_cast<float>(j);
  return {x, y, 0.3f * std::sin(x) * std::cos(0.7f * y)};
}

GridTile make_grid_tile() {
  GridTile t;
  for (int j = 0; j < kSide; ++j) {
    for (int i = 0; i < kSide; ++i) t.positions.push_back(grid_point(i, j));
  }
  const auto id = [](int i, int j) { return static_cast<std::uint32_t>(j * kSide + i); };
  for (int j = 0; j < kQuads; ++j) {
    for (int i = 0; i < kQuads; ++i) {
      t.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  std::vector<std::vector<std::uint32_t>> rings(t.positions.size());
  for (const auto& tri : t.triangles) {
    for (int c = 0; c < 3; ++c) {
      rings[tri[c]].push_back(tri[(c + 1) % 3]);
      rings[tri[c]].push_back(tri[(c + 2) % 3]);
    }
  }
  for (auto& r : rings) {
    std::sort(r.begin(), r.end(),
              [&](std::uint32_t a, std::uint32_t b) { return position_key(t.positions[a]) < position_key(t.positions[b]); });
    r.erase(std::unique(r.begin(), r.end()), r.end());
    t.ring.neighbours.insert(t.ring.neighbours.end(), r.begin(), r.end());
    t.ring.offsets.push_back(static_cast<std::uint32_t>(t.ring.neighbours.size()));
  }
  std::vector<std::vector<Vec3d>> areas(t.positions.size());
  for (const auto& tri : t.triangles) {
    const auto a = triangle_area_vector(t.positions[tri[0]], t.positions[tri[1]], t.positions[tri[2]]);
    for (const std::uint32_t v : tri) areas[v].push_back(a.value_or(Vec3d{}));
  }
  for (auto& a : areas) t.normals.push_back(area_weighted_normal(a));
  return t;
}

const GridTile& grid_tile() {
  static const GridTile tile = make_grid_tile();
  return tile;
}

void BM_Normals_Pass(benchmark::State& state) {
  const GridTile& t = grid_tile();
  std::vector<Vec3f> current = t.normals, next(current.size());
  for (auto _ : state) {
    smooth_ring(t.ring, current, next);
    std::swap(current, next);
    benchmark::DoNotOptimize(current.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(current.size()));
  state.counters["vertices"] = static_cast<double>(current.size());
  state.counters["triangles"] = static_cast<double>(t.triangles.size());
}
BENCHMARK(BM_Normals_Pass)->Unit(benchmark::kMillisecond);

void BM_Normals_AreaWeighted(benchmark::State& state) {
  const GridTile& t = grid_tile();
  // Each vertex's contributions, as phase "area" gathers them (CSR), then sorted and summed per vertex.
  std::vector<std::uint32_t> offsets{0};
  std::vector<Vec3d> contributions;
  {
    std::vector<std::vector<Vec3d>> areas(t.positions.size());
    for (const auto& tri : t.triangles) {
      const auto a = triangle_area_vector(t.positions[tri[0]], t.positions[tri[1]], t.positions[tri[2]]);
      for (const std::uint32_t v : tri) areas[v].push_back(a.value_or(Vec3d{}));
    }
    for (const auto& a : areas) {
      contributions.insert(contributions.end(), a.begin(), a.end());
      offsets.push_back(static_cast<std::uint32_t>(contributions.size()));
    }
  }
  std::vector<Vec3d> scratch = contributions;
  std::vector<Vec3f> out(t.positions.size());
  for (auto _ : state) {
    std::copy(contributions.begin(), contributions.end(), scratch.begin());
    for (std::size_t v = 0; v + 1 < offsets.size(); ++v) {
      out[v] = area_weighted_normal(std::span(scratch).subspan(offsets[v], offsets[v + 1] - offsets[v]));
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(out.size()));
}
BENCHMARK(BM_Normals_AreaWeighted)->Unit(benchmark::kMillisecond);

}  // namespace
