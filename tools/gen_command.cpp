// `grain gen part` and `grain gen texture`: the built-in demo parts and procedural grains.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/core/demo_parts.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/io/stl_writer.hpp"

namespace grain::tools {

namespace {

struct GenPartArgs {
  std::string shape = "octant";
  double edge_mm = 1.0;
  std::string output;
};

struct GenTextureArgs {
  std::string kind = "leather";
  int size_px = 1024;
  double pitch_mm = 0.05;
  std::uint64_t seed = 1;
  double cell_mm = 0.5;
  std::string output;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Streams the part into a binary STL through a fixed buffer, so memory does not grow with the triangle count.
Status write_demo_part(DemoPartGenerator& generator, const std::string& output) {
  auto writer = io::StlWriter::create(output);
  GRAIN_TRY(writer);
  std::vector<Triangle> chunk(1 << 15);
  while (const std::size_t n = generator.generate(chunk)) {
    GRAIN_TRY(writer.value().write(std::span(chunk).first(n)));
  }
  return writer.value().finish();
}

int run_gen_part(const GenPartArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  auto shape = parse_demo_shape(args.shape);
  if (!shape.ok()) return report_error(shape.error());
  auto generator = DemoPartGenerator::create({.shape = shape.value(), .edge_length_mm = args.edge_mm});
  if (!generator.ok()) return report_error(generator.error());
  if (Status s = write_demo_part(generator.value(), args.output); !s.ok()) return report_error(s.error());
  std::printf("wrote %s: %s part, %llu triangles, edge %.4g mm, %.2f s\n", args.output.c_str(), args.shape.c_str(),
              static_cast<unsigned long long>(generator.value().triangle_count()), args.edge_mm,
              seconds_since(start));
  return kExitOk;
}

int run_gen_texture(const GenTextureArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto kind = parse_procedural_grain_kind(args.kind);
  if (!kind) {
    return report_error(error_in(ErrorCode::InvalidArgument, "--kind", "must be leather or cells, not " + args.kind));
  }
  auto map = make_procedural_grain({.kind = *kind,
                                    .size_px = args.size_px,
                                    .pixel_pitch_mm = args.pitch_mm,
                                    .seed = args.seed,
                                    .cell_size_mm = args.cell_mm});
  if (!map.ok()) return report_error(map.error());
  if (Status s = io::write_height_map(args.output, map.value()); !s.ok()) return report_error(s.error());
  std::printf("wrote %s: %s grain, %d x %d px at %.4g mm/px (%.4g x %.4g mm), seed %llu, %.2f s\n",
              args.output.c_str(), args.kind.c_str(), args.size_px, args.size_px, args.pitch_mm,
              args.size_px * args.pitch_mm, args.size_px * args.pitch_mm, static_cast<unsigned long long>(args.seed),
              seconds_since(start));
  return kExitOk;
}

}  // namespace

void register_gen(CLI::App& app, Action& action) {
  CLI::App* gen = app.add_subcommand("gen", "Make demo and test inputs: parts and procedural grains");
  gen->require_subcommand(1);

  auto part_args = std::make_shared<GenPartArgs>();
  CLI::App* part = gen->add_subcommand("part", "Write a demo part as binary STL (streamed, any size)");
  part->add_option("--shape", part_args->shape,
                   "octant: 1/8 sphere, R 25 mm, open (Miura 2011); panel: car-interior-like panel ~150 x 100 mm "
                   "with 3-10 deg draft walls, open at the bottom; box: closed rounded box 60 x 40 x 30 mm")
      ->check(CLI::IsMember({"octant", "panel", "box"}))
      ->capture_default_str();
  part->add_option("--edge", part_args->edge_mm, "Target triangle edge length in mm")
      ->check(CLI::Range(kMinDemoEdgeLengthMm, kMaxDemoEdgeLengthMm))
      ->capture_default_str();
  part->add_option("-o,--output", part_args->output, "Output binary STL file")->required();
  part->callback([part_args, &action] { action = [part_args] { return run_gen_part(*part_args); }; });

  auto tex_args = std::make_shared<GenTextureArgs>();
  CLI::App* texture = gen->add_subcommand("texture", "Write a procedural, tileable grain height map (EXR or PNG)");
  texture->add_option("--kind", tex_args->kind, "leather: pebbles, creases, wrinkles, pores; cells: clean cells")
      ->check(CLI::IsMember({"leather", "cells"}))
      ->capture_default_str();
  texture->add_option("--size", tex_args->size_px, "Width and height in pixels")
      ->check(CLI::Range(1, ProceduralGrainOptions::kMaxSizePx))
      ->capture_default_str();
  texture->add_option("--pitch", tex_args->pitch_mm, "Pixel pitch in mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  texture->add_option("--seed", tex_args->seed, "Seed; the same seed gives the same bytes")->capture_default_str();
  texture->add_option("--cell", tex_args->cell_mm, "Typical cell (pebble) size in mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  texture->add_option("-o,--output", tex_args->output, "Output file: .exr (float) or .png (16-bit)")->required();
  texture->callback([tex_args, &action] { action = [tex_args] { return run_gen_texture(*tex_args); }; });
}

}  // namespace grain::tools
