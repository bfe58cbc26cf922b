// DemoPartGenerator: validates the options, plans the shape and hands its strips out in caller-sized chunks.
#include "grain/core/demo_parts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "demo_part_strips.hpp"

namespace grain {

std::string_view demo_shape_name(DemoShape shape) {
  switch (shape) {
    case DemoShape::Octant: return "octant";
    case DemoShape::Panel: return "panel";
    case DemoShape::Box: return "box";
  }
  return "unknown";
}

Result<DemoShape> parse_demo_shape(std::string_view name) {
  for (DemoShape shape : {DemoShape::Octant, DemoShape::Panel, DemoShape::Box}) {
    if (name == demo_shape_name(shape)) return shape;
  }
  return Error{ErrorCode::InvalidArgument,
               "unknown demo part shape '" + std::string(name) + "' (expected octant, panel or box)"};
}

Result<DemoPartGenerator> DemoPartGenerator::create(const DemoPartOptions& options) {
  const double edge = options.edge_length_mm;
  if (!std::isfinite(edge) || edge < kMinDemoEdgeLengthMm || edge > kMaxDemoEdgeLengthMm) {
    return Error{ErrorCode::InvalidArgument, "demo part edge length " + std::to_string(edge) +
                                                 " mm is outside [" + std::to_string(kMinDemoEdgeLengthMm) + ", " +
                                                 std::to_string(kMaxDemoEdgeLengthMm) + "] mm"};
  }
  std::unique_ptr<detail::DemoStripSource> source;
  switch (options.shape) {
    case DemoShape::Octant: source = detail::make_octant_source(edge); break;
    case DemoShape::Panel: source = detail::make_panel_source(edge); break;
    case DemoShape::Box: source = detail::make_box_source(edge); break;
  }
  if (!source) return Error{ErrorCode::InvalidArgument, "unknown demo part shape"};
  // Binary STL stores the triangle count in 32 bits.
  if (source->triangle_count() > std::numeric_limits<std::uint32_t>::max()) {
    return Error{ErrorCode::TooLarge, "demo part " + std::string(demo_shape_name(options.shape)) + " at edge " +
                                          std::to_string(edge) + " mm would have " +
                                          std::to_string(source->triangle_count()) +
                                          " triangles, more than binary STL can hold (4294967295)"};
  }
  return DemoPartGenerator(std::move(source));
}

DemoPartGenerator::DemoPartGenerator(std::unique_ptr<detail::DemoStripSource> source) : source_(std::move(source)) {}
DemoPartGenerator::DemoPartGenerator(DemoPartGenerator&&) noexcept = default;
DemoPartGenerator& DemoPartGenerator::operator=(DemoPartGenerator&&) noexcept = default;
DemoPartGenerator::~DemoPartGenerator() = default;

std::uint64_t DemoPartGenerator::triangle_count() const { return source_->triangle_count(); }

std::size_t DemoPartGenerator::generate(std::span<Triangle> out) {
  GRAIN_ASSERT(!out.empty());  // 0 means "finished"
  std::size_t written = 0;
  while (written < out.size()) {
    if (strip_pos_ == strip_.size()) {
      strip_.clear();
      strip_pos_ = 0;
      if (!source_->next_strip(strip_)) break;
    }
    const std::size_t n = std::min(out.size() - written, strip_.size() - strip_pos_);
    std::copy_n(strip_.begin() + static_cast<std::ptrdiff_t>(strip_pos_), n,
                out.begin() + static_cast<std::ptrdiff_t>(written));
    strip_pos_ += n;
    written += n;
  }
  generated_ += written;
  GRAIN_ASSERT(generated_ <= source_->triangle_count());
  GRAIN_ASSERT(written == out.size() || generated_ == source_->triangle_count());
  return written;
}

}  // namespace grain
