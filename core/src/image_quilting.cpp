// Efros & Freeman 2001 image quilting of a height-map sample: the block layout (plain or wrapping), the per-block
// search, choice and cut, the parallel waves of independent blocks, and the seam statistics.
#include "grain/core/image_quilting.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <optional>
#include <string>

#include "grain/core/quilting.hpp"
#include "overlap_search.hpp"
#include "pyramid_search.hpp"

namespace grain {

namespace {

using detail::OverlapSearch;
using detail::OverlapShape;

std::size_t to_size(std::int64_t v) { return static_cast<std::size_t>(v); }

Error invalid(const char* option, const std::string& reason) {
  return error_in(ErrorCode::InvalidArgument, option, reason);
}

// Block origins along one axis and the canvas length they cover. Plain: a fixed step, the canvas as long as the
// blocks reach (cropped later). Tileable: n blocks spread evenly over exactly `size` pixels, the last wrapping.
struct AxisLayout {
  std::vector<std::int32_t> origins;
  std::int32_t canvas = 0;
};

AxisLayout plain_axis(std::int32_t size, std::int32_t block, std::int32_t step) {
  AxisLayout axis;
  const std::int32_t count = size <= block ? 1 : 1 + (size - block + step - 1) / step;
  for (std::int32_t i = 0; i < count; ++i) axis.origins.push_back(i * step);
  axis.canvas = (count - 1) * step + block;
  return axis;
}

Result<AxisLayout> tileable_axis(std::int32_t size, std::int32_t block, std::int32_t step, const char* which) {
  AxisLayout axis;
  axis.canvas = size;
  const std::int32_t count = (size + step - 1) / step;
  for (std::int32_t i = 0; i < count; ++i) {
    axis.origins.push_back(static_cast<std::int32_t>(std::int64_t{i} * size / count));
  }
  // Each gap between origins is floor or ceil of size / count, at most step; it must stay >= block / 2 so every
  // pixel lies in at most two blocks along the axis.
  const std::int32_t smallest_gap = size / count;
  if (count < 2 || 2 * smallest_gap < block) {
    return invalid("`tileable`", std::string("the ") + which + " " + std::to_string(size) +
                                     " px does not hold at least two evenly spread blocks with overlaps of at most "
                                     "block / 2; use a size that is a multiple of block - overlap (" +
                                     std::to_string(step) + ") and at least twice it");
  }
  return axis;
}

Status validate(const HeightMap& sample, const ImageQuiltingOptions& o) {
  if (o.width < 1 || o.height < 1) return invalid("`width x height`", "must each be at least 1 px");
  if (static_cast<std::uint64_t>(o.width) * static_cast<std::uint64_t>(o.height) > ImageQuiltingOptions::kMaxOutputPixels) {
    return error_in(ErrorCode::TooLarge, "`width x height`",
                    std::to_string(o.width) + " x " + std::to_string(o.height) + " px is above the limit of " +
                        std::to_string(ImageQuiltingOptions::kMaxOutputPixels) + " pixels (8192 x 8192)");
  }
  if (o.block_px < 2) return invalid("`block_px`", "must be at least 2 px");
  if (o.overlap_px < 1 || 2 * o.overlap_px > o.block_px) {
    return invalid("`overlap_px`", "must be between 1 and block / 2 (" + std::to_string(o.block_px / 2) + " px), not " +
                                    std::to_string(o.overlap_px));
  }
  if (!std::isfinite(o.tolerance) || o.tolerance < 0.0) return invalid("`tolerance`", "must be finite and >= 0");
  if (!std::isfinite(o.blend_px) || o.blend_px < 0.0 || o.blend_px > o.overlap_px) {
    return invalid("`blend_px`", "must be between 0 and the overlap");
  }
  if (sample.is_empty()) return invalid("sample", "is empty");
  if (sample.pixel_count() > ImageQuiltingOptions::kMaxSamplePixels) {
    return error_in(ErrorCode::TooLarge, "sample",
                    std::to_string(sample.width()) + " x " + std::to_string(sample.height()) +
                        " px is above the limit of " + std::to_string(ImageQuiltingOptions::kMaxSamplePixels) +
                        " pixels (2048 x 2048)");
  }
  if (o.block_px > sample.width() || o.block_px > sample.height()) {
    return invalid("`block_px`", std::to_string(o.block_px) + " px is larger than the sample (" +
                                  std::to_string(sample.width()) + " x " + std::to_string(sample.height()) + " px)");
  }
  for (const float v : sample.samples()) {
    if (!std::isfinite(v)) return invalid("sample", "holds a NaN or infinite value");
  }
  return {};
}

// The 4-neighbour graph of a block's pixels, shared by the graph cut and the seam distances.
quilting::SeamAdjacency block_grid_adjacency(std::int32_t block) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  const auto id = [block](std::int32_t x, std::int32_t y) { return static_cast<std::uint32_t>(y * block + x); };
  for (std::int32_t y = 0; y < block; ++y) {
    for (std::int32_t x = 0; x < block; ++x) {
      if (x + 1 < block) edges.emplace_back(id(x, y), id(x + 1, y));
      if (y + 1 < block) edges.emplace_back(id(x, y), id(x, y + 1));
    }
  }
  return quilting::make_seam_adjacency(to_size(block) * to_size(block), edges);
}

// How many 2x reductions the coarse-to-fine search uses: none for a sample of at most kFullSearchPx (every window
// at full resolution is cheap enough), else halve while the halved sample keeps at least kCoarsePx and the coarse
// block at least 8 px. 0 = exhaustive search at full resolution. A 512 px sample is searched at 128 px, not 256 px
// as first built: coarse FFTs four times smaller, more exact sums near the best coarse windows (5 x 5 per window
// instead of 3 x 3), half the search time and blocks that fit as well (docs/design.md §7). A 300 px sample stays at
// 150 px: at 75 px its blocks fit visibly worse.
std::int32_t pyramid_levels(const HeightMap& sample, std::int32_t block, bool exhaustive) {
  constexpr std::int32_t kFullSearchPx = 256;
  constexpr std::int32_t kCoarsePx = 128;
  const std::int32_t side = std::max(sample.width(), sample.height());
  std::int32_t levels = 0;
  if (exhaustive || side <= kFullSearchPx) return 0;
  while ((side >> (levels + 1)) >= kCoarsePx && (block >> (levels + 1)) >= 8) ++levels;
  return levels;
}

// Coarse-to-fine search for large samples: the masked SSD of every window of a box-downsampled sample (FFT), then
// the exact full-resolution SSD at every window near the best coarse ones. Windows it does not reach get +inf.
class PyramidSearch {
  struct Scratch {                // one thread's buffers
    std::vector<double> target;  // the coarse block's overlap
    std::vector<double> errors;  // at every coarse window
    std::vector<std::size_t> chosen;
    std::vector<std::size_t> scope;
  };

 public:
  PyramidSearch(const HeightMap& sample, std::int32_t block, std::int32_t levels)
      : factor_(1 << levels), block_(block), coarse_(downsample(sample, factor_)),
        coarse_search_(coarse_, block / factor_) {}

  void prepare(std::span<const OverlapShape> shapes) {
    std::vector<OverlapShape> coarse;
    for (const OverlapShape& s : shapes) {
      if (!s.is_empty()) coarse.push_back(coarse_shape(s));
    }
    coarse_search_.prepare(coarse);
  }

  // The full-resolution windows within half a cell of the best coarse ones: `positions` ascending, and
  // `best_first` the same windows (some twice) ordered by the coarse error of the window that reached them.
  void reach(const OverlapSearch& fine, std::span<const double> target, const OverlapShape& shape, double tolerance,
             std::vector<std::size_t>& positions, std::vector<std::size_t>& best_first) const {
    Scratch& s = scratch_.local();
    coarse_target(target, shape, s.target);
    const OverlapShape cs = coarse_shape(shape);
    // Refined near (1 + 2 tolerance) x the best, the limit best_coarse uses.
    const double delta = coarse_search_.search(s.target, cs, 2.0 * tolerance, s.errors);
    best_coarse(s, cs, tolerance, delta);
    std::sort(s.chosen.begin(), s.chosen.end(), detail::LowerError{s.errors});
    // The full-resolution windows within half a cell of each chosen coarse one.
    const detail::ChildWindow window{factor_, factor_ / 2, factor_ / 2};
    detail::child_positions(s.chosen, {coarse_search_.positions_x(), coarse_search_.positions_y()},
                            {fine.positions_x(), fine.positions_y()}, window, best_first);
    positions = best_first;
    detail::sort_unique(positions);
  }

 private:
  static HeightMap downsample(const HeightMap& sample, std::int32_t factor) {
    auto coarse = HeightMap::create(sample.width() / factor, sample.height() / factor, sample.pixel_pitch_mm() * factor);
    GRAIN_ASSERT(coarse.ok());
    HeightMap& c = coarse.value();
    for (std::int32_t y = 0; y < c.height(); ++y) {
      for (std::int32_t x = 0; x < c.width(); ++x) {
        double sum = 0.0;
        for (std::int32_t dy = 0; dy < factor; ++dy) {
          for (std::int32_t dx = 0; dx < factor; ++dx) sum += sample.at(x * factor + dx, y * factor + dy);
        }
        c.at(x, y) = static_cast<float>(sum / (factor * factor));
      }
    }
    return std::move(coarse).value();
  }

  OverlapShape coarse_shape(const OverlapShape& s) const {
    const auto reduce = [this](std::int32_t w) { return w > 0 ? std::max(1, (w + factor_ / 2) / factor_) : 0; };
    return {reduce(s.left), reduce(s.top), reduce(s.right), reduce(s.bottom)};
  }

  // The mean of the overlap's pixels in each coarse cell (cells without one stay 0: outside the coarse mask).
  void coarse_target(std::span<const double> target, const OverlapShape& shape, std::vector<double>& out) const {
    const std::int32_t cb = block_ / factor_;
    out.assign(to_size(cb) * to_size(cb), 0.0);
    for (std::int32_t cy = 0; cy < cb; ++cy) {
      for (std::int32_t cx = 0; cx < cb; ++cx) {
        double sum = 0.0;
        std::int32_t count = 0;
        for (std::int32_t dy = 0; dy < factor_; ++dy) {
          for (std::int32_t dx = 0; dx < factor_; ++dx) {
            const std::int32_t x = cx * factor_ + dx;
            const std::int32_t y = cy * factor_ + dy;
            if (!shape.contains(x, y, block_)) continue;
            sum += target[to_size(y) * to_size(block_) + to_size(x)];
            ++count;
          }
        }
        if (count > 0) out[to_size(cy) * to_size(cb) + to_size(cx)] = sum / count;
      }
    }
  }

  // The coarse windows worth refining (s.chosen, in no particular order): the shared rule (pyramid_search.hpp) with
  // at least kMinCandidates and at most kMaxCandidates (each costs up to 9 exact sums), the latter the best of the
  // qualifying ones. The set is the one exact coarse errors give: the search made the best and the errors near the
  // limit exact, and the ranks are taken after every window that rounding could move across the kMinCandidates-th or
  // kMaxCandidates-th error is made exact too.
  void best_coarse(Scratch& s, const OverlapShape& shape, double tolerance, double delta) const {
    constexpr std::size_t kMinCandidates = 32;
    constexpr std::size_t kMaxCandidates = 256;
    switch (detail::qualify_coarse(s.errors, tolerance, kMinCandidates, kMaxCandidates, s.chosen)) {
      case detail::CoarseCandidates::TooFew:
        s.scope.resize(s.errors.size());
        std::iota(s.scope.begin(), s.scope.end(), std::size_t{0});
        s.chosen = s.scope;
        keep_exact_best(s, shape, kMinCandidates, delta);
        break;
      case detail::CoarseCandidates::Qualifying:
        break;
      case detail::CoarseCandidates::TooMany:
        s.scope = s.chosen;
        keep_exact_best(s, shape, kMaxCandidates, delta);
        break;
    }
  }

  // Reduces s.chosen (a superset of the `count` best of s.scope) to the `count` best of s.scope by exact errors:
  // with a the count-th error, a window whose error is more than 2 delta from a stays on its side of the exact
  // count-th error whatever the rounding (each is within delta of exact); the windows within 2 delta are recomputed
  // directly before the final ranking.
  void keep_exact_best(Scratch& s, const OverlapShape& shape, std::size_t count, double delta) const {
    std::vector<std::size_t>& chosen = s.chosen;
    detail::keep_lowest(chosen, s.errors, count);
    const double a = s.errors[*std::max_element(chosen.begin(), chosen.end(), detail::LowerError{s.errors})];
    const std::size_t kept = chosen.size();  // sorted by position
    const std::size_t cpx = to_size(coarse_search_.positions_x());
    for (const std::size_t i : s.scope) {
      if (std::abs(s.errors[i] - a) > 2.0 * delta) continue;
      s.errors[i] = coarse_search_.exact_ssd(s.target, shape, static_cast<std::int32_t>(i % cpx),
                                             static_cast<std::int32_t>(i / cpx));
      if (!std::binary_search(chosen.begin(), chosen.begin() + static_cast<std::ptrdiff_t>(kept), i)) {
        chosen.push_back(i);
      }
    }
    detail::keep_lowest(chosen, s.errors, count);
  }

  std::int32_t factor_;
  std::int32_t block_;
  HeightMap coarse_;
  OverlapSearch coarse_search_;
  mutable tbb::enumerable_thread_specific<Scratch> scratch_;  // per thread: blocks of a wave are searched at once
};
// One thread's buffers for placing a block (the blocks of a wave are placed at once).
struct PlaceScratch {
  std::vector<std::size_t> positions;    // candidate windows, ascending
  std::vector<std::size_t> best_first;   // coarse to fine: the same by the coarse error that reached them
  std::vector<double> errors;
  std::vector<double> allowed;
  std::vector<std::uint8_t> is_done;
};

struct BlockSite {
  std::int32_t x0 = 0;  // canvas origin
  std::int32_t y0 = 0;
  OverlapShape shape;
  std::vector<std::size_t> earlier_neighbours;  // blocks before it in raster order that it overlaps
};

// What one block's placement contributes to the statistics.
struct BlockOutcome {
  bool has_overlap = false;
  double overlap_error = 0.0;  // mean squared difference per overlap pixel
  std::size_t candidates = 0;
};

class Quilter {
 public:
  Quilter(const HeightMap& sample, const ImageQuiltingOptions& options, AxisLayout xs, AxisLayout ys)
      : sample_(sample),
        o_(options),
        xs_(std::move(xs)),
        ys_(std::move(ys)),
        block_(options.block_px),
        canvas_(to_size(xs_.canvas) * to_size(ys_.canvas), 0.0f),
        owner_(canvas_.size(), -1),
        search_(sample, options.block_px),
        levels_(pyramid_levels(sample, options.block_px, options.exhaustive_search)),
        grid_(block_grid_adjacency(options.block_px)) {
    make_sites();
    find_earlier_neighbours();
    source_u_.assign(sites_.size(), 0);
    source_v_.assign(sites_.size(), 0);
  }

  ImageQuiltingResult run() {
    if (o_.mode != QuiltMode::Random) {
      std::vector<OverlapShape> shapes;
      for (const BlockSite& s : sites_) shapes.push_back(s.shape);
      if (levels_ > 0) {
        pyramid_ = std::make_unique<PyramidSearch>(sample_, block_, levels_);
        pyramid_->prepare(shapes);
      } else {
        search_.prepare(shapes);
      }
    }
    std::vector<BlockOutcome> outcomes(sites_.size());
    for (const std::vector<std::size_t>& wave : waves()) {
      tbb::parallel_for(std::size_t{0}, wave.size(), [&](std::size_t k) {
        outcomes[wave[k]] = place(wave[k]);
      });
    }
    return finish(outcomes);
  }

 private:
  std::int32_t nx() const { return static_cast<std::int32_t>(xs_.origins.size()); }
  std::int32_t ny() const { return static_cast<std::int32_t>(ys_.origins.size()); }

  std::size_t canvas_index(std::int32_t x0, std::int32_t y0, std::int32_t x, std::int32_t y) const {
    // Wrapping only ever moves a coordinate back by one canvas length (blocks are shorter than the canvas).
    std::int32_t cx = x0 + x;
    std::int32_t cy = y0 + y;
    if (cx >= xs_.canvas) cx -= xs_.canvas;
    if (cy >= ys_.canvas) cy -= ys_.canvas;
    return to_size(cy) * to_size(xs_.canvas) + to_size(cx);
  }

  void make_sites() {
    const std::int32_t b = block_;
    for (std::int32_t j = 0; j < ny(); ++j) {
      for (std::int32_t i = 0; i < nx(); ++i) {
        BlockSite s;
        s.x0 = xs_.origins[to_size(i)];
        s.y0 = ys_.origins[to_size(j)];
        if (i > 0) s.shape.left = xs_.origins[to_size(i - 1)] + b - s.x0;
        if (j > 0) s.shape.top = ys_.origins[to_size(j - 1)] + b - s.y0;
        if (o_.tileable && i == nx() - 1) s.shape.right = s.x0 + b - xs_.canvas;
        if (o_.tileable && j == ny() - 1) s.shape.bottom = s.y0 + b - ys_.canvas;
        sites_.push_back(s);
      }
    }
  }

  // Blocks grouped so that no two blocks of a wave overlap and every block comes after all earlier (raster order)
  // blocks it overlaps: running a wave in parallel gives exactly the raster-order result.
  std::vector<std::vector<std::size_t>> waves() const {
    std::vector<std::int32_t> wave_of(sites_.size(), 0);
    std::int32_t last = 0;
    for (std::size_t me = 0; me < sites_.size(); ++me) {
      for (const std::size_t other : sites_[me].earlier_neighbours) {
        wave_of[me] = std::max(wave_of[me], wave_of[other] + 1);
      }
      last = std::max(last, wave_of[me]);
    }
    std::vector<std::vector<std::size_t>> groups(to_size(last) + 1);
    for (std::size_t k = 0; k < sites_.size(); ++k) groups[to_size(wave_of[k])].push_back(k);
    return groups;
  }

  // Blocks overlap only their 8 grid neighbours (overlaps are at most block / 2), with wrap for tileable output.
  void find_earlier_neighbours() {
    for (std::int32_t j = 0; j < ny(); ++j) {
      for (std::int32_t i = 0; i < nx(); ++i) {
        const std::size_t me = to_size(j) * to_size(nx()) + to_size(i);
        for (std::int32_t dj = -1; dj <= 1; ++dj) {
          for (std::int32_t di = -1; di <= 1; ++di) {
            std::int32_t ni = i + di;
            std::int32_t nj = j + dj;
            if (o_.tileable) {
              ni = (ni + nx()) % nx();
              nj = (nj + ny()) % ny();
            }
            if (ni < 0 || nj < 0 || ni >= nx() || nj >= ny()) continue;
            const std::size_t other = to_size(nj) * to_size(nx()) + to_size(ni);
            std::vector<std::size_t>& list = sites_[me].earlier_neighbours;
            if (other < me && std::find(list.begin(), list.end(), other) == list.end()) list.push_back(other);
          }
        }
      }
    }
  }

  // Canvas offset from block `from` to block `to` along one axis, the short way round on a wrapping canvas.
  std::int32_t offset(std::int32_t from, std::int32_t to, std::int32_t canvas) const {
    std::int32_t d = to - from;
    if (o_.tileable && 2 * d > canvas) d -= canvas;
    if (o_.tileable && 2 * d < -canvas) d += canvas;
    return d;
  }

  // Rules out the windows that would continue an overlapping neighbour's window verbatim (within half an overlap
  // of the sample position that lies at the same offset from it as the blocks do on the canvas). Whenever the sample
  // is larger than the block grid needs, that continuation matches with error exactly 0, (1 + tolerance) * 0 admits
  // nothing else, and the output would be a copy of the sample with no seams at all.
  void exclude_continuations(std::size_t index, std::span<const std::size_t> positions,
                             std::vector<double>& errors) const {
    const BlockSite& site = sites_[index];
    const std::int32_t radius = std::max(1, o_.overlap_px / 2);
    const auto px = to_size(search_.positions_x());
    for (const std::size_t n : site.earlier_neighbours) {
      const std::int32_t cu = source_u_[n] + offset(sites_[n].x0, site.x0, xs_.canvas);
      const std::int32_t cv = source_v_[n] + offset(sites_[n].y0, site.y0, ys_.canvas);
      for (std::size_t k = 0; k < positions.size(); ++k) {
        const auto u = static_cast<std::int32_t>(positions[k] % px);
        const auto v = static_cast<std::int32_t>(positions[k] / px);
        if (std::abs(u - cu) < radius && std::abs(v - cv) < radius) errors[k] = std::numeric_limits<double>::infinity();
      }
    }
  }

  double exact_ssd_at(std::span<const double> target, const OverlapShape& shape, std::size_t position,
                      double stop_above = std::numeric_limits<double>::infinity()) const {
    const auto px = to_size(search_.positions_x());
    return search_.exact_ssd(target, shape, static_cast<std::int32_t>(position % px),
                             static_cast<std::int32_t>(position / px), stop_above);
  }

  // The exact errors of the reached windows for select_within_tolerance, with +inf for the ruled-out continuations
  // and for every window that cannot be chosen: each sum stops once it exceeds (1 + tolerance) times the best allowed
  // error so far (windows are summed in the order of their coarse errors, so that bound is tight early). The best
  // window and every one within (1 + tolerance) of it are never cut short (their partial sums stay below the bound),
  // so the choice is the one the whole sums give.
  void reached_errors(std::size_t index, std::span<const double> target, const OverlapShape& shape,
                      PlaceScratch& s) const {
    const std::size_t n = s.positions.size();
    s.errors.assign(n, 0.0);
    exclude_continuations(index, s.positions, s.errors);
    s.is_done.assign(n, 0);
    double best = std::numeric_limits<double>::infinity();
    const auto evaluate = [&](std::size_t k) {
      if (s.is_done[k]) return;
      s.is_done[k] = 1;
      if (std::isinf(s.errors[k])) return;  // ruled out
      const double bound = (1.0 + o_.tolerance) * best;
      const double e = exact_ssd_at(target, shape, s.positions[k], bound);
      s.errors[k] = e <= bound ? e : std::numeric_limits<double>::infinity();
      best = std::min(best, s.errors[k]);
    };
    for (const std::size_t p : s.best_first) {
      evaluate(to_size(std::lower_bound(s.positions.begin(), s.positions.end(), p) - s.positions.begin()));
    }
  }

  BlockOutcome place(std::size_t index) {
    const BlockSite& site = sites_[index];
    const std::size_t pixels = to_size(block_) * to_size(block_);
    quilting::QuiltRng rng = quilting::QuiltRng::for_stream(o_.seed, index);
    std::vector<double> old_values(pixels, 0.0);
    for (std::int32_t y = 0; y < block_; ++y) {
      for (std::int32_t x = 0; x < block_; ++x) {
        const std::size_t c = canvas_index(site.x0, site.y0, x, y);
        GRAIN_ASSERT((owner_[c] >= 0) == site.shape.contains(x, y, block_));
        old_values[to_size(y) * to_size(block_) + to_size(x)] = canvas_[c];
      }
    }
    BlockOutcome outcome;
    std::size_t chosen = 0;
    if (o_.mode == QuiltMode::Random || site.shape.is_empty()) {
      chosen = rng.uniform_below(search_.position_count());
    } else {
      PlaceScratch& s = scratch_.local();
      std::optional<quilting::ToleranceChoice> choice;
      if (pyramid_) {
        pyramid_->reach(search_, old_values, site.shape, o_.tolerance, s.positions, s.best_first);
        reached_errors(index, old_values, site.shape, s);
        choice = quilting::select_within_tolerance(s.errors, o_.tolerance, rng);
        if (!choice) {  // a tiny sample: every reached window continues a neighbour
          for (std::size_t k = 0; k < s.positions.size(); ++k) s.errors[k] = exact_ssd_at(old_values, site.shape, s.positions[k]);
          choice = quilting::select_within_tolerance(s.errors, o_.tolerance, rng);
        }
      } else {
        search_.search(old_values, site.shape, o_.tolerance, s.errors);
        s.positions.resize(s.errors.size());
        for (std::size_t k = 0; k < s.positions.size(); ++k) s.positions[k] = k;
        s.allowed = s.errors;
        exclude_continuations(index, s.positions, s.allowed);
        choice = quilting::select_within_tolerance(s.allowed, o_.tolerance, rng);
        if (!choice) choice = quilting::select_within_tolerance(s.errors, o_.tolerance, rng);  // a tiny sample
      }
      GRAIN_ASSERT(choice.has_value());
      chosen = s.positions[choice->index];
      outcome.candidates = choice->candidate_count;
    }
    const auto u = static_cast<std::int32_t>(chosen % to_size(search_.positions_x()));
    const auto v = static_cast<std::int32_t>(chosen / to_size(search_.positions_x()));
    source_u_[index] = u;
    source_v_[index] = v;
    std::vector<double> new_values;
    search_.window(u, v, new_values);
    if (!site.shape.is_empty()) {
      outcome.has_overlap = true;
      outcome.overlap_error = search_.exact_ssd(old_values, site.shape, u, v) / overlap_pixels(site.shape);
    }
    write_block(index, site, old_values, new_values);
    return outcome;
  }

  double overlap_pixels(const OverlapShape& shape) const {
    double count = 0.0;
    for (std::int32_t y = 0; y < block_; ++y) {
      for (std::int32_t x = 0; x < block_; ++x) count += shape.contains(x, y, block_) ? 1.0 : 0.0;
    }
    return count;
  }

  // Which pixels take the new block (1) and with what weight of the new value.
  void cut_block(const BlockSite& site, const std::vector<double>& old_values, const std::vector<double>& new_values,
                 std::vector<std::uint8_t>& is_new, std::vector<double>& weight) const {
    const std::size_t pixels = old_values.size();
    is_new.assign(pixels, 1);
    weight.assign(pixels, 1.0);
    if (o_.mode != QuiltMode::Cut || site.shape.is_empty()) return;
    std::vector<double> errors(pixels, 0.0);
    for (std::int32_t y = 0; y < block_; ++y) {
      for (std::int32_t x = 0; x < block_; ++x) {
        const std::size_t p = to_size(y) * to_size(block_) + to_size(x);
        if (site.shape.contains(x, y, block_)) errors[p] = (old_values[p] - new_values[p]) * (old_values[p] - new_values[p]);
      }
    }
    const quilting::SeamGraph graph{errors, grid_.offsets, grid_.neighbours};
    if (site.shape.right == 0 && site.shape.bottom == 0) {
      is_new = quilting::min_error_boundary_cut({errors, block_, block_}, site.shape.left, site.shape.top).is_new;
    } else {
      is_new = wrap_cut(site.shape, errors);
    }
    if (o_.blend_px > 0.0) {
      const std::vector<double> distance = quilting::seam_distances(graph, is_new);
      for (std::int32_t y = 0; y < block_; ++y) {
        for (std::int32_t x = 0; x < block_; ++x) {
          const std::size_t p = to_size(y) * to_size(block_) + to_size(x);
          weight[p] = site.shape.contains(x, y, block_) ? quilting::blend_weight(distance[p], o_.blend_px) : 1.0;
        }
      }
    } else {
      for (std::size_t p = 0; p < pixels; ++p) weight[p] = is_new[p] ? 1.0 : 0.0;
    }
  }

  // A block of the wrapping last column or row has overlaps on three or four sides, which the L-shaped DP does not
  // cover: the general graph cut over the overlap's pixels (the band), its outer border on the overlapped sides kept
  // old and its inner border (next to the pixels only the new block covers) forced new. The band holds only pixels
  // with both an old and a new value, so every cut edge costs what a seam there would.
  std::vector<std::uint8_t> wrap_cut(const OverlapShape& shape, const std::vector<double>& errors) const {
    const auto in_band = [&](std::int32_t x, std::int32_t y) {
      return x >= 0 && y >= 0 && x < block_ && y < block_ && shape.contains(x, y, block_);
    };
    constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> node_of(errors.size(), kNone);
    std::vector<std::size_t> pixel_of;
    for (std::int32_t y = 0; y < block_; ++y) {
      for (std::int32_t x = 0; x < block_; ++x) {
        if (!in_band(x, y)) continue;
        node_of[to_size(y) * to_size(block_) + to_size(x)] = static_cast<std::uint32_t>(pixel_of.size());
        pixel_of.push_back(to_size(y) * to_size(block_) + to_size(x));
      }
    }
    std::vector<double> node_error(pixel_of.size());
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    std::vector<std::uint32_t> old_nodes;
    std::vector<std::uint32_t> new_nodes;
    for (std::uint32_t n = 0; n < pixel_of.size(); ++n) {
      const auto x = static_cast<std::int32_t>(pixel_of[n] % to_size(block_));
      const auto y = static_cast<std::int32_t>(pixel_of[n] / to_size(block_));
      node_error[n] = errors[pixel_of[n]];
      if (in_band(x + 1, y)) edges.emplace_back(n, node_of[pixel_of[n] + 1]);
      if (in_band(x, y + 1)) edges.emplace_back(n, node_of[pixel_of[n] + to_size(block_)]);
      const bool outer = (shape.left > 0 && x == 0) || (shape.top > 0 && y == 0) ||
                         (shape.right > 0 && x == block_ - 1) || (shape.bottom > 0 && y == block_ - 1);
      const bool inner = (x + 1 < block_ && !in_band(x + 1, y)) || (x > 0 && !in_band(x - 1, y)) ||
                         (y + 1 < block_ && !in_band(x, y + 1)) || (y > 0 && !in_band(x, y - 1));
      if (outer) {
        old_nodes.push_back(n);
      } else if (inner) {
        new_nodes.push_back(n);
      }
    }
    const quilting::SeamAdjacency adjacency = quilting::make_seam_adjacency(pixel_of.size(), edges);
    auto cut = quilting::minimum_error_cut({node_error, adjacency.offsets, adjacency.neighbours}, old_nodes, new_nodes);
    GRAIN_ASSERT(cut.ok());
    std::vector<std::uint8_t> is_new(errors.size(), 1);
    for (std::uint32_t n = 0; n < pixel_of.size(); ++n) is_new[pixel_of[n]] = cut.value().is_new[n];
    return is_new;
  }

  void write_block(std::size_t index, const BlockSite& site, const std::vector<double>& old_values,
                   const std::vector<double>& new_values) {
    std::vector<std::uint8_t> is_new;
    std::vector<double> weight;
    cut_block(site, old_values, new_values, is_new, weight);
    for (std::int32_t y = 0; y < block_; ++y) {
      for (std::int32_t x = 0; x < block_; ++x) {
        const std::size_t p = to_size(y) * to_size(block_) + to_size(x);
        const std::size_t c = canvas_index(site.x0, site.y0, x, y);
        const double w = weight[p];
        if (w >= 1.0) {
          canvas_[c] = static_cast<float>(new_values[p]);
        } else if (w > 0.0) {
          canvas_[c] = static_cast<float>(old_values[p] + w * (new_values[p] - old_values[p]));
        }
        if (is_new[p]) owner_[c] = static_cast<std::int32_t>(index);
      }
    }
  }

  // Where the output starts on the canvas. A wrapping canvas is periodic, so any origin tiles; the middle of the
  // first block's own part (past the wrapped strip of the last block, before the next block) puts the output's
  // edge away from every block boundary. A plain canvas is cropped from its origin.
  std::int32_t crop_origin(const AxisLayout& axis) const {
    if (!o_.tileable) return 0;
    const std::int32_t wrapped = axis.origins.back() + block_ - axis.canvas;
    return (wrapped + axis.origins[1]) / 2;
  }

  ImageQuiltingResult finish(const std::vector<BlockOutcome>& outcomes) {
    ImageQuiltingStats stats;
    stats.blocks_x = nx();
    stats.blocks_y = ny();
    double error_sum = 0.0;
    double candidate_sum = 0.0;
    for (const BlockOutcome& b : outcomes) {
      if (!b.has_overlap) continue;
      ++stats.blocks_with_overlap;
      error_sum += b.overlap_error;
      candidate_sum += static_cast<double>(b.candidates);
    }
    if (stats.blocks_with_overlap > 0) {
      stats.mean_overlap_error = error_sum / static_cast<double>(stats.blocks_with_overlap);
      if (o_.mode != QuiltMode::Random) {
        stats.mean_candidates = candidate_sum / static_cast<double>(stats.blocks_with_overlap);
      }
    }
    auto map = HeightMap::create(o_.width, o_.height, sample_.pixel_pitch_mm());
    GRAIN_ASSERT(map.ok());
    std::vector<std::int32_t> owners(map.value().pixel_count());
    const std::int32_t sx = crop_origin(xs_);
    const std::int32_t sy = crop_origin(ys_);
    for (std::int32_t y = 0; y < o_.height; ++y) {
      for (std::int32_t x = 0; x < o_.width; ++x) {
        const std::size_t c = canvas_index(sx, sy, x, y);
        map.value().at(x, y) = canvas_[c];
        owners[to_size(y) * to_size(o_.width) + to_size(x)] = owner_[c];
      }
    }
    stats.seams = measure_seams(map.value(), owners);
    return {std::move(map).value(), stats};
  }

  const HeightMap& sample_;
  const ImageQuiltingOptions& o_;
  AxisLayout xs_;
  AxisLayout ys_;
  std::int32_t block_;
  std::vector<float> canvas_;
  std::vector<std::int32_t> owner_;
  OverlapSearch search_;
  std::int32_t levels_;
  std::unique_ptr<PyramidSearch> pyramid_;
  quilting::SeamAdjacency grid_;
  std::vector<BlockSite> sites_;
  tbb::enumerable_thread_specific<PlaceScratch> scratch_;
  std::vector<std::int32_t> source_u_;  // the sample window each placed block was taken from
  std::vector<std::int32_t> source_v_;
};

// Sum of squared differences and count, for one class of pixel pairs.
struct PairSum {
  double squares = 0.0;
  std::uint64_t count = 0;
  void add(float a, float b) {
    const double d = static_cast<double>(a) - static_cast<double>(b);
    squares += d * d;
    ++count;
  }
  double rms() const { return count > 0 ? std::sqrt(squares / static_cast<double>(count)) : 0.0; }
};

}  // namespace

std::string_view quilt_mode_name(QuiltMode mode) {
  switch (mode) {
    case QuiltMode::Random: return "random";
    case QuiltMode::Overlap: return "overlap";
    case QuiltMode::Cut: return "cut";
  }
  return "unknown";
}

std::optional<QuiltMode> parse_quilt_mode(std::string_view name) {
  if (name == "random") return QuiltMode::Random;
  if (name == "overlap") return QuiltMode::Overlap;
  if (name == "cut") return QuiltMode::Cut;
  return std::nullopt;
}

SeamStatistics measure_seams(const HeightMap& map, std::span<const std::int32_t> owners) {
  GRAIN_ASSERT(owners.size() == map.pixel_count());
  const std::int32_t w = map.width();
  const std::int32_t h = map.height();
  const auto owner = [&](std::int32_t x, std::int32_t y) { return owners[to_size(y) * to_size(w) + to_size(x)]; };
  PairSum seam;
  PairSum wrap_seam;
  PairSum all;
  PairSum wrap_all;
  std::vector<PairSum> column_lines(to_size(w));  // line x: pairs (x, y)-(x + 1, y), the last one wrapping
  std::vector<PairSum> row_lines(to_size(h));     // line y: pairs (x, y)-(x, y + 1), the last one wrapping
  const auto pair = [&](std::int32_t x0, std::int32_t y0, std::int32_t x1, std::int32_t y1, PairSum& seams,
                        PairSum& every, PairSum& line) {
    every.add(map.at(x0, y0), map.at(x1, y1));
    line.add(map.at(x0, y0), map.at(x1, y1));
    if (owner(x0, y0) != owner(x1, y1)) seams.add(map.at(x0, y0), map.at(x1, y1));
  };
  for (std::int32_t y = 0; y < h; ++y) {
    for (std::int32_t x = 0; x < w; ++x) {
      if (x + 1 < w) pair(x, y, x + 1, y, seam, all, column_lines[to_size(x)]);
      if (y + 1 < h) pair(x, y, x, y + 1, seam, all, row_lines[to_size(y)]);
    }
  }
  if (w > 1) {
    for (std::int32_t y = 0; y < h; ++y) pair(w - 1, y, 0, y, wrap_seam, wrap_all, column_lines[to_size(w - 1)]);
  }
  if (h > 1) {
    for (std::int32_t x = 0; x < w; ++x) pair(x, h - 1, x, 0, wrap_seam, wrap_all, row_lines[to_size(h - 1)]);
  }
  double line_max = 0.0;
  for (std::int32_t x = 0; x + 1 < w; ++x) line_max = std::max(line_max, column_lines[to_size(x)].rms());
  for (std::int32_t y = 0; y + 1 < h; ++y) line_max = std::max(line_max, row_lines[to_size(y)].rms());
  SeamStatistics s;
  s.seam_pairs = seam.count;
  s.seam_rms = seam.rms();
  s.wrap_seam_pairs = wrap_seam.count;
  s.wrap_seam_rms = wrap_seam.rms();
  s.neighbour_rms = all.rms();
  s.wrap_rms = wrap_all.rms();
  s.line_rms_max = line_max;
  s.wrap_line_rms_max = std::max(column_lines.back().rms(), row_lines.back().rms());
  return s;
}

Result<ImageQuiltingResult> quilt_image(const HeightMap& sample, const ImageQuiltingOptions& options) {
  GRAIN_TRY(validate(sample, options));
  const std::int32_t step = options.block_px - options.overlap_px;
  AxisLayout xs;
  AxisLayout ys;
  if (options.tileable) {
    auto tx = tileable_axis(options.width, options.block_px, step, "width");
    GRAIN_TRY(tx);
    auto ty = tileable_axis(options.height, options.block_px, step, "height");
    GRAIN_TRY(ty);
    xs = std::move(tx).value();
    ys = std::move(ty).value();
  } else {
    xs = plain_axis(options.width, options.block_px, step);
    ys = plain_axis(options.height, options.block_px, step);
  }
  Quilter quilter(sample, options, std::move(xs), std::move(ys));
  return quilter.run();
}

}  // namespace grain
