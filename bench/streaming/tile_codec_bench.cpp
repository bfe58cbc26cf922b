// Encode and decode speed of the tile format on a realistic fine tile: a wavy surface meshed at 0.05 mm, 2^17
// triangles, with the encoded size per triangle beside the speed. Bytes per second count the tile's raw stream bytes
// (what decoding produces), items per second its triangles.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "grain/streaming/tile_codec.hpp"

namespace grain::streaming {
namespace {

constexpr std::uint32_t kCells = 256;  // 256 x 256 cells, two triangles each: 2^17 triangles
constexpr float kSpacingMm = 0.05f;

enum class Order { Grid = 0, Scrambled = 1 };

Vec3f surface_point(std::uint32_t i, std::uint32_t j) {
  const float x = 100.0f + kSpacingMm * float(i);  // an arbitrary place in a part's coordinates
  const float y = -40.0f + kSpacingMm * float(j);
  return {x, y, 12.0f + 0.8f * std::sin(x * 0.7f) * std::cos(y * 0.45f) + 0.05f * std::sin(3.1f * x + 2.3f * y)};
}

Vec3f unit_normal(Vec3f a, Vec3f b, Vec3f c) { return normalized(cross(b - a, c - a)); }

// The tile's last column of vertices belongs to its neighbour (ghosts). Grid order numbers vertices and triangles
// row by row, as a tile built in scan order; Scrambled shuffles the triangles and numbers vertices by first use,
// the order a triangle soup from a CAD exporter arrives in.
Tile wavy_tile(Order order, bool with_attributes) {
  const std::uint32_t n = kCells + 1;
  std::vector<std::array<std::uint32_t, 3>> grid_triangles;
  grid_triangles.reserve(2 * kCells * kCells);
  for (std::uint32_t j = 0; j < kCells; ++j) {
    for (std::uint32_t i = 0; i < kCells; ++i) {
      const std::uint32_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      grid_triangles.push_back({a, b, c});
      grid_triangles.push_back({b, d, c});
    }
  }
  if (order == Order::Scrambled) std::shuffle(grid_triangles.begin(), grid_triangles.end(), std::mt19937(42));

  // Number vertices: owned ones (i < kCells) in order of first use, ghosts (i == kCells) after them.
  constexpr std::uint32_t kUnset = 0xffffffffu;
  std::vector<std::uint32_t> local(n * n, kUnset);
  Tile tile;
  tile.id = 17;
  std::vector<std::uint32_t> ghost_grid;
  for (const auto& t : grid_triangles) {
    for (const std::uint32_t g : t) {
      if (local[g] != kUnset || g % n == kCells) continue;
      local[g] = tile.owned_count();
      tile.owned_positions.push_back(surface_point(g % n, g / n));
    }
  }
  for (const auto& t : grid_triangles) {
    for (const std::uint32_t g : t) {
      if (local[g] != kUnset) continue;
      local[g] = tile.owned_count() + tile.ghost_count();
      tile.ghosts.push_back({18, g / n});
      tile.ghost_positions.push_back(surface_point(g % n, g / n));
    }
  }
  for (const auto& t : grid_triangles) tile.triangles.push_back({local[t[0]], local[t[1]], local[t[2]]});
  tile.bounds_min = surface_point(0, 0) - Vec3f{0.0f, 0.0f, 1.0f};
  tile.bounds_max = {100.0f + kSpacingMm * kCells, -40.0f + kSpacingMm * kCells, 13.0f};
  if (with_attributes) {
    std::vector<Vec3f> normals(tile.owned_count());
    std::vector<std::uint32_t> region(tile.triangle_count());
    for (std::uint32_t t = 0; t < tile.triangle_count(); ++t) {
      const auto& tri = tile.triangles[t];
      const Vec3f nt = unit_normal(tile.position(tri[0]), tile.position(tri[1]), tile.position(tri[2]));
      for (const std::uint32_t r : tri) {
        if (r < tile.owned_count()) normals[r] += nt;
      }
      region[t] = nt.z > 0.99f ? 0u : (nt.x > 0.0f ? 1u : 2u);  // a coarse normal-bin label
    }
    for (Vec3f& v : normals) v = normalized(v);
    tile.set_vertex_attribute("normal", std::move(normals));
    tile.set_triangle_attribute("region", std::move(region));
  }
  return tile;
}

// Arguments: order (0 grid, 1 scrambled), attributes (0 core streams only, 1 with normal and region),
// filters (0 automatic, 1 None, 2 Shuffle, 3 DeltaShuffle for every stream).
TileCodecOptions options_of(const benchmark::State& state) {
  TileCodecOptions options;
  if (state.range(2) != 0) {
    options.automatic_filters = false;
    options.filter = static_cast<TileStreamFilter>(state.range(2) - 1);
  }
  return options;
}

std::uint64_t raw_bytes(const Tile& tile) {
  std::uint64_t bytes = tile.owned_positions.size() * 12 + tile.ghosts.size() * 20 + tile.triangles.size() * 12;
  for (const AttributeStream& s : tile.attributes.streams()) bytes += s.size() * attribute_element_bytes(s.type());
  return bytes;
}

void report(benchmark::State& state, const Tile& tile, std::size_t encoded_bytes) {
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * raw_bytes(tile)));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * tile.triangle_count()));
  state.counters["encoded_B_per_tri"] = double(encoded_bytes) / tile.triangle_count();
  state.counters["raw_B_per_tri"] = double(raw_bytes(tile)) / tile.triangle_count();
}

void BM_TileCodec_Encode(benchmark::State& state) {
  const Tile tile = wavy_tile(static_cast<Order>(state.range(0)), state.range(1) != 0);
  const TileCodecOptions options = options_of(state);
  std::size_t encoded = 0;
  for (auto _ : state) {
    Result<std::vector<std::byte>> bytes = encode_tile(tile, options);
    if (!bytes.ok()) {
      state.SkipWithError(bytes.error().message.c_str());
      return;
    }
    encoded = bytes.value().size();
    benchmark::DoNotOptimize(bytes.value().data());
  }
  report(state, tile, encoded);
}

void BM_TileCodec_Decode(benchmark::State& state) {
  const Tile tile = wavy_tile(static_cast<Order>(state.range(0)), state.range(1) != 0);
  Result<std::vector<std::byte>> bytes = encode_tile(tile, options_of(state));
  if (!bytes.ok()) {
    state.SkipWithError(bytes.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    Result<Tile> decoded = decode_tile(bytes.value(), "bench");
    if (!decoded.ok()) {
      state.SkipWithError(decoded.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(decoded.value().triangles.data());
  }
  report(state, tile, bytes.value().size());
}

void codec_arguments(benchmark::internal::Benchmark* b) {
  b->ArgNames({"scrambled", "attributes", "filters"});
  for (const int order : {0, 1}) {
    for (const int attributes : {0, 1}) {
      for (const int filters : {0, 1, 2, 3}) b->Args({order, attributes, filters});
    }
  }
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_TileCodec_Encode)->Apply(codec_arguments);
BENCHMARK(BM_TileCodec_Decode)->Apply(codec_arguments);

}  // namespace
}  // namespace grain::streaming
