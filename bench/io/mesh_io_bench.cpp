// Mesh reader and writer throughput on a 1M-triangle grid, read from the page cache (files written once).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grain/io/mesh_reader.hpp"
#include "grain/io/ply_writer.hpp"
#include "grain/io/stl_writer.hpp"

namespace {

using grain::Triangle;
using grain::Vec3f;

constexpr int kColumns = 1000;
constexpr int kRows = 500;  // 1000 × 500 squares = 1,000,000 triangles

Vec3f grid_point(int i, int j) {
  const float x = 0.1f * static_cast<float>(i);
  const float y = 0.1f * static_cast<float>(j);
  return {x, y, 0.05f * std::sin(x) * std::cos(y)};
}

std::uint32_t grid_index(int i, int j) { return static_cast<std::uint32_t>(j * (kColumns + 1) + i); }

std::vector<std::array<std::uint32_t, 3>> grid_faces() {
  std::vector<std::array<std::uint32_t, 3>> faces;
  faces.reserve(2u * kColumns * kRows);
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kColumns; ++i) {
      faces.push_back({grid_index(i, j), grid_index(i + 1, j), grid_index(i + 1, j + 1)});
      faces.push_back({grid_index(i, j), grid_index(i + 1, j + 1), grid_index(i, j + 1)});
    }
  }
  return faces;
}

std::vector<Vec3f> grid_vertices() {
  std::vector<Vec3f> vertices;
  for (int j = 0; j <= kRows; ++j) {
    for (int i = 0; i <= kColumns; ++i) vertices.push_back(grid_point(i, j));
  }
  return vertices;
}

void append_number(std::string& out, float value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

void append_point(std::string& out, const char* prefix, Vec3f p) {
  out += prefix;
  append_number(out, p.x);
  out += ' ';
  append_number(out, p.y);
  out += ' ';
  append_number(out, p.z);
  out += '\n';
}

// The benchmark's files, written once per process into a temporary folder and removed at exit.
struct Fixture {
  std::filesystem::path dir;
  std::vector<Vec3f> vertices = grid_vertices();
  std::vector<std::array<std::uint32_t, 3>> faces = grid_faces();
  std::vector<Triangle> triangles;

  Fixture() {
    dir = std::filesystem::temp_directory_path() / ("grain-mesh-bench-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    for (const auto& f : faces) triangles.push_back({{vertices[f[0]], vertices[f[1]], vertices[f[2]]}});
    write_stl_binary(dir / "grid.stl");
    write_ply_binary(dir / "grid.ply");
    write_text(dir / "grid_ascii.stl", stl_ascii());
    write_text(dir / "grid.obj", obj());
  }
  ~Fixture() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }

  void write_stl_binary(const std::filesystem::path& path) const {
    auto writer = grain::io::StlWriter::create(path);
    if (!writer.ok() || !writer.value().write(triangles).ok() || !writer.value().finish().ok()) std::abort();
  }

  void write_ply_binary(const std::filesystem::path& path) const {
    grain::io::PlyWriteOptions options;
    options.vertex_count = vertices.size();
    options.face_count = faces.size();
    auto writer = grain::io::PlyWriter::create(path, options);
    if (!writer.ok()) std::abort();
    for (const Vec3f& v : vertices) {
      if (!writer.value().write_vertex(v).ok()) std::abort();
    }
    for (const auto& f : faces) {
      if (!writer.value().write_face(f).ok()) std::abort();
    }
    if (!writer.value().finish().ok()) std::abort();
  }

  std::string stl_ascii() const {
    std::string out = "solid grid\n";
    for (const Triangle& t : triangles) {
      out += "facet normal 0 0 1\nouter loop\n";
      for (const Vec3f& v : t.v) append_point(out, "vertex ", v);
      out += "endloop\nendfacet\n";
    }
    return out + "endsolid grid\n";
  }

  std::string obj() const {
    std::string out;
    for (const Vec3f& v : vertices) append_point(out, "v ", v);
    for (const auto& f : faces) {
      out += "f " + std::to_string(f[0] + 1) + ' ' + std::to_string(f[1] + 1) + ' ' + std::to_string(f[2] + 1) + '\n';
    }
    return out;
  }

  static void write_text(const std::filesystem::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary).write(text.data(), static_cast<std::streamsize>(text.size()));
  }
};

const Fixture& fixture() {
  static const Fixture instance;
  return instance;
}

void read_file(benchmark::State& state, const std::string& name) {
  const std::filesystem::path path = fixture().dir / name;
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  std::vector<Triangle> chunk(1 << 16);
  std::uint64_t triangles = 0;
  for (auto _ : state) {
    auto reader = grain::io::open_mesh_reader(path);
    if (!reader.ok()) {
      state.SkipWithError(reader.error().message.c_str());
      return;
    }
    for (;;) {
      auto n = reader.value()->read(chunk);
      if (!n.ok()) {
        state.SkipWithError(n.error().message.c_str());
        return;
      }
      if (n.value() == 0) break;
      triangles += n.value();
      benchmark::DoNotOptimize(chunk.data());
    }
  }
  state.SetBytesProcessed(bytes * state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(triangles));
  state.counters["file_MB"] = static_cast<double>(bytes) / 1e6;
}

void BM_StlBinary_Read(benchmark::State& state) { read_file(state, "grid.stl"); }
void BM_StlAscii_Read(benchmark::State& state) { read_file(state, "grid_ascii.stl"); }
void BM_PlyBinary_Read(benchmark::State& state) { read_file(state, "grid.ply"); }
void BM_Obj_Read(benchmark::State& state) { read_file(state, "grid.obj"); }

void BM_StlBinary_Write(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) f.write_stl_binary(f.dir / "written.stl");
  state.SetBytesProcessed(static_cast<std::int64_t>(84 + 50 * f.triangles.size()) * state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(f.triangles.size()) * state.iterations());
}

// The encode-and-write part alone, into the page cache: create and finish (fsync, rename) are not timed. Durable
// writes are measured by BM_StlBinary_Write; their speed is the disk's.
void BM_StlBinary_WriteToPageCache(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    state.PauseTiming();
    auto writer = grain::io::StlWriter::create(f.dir / "written.stl");
    if (!writer.ok()) std::abort();
    state.ResumeTiming();
    if (!writer.value().write(f.triangles).ok()) std::abort();
    state.PauseTiming();
    if (!writer.value().finish().ok()) std::abort();
    state.ResumeTiming();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(84 + 50 * f.triangles.size()) * state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(f.triangles.size()) * state.iterations());
}

void BM_PlyBinary_Write(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) f.write_ply_binary(f.dir / "written.ply");
  state.SetBytesProcessed(static_cast<std::int64_t>(std::filesystem::file_size(f.dir / "written.ply")) *
                          state.iterations());
  state.SetItemsProcessed(static_cast<std::int64_t>(f.faces.size()) * state.iterations());
}

BENCHMARK(BM_StlBinary_Read)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StlAscii_Read)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlyBinary_Read)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Obj_Read)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StlBinary_Write)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StlBinary_WriteToPageCache)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlyBinary_Write)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
