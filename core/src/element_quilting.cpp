// Planar mesh quilting (Zhou et al. 2006 §4): seed cells in order, a translation per cell by geometry matching, and
// the merge of the patch's elements into the output, every element kept whole.
#include "grain/core/element_quilting.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <utility>

#include "element_field.hpp"
#include "element_merge.hpp"
#include "grain/core/quilting.hpp"

namespace grain {

namespace {

using element_detail::DistanceField;
using element_detail::SurfaceSample;

constexpr std::size_t kSamplesPerElement = 24;
// Translations move by whole steps of a quarter cell: a lattice of elements finds its phase, and the patch stays a
// whole cell.
constexpr std::int64_t kStepsPerCell = 8;
constexpr std::int64_t kMaxCells = 1'000'000;
constexpr std::int64_t kMaxVoxels = std::int64_t{1} << 26;
constexpr std::pair<std::array<std::int64_t, 2>, std::array<std::int64_t, 2>> kAllVoxels{
    {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min()},
    {std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max()}};

struct CellIndex {
  std::int64_t i = 0, j = 0;
};

// An element with what the matching and the merge ask of it again and again.
struct Measured {
  QuiltedElement element;
  ElementShape shape;
  std::vector<SurfaceSample> samples;
  std::shared_ptr<const element_detail::ElementBlock> block;  // shared by the copies of one swatch element
  std::array<std::int64_t, 2> at{};                           // the block's voxel (0, 0) in the field it goes to
  bool alive = true;
  bool is_existing = false;  // given with the options: matched against, not returned
};

Measured measured(QuiltedElement element, const DistanceField::Grid& lattice) {
  Measured m;
  m.shape = measure_element(element.mesh);
  m.samples = element_detail::element_samples(element.mesh, kSamplesPerElement);
  auto block = std::make_shared<element_detail::ElementBlock>(element_detail::element_block(element.mesh, lattice));
  m.at = block->at;
  m.block = std::move(block);
  m.element = std::move(element);
  return m;
}

void shift(ElementShape& shape, Vec2d t) {
  shape.centre = shape.centre + t;
  shape.bbox_min = shape.bbox_min + t;
  shape.bbox_max = shape.bbox_max + t;
  for (Vec2d& p : shape.footprint) p = p + t;
}


// The sizes that follow from the swatch: cell, voxel steps, clamp distance.
struct Scales {
  double cell = 0;
  double voxel_xy = 0, voxel_z = 0;
  double clamp = 0;
  double step = 0;                   // of the translations
  std::int64_t voxels_per_step = 0;  // translations by whole steps move the voxel lattice onto itself
  double clearance = 0;              // elements closer than this count as touching
  double z_lo = 0, z_hi = 0;
  // Where translations may take the patch from: the base, less the bands along its edges that hold no element
  // centre (a swatch generator leaves out elements that would cross its border).
  Vec2d domain_origin, domain_size;
};

Result<Scales> scales_for(const Swatch& swatch, const std::vector<ElementShape>& shapes, double cell_mm) {
  const double spacing = element_spacing_mm(swatch);
  Scales s;
  s.cell = cell_mm > 0 ? cell_mm : 1.5 * spacing;
  s.step = s.cell / kStepsPerCell;
  s.voxels_per_step = std::max<std::int64_t>(1, std::llround(s.step / (spacing / 8)));
  s.voxel_xy = s.step / static_cast<double>(s.voxels_per_step);
  s.clamp = spacing / 5;
  double top = 0, bottom = 0;
  for (const ElementShape& e : shapes) {
    top = std::max(top, e.height_mm);
    bottom = std::min(bottom, e.min_z_mm);
  }
  s.voxel_z = std::max(top - bottom, 1e-3 * spacing) / 6;
  Vec2d lo = swatch.origin + swatch.size, hi = swatch.origin;
  for (const ElementShape& e : shapes) {
    lo = {std::min(lo.x, e.centre.x), std::min(lo.y, e.centre.y)};
    hi = {std::max(hi.x, e.centre.x), std::max(hi.y, e.centre.y)};
  }
  const Vec2d half{spacing / 2, spacing / 2};
  s.domain_origin = {std::max(swatch.origin.x, lo.x - half.x), std::max(swatch.origin.y, lo.y - half.y)};
  const Vec2d domain_end{std::min(swatch.origin.x + swatch.size.x, hi.x + half.x),
                         std::min(swatch.origin.y + swatch.size.y, hi.y + half.y)};
  s.domain_size = {std::max(0.0, domain_end.x - s.domain_origin.x), std::max(0.0, domain_end.y - s.domain_origin.y)};
  s.z_lo = bottom - s.clamp;
  s.z_hi = top + s.clamp;
  if (!(s.cell > 0) || !std::isfinite(s.cell) || s.cell / (spacing / 8) > 1e6) {
    return error_in(ErrorCode::InvalidArgument, "`cell_mm`", "must be positive and finite");
  }
  return s;
}

Result<DistanceField::Grid> field_grid(Vec2d lo, Vec2d size, const Scales& s) {
  DistanceField::Grid g;
  g.origin = {lo.x, lo.y, s.z_lo};
  g.step = {s.voxel_xy, s.voxel_xy, s.voxel_z};
  g.clamp_mm = s.clamp;
  g.count = {static_cast<std::int64_t>(std::ceil(size.x / s.voxel_xy)), static_cast<std::int64_t>(std::ceil(size.y / s.voxel_xy)),
             static_cast<std::int64_t>(std::ceil((s.z_hi - s.z_lo) / s.voxel_z))};
  const double voxels = static_cast<double>(g.count[0]) * static_cast<double>(g.count[1]) * static_cast<double>(g.count[2]);
  if (voxels > static_cast<double>(kMaxVoxels)) {
    return error_in(ErrorCode::TooLarge, "element quilting",
                    "the distance field would need " + std::to_string(static_cast<long long>(voxels)) +
                        " voxels, more than 2^26: quilt a smaller rectangle");
  }
  return g;
}

// The matching cost of one sample against a field (§4.2): squared distance to the nearest face over the clamp
// squared, plus the weighted difference of normals; 1 + weight where nothing is near.
// A surface sample by the voxel that holds it, for lookups shifted by whole voxels.
struct VoxelSample {
  std::array<std::int64_t, 3> voxel{};
  Vec3d normal;
  double weight = 0;
};

VoxelSample voxel_sample(const SurfaceSample& s, const DistanceField& field) {
  return {field.voxel_of(s.position), s.normal, s.weight};
}

double sample_cost(const VoxelSample& s, const DistanceField::Hit& hit, double clamp, double normal_weight) {
  const double d = hit.distance / clamp;
  return s.weight * (d * d + normal_weight * (1.0 - std::max(0.0, dot(s.normal, hit.normal))));
}

// Elements per mm² of those centred in the rectangle [origin, origin + size] shrunk by `margin` on every side (the
// whole rectangle when that leaves nothing), so that the thinning at a swatch's edges does not count.
double interior_density(const std::vector<Vec2d>& centres, Vec2d origin, Vec2d size, double margin) {
  if (2 * margin >= size.x || 2 * margin >= size.y) margin = 0;
  const Vec2d lo = origin + Vec2d{margin, margin}, hi = origin + size - Vec2d{margin, margin};
  const auto inside = std::count_if(centres.begin(), centres.end(),
                                    [&](Vec2d c) { return c.x >= lo.x && c.y >= lo.y && c.x < hi.x && c.y < hi.y; });
  return static_cast<double>(inside) / ((hi.x - lo.x) * (hi.y - lo.y));
}

}  // namespace

// The swatch as the synthesis reads it, at one cell size: its elements measured with their field blocks, its
// distance field, its elements and samples by translation step.
struct PreparedSwatch::Impl {
  Swatch swatch;
  Scales s;
  DistanceField field{DistanceField::Grid{}};
  std::vector<Measured> parts;
  std::vector<std::vector<std::uint32_t>> cell_elements;
  std::vector<std::vector<VoxelSample>> cell_samples;
  std::int64_t sx = 0, sy = 0;  // the swatch in translation steps

  Status prepare();
  double clearance() const;
  std::int64_t step_cell(double x, double y) const {
    const auto u = static_cast<std::int64_t>(std::floor((x - s.domain_origin.x) / s.step));
    const auto v = static_cast<std::int64_t>(std::floor((y - s.domain_origin.y) / s.step));
    return u >= 0 && v >= 0 && u < sx && v < sy ? v * sx + u : -1;
  }
};

namespace {

class ElementQuilter {
 public:
  ElementQuilter(const PreparedSwatch::Impl& prepared, const ElementQuiltingOptions& options, DistanceField output_field)
      : m_(prepared), options_(options), output_field_(std::move(output_field)) {}

  Status prepare();
  Status run();
  ElementQuiltingResult finish();

 private:
  std::int64_t cell_id(std::int64_t i, std::int64_t j) const { return j * nx_ + i; }
  CellIndex output_cell_of(double x, double y) const {
    return {static_cast<std::int64_t>(std::floor(x / m_.s.cell)), static_cast<std::int64_t>(std::floor(y / m_.s.cell))};
  }
  bool in_grid(CellIndex c) const { return c.i >= 0 && c.j >= 0 && c.i < nx_ && c.j < ny_; }

  CellIndex next_seed() const;
  void mark_processed(CellIndex seed);
  std::vector<CellIndex> processed_neighbours(CellIndex seed) const;
  std::vector<VoxelSample> output_samples_in(const std::vector<CellIndex>& cells) const;
  double mismatch(std::int64_t a, std::int64_t b, const std::vector<VoxelSample>& out_samples,
                  const std::vector<CellIndex>& cells) const;
  Vec2d translation(std::int64_t a, std::int64_t b) const {
    return {static_cast<double>(a) * m_.s.step - m_.s.domain_origin.x, static_cast<double>(b) * m_.s.step - m_.s.domain_origin.y};
  }
  Measured copy_of(std::uint32_t id, std::int64_t a, std::int64_t b) const;
  Measured existing_measured(const QuiltedElement& e) const;
  Status step(std::uint64_t number);
  Status place_patch(CellIndex seed, const std::vector<CellIndex>& overlap, std::int64_t a, std::int64_t b);
  Status resolve(Measured patch_element, const std::vector<CellIndex>& overlap);
  bool wholly_in(const ElementShape& shape, const std::vector<CellIndex>& cells) const;
  std::vector<std::uint32_t> conflicts_of(const ElementShape& shape, std::uint32_t ignore) const;
  std::vector<std::int64_t> cells_under(Vec2d lo, Vec2d hi) const;
  std::vector<std::uint32_t> elements_near(Vec2d lo, Vec2d hi) const;
  void insert(Measured m);
  void remove(std::uint32_t id);
  void index_cells(std::uint32_t id, bool add);

  const PreparedSwatch::Impl& m_;  // the swatch's measures, field and buckets
  const ElementQuiltingOptions& options_;
  DistanceField output_field_;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> processed_;
  std::vector<std::uint8_t> outside_;  // cells the options leave out: never seeds, never overlap
  std::vector<int> neighbour_count_;
  std::set<std::pair<int, std::int64_t>> queue_;  // (-processed neighbours, cell id) of the unprocessed cells
  std::vector<std::vector<std::uint32_t>> cell_elements_;
  std::vector<Measured> placed_;
  ElementQuiltingReport report_;

  Vec2d cell_lo(CellIndex c) const { return {static_cast<double>(c.i) * m_.s.cell, static_cast<double>(c.j) * m_.s.cell}; }
};

}  // namespace

Status PreparedSwatch::Impl::prepare() {
  sx = static_cast<std::int64_t>(std::floor(s.domain_size.x / s.step));
  sy = static_cast<std::int64_t>(std::floor(s.domain_size.y / s.step));
  if (sx < 3 * kStepsPerCell || sy < 3 * kStepsPerCell) {
    return error_in(ErrorCode::InvalidArgument, "`cell_mm`",
                    "the swatch must be at least 3 cells across; make the cell smaller than " +
                        std::to_string(std::min(s.domain_size.x, s.domain_size.y) / 3) + " mm");
  }
  cell_elements.assign(static_cast<std::size_t>(sx * sy), {});
  cell_samples.assign(cell_elements.size(), {});
  for (std::uint32_t k = 0; k < swatch.elements.size(); ++k) {
    Measured m = measured({swatch.elements[k], {{k, {}}}}, field.grid());
    field.combine(m.block->field, m.at, kAllVoxels.first, kAllVoxels.second);
    if (const std::int64_t c = step_cell(m.shape.centre.x, m.shape.centre.y); c >= 0) {
      cell_elements[static_cast<std::size_t>(c)].push_back(k);
    }
    for (const SurfaceSample& sample : m.samples) {
      if (const std::int64_t c = step_cell(sample.position.x, sample.position.y); c >= 0) {
        cell_samples[static_cast<std::size_t>(c)].push_back(voxel_sample(sample, field));
      }
    }
    parts.push_back(std::move(m));
  }
  s.clearance = clearance();
  return {};
}

// A quarter of the median gap between a swatch element and its nearest neighbour: a patch element nearer than that
// to the output's is its partner, so copies keep the swatch's spacing rather than squeezing into narrow gaps.
double PreparedSwatch::Impl::clearance() const {
  std::vector<double> gaps;
  for (std::int64_t v = 0; v < sy; ++v) {
    for (std::int64_t u = 0; u < sx; ++u) {
      for (std::uint32_t a : cell_elements[static_cast<std::size_t>(v * sx + u)]) {
        double nearest = std::numeric_limits<double>::infinity();
        for (std::int64_t dv = -kStepsPerCell; dv <= kStepsPerCell; ++dv) {
          for (std::int64_t du = -kStepsPerCell; du <= kStepsPerCell; ++du) {
            if (u + du < 0 || v + dv < 0 || u + du >= sx || v + dv >= sy) continue;
            for (std::uint32_t b : cell_elements[static_cast<std::size_t>((v + dv) * sx + u + du)]) {
              if (b != a) nearest = std::min(nearest, convex_polygon_gap(parts[a].shape.footprint, parts[b].shape.footprint));
            }
          }
        }
        if (std::isfinite(nearest)) gaps.push_back(nearest);
      }
    }
  }
  if (gaps.empty()) return 0.0;
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(gaps.size() / 2), gaps.end());
  return std::max(0.0, 0.25 * gaps[gaps.size() / 2]);
}

namespace {

Status ElementQuilter::prepare() {
  nx_ = static_cast<std::int64_t>(std::ceil(options_.size.x / m_.s.cell));
  ny_ = static_cast<std::int64_t>(std::ceil(options_.size.y / m_.s.cell));
  if (nx_ * ny_ > kMaxCells) return error_in(ErrorCode::TooLarge, "`cell_mm`", "gives more than 10^6 output cells");
  processed_.assign(static_cast<std::size_t>(nx_ * ny_), 0);
  outside_.assign(processed_.size(), 0);
  neighbour_count_.assign(processed_.size(), 0);
  cell_elements_.assign(processed_.size(), {});
  std::vector<CellIndex> done;
  for (std::int64_t j = 0; j < ny_; ++j) {
    for (std::int64_t i = 0; i < nx_; ++i) {
      const CellState state = options_.cell_state ? options_.cell_state(cell_lo({i, j}), cell_lo({i + 1, j + 1}))
                                                  : CellState::Quilt;
      if (state == CellState::Quilt) queue_.insert({0, cell_id(i, j)});
      if (state == CellState::Outside) outside_[static_cast<std::size_t>(cell_id(i, j))] = 1;
      if (state == CellState::Done) done.push_back({i, j});
    }
  }
  for (CellIndex c : done) mark_processed(c);
  for (const QuiltedElement& e : options_.existing) {
    Measured m = existing_measured(e);
    m.is_existing = true;
    insert(std::move(m));
  }
  return {};
}

// An element given as output already there: a rigid copy at a translation on this synthesis' step lattice shares its
// swatch element's block (as the patch's copies do); any other is measured and rasterised.
Measured ElementQuilter::existing_measured(const QuiltedElement& e) const {
  if (e.sources.size() == 1 && e.sources.front().element < m_.parts.size()) {
    const Vec2d t = e.sources.front().translation;
    const double a = (t.x + m_.s.domain_origin.x) / m_.s.step, b = (t.y + m_.s.domain_origin.y) / m_.s.step;
    const double ra = std::round(a), rb = std::round(b);
    if (std::abs(a - ra) < 1e-6 && std::abs(b - rb) < 1e-6) {
      return copy_of(e.sources.front().element, static_cast<std::int64_t>(ra), static_cast<std::int64_t>(rb));
    }
  }
  return measured(e, output_field_.grid());
}

// The patch element that copies swatch element `id` by translation (a, b): its mesh moved, its measures and samples
// moved, its field block shared.
Measured ElementQuilter::copy_of(std::uint32_t id, std::int64_t a, std::int64_t b) const {
  const Measured& part = m_.parts[id];
  const Vec2d t = translation(a, b);
  Measured m;
  m.element = {translated_element(m_.swatch.elements[id], t), {{id, t}}};
  m.shape = part.shape;
  shift(m.shape, t);
  m.samples = part.samples;
  for (SurfaceSample& sample : m.samples) sample.position += Vec3d{t.x, t.y, 0};
  m.block = part.block;
  m.at = {part.at[0] + a * m_.s.voxels_per_step, part.at[1] + b * m_.s.voxels_per_step};
  return m;
}

// Zhou 2006 §4.1: the next seed is the unprocessed cell with the most processed neighbours (first in row order).
CellIndex ElementQuilter::next_seed() const {
  const std::int64_t id = queue_.begin()->second;
  return {id % nx_, id / nx_};
}

void ElementQuilter::mark_processed(CellIndex seed) {
  const std::int64_t id = cell_id(seed.i, seed.j);
  processed_[static_cast<std::size_t>(id)] = 1;
  queue_.erase({-neighbour_count_[static_cast<std::size_t>(id)], id});
  for (std::int64_t dj = -1; dj <= 1; ++dj) {
    for (std::int64_t di = -1; di <= 1; ++di) {
      const CellIndex c{seed.i + di, seed.j + dj};
      if (!in_grid(c)) continue;
      const std::int64_t n = cell_id(c.i, c.j);
      int& count = neighbour_count_[static_cast<std::size_t>(n)];
      // Only the cells still to quilt are queued; the others keep their count for nothing.
      const bool queued = queue_.erase({-count, n}) > 0;
      ++count;
      if (queued) queue_.insert({-count, n});
    }
  }
}

std::vector<CellIndex> ElementQuilter::processed_neighbours(CellIndex seed) const {
  std::vector<CellIndex> out;
  for (std::int64_t dj = -1; dj <= 1; ++dj) {
    for (std::int64_t di = -1; di <= 1; ++di) {
      const CellIndex c{seed.i + di, seed.j + dj};
      if ((di != 0 || dj != 0) && in_grid(c) && processed_[static_cast<std::size_t>(cell_id(c.i, c.j))]) out.push_back(c);
    }
  }
  return out;
}

bool contains_cell(const std::vector<CellIndex>& cells, CellIndex c) {
  return std::any_of(cells.begin(), cells.end(), [c](CellIndex x) { return x.i == c.i && x.j == c.j; });
}

std::vector<VoxelSample> ElementQuilter::output_samples_in(const std::vector<CellIndex>& cells) const {
  std::vector<std::uint32_t> ids;
  for (CellIndex c : cells) {
    const auto& list = cell_elements_[static_cast<std::size_t>(cell_id(c.i, c.j))];
    ids.insert(ids.end(), list.begin(), list.end());
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  std::vector<VoxelSample> out;
  for (std::uint32_t id : ids) {
    for (const SurfaceSample& sample : placed_[id].samples) {
      if (contains_cell(cells, output_cell_of(sample.position.x, sample.position.y))) {
        out.push_back(voxel_sample(sample, output_field_));
      }
    }
  }
  return out;
}

// Zhou 2006 §4.2: the mismatch of translation (a, b) over the overlap: output samples against the swatch's faces and
// the swatch's samples against the output's faces, per unit weight.
double ElementQuilter::mismatch(std::int64_t a, std::int64_t b, const std::vector<VoxelSample>& out_samples,
                                const std::vector<CellIndex>& cells) const {
  // The translation moves the swatch's voxel lattice onto the output's by whole voxels.
  const std::int64_t dx = a * m_.s.voxels_per_step, dy = b * m_.s.voxels_per_step;
  double cost = 0, weight = 0;
  for (const VoxelSample& sample : out_samples) {
    const auto& v = sample.voxel;
    cost += sample_cost(sample, m_.field.at_voxel({v[0] - dx, v[1] - dy, v[2]}), m_.s.clamp, options_.normal_weight);
    weight += sample.weight;
  }
  for (CellIndex c : cells) {
    for (std::int64_t dv = 0; dv < kStepsPerCell; ++dv) {
      for (std::int64_t du = 0; du < kStepsPerCell; ++du) {
        const std::int64_t u = kStepsPerCell * c.i + du - a, v = kStepsPerCell * c.j + dv - b;
        for (const VoxelSample& sample : m_.cell_samples[static_cast<std::size_t>(v * m_.sx + u)]) {
          const auto& x = sample.voxel;
          cost += sample_cost(sample, output_field_.at_voxel({x[0] + dx, x[1] + dy, x[2]}), m_.s.clamp,
                              options_.normal_weight);
          weight += sample.weight;
        }
      }
    }
  }
  return weight > 0 ? cost / weight : 0.0;
}

Status ElementQuilter::run() {
  for (std::uint64_t n = 0; !queue_.empty(); ++n) {
    if (options_.is_cancelled && options_.is_cancelled()) {
      return error_in(ErrorCode::Cancelled, "element quilting", "cancelled");
    }
    GRAIN_TRY(step(n));
  }
  return {};
}

Status ElementQuilter::step(std::uint64_t number) {
  const CellIndex seed = next_seed();
  const std::vector<CellIndex> overlap = processed_neighbours(seed);
  // Translations by whole steps that keep the seed and its overlap inside the swatch: swatch step = step - (a, b).
  std::int64_t a_lo = std::numeric_limits<std::int64_t>::min(), a_hi = std::numeric_limits<std::int64_t>::max();
  std::int64_t b_lo = a_lo, b_hi = a_hi;
  std::vector<CellIndex> window = overlap;
  window.push_back(seed);
  for (CellIndex c : window) {
    a_lo = std::max(a_lo, kStepsPerCell * (c.i + 1) - m_.sx);
    a_hi = std::min(a_hi, kStepsPerCell * c.i);
    b_lo = std::max(b_lo, kStepsPerCell * (c.j + 1) - m_.sy);
    b_hi = std::min(b_hi, kStepsPerCell * c.j);
  }
  const std::int64_t na = a_hi - a_lo + 1, nb = b_hi - b_lo + 1;
  GRAIN_ASSERT(na > 0 && nb > 0);  // a window of 3 x 3 cells fits in a swatch of 3 x 3 cells or more
  const std::vector<VoxelSample> out_samples = output_samples_in(overlap);
  std::vector<double> errors(static_cast<std::size_t>(na * nb), 0.0);
  if (!overlap.empty()) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, errors.size()), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t k = r.begin(); k < r.end(); ++k) {
        const auto kk = static_cast<std::int64_t>(k);
        errors[k] = mismatch(a_lo + kk % na, b_lo + kk / na, out_samples, overlap);
      }
    });
  }
  quilting::QuiltRng rng = quilting::QuiltRng::for_stream(options_.seed, number);
  const auto choice = quilting::select_within_tolerance(errors, options_.tolerance, rng);
  GRAIN_ASSERT(choice.has_value());
  const auto k = static_cast<std::int64_t>(choice->index);
  ++report_.steps;
  report_.candidates_evaluated += errors.size();
  if (!overlap.empty() && !out_samples.empty()) {
    ++report_.matched_steps;
    report_.chosen_mismatch_mean += errors[choice->index];
    double mean = 0;
    for (double e : errors) mean += e / static_cast<double>(errors.size());
    report_.random_mismatch_mean += mean;
  }
  GRAIN_TRY(place_patch(seed, overlap, a_lo + k % na, b_lo + k / na));
  mark_processed(seed);
  return {};
}

// The patch: the swatch's elements centred in the seed cell, moved by the chosen translation (the overlap's only
// decide the translation and meet the output's in the merge); those centred outside the output rectangle are left
// out.
Status ElementQuilter::place_patch(CellIndex seed, const std::vector<CellIndex>& overlap, std::int64_t a, std::int64_t b) {
  std::vector<std::uint32_t> ids;
  for (std::int64_t dv = 0; dv < kStepsPerCell; ++dv) {
    for (std::int64_t du = 0; du < kStepsPerCell; ++du) {
      const std::int64_t u = kStepsPerCell * seed.i + du - a, v = kStepsPerCell * seed.j + dv - b;
      const auto& list = m_.cell_elements[static_cast<std::size_t>(v * m_.sx + u)];
      ids.insert(ids.end(), list.begin(), list.end());
    }
  }
  std::sort(ids.begin(), ids.end());
  const Vec2d t = translation(a, b);
  for (std::uint32_t id : ids) {
    const Vec2d centre = m_.parts[id].shape.centre + t;
    if (centre.x < 0 || centre.y < 0 || centre.x >= options_.size.x || centre.y >= options_.size.y) continue;
    GRAIN_TRY(resolve(copy_of(id, a, b), overlap));
  }
  return {};
}

// Whether the footprint lies in the given cells: its hull's corners and the points along its sides.
bool ElementQuilter::wholly_in(const ElementShape& shape, const std::vector<CellIndex>& cells) const {
  const std::size_t n = shape.footprint.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec2d p = shape.footprint[k], q = shape.footprint[(k + 1) % n];
    for (int f = 0; f < 4; ++f) {
      const Vec2d x = p + (q - p) * (f / 4.0);
      if (!contains_cell(cells, output_cell_of(x.x, x.y))) return false;
    }
  }
  return n > 0;
}

// The output cells a rectangle meets, clamped to the grid (elements reach out of it).
std::vector<std::int64_t> ElementQuilter::cells_under(Vec2d lo, Vec2d hi) const {
  const CellIndex c0 = output_cell_of(lo.x, lo.y), c1 = output_cell_of(hi.x, hi.y);
  std::vector<std::int64_t> cells;
  for (std::int64_t j = std::max<std::int64_t>(0, c0.j); j <= std::min(ny_ - 1, c1.j); ++j) {
    for (std::int64_t i = std::max<std::int64_t>(0, c0.i); i <= std::min(nx_ - 1, c1.i); ++i) cells.push_back(cell_id(i, j));
  }
  return cells;
}

std::vector<std::uint32_t> ElementQuilter::elements_near(Vec2d lo, Vec2d hi) const {
  std::vector<std::uint32_t> ids;
  for (std::int64_t c : cells_under(lo, hi)) {
    const auto& list = cell_elements_[static_cast<std::size_t>(c)];
    ids.insert(ids.end(), list.begin(), list.end());
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::vector<std::uint32_t> ElementQuilter::conflicts_of(const ElementShape& shape, std::uint32_t ignore) const {
  const Vec2d margin{m_.s.clearance, m_.s.clearance};
  std::vector<std::uint32_t> out;
  for (std::uint32_t id : elements_near(shape.bbox_min - margin, shape.bbox_max + margin)) {
    if (id != ignore && convex_polygons_overlap(shape.footprint, placed_[id].shape.footprint, m_.s.clearance)) {
      out.push_back(id);
    }
  }
  return out;
}

// Zhou 2006 §4.3: a patch element with no partner in the output is copied; of a pair, the one wholly inside the
// overlap gives way; a pair that both reach out of it is cut and stitched into one element.
Status ElementQuilter::resolve(Measured p, const std::vector<CellIndex>& overlap) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  const std::vector<std::uint32_t> partners = conflicts_of(p.shape, kNone);
  if (partners.empty()) {
    ++report_.copied;
    insert(std::move(p));
    return {};
  }
  if (wholly_in(p.shape, overlap)) {
    ++report_.kept;
    return {};
  }
  if (partners.size() > 1) {
    ++report_.dropped;
    return {};
  }
  const std::uint32_t o = partners.front();
  if (placed_[o].is_existing) {  // output placed before this synthesis stays as it is: the patch element gives way
    ++report_.kept;
    return {};
  }
  if (wholly_in(placed_[o].shape, overlap)) {
    ++report_.replaced;
    remove(o);
    insert(std::move(p));
    return {};
  }
  if (!placed_[o].shape.is_height_field || !p.shape.is_height_field) {
    ++report_.dropped;
    return {};
  }
  const bool align = options_.deform;
  auto mesh = element_detail::merge_elements(
      placed_[o].element.mesh, align ? element_detail::aligned_to(p.element.mesh, placed_[o].element.mesh) : p.element.mesh);
  if (!mesh.ok() && mesh.error().code == ErrorCode::InvalidArgument) {  // the hulls meet where the tops do not
    ++report_.dropped;
    return {};
  }
  GRAIN_TRY(mesh);
  QuiltedElement merged{std::move(mesh.value()), placed_[o].element.sources};
  merged.sources.insert(merged.sources.end(), p.element.sources.begin(), p.element.sources.end());
  Measured m = measured(std::move(merged), output_field_.grid());
  if (!conflicts_of(m.shape, o).empty()) {
    ++report_.dropped;
    return {};
  }
  ++report_.merged;
  report_.aligned += align ? 1 : 0;
  remove(o);
  insert(std::move(m));
  return {};
}

void ElementQuilter::index_cells(std::uint32_t id, bool add) {
  const ElementShape& shape = placed_[id].shape;
  for (std::int64_t c : cells_under(shape.bbox_min, shape.bbox_max)) {
    auto& list = cell_elements_[static_cast<std::size_t>(c)];
    if (add) {
      list.push_back(id);
    } else {
      list.erase(std::remove(list.begin(), list.end(), id), list.end());
    }
  }
}

void ElementQuilter::insert(Measured m) {
  output_field_.combine(m.block->field, m.at, kAllVoxels.first, kAllVoxels.second);
  placed_.push_back(std::move(m));
  index_cells(static_cast<std::uint32_t>(placed_.size() - 1), true);
}

// Takes an element out: the voxels of its block are cleared and refilled from the blocks of the elements around.
void ElementQuilter::remove(std::uint32_t id) {
  index_cells(id, false);
  Measured& gone = placed_[id];
  gone.alive = false;
  const DistanceField::Grid& g = gone.block->field.grid();
  const std::array<std::int64_t, 2> lo = gone.at, hi{gone.at[0] + g.count[0], gone.at[1] + g.count[1]};
  output_field_.clear(lo, hi);
  const Vec2d reach{2 * m_.s.clamp + 2 * m_.s.voxel_xy, 2 * m_.s.clamp + 2 * m_.s.voxel_xy};
  for (std::uint32_t other : elements_near(gone.shape.bbox_min - reach, gone.shape.bbox_max + reach)) {
    output_field_.combine(placed_[other].block->field, placed_[other].at, lo, hi);
  }
  gone.element.mesh = {};
  gone.samples = {};
  gone.block.reset();
}

ElementQuiltingResult ElementQuilter::finish() {
  ElementQuiltingResult result;
  for (Measured& m : placed_) {
    if (m.alive && !m.is_existing) result.elements.push_back(std::move(m.element));
  }
  report_.cell_mm = m_.s.cell;
  report_.cells_x = static_cast<std::uint32_t>(nx_);
  report_.cells_y = static_cast<std::uint32_t>(ny_);
  report_.swatch_cells_x = static_cast<std::uint32_t>(m_.sx / kStepsPerCell);
  report_.swatch_cells_y = static_cast<std::uint32_t>(m_.sy / kStepsPerCell);
  if (report_.matched_steps > 0) {
    report_.chosen_mismatch_mean /= static_cast<double>(report_.matched_steps);
    report_.random_mismatch_mean /= static_cast<double>(report_.matched_steps);
  }
  std::vector<Vec2d> swatch_centres, output_centres;
  for (const Measured& m : m_.parts) swatch_centres.push_back(m.shape.centre);
  for (const Measured& m : placed_) {
    if (m.alive && !m.is_existing) output_centres.push_back(m.shape.centre);
  }
  const double margin = element_spacing_mm(m_.swatch);
  report_.swatch_density_per_mm2 = interior_density(swatch_centres, m_.swatch.origin, m_.swatch.size, margin);
  report_.output_density_per_mm2 = interior_density(output_centres, {0, 0}, options_.size, margin);
  result.report = report_;
  return result;
}

Status check_swatch(const Swatch& swatch) {
  if (swatch.elements.empty()) return error_in(ErrorCode::InvalidArgument, "swatch", "has no elements");
  if (!(swatch.size.x > 0) || !(swatch.size.y > 0)) {
    return error_in(ErrorCode::InvalidArgument, "swatch", "base rectangle must have a positive size");
  }
  return {};
}

Status check_options(const ElementQuiltingOptions& o) {
  if (!(o.size.x > 0) || !(o.size.y > 0) || !std::isfinite(o.size.x) || !std::isfinite(o.size.y)) {
    return error_in(ErrorCode::InvalidArgument, "`size`", "must be positive and finite");
  }
  if (!(o.cell_mm >= 0) || !std::isfinite(o.cell_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`cell_mm`", "must be 0 (from the swatch) or positive");
  }
  if (!(o.tolerance >= 0) || !std::isfinite(o.tolerance)) {
    return error_in(ErrorCode::InvalidArgument, "`tolerance`", "must be finite and >= 0");
  }
  if (!(o.normal_weight >= 0) || !std::isfinite(o.normal_weight)) {
    return error_in(ErrorCode::InvalidArgument, "`normal_weight`", "must be finite and >= 0");
  }
  return {};
}

}  // namespace

PreparedSwatch::PreparedSwatch(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PreparedSwatch::PreparedSwatch(PreparedSwatch&&) noexcept = default;
PreparedSwatch& PreparedSwatch::operator=(PreparedSwatch&&) noexcept = default;
PreparedSwatch::~PreparedSwatch() = default;

const Swatch& PreparedSwatch::swatch() const { return impl_->swatch; }
double PreparedSwatch::cell_mm() const { return impl_->s.cell; }
PreparedSwatch::TranslationLattice PreparedSwatch::lattice() const { return {impl_->s.step, impl_->s.domain_origin}; }

Result<PreparedSwatch> PreparedSwatch::create(const Swatch& swatch, double cell_mm) {
  GRAIN_TRY(check_swatch(swatch));
  if (!(cell_mm >= 0) || !std::isfinite(cell_mm)) {
    return error_in(ErrorCode::InvalidArgument, "`cell_mm`", "must be 0 (from the swatch) or positive");
  }
  auto impl = std::make_unique<Impl>();
  impl->swatch = swatch;
  std::vector<ElementShape> shapes;
  for (const SwatchElement& e : swatch.elements) shapes.push_back(measure_element(e));
  auto scales = scales_for(swatch, shapes, cell_mm);
  GRAIN_TRY(scales);
  impl->s = scales.value();
  // Elements reach out of their cells: the field extends a cell beyond the translation domain.
  const Vec2d margin{impl->s.cell, impl->s.cell};
  auto grid = field_grid(impl->s.domain_origin - margin, impl->s.domain_size + margin * 2.0, impl->s);
  GRAIN_TRY(grid);
  impl->field = DistanceField(grid.value());
  GRAIN_TRY(impl->prepare());
  return PreparedSwatch(std::move(impl));
}

Result<ElementQuiltingResult> quilt_elements(const PreparedSwatch& swatch, const ElementQuiltingOptions& options) {
  GRAIN_TRY(check_options(options));
  const PreparedSwatch::Impl& prepared = *swatch.impl_;
  if (options.cell_mm > 0 && options.cell_mm != prepared.s.cell) {
    return error_in(ErrorCode::InvalidArgument, "`cell_mm`", "differs from the cell the swatch was prepared for");
  }
  const Vec2d margin{prepared.s.cell, prepared.s.cell};
  auto output_grid = field_grid(Vec2d{} - margin, options.size + margin * 2.0, prepared.s);
  GRAIN_TRY(output_grid);
  ElementQuilter quilter(prepared, options, DistanceField(output_grid.value()));
  GRAIN_TRY(quilter.prepare());
  GRAIN_TRY(quilter.run());
  return quilter.finish();
}

Result<ElementQuiltingResult> quilt_elements(const Swatch& swatch, const ElementQuiltingOptions& options) {
  GRAIN_TRY(check_options(options));
  auto prepared = PreparedSwatch::create(swatch, options.cell_mm);
  GRAIN_TRY(prepared);
  return quilt_elements(prepared.value(), options);
}

}  // namespace grain
