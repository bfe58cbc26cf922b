// Ingest's view of the input (read, weld, drop collapsed, refine) and pass 1: counts, bounds and the centroid sample.
#include <algorithm>
#include <string>

#include "grain/core/refine.hpp"
#include "grain/io/mesh_reader.hpp"
#include "ingest_internal.hpp"

namespace grain::streaming::detail {

namespace {

constexpr std::size_t kReadChunk = std::size_t{1} << 14;

std::uint64_t spread_bits_21(std::uint64_t v) {  // bit i of v goes to bit 3i
  v &= 0x1FFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFull;
  v = (v | (v << 16)) & 0x1F0000FF0000FFull;
  v = (v | (v << 8)) & 0x100F00F00F00F00Full;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ull;
  v = (v | (v << 2)) & 0x1249249249249249ull;
  return v;
}

std::uint64_t quantise(float v, float lo, float hi) {
  constexpr double kSteps = double((1u << 21) - 1);
  if (!(hi > lo)) return 0;
  const double t = (static_cast<double>(v) - lo) / (static_cast<double>(hi) - lo) * kSteps;
  return static_cast<std::uint64_t>(std::clamp(t, 0.0, kSteps));
}

bool is_collapsed(const Triangle& t) {
  return same_position(t.v[0], t.v[1]) || same_position(t.v[1], t.v[2]) || same_position(t.v[0], t.v[2]);
}

}  // namespace

std::uint64_t morton_code(Vec3f p, const Box3f& box) {
  return spread_bits_21(quantise(p.x, box.min.x, box.max.x)) |
         (spread_bits_21(quantise(p.y, box.min.y, box.max.y)) << 1) |
         (spread_bits_21(quantise(p.z, box.min.z, box.max.z)) << 2);
}

PositionKey position_key(Vec3f p, const Box3f& root_box) {
  return {morton_code(p, root_box), std::bit_cast<std::uint32_t>(p.x), std::bit_cast<std::uint32_t>(p.y),
          std::bit_cast<std::uint32_t>(p.z)};
}

Result<StreamCounts> stream_triangles(const IngestOptions& options,
                                      const std::function<Status(std::span<const Triangle>)>& sink) {
  const auto unit = io::parse_length_unit(options.units);
  if (!unit) return error_in(ErrorCode::InvalidArgument, "--units", "must be mm, in or m, not " + options.units);
  std::optional<TriangleRefiner> refiner;
  if (options.edge_length_mm) {
    // One input triangle's refinement is held at once (~136 B per output triangle with the refiner's scratch):
    // a quarter of the budget bounds it.
    const std::uint64_t max_outputs = std::max<std::uint64_t>(options.memory_budget_bytes / 4 / 136, 1);
    auto created = TriangleRefiner::create(
        {.max_edge_length_mm = *options.edge_length_mm, .max_output_triangles_per_input = max_outputs});
    if (!created.ok()) return error_in(created.error().code, "--edge", created.error().message);
    refiner.emplace(std::move(created).value());
  }
  auto reader = io::open_mesh_reader(options.input, {.unit = *unit, .drop_nonfinite = options.drop_nonfinite});
  GRAIN_TRY(reader);
  StreamCounts counts;
  std::vector<Triangle> chunk(kReadChunk);
  std::vector<Triangle> out;
  out.reserve(kReadChunk);
  const auto flush = [&]() -> Status {
    counts.triangles += out.size();
    Status status = out.empty() ? Status() : sink(out);
    out.clear();
    return status;
  };
  while (true) {
    auto n = reader.value()->read(chunk);
    GRAIN_TRY(n);
    if (n.value() == 0) break;
    counts.input_triangles += n.value();
    for (std::size_t i = 0; i < n.value(); ++i) {
      const Triangle& raw = chunk[i];
      Triangle t;
      for (int c = 0; c < 3; ++c) t.v[c] = weld_position(raw.v[c], options.weld_tolerance_mm);
      if (!is_finite(t)) {
        return error_in(ErrorCode::InvalidArgument, options.input.string(),
                        "triangle " + std::to_string(counts.input_triangles - n.value() + i) +
                            ": a coordinate leaves the float range when snapped to --weld-tolerance");
      }
      if (is_collapsed(t)) {
        ++counts.collapsed_dropped;
        continue;
      }
      if (!refiner) {
        out.push_back(t);
        continue;
      }  // else: batches are handed on as they fill, however much one triangle refines into
      const std::size_t first = out.size();
      auto refined = refiner->refine(t, out);
      if (!refined.ok()) {
        return Error{refined.error().code, options.input.string() + ": triangle " +
                                               std::to_string(counts.input_triangles - n.value() + i) + ": " +
                                               refined.error().message};
      }
      // Refined points are canonical too (-0 as +0); a refined triangle with two equal corners is dropped like
      // an input one.
      std::size_t kept = first;
      for (std::size_t r = first; r < out.size(); ++r) {
        for (Vec3f& p : out[r].v) p = weld_position(p, 0.0);
        if (is_collapsed(out[r])) {
          ++counts.collapsed_dropped;
        } else {
          out[kept++] = out[r];
        }
      }
      out.resize(kept);
      if (out.size() >= kReadChunk) GRAIN_TRY(flush());
    }
    GRAIN_TRY(flush());
  }
  counts.nonfinite_dropped = reader.value()->stats().nonfinite_dropped;
  return counts;
}

Result<ScanResult> scan_input(const IngestOptions& options) {
  ScanResult scan;
  scan.samples.reserve(kMaxSamples);
  bool any = false;
  std::uint64_t index = 0;  // of the output triangle
  std::uint64_t stride = 1;  // keep triangles whose index is a multiple of stride
  auto counts = stream_triangles(options, [&](std::span<const Triangle> triangles) -> Status {
    for (const Triangle& t : triangles) {
      if (!any) scan.bbox = {t.v[0], t.v[0]};
      any = true;
      for (const Vec3f& p : t.v) {
        scan.bbox.min = component_min(scan.bbox.min, p);
        scan.bbox.max = component_max(scan.bbox.max, p);
      }
      if (index % stride == 0) {
        if (scan.samples.size() == kMaxSamples) {
          // Keep every other sample (those at multiples of 2 * stride) and halve the rate: bounded, deterministic.
          for (std::size_t i = 0; 2 * i < scan.samples.size(); ++i) scan.samples[i] = scan.samples[2 * i];
          scan.samples.resize(kMaxSamples / 2);
          stride *= 2;
        }
        if (index % stride == 0) scan.samples.push_back(centroid_of(t));
      }
      ++index;
    }
    return {};
  });
  GRAIN_TRY(counts);
  scan.counts = counts.value();
  return scan;
}

}  // namespace grain::streaming::detail
