// The consumer: makes the demo octant with grain::core, writes it as binary STL with grain::io, ingests it and
// computes its normals with grain::streaming, and checks the counts agree. Usage: grain_consumer SCRATCH_DIR
#include <cstdio>
#include <filesystem>
#include <vector>

#include "grain/core/demo_parts.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/streaming/ingest.hpp"
#include "grain/streaming/normals.hpp"

namespace {

int fail(const grain::Error& error) {
  std::fprintf(stderr, "grain_consumer: %s\n", error.message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: grain_consumer SCRATCH_DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);

  auto part = grain::DemoPartGenerator::create({.shape = grain::DemoShape::Octant, .edge_length_mm = 2.0});
  if (!part.ok()) return fail(part.error());
  auto writer = grain::io::StlWriter::create(dir / "octant.stl");
  if (!writer.ok()) return fail(writer.error());
  std::vector<grain::Triangle> chunk(4096);
  while (const std::size_t n = part.value().generate(chunk)) {
    if (auto s = writer.value().write(std::span(chunk).first(n)); !s.ok()) return fail(s.error());
  }
  if (auto s = writer.value().finish(); !s.ok()) return fail(s.error());

  grain::streaming::IngestOptions ingest{.input = dir / "octant.stl", .work_dir = dir / "work"};
  auto ingested = grain::streaming::ingest_mesh(ingest);
  if (!ingested.ok()) return fail(ingested.error());
  auto normals = grain::streaming::compute_normals({.work_dir = dir / "work"});
  if (!normals.ok()) return fail(normals.error());

  const std::uint64_t made = part.value().triangle_count();
  const std::uint64_t tiled = ingested.value().manifest.counts.triangles;
  std::printf("grain_consumer: %llu triangles made, %llu in %zu tiles, normals done\n",
              static_cast<unsigned long long>(made), static_cast<unsigned long long>(tiled),
              ingested.value().manifest.tiles.size());
  return made == tiled && made > 0 ? 0 : 1;
}
