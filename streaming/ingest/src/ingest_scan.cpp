// Ingest's view of the input (read, weld, drop collapsed, refine) and pass 1: counts, bounds and the centroid sample.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>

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

namespace {

/// The most output triangles one refinement step may make (TriangleRefiner::max_output_count, a bound about twice
/// the real count): bigger input triangles are cut into pieces of at most this, so that a worker's scratch (about
/// 136 B per output triangle) stays near 9 MB however big the input triangle.
constexpr std::uint64_t kMaxPieceOutputs = std::uint64_t{1} << 16;

/// Input triangles on their way through the pipeline, and what became of them.
struct Batch {
  std::vector<std::uint64_t> index;  ///< input index of each element of `in` or `pieces` (for messages)
  std::vector<Triangle> in;          ///< without edge_length_mm: welded, finite, not collapsed
  std::vector<RefinePiece> pieces;   ///< with edge_length_mm: the same triangles, whole or cut into pieces
  std::vector<Triangle> out;
  std::uint64_t input_count = 0;  ///< read from the file, including the dropped ones
  std::uint64_t bytes_read = 0;   ///< of the input when this batch had been read (for progress)
  std::uint64_t collapsed = 0;
  std::optional<Error> error;
};

/// Reads the input into batches of about kStreamBatchTriangles expected outputs; welds, checks, drops and (with a
/// refiner) cuts big triangles into pieces here.
class BatchReader {
 public:
  BatchReader(const IngestOptions& options, io::MeshReader& reader, const TriangleRefiner* refiner)
      : options_(options), reader_(reader), refiner_(refiner), chunk_(kReadChunk) {}

  /// Fills `batch`; false at the end of the input (batch empty). An error is handed on in batch.error.
  bool next(Batch& batch) {
    batch = Batch{};
    std::uint64_t expected = 0;
    while (expected < kStreamBatchTriangles) {
      if (pending_next_ < pending_.size()) {  // the rest of a big triangle's pieces
        batch.pieces.push_back(pending_[pending_next_++]);
        batch.index.push_back(pending_index_);
        expected += kMaxPieceOutputs / 2;
        continue;
      }
      if (position_ == filled_) {
        auto n = reader_.read(chunk_);
        if (!n.ok()) {
          batch.error = n.error();
          return true;
        }
        if (n.value() == 0) break;
        filled_ = n.value();
        position_ = 0;
      }
      const std::uint64_t index = read_++;
      ++batch.input_count;
      const Triangle& raw = chunk_[position_++];
      Triangle t;
      for (int c = 0; c < 3; ++c) t.v[c] = weld_position(raw.v[c], options_.weld_tolerance_mm);
      if (!is_finite(t)) {
        batch.error = error_in(ErrorCode::InvalidArgument, options_.input.string(),
                               "triangle " + std::to_string(index) +
                                   ": a coordinate leaves the float range when snapped to `weld_tolerance_mm`");
        return true;
      }
      if (is_collapsed(t)) {
        ++batch.collapsed;
        continue;
      }
      if (!refiner_) {
        batch.in.push_back(t);
        batch.index.push_back(index);
        ++expected;
        continue;
      }
      pending_.clear();
      pending_next_ = 0;
      pending_index_ = index;
      Status cut = refiner_->split_into_pieces(t, kMaxPieceOutputs, pending_);
      if (!cut.ok()) {
        batch.error = Error{cut.error().code, options_.input.string() + ": triangle " + std::to_string(index) +
                                                  ": " + cut.error().message};
        return true;
      }
      if (pending_.size() == 1) {
        batch.pieces.push_back(pending_[0]);
        batch.index.push_back(index);
        pending_next_ = 1;
        expected += std::max<std::uint64_t>(refiner_->estimated_output_count(t), 1);
      }
    }
    return batch.input_count > 0 || !batch.pieces.empty();
  }

 private:
  const IngestOptions& options_;
  io::MeshReader& reader_;
  const TriangleRefiner* refiner_;
  std::vector<Triangle> chunk_;
  std::size_t position_ = 0, filled_ = 0;
  std::uint64_t read_ = 0;
  std::vector<RefinePiece> pending_;
  std::size_t pending_next_ = 0;
  std::uint64_t pending_index_ = 0;
};

RefineOptions refine_options(const IngestOptions& options) {
  return {.max_edge_length_mm = *options.edge_length_mm, .max_output_triangles_per_input = kMaxPieceOutputs};
}

Result<TriangleRefiner> make_refiner(const RefineOptions& refine) {
  auto created = TriangleRefiner::create(refine);
  if (!created.ok()) return error_in(created.error().code, "`edge_length_mm`", created.error().message);
  return created;
}

/// Refines batch.pieces into batch.out (or hands batch.in on), canonicalising the new points and dropping
/// collapsed results.
void refine_batch(const IngestOptions& options, TriangleRefiner* refiner, Batch& batch) {
  if (!refiner) {
    batch.out = std::move(batch.in);
    return;
  }
  for (std::size_t i = 0; i < batch.pieces.size(); ++i) {
    const std::size_t first = batch.out.size();
    auto refined = refiner->refine(batch.pieces[i], batch.out);
    if (!refined.ok()) {
      batch.error = Error{refined.error().code, options.input.string() + ": triangle " +
                                                    std::to_string(batch.index[i]) + ": " + refined.error().message};
      return;
    }
    // Refined points are canonical too (-0 as +0); a refined triangle with two equal corners is dropped like an
    // input one.
    std::size_t kept = first;
    for (std::size_t r = first; r < batch.out.size(); ++r) {
      for (Vec3f& p : batch.out[r].v) p = weld_position(p, 0.0);
      if (is_collapsed(batch.out[r])) {
        ++batch.collapsed;
      } else {
        batch.out[kept++] = batch.out[r];
      }
    }
    batch.out.resize(kept);
  }
  batch.pieces = {};
  batch.index = {};
}

}  // namespace

std::unique_ptr<PhaseProgress> input_progress(const IngestOptions& options, std::string_view phase) {
  const auto size = input_size_bytes(options.input);
  return std::make_unique<PhaseProgress>(options.on_progress, phase, size.ok() ? size.value() : 0, "bytes");
}

Result<StreamCounts> stream_triangles(const IngestOptions& options, bool refine,
                                      const std::function<Status(std::span<const Triangle>)>& sink,
                                      PhaseProgress& progress) {
  const auto unit = io::parse_length_unit(options.units);
  if (!unit) return error_in(ErrorCode::InvalidArgument, "`units`", "must be mm, in or m, not " + options.units);
  const bool refining = refine && options.edge_length_mm.has_value();
  const unsigned threads = static_cast<unsigned>(std::max(1, tbb::this_task_arena::max_concurrency()));
  std::optional<TriangleRefiner> estimator;
  RefineOptions refine_with;
  if (refining) {
    refine_with = refine_options(options);
    auto created = make_refiner(refine_with);
    GRAIN_TRY(created);
    estimator.emplace(std::move(created).value());
  }
  auto reader = io::open_mesh_reader(options.input, {.unit = *unit, .drop_nonfinite = options.drop_nonfinite});
  GRAIN_TRY(reader);

  // Workers keep their refiner (and its scratch) between batches.
  tbb::enumerable_thread_specific<std::optional<TriangleRefiner>> refiners;
  BatchReader batches(options, *reader.value(), estimator ? &*estimator : nullptr);
  StreamCounts counts;
  std::optional<Error> failure;
  bool input_done = false;
  tbb::parallel_pipeline(
      2 * threads,
      tbb::make_filter<void, std::shared_ptr<Batch>>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& fc) -> std::shared_ptr<Batch> {
            auto batch = std::make_shared<Batch>();
            if (input_done || !batches.next(*batch)) {
              fc.stop();
              return nullptr;
            }
            if (batch->error) input_done = true;  // hand the error on in order, read no further
            batch->bytes_read = reader.value()->bytes_consumed();
            return batch;
          }) &
          tbb::make_filter<std::shared_ptr<Batch>, std::shared_ptr<Batch>>(
              tbb::filter_mode::parallel,
              [&](std::shared_ptr<Batch> batch) {
                if (batch->error) return batch;
                TriangleRefiner* refiner = nullptr;
                if (refining) {
                  std::optional<TriangleRefiner>& local = refiners.local();
                  if (!local) local.emplace(TriangleRefiner::create(refine_with).value());  // checked above
                  refiner = &*local;
                }
                refine_batch(options, refiner, *batch);
                return batch;
              }) &
          tbb::make_filter<std::shared_ptr<Batch>, void>(
              tbb::filter_mode::serial_in_order, [&](std::shared_ptr<Batch> batch) {
                if (failure) return;
                counts.input_triangles += batch->input_count;
                counts.collapsed_dropped += batch->collapsed;
                if (batch->error) {
                  failure = std::move(batch->error);
                  input_done = true;
                  return;
                }
                counts.triangles += batch->out.size();
                Status status = unless_cancelled(options);
                if (status.ok() && !batch->out.empty()) status = sink(batch->out);
                if (!status.ok()) {
                  failure = status.error();
                  input_done = true;
                  return;
                }
                progress.advance_to(batch->bytes_read);
              }));
  if (failure) return *failure;
  counts.nonfinite_dropped = reader.value()->stats().nonfinite_dropped;
  return counts;
}

namespace {

/// Keeps every stride-th of a stream of points, halving the rate whenever kMaxSamples are held: bounded and
/// deterministic.
class CentroidSampler {
 public:
  explicit CentroidSampler(std::vector<Vec3f>& samples) : samples_(samples) { samples_.reserve(kMaxSamples); }

  /// Accounts for `count` consecutive stream elements; point(k) gives the k-th of them (0-based) when sampled.
  template <class PointOf>
  void add(std::uint64_t count, PointOf point) {
    const std::uint64_t end = index_ + count;
    for (std::uint64_t i = next_multiple(index_); i < end; i = next_multiple(i + 1)) {
      if (samples_.size() == kMaxSamples) {
        for (std::size_t k = 0; 2 * k < samples_.size(); ++k) samples_[k] = samples_[2 * k];
        samples_.resize(kMaxSamples / 2);
        stride_ *= 2;
        if (i % stride_ != 0) continue;
      }
      samples_.push_back(point(i - index_));
    }
    index_ = end;
  }

 private:
  std::uint64_t next_multiple(std::uint64_t i) const { return (i + stride_ - 1) / stride_ * stride_; }

  std::vector<Vec3f>& samples_;
  std::uint64_t index_ = 0;
  std::uint64_t stride_ = 1;
};

/// Point k of a low-discrepancy sequence (the R2 sequence) folded into triangle t.
Vec3f point_in_triangle(const Triangle& t, std::uint64_t k) {
  constexpr double kA1 = 0.7548776662466927, kA2 = 0.5698402909980532;  // 1/g, 1/g^2 for the plastic number g
  double u = std::fmod(0.5 + kA1 * double(k), 1.0), v = std::fmod(0.5 + kA2 * double(k), 1.0);
  if (u + v > 1.0) {
    u = 1.0 - u;
    v = 1.0 - v;
  }
  const Vec3d a = vec_cast<double>(t.v[0]), b = vec_cast<double>(t.v[1]), c = vec_cast<double>(t.v[2]);
  return vec_cast<float>(a + (b - a) * u + (c - a) * v);
}

}  // namespace

Result<ScanResult> scan_input(const IngestOptions& options) {
  ScanResult scan;
  CentroidSampler sampler(scan.samples);
  std::optional<TriangleRefiner> estimator;
  if (options.edge_length_mm) {
    auto created = make_refiner(refine_options(options));
    GRAIN_TRY(created);
    estimator.emplace(std::move(created).value());
  }
  bool any = false;
  std::uint64_t expected = 0;
  const auto progress = input_progress(options, "scan");
  auto counts = stream_triangles(options, /*refine=*/false, [&](std::span<const Triangle> triangles) -> Status {
    for (const Triangle& t : triangles) {
      if (!any) scan.bbox = {t.v[0], t.v[0]};
      any = true;
      for (const Vec3f& p : t.v) {
        scan.bbox.min = component_min(scan.bbox.min, p);
        scan.bbox.max = component_max(scan.bbox.max, p);
      }
      if (!estimator) {
        sampler.add(1, [&](std::uint64_t) { return centroid_of(t); });
        continue;
      }
      const std::uint64_t n = std::max<std::uint64_t>(estimator->estimated_output_count(t), 1);
      expected += n;
      if (n == 1) {
        sampler.add(1, [&](std::uint64_t) { return centroid_of(t); });
      } else {
        sampler.add(n, [&](std::uint64_t k) { return point_in_triangle(t, k); });
      }
    }
    return {};
  }, *progress);
  GRAIN_TRY(counts);
  scan.counts = counts.value();
  if (estimator) scan.counts.triangles = expected;
  progress->finish();
  return scan;
}

}  // namespace grain::streaming::detail
