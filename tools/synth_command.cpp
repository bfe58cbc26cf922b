// `grain synth`: 2D image quilting of a grain sample into a larger (optionally tileable) height map.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "command.hpp"
#include "grain/core/image_quilting.hpp"
#include "grain/io/atomic_file.hpp"
#include "grain/io/height_map_io.hpp"

namespace grain::tools {

namespace {

struct SynthArgs {
  std::string sample;
  std::string output;
  std::string size;
  std::int32_t block = 64;
  std::int32_t overlap = 0;  // 0: block / 6
  std::string mode = "cut";
  double tolerance = 0.1;
  std::uint64_t seed = 1;
  bool tileable = false;
  double blend = 0.0;
  bool compare = false;
  bool exhaustive = false;
  std::string channel;
  std::string report;
  int threads = 0;
};

using nlohmann::ordered_json;

// "WxH" or "N" (square), each 1 .. 2^31 - 1.
Result<std::pair<std::int32_t, std::int32_t>> parse_size(const std::string& text) {
  const Error bad = error_in(ErrorCode::InvalidArgument, "--size", "must be WIDTHxHEIGHT or N in pixels, not '" + text + "'");
  const std::size_t x = text.find_first_of("xX");
  const std::string w = x == std::string::npos ? text : text.substr(0, x);
  const std::string h = x == std::string::npos ? text : text.substr(x + 1);
  const auto number = [](const std::string& s) -> long long {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return -1;
    }
    return std::stoll(s);
  };
  const long long wv = number(w);
  const long long hv = number(h);
  if (wv < 1 || hv < 1) return bad;
  return std::pair{static_cast<std::int32_t>(wv), static_cast<std::int32_t>(hv)};
}

bool has_extension(const std::string& path, const char* ext) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const std::string e(ext);
  return lower.size() > e.size() && lower.compare(lower.size() - e.size(), e.size(), e) == 0;
}

// PNG keeps the sample's value range: an integer image's [0, 1] exactly (so 16-bit samples are copied bit for bit),
// otherwise the sample's own [min, max].
Status write_output(const std::string& path, const HeightMap& map, const HeightMap& sample) {
  if (has_extension(path, ".exr")) return io::write_height_map_exr(path, map);
  float lo = sample.min();
  float hi = sample.max();
  if (lo >= 0.0f && hi <= 1.0f) {
    lo = 0.0f;
    hi = 1.0f;
  } else if (!(lo < hi)) {
    hi = lo + 1.0f;
  }
  return io::write_height_map_png16(path, map, lo, hi);
}

ordered_json run_json(QuiltMode mode, const ImageQuiltingStats& s, bool written, bool tileable) {
  ordered_json j = {{"mode", std::string(quilt_mode_name(mode))},
                    {"written", written},
                    {"blocks", {s.blocks_x, s.blocks_y}},
                    {"blocks_with_overlap", s.blocks_with_overlap},
                    {"mean_overlap_error", s.mean_overlap_error},
                    {"mean_candidates", s.mean_candidates},
                    {"seam_pairs", s.seams.seam_pairs},
                    {"seam_rms", s.seams.seam_rms},
                    {"neighbour_rms", s.seams.neighbour_rms},
                    {"line_rms_max", s.seams.line_rms_max}};
  ordered_json wrap = {{"seam_pairs", s.seams.wrap_seam_pairs},
                       {"seam_rms", s.seams.wrap_seam_rms},
                       {"rms", s.seams.wrap_rms},
                       {"line_rms_max", s.seams.wrap_line_rms_max}};
  if (tileable) j["wrap"] = wrap;
  return j;
}

void print_run(QuiltMode mode, const ImageQuiltingStats& s, bool tileable) {
  std::printf("  %-7s mean overlap error %.6g, seam RMS %.6g over %llu pairs (all neighbours %.6g)",
              std::string(quilt_mode_name(mode)).c_str(), s.mean_overlap_error, s.seams.seam_rms,
              static_cast<unsigned long long>(s.seams.seam_pairs), s.seams.neighbour_rms);
  if (tileable) {
    std::printf(", wrap seam RMS %.6g over %llu pairs (all wrap pairs %.6g; roughest wrap line %.6g, inside %.6g)",
                s.seams.wrap_seam_rms, static_cast<unsigned long long>(s.seams.wrap_seam_pairs), s.seams.wrap_rms,
                s.seams.wrap_line_rms_max, s.seams.line_rms_max);
  }
  std::printf("\n");
}

Status write_report(const std::string& path, const ordered_json& report) {
  auto file = io::AtomicFile::create(path);
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(report.dump(2) + "\n"));
  return file.value().commit();
}

int run_synth(const SynthArgs& args) {
  const auto start = std::chrono::steady_clock::now();
  const auto threads = limit_threads(args.threads);
  const auto size = parse_size(args.size);
  if (!size.ok()) return report_error(size.error());
  if (!has_extension(args.output, ".exr") && !has_extension(args.output, ".png")) {
    return report_error(error_in(ErrorCode::InvalidArgument, args.output, "the output must be a .exr or .png file"));
  }
  const auto mode = parse_quilt_mode(args.mode);
  if (!mode) return report_error(error_in(ErrorCode::InvalidArgument, "--mode", "must be random, overlap or cut"));

  auto loaded = io::read_height_map(
      args.sample, {.channel = args.channel, .max_pixels = ImageQuiltingOptions::kMaxSamplePixels});
  if (!loaded.ok()) return report_error(loaded.error());
  const HeightMap& sample = loaded.value().map;
  if (args.block > sample.width() || args.block > sample.height()) {
    return report_error(error_in(ErrorCode::InvalidArgument, args.sample,
                                 "--block " + std::to_string(args.block) + " px is larger than the sample (" +
                                     std::to_string(sample.width()) + " x " + std::to_string(sample.height()) + " px)"));
  }
  ImageQuiltingOptions options;
  options.width = size.value().first;
  options.height = size.value().second;
  options.block_px = args.block;
  options.overlap_px = args.overlap > 0 ? args.overlap : std::max(1, args.block / 6);
  options.tolerance = args.tolerance;
  options.seed = args.seed;
  options.tileable = args.tileable;
  options.blend_px = args.blend;
  options.exhaustive_search = args.exhaustive;

  std::vector<QuiltMode> modes{*mode};
  if (args.compare) {
    for (const QuiltMode m : {QuiltMode::Random, QuiltMode::Overlap, QuiltMode::Cut}) {
      if (m != *mode) modes.push_back(m);
    }
  }
  ordered_json runs = ordered_json::array();
  std::vector<ImageQuiltingStats> stats;
  for (std::size_t k = 0; k < modes.size(); ++k) {
    options.mode = modes[k];
    auto result = quilt_image(sample, options);
    if (!result.ok()) return report_error(result.error());
    if (k == 0) {
      if (Status s = write_output(args.output, result.value().map, sample); !s.ok()) return report_error(s.error());
    }
    stats.push_back(result.value().stats);
    runs.push_back(run_json(modes[k], result.value().stats, k == 0, args.tileable));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %s: %d x %d px quilted from %s (%d x %d px), %s mode, %d x %d blocks of %d px, overlap %d px%s, "
              "seed %llu, %.2f s\n",
              args.output.c_str(), options.width, options.height, args.sample.c_str(), sample.width(),
              sample.height(), args.mode.c_str(), stats[0].blocks_x, stats[0].blocks_y, options.block_px,
              options.overlap_px, args.tileable ? ", tileable" : "", static_cast<unsigned long long>(args.seed),
              seconds);
  for (std::size_t k = 0; k < modes.size(); ++k) print_run(modes[k], stats[k], args.tileable);

  if (!args.report.empty()) {
    const ordered_json report = {{"command", "synth"},
                                 {"sample", {{"path", args.sample}, {"width", sample.width()}, {"height", sample.height()},
                                             {"min", sample.min()}, {"max", sample.max()}}},
                                 {"output", {{"path", args.output}, {"width", options.width}, {"height", options.height}}},
                                 {"parameters", {{"block", options.block_px},
                                                 {"overlap", options.overlap_px},
                                                 {"tolerance", options.tolerance},
                                                 {"seed", options.seed},
                                                 {"tileable", options.tileable},
                                                 {"blend", options.blend_px},
                                                 {"exhaustive", options.exhaustive_search}}},
                                 {"runs", runs},
                                 {"seconds", seconds}};
    if (Status s = write_report(args.report, report); !s.ok()) return report_error(s.error());
  }
  return kExitOk;
}

}  // namespace

void register_synth(CLI::App& app, Action& action) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Quilt a grain sample into a larger height map (Efros & Freeman 2001 image quilting)");
  cmd->add_option("sample", args->sample, "Grain sample: EXR, PNG, JPEG or TIFF (colour becomes luminance)")
      ->required();
  cmd->add_option("-o,--output", args->output, "Output file: .exr (float) or .png (16-bit)")->required();
  cmd->add_option("--size", args->size, "Output size WIDTHxHEIGHT (or N for N x N) in pixels; at most 2^26 pixels")
      ->required();
  cmd->add_option("--block", args->block, "Block side in pixels (at most the sample's width and height)")
      ->check(CLI::Range(2, 1 << 16))
      ->capture_default_str();
  cmd->add_option("--overlap", args->overlap, "Overlap between blocks in pixels, 1 .. block/2 (default block/6)")
      ->check(CLI::Range(0, 1 << 15));
  cmd->add_option("--mode", args->mode,
                  "random: blocks at random; overlap: blocks matching the overlap; cut: matching blocks joined along "
                  "the minimum-error boundary cut")
      ->check(CLI::IsMember({"random", "overlap", "cut"}))
      ->capture_default_str();
  cmd->add_option("--tolerance", args->tolerance,
                  "Choose at random among blocks with overlap error <= (1 + tolerance) * best")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed; the same seed gives the same bytes at any thread count")
      ->capture_default_str();
  cmd->add_flag("--tileable", args->tileable,
                "The output wraps seamlessly in both directions (last blocks matched and cut against the first)");
  cmd->add_option("--blend", args->blend, "Cut mode: blend over this many pixels on either side of the seam (0: hard cut)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--compare", args->compare,
                "Also run the other two modes with the same seed and report their figures (only --mode is written)");
  cmd->add_flag("--exhaustive", args->exhaustive,
                "Search every window of a sample above 256 px at full resolution (default: coarse to fine)");
  cmd->add_option("--channel", args->channel, "EXR channel to read (default Y, else R, else Z, else the only one)");
  cmd->add_option("--report", args->report, "Write a JSON report (per mode: overlap error, seam RMS) to this file");
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->callback([args, &action] { action = [args] { return run_synth(*args); }; });
}

}  // namespace grain::tools
