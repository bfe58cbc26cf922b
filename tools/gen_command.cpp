// `grain gen part`, `grain gen texture` and `grain gen swatch`: the built-in demo parts, procedural grains and
// swatches of geometric elements.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/core/demo_parts.hpp"
#include "grain/core/procedural_grain.hpp"
#include "grain/core/swatch.hpp"
#include "grain/io/height_map_io.hpp"
#include "grain/io/stl_writer.hpp"
#include "grain/io/swatch_io.hpp"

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

struct GenSwatchArgs {
  std::string kind = "studs";
  double pitch_mm = 2.0;
  double jitter = 0.25;
  std::uint64_t seed = 1;
  std::string size;
  double height_mm = 0.0;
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

int run_gen_swatch(const GenSwatchArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  SwatchOptions options{.kind = *parse_swatch_kind(args.kind),  // CLI11 checked the name
                        .pitch_mm = args.pitch_mm,
                        .jitter = args.jitter,
                        .seed = args.seed,
                        .size = {},
                        .height_mm = args.height_mm};
  if (!args.size.empty()) {
    auto size = parse_size_mm(args.size, "--size");
    if (!size.ok()) return report_error(size.error());
    options.size = {size.value().first, size.value().second};
  }
  auto swatch = make_swatch(options);
  if (!swatch.ok()) return report_error(swatch.error());
  char made[160];
  std::snprintf(made, sizeof made, "grain gen swatch --kind %s --pitch %.17g --jitter %.17g --seed %llu", args.kind.c_str(),
                args.pitch_mm, args.jitter, static_cast<unsigned long long>(args.seed));
  if (Status s = io::write_swatch(args.output, swatch.value(), {made}); !s.ok()) return report_error(s.error());
  std::uint64_t triangles = 0;
  for (const SwatchElement& e : swatch.value().elements) triangles += e.triangles.size();
  std::printf("wrote %s: %s swatch, %zu elements, %llu triangles, base %.4g x %.4g mm, pitch %.4g mm, %.2f s\n",
              args.output.c_str(), args.kind.c_str(), swatch.value().elements.size(),
              static_cast<unsigned long long>(triangles), swatch.value().size.x, swatch.value().size.y, args.pitch_mm,
              seconds_since(start));
  return kExitOk;
}

}  // namespace

void register_gen(CLI::App& app, Action& action) {
  CLI::App* gen = app.add_subcommand("gen", "Make demo and test inputs: parts, procedural grains, element swatches");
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

  auto sw_args = std::make_shared<GenSwatchArgs>();
  CLI::App* swatch = gen->add_subcommand(
      "swatch", "Write a swatch of geometric elements for quilt-elements (binary PLY, mm): each element a closed "
                "height field standing on z = 0");
  swatch->add_option("--kind", sw_args->kind,
                     "studs: round flat-topped studs; domes: spherical caps; hex: hexagonal cells; knurl: diamond "
                     "pyramids; stitches: slanted elongated stitches in rows")
      ->check(CLI::IsMember({"studs", "domes", "hex", "knurl", "stitches"}))
      ->capture_default_str();
  swatch->add_option("--pitch", sw_args->pitch_mm, "Spacing of the elements in mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  swatch->add_option("--jitter", sw_args->jitter,
                     "Irregularity 0..0.5: scatter of position, size, height and angle, as a fraction")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  swatch->add_option("--seed", sw_args->seed, "Seed; the same seed gives the same bytes")->capture_default_str();
  swatch->add_option("--size", sw_args->size, "Base rectangle WxH in mm (default 12 pitches square)");
  swatch->add_option("--height", sw_args->height_mm, "Element height in mm (default pitch / 5)")
      ->check(CLI::NonNegativeNumber);
  swatch->add_option("-o,--output", sw_args->output, "Output PLY file")->required();
  swatch->callback([sw_args, &action] { action = [sw_args] { return run_gen_swatch(*sw_args); }; });
}

}  // namespace grain::tools
