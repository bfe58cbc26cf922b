// The tiled texture of the plan: its size under the memory budget, making it (the sample made tileable by 2D image
// quilting, or the sample as it is with texture_tiles), and storing and reading DIR/tiles/plan_texture.f32.
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "grain/core/image_quilting.hpp"
#include "grain/io/atomic_file.hpp"
#include "plan_internal.hpp"

namespace grain::streaming {

namespace {

static_assert(std::endian::native == std::endian::little, "plan_texture.f32 holds the host's float words");

constexpr char kMagic[8] = {'G', 'R', 'A', 'I', 'N', 'T', 'E', 'X'};
constexpr std::uint32_t kTextureFileVersion = 1;

// The file's header, as written (40 bytes, no padding).
struct TextureFileHeader {
  char magic[8];
  std::uint32_t version;
  std::uint32_t width;
  std::uint32_t height;
  std::uint32_t reserved;
  double pixel_size_mm;
  std::uint64_t hash;
};
static_assert(sizeof(TextureFileHeader) == 40);

std::uint64_t file_bytes(std::int32_t width, std::int32_t height) {
  return sizeof(TextureFileHeader) + std::uint64_t(width) * std::uint64_t(height) * sizeof(float);
}

std::uint64_t mib(std::uint64_t bytes) { return (bytes + (1u << 20) - 1) >> 20; }

// Bytes the plan keeps for a tiled texture of `pixels`, and what quilting it from `sample_pixels` needs at its peak
// (canvas, owner map and output 9 B an output pixel; spectra and buffers about 50 B a sample pixel, and the sample).
std::uint64_t resident_bytes(std::uint64_t pixels) { return pixels * kTiledBytesPerPixelTimes3 / 3; }
std::uint64_t quilting_bytes(std::uint64_t pixels, std::uint64_t sample_pixels) {
  return 9 * pixels + 54 * sample_pixels;
}

// 2D quilting's block for a sample: 64 px as `grain synth` takes by default, at most half the sample's shorter side
// (so the sample offers windows to choose from), at least 2 px.
std::int32_t quilting_block_px(const HeightMap& sample) {
  return std::clamp(std::min(sample.width(), sample.height()) / 2, 2, 64);
}

}  // namespace

std::filesystem::path plan_texture_path(const std::filesystem::path& work_dir, std::uint32_t grain) {
  if (grain == 0) return work_dir / "tiles" / "plan_texture.f32";
  return work_dir / "tiles" / ("plan_texture_" + std::to_string(grain) + ".f32");
}

std::array<double, 2> plan_texture_period_mm(const PlanParameters& p) { return plan_texture_period_mm(plan_grain(p, 0)); }

std::array<double, 2> plan_texture_period_mm(const PlanGrain& g) {
  return {g.tiled_width * g.pixel_size_mm, g.tiled_height * g.pixel_size_mm};
}

Result<HeightMap> read_plan_texture(const std::filesystem::path& work_dir, const PlanRecord& plan, std::uint32_t grain) {
  const std::filesystem::path path = plan_texture_path(work_dir, grain);
  if (grain >= grain_count(plan.parameters) || plan.grain_tiled.size() + 1 != grain_count(plan.parameters)) {
    return error_in(ErrorCode::Malformed, path.string(), "the plan records no such grain");
  }
  const PlanGrain p = plan_grain(plan.parameters, grain);
  const TiledTexture& tiled = grain == 0 ? plan.tiled : plan.grain_tiled[grain - 1];
  if (p.tiled_width <= 0 || p.tiled_height <= 0 || p.tiled_width > 65536 || p.tiled_height > 65536) {
    return error_in(ErrorCode::Malformed, path.string(), "the plan records no usable tiled texture size");
  }
  // The length first, so nothing of a wrong file's size is ever allocated.
  const std::uint64_t expected = file_bytes(p.tiled_width, p.tiled_height);
  std::error_code ec;
  const std::uint64_t size = std::filesystem::file_size(path, ec);
  if (ec) return io_error(path, "cannot read the plan's texture", ec.value());
  if (size != expected) {
    return error_in(ErrorCode::Malformed, path.string(),
                    "is not " + std::to_string(expected) + " bytes long (the plan's " + std::to_string(p.tiled_width) +
                        " x " + std::to_string(p.tiled_height) + " px texture); plan again");
  }
  auto map = HeightMap::create(p.tiled_width, p.tiled_height, p.pixel_size_mm);
  GRAIN_TRY(map);
  TextureFileHeader header{};
  const auto header_bytes = std::as_writable_bytes(std::span(&header, 1));
  const auto sample_bytes = std::as_writable_bytes(map.value().samples());
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return io_error(path, "cannot open the plan's texture", errno);
  const bool complete = std::fread(header_bytes.data(), 1, header_bytes.size(), file) == header_bytes.size() &&
                        std::fread(sample_bytes.data(), 1, sample_bytes.size(), file) == sample_bytes.size();
  const int read_errno = errno;
  std::fclose(file);
  if (!complete) return io_error(path, "cannot read the plan's texture", read_errno);
  if (std::memcmp(header.magic, kMagic, sizeof kMagic) != 0 || header.version != kTextureFileVersion) {
    return error_in(ErrorCode::Malformed, path.string(), "is not a grain plan texture (version 1)");
  }
  if (header.width != std::uint32_t(p.tiled_width) || header.height != std::uint32_t(p.tiled_height) ||
      header.pixel_size_mm != p.pixel_size_mm || header.hash != tiled.hash) {
    return error_in(ErrorCode::Malformed, path.string(), "its header differs from the plan's texture; plan again");
  }
  if (plan_texture_hash(map.value()) != tiled.hash) {
    return error_in(ErrorCode::Malformed, path.string(), "its samples differ from the plan's texture; plan again");
  }
  return map;
}

namespace plan_detail {

Result<TiledSize> choose_tiled_size(const HeightMap& sample, const PlanOptions& o) {
  const std::uint64_t share = o.memory_budget_bytes / 2;
  const std::uint64_t sample_pixels = sample.pixel_count();
  const std::string file = o.texture.string();
  const std::string sample_size = std::to_string(sample.width()) + " x " + std::to_string(sample.height()) + " px";
  // Even a texture of the sample's own size must fit, with its pyramid and template.
  if (resident_bytes(sample_pixels) > share) {
    return error_in(ErrorCode::TooLarge, file,
                    sample_size + " need " + std::to_string(mib(resident_bytes(sample_pixels))) +
                        " MiB with their placement pyramid and template, more than half of `memory_budget_bytes`; "
                        "raise `memory_budget_bytes` or use a smaller texture");
  }
  if (o.texture_tiles) return TiledSize{sample.width(), sample.height()};
  if (sample_pixels > ImageQuiltingOptions::kMaxSamplePixels) {
    return error_in(ErrorCode::TooLarge, file,
                    sample_size + " is more than 2D quilting takes to make a tileable texture (2048 x 2048 px); "
                                  "give `texture_tiles` if the texture tiles, or use a smaller sample");
  }
  const std::int32_t longer = std::max(sample.width(), sample.height());
  const std::int32_t smallest = (longer + kTiledGranulePx - 1) / kTiledGranulePx * kTiledGranulePx;
  const std::int32_t wanted = std::max(kTiledGranulePx, std::min(kMaxTiledSidePx, 2 * longer) / kTiledGranulePx *
                                                            kTiledGranulePx);
  const auto fits = [&](std::int32_t side) {
    const std::uint64_t pixels = std::uint64_t(side) * std::uint64_t(side);
    return resident_bytes(pixels) <= share && quilting_bytes(pixels, sample_pixels) <= share;
  };
  std::int32_t side = std::max(wanted, smallest);
  while (side > smallest && !fits(side)) side -= kTiledGranulePx;
  if (!fits(side)) {
    const std::uint64_t pixels = std::uint64_t(side) * std::uint64_t(side);
    return error_in(ErrorCode::TooLarge, file,
                    "a tileable " + std::to_string(side) + " x " + std::to_string(side) + " px texture quilted from " +
                        sample_size + " needs " + std::to_string(mib(resident_bytes(pixels))) + " MiB (" +
                        std::to_string(mib(quilting_bytes(pixels, sample_pixels))) +
                        " MiB while quilting), more than half of `memory_budget_bytes`; raise "
                        "`memory_budget_bytes` or use a smaller texture");
  }
  return TiledSize{side, side};
}

Result<HeightMap> make_tiled_texture(HeightMap sample, const PlanOptions& o, TiledSize size) {
  if (o.texture_tiles) return sample;
  ImageQuiltingOptions q;
  q.width = size.width;
  q.height = size.height;
  q.block_px = quilting_block_px(sample);
  q.overlap_px = std::max(1, q.block_px / 6);  // grain synth's default
  q.mode = QuiltMode::Cut;
  q.seed = o.seed;
  q.tileable = true;
  auto quilted = quilt_image(sample, q);
  if (!quilted.ok()) {
    return error_in(quilted.error().code, o.texture.string(),
                    "making it tileable: " + quilted.error().message);
  }
  return std::move(quilted.value().map);
}

Status write_plan_texture(const std::filesystem::path& work_dir, const HeightMap& texture, double pixel_size_mm,
                          std::uint64_t hash, std::uint32_t grain) {
  TextureFileHeader header{};
  std::memcpy(header.magic, kMagic, sizeof kMagic);
  header.version = kTextureFileVersion;
  header.width = static_cast<std::uint32_t>(texture.width());
  header.height = static_cast<std::uint32_t>(texture.height());
  header.pixel_size_mm = pixel_size_mm;
  header.hash = hash;
  auto file = io::AtomicFile::create(plan_texture_path(work_dir, grain));
  GRAIN_TRY(file);
  GRAIN_TRY(file.value().write(std::as_bytes(std::span(&header, 1))));
  GRAIN_TRY(file.value().write(std::as_bytes(texture.samples())));
  return file.value().commit();
}

bool has_plan_texture(const std::filesystem::path& work_dir, const PlanParameters& p) {
  for (std::uint32_t k = 0; k < grain_count(p); ++k) {
    const PlanGrain g = plan_grain(p, k);
    std::error_code ec;
    const auto size = std::filesystem::file_size(plan_texture_path(work_dir, k), ec);
    if (ec || size != file_bytes(g.tiled_width, g.tiled_height)) return false;
  }
  return true;
}

}  // namespace plan_detail

}  // namespace grain::streaming
