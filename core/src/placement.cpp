// find_placement: the coarse-to-fine search for a region's texture offset over its overlap band (Miura 2011 §4.3.3),
// with Efros & Freeman's random choice within a tolerance of the best.
#include "grain/core/placement.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <span>
#include <string>
#include <type_traits>
#include <utility>

#include "pyramid_search.hpp"

namespace grain {

namespace {

std::size_t to_size(std::int64_t v) { return static_cast<std::size_t>(v); }

// One term of the error, written once so the search and placement_error round identically.
inline double squared_difference(double weight, double texture_value, double value) {
  const double d = texture_value - value;
  return weight * d * d;
}

Error invalid(const std::string& reason) { return error_in(ErrorCode::InvalidArgument, "placement", reason); }

Status check_options(const PlacementOptions& o) {
  if (!std::isfinite(o.tolerance) || o.tolerance < 0.0) return invalid("tolerance must be finite and >= 0");
  if (o.min_candidates < 1 || o.max_candidates < o.min_candidates) {
    return invalid("need 1 <= min_candidates <= max_candidates (got " + std::to_string(o.min_candidates) + ", " +
                   std::to_string(o.max_candidates) + ")");
  }
  if (o.min_coarse_side_px < 1) return invalid("min_coarse_side_px must be >= 1");
  if (o.max_levels < 1) return invalid("max_levels must be >= 1");
  if (o.max_coarse_work < 1) return invalid("max_coarse_work must be >= 1");
  return {};
}

Status check_texture(const HeightMap& texture) {
  if (texture.is_empty()) return invalid("the texture is empty");
  const auto samples = texture.samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (!std::isfinite(samples[i])) {
      const auto w = to_size(texture.width());
      return invalid("texture pixel (" + std::to_string(i % w) + ", " + std::to_string(i / w) + ") is not finite");
    }
  }
  return {};
}

Status check_template(std::int32_t texture_width, std::int32_t texture_height, const PlacementTemplate& t,
                      bool wrap) {
  const std::string size = std::to_string(t.width) + "x" + std::to_string(t.height);
  if (t.width <= 0 || t.height <= 0) return invalid("the template is empty (" + size + ")");
  if (!wrap && (t.width > texture_width || t.height > texture_height)) {
    return invalid("the template (" + size + ") is larger than the texture (" + std::to_string(texture_width) + "x" +
                   std::to_string(texture_height) + ")");
  }
  const std::size_t n = to_size(t.width) * to_size(t.height);
  if (t.weight.size() != n || t.weighted_value.size() != n) {
    return invalid("the template " + size + " needs " + std::to_string(n) + " weights and weighted values (got " +
                   std::to_string(t.weight.size()) + ", " + std::to_string(t.weighted_value.size()) + ")");
  }
  const auto where = [&t](std::size_t i) {
    return "template pixel (" + std::to_string(i % to_size(t.width)) + ", " + std::to_string(i / to_size(t.width)) +
           ")";
  };
  bool has_weight = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = t.weight[i];
    const double wv = t.weighted_value[i];
    if (!std::isfinite(w) || w < 0.0) return invalid(where(i) + ": weight must be finite and >= 0");
    if (!std::isfinite(wv)) return invalid(where(i) + ": weighted value is not finite");
    if (w == 0.0 && wv != 0.0) return invalid(where(i) + ": weighted value without weight");
    if (w > 0.0 && !std::isfinite(wv / w)) return invalid(where(i) + ": height (weighted value / weight) overflows");
    has_weight = has_weight || w > 0.0;
  }
  if (!has_weight) return invalid("the template " + size + " has no positive weight");
  return {};
}

// --- pyramid ---------------------------------------------------------------------------------------------------------

// A texture level's 2x2 box means (odd last row and column dropped).
std::vector<float> halve_samples(const PlacementTextureLevel& fine) {
  const std::size_t cw = to_size(fine.width / 2);
  const std::size_t ch = to_size(fine.height / 2);
  std::vector<float> coarse(cw * ch);
  const std::size_t fw = to_size(fine.width);
  for (std::size_t y = 0; y < ch; ++y) {
    const float* r0 = fine.samples.data() + 2 * y * fw;
    const float* r1 = r0 + fw;
    for (std::size_t x = 0; x < cw; ++x) {
      const double top = static_cast<double>(r0[2 * x]) + r0[2 * x + 1];
      const double bottom = static_cast<double>(r1[2 * x]) + r1[2 * x + 1];
      const double sum = top + bottom;
      coarse[y * cw + x] = static_cast<float>(0.25 * sum);
    }
  }
  return coarse;
}

// A template level as weight and weighted-value grids (the coarse ones sum 2x2 cells, so a coarse value is the
// weighted mean of its cell).
struct TemplateGrid {
  std::int32_t width = 0;
  std::int32_t height = 0;
  std::vector<double> weight;
  std::vector<double> weighted_value;
};

TemplateGrid halve_template(std::span<const double> weight, std::span<const double> weighted_value,
                            std::int32_t width, std::int32_t height) {
  TemplateGrid coarse;
  coarse.width = (width + 1) / 2;
  coarse.height = (height + 1) / 2;
  const std::size_t n = to_size(coarse.width) * to_size(coarse.height);
  coarse.weight.assign(n, 0.0);
  coarse.weighted_value.assign(n, 0.0);
  for (std::size_t y = 0; y < to_size(height); ++y) {
    for (std::size_t x = 0; x < to_size(width); ++x) {
      const std::size_t f = y * to_size(width) + x;
      const std::size_t c = (y / 2) * to_size(coarse.width) + x / 2;
      coarse.weight[c] += weight[f];
      coarse.weighted_value[c] += weighted_value[f];
    }
  }
  return coarse;
}

// The nonzero pixels of a template in raster order, as offsets into the texture level's samples (on the torus as
// column and row reduced modulo the texture level's size): the list the error sums run over.
struct PixelList {
  std::vector<std::int64_t> texel;  // y * texture width + x; empty on the torus
  std::vector<std::int32_t> col;    // on the torus: x mod texture width, y mod texture height; else empty
  std::vector<std::int32_t> row;
  std::vector<double> weight;
  std::vector<double> value;  // weighted_value / weight
  double weight_sum = 0.0;
  std::size_t size() const { return weight.size(); }
};

PixelList list_pixels(std::span<const double> weight, std::span<const double> weighted_value, std::int32_t width,
                      PlacementTextureLevel texture, bool wrap) {
  PixelList list;
  const auto nonzero = to_size(std::count_if(weight.begin(), weight.end(), [](double w) { return w > 0.0; }));
  list.texel.reserve(wrap ? 0 : nonzero);
  list.col.reserve(wrap ? nonzero : 0);
  list.row.reserve(wrap ? nonzero : 0);
  list.weight.reserve(nonzero);
  list.value.reserve(nonzero);
  for (std::size_t i = 0; i < weight.size(); ++i) {
    if (!(weight[i] > 0.0)) continue;
    const auto x = static_cast<std::int64_t>(i % to_size(width));
    const auto y = static_cast<std::int64_t>(i / to_size(width));
    if (wrap) {
      list.col.push_back(static_cast<std::int32_t>(x % texture.width));
      list.row.push_back(static_cast<std::int32_t>(y % texture.height));
    } else {
      list.texel.push_back(y * texture.width + x);
    }
    list.weight.push_back(weight[i]);
    list.value.push_back(weighted_value[i] / weight[i]);
    list.weight_sum += weight[i];
  }
  return list;
}

// One level of the search: texture, template pixels and the range of valid offsets.
struct Level {
  PlacementTextureLevel texture;
  TemplateGrid grid;  // the halved template; empty at level 0 (the caller's template is used)
  std::int32_t template_width = 0;
  std::int32_t template_height = 0;
  PixelList pixels;
  bool wrap = false;  // on the torus: offsets over the whole texture, samples read modulo its size
  std::int32_t offsets_x = 0;
  std::int32_t offsets_y = 0;
  std::size_t offset_count() const { return to_size(offsets_x) * to_size(offsets_y); }
  std::uint64_t exhaustive_work() const { return offset_count() * pixels.size(); }
};

Level make_level(PlacementTextureLevel texture, std::span<const double> weight, std::span<const double> weighted_value,
                 std::int32_t template_width, std::int32_t template_height, bool wrap) {
  Level level;
  level.template_width = template_width;
  level.template_height = template_height;
  level.pixels = list_pixels(weight, weighted_value, template_width, texture, wrap);
  level.wrap = wrap;
  level.offsets_x = wrap ? texture.width : texture.width - template_width + 1;
  level.offsets_y = wrap ? texture.height : texture.height - template_height + 1;
  level.texture = texture;
  return level;
}

// Whether the texture level below the finer one can be searched: off the torus the halved template must fit the
// halved texture; on the torus the finer level must have even sides, or the halved texture would not repeat with
// half the period and coarse offset c would not lie over fine offset 2c across the wrap.
bool coarse_level_fits(const PlacementTexture& texture, std::size_t coarse, std::int32_t template_width,
                       std::int32_t template_height, bool wrap) {
  if (wrap) {
    const PlacementTextureLevel fine = texture.level(coarse - 1);
    return fine.width % 2 == 0 && fine.height % 2 == 0;
  }
  const PlacementTextureLevel halved = texture.level(coarse);
  return template_width <= halved.width && template_height <= halved.height;
}

// Level 0 first. Coarser levels are added while the coarsest is too much work to search exhaustively and the
// halved template still has min_coarse_side_px on its shorter side and fits the halved texture (coarse_level_fits).
std::vector<Level> build_pyramid(const PlacementTexture& texture, const PlacementTemplate& t,
                                 const PlacementOptions& o) {
  std::vector<Level> levels;
  levels.push_back(make_level(texture.level(0), t.weight, t.weighted_value, t.width, t.height, o.wrap));
  while (static_cast<std::int32_t>(levels.size()) < o.max_levels &&
         levels.back().exhaustive_work() > o.max_exhaustive_work) {
    const Level& fine = levels.back();
    const std::int32_t coarse_width = (fine.template_width + 1) / 2;
    const std::int32_t coarse_height = (fine.template_height + 1) / 2;
    if (std::min(coarse_width, coarse_height) < o.min_coarse_side_px) break;
    if (levels.size() >= texture.level_count()) break;
    if (!coarse_level_fits(texture, levels.size(), coarse_width, coarse_height, o.wrap)) break;
    const PlacementTextureLevel coarse_texture = texture.level(levels.size());
    const bool is_first = levels.size() == 1;
    TemplateGrid grid = halve_template(is_first ? std::span<const double>(t.weight) : fine.grid.weight,
                                       is_first ? std::span<const double>(t.weighted_value) : fine.grid.weighted_value,
                                       fine.template_width, fine.template_height);
    Level coarse = make_level(coarse_texture, grid.weight, grid.weighted_value, grid.width, grid.height, o.wrap);
    coarse.grid = std::move(grid);  // moving the vectors keeps their buffers; nothing views them
    levels.push_back(std::move(coarse));
  }
  return levels;
}

// --- error sums ------------------------------------------------------------------------------------------------------

// The errors of `Lanes` consecutive offsets along a row, starting at texture sample `origin`. Each lane sums its own
// offset's terms in the template's raster order, so every error is the one placement_error computes; the lanes
// only give the processor independent additions to overlap.
template <int Lanes>
void errors_of_run(const Level& level, std::size_t origin, double* out) {
  double acc[Lanes] = {};
  const float* base = level.texture.samples.data() + origin;
  const PixelList& p = level.pixels;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const float* t = base + p.texel[k];
    const double w = p.weight[k];
    const double v = p.value[k];
    for (int j = 0; j < Lanes; ++j) acc[j] += squared_difference(w, static_cast<double>(t[j]), v);
  }
  for (int j = 0; j < Lanes; ++j) out[j] = acc[j] / p.weight_sum;
}

// The same on the torus, for the offsets (x .. x + Lanes - 1, y), x + Lanes <= texture width: each template pixel
// reads its row and columns modulo the texture size. The lanes of a pixel lie side by side in one texture row unless
// they cross its right edge, which only the last Lanes - 1 columns do; those wrap lane by lane.
template <int Lanes>
void errors_of_torus_run(const Level& level, std::int32_t x, std::int32_t y, double* out) {
  const std::int32_t width = level.texture.width;
  const std::int32_t height = level.texture.height;
  GRAIN_ASSERT(x >= 0 && x + Lanes <= width && y >= 0 && y < height);
  double acc[Lanes] = {};
  const PixelList& p = level.pixels;
  for (std::size_t k = 0; k < p.size(); ++k) {
    std::int32_t col = p.col[k] + x;
    col -= col >= width ? width : 0;
    std::int32_t row = p.row[k] + y;
    row -= row >= height ? height : 0;
    const float* r = level.texture.samples.data() + to_size(row) * to_size(width);
    const double w = p.weight[k];
    const double v = p.value[k];
    if (col + Lanes <= width) {
      const float* t = r + col;
      for (int j = 0; j < Lanes; ++j) acc[j] += squared_difference(w, static_cast<double>(t[j]), v);
    } else {
      for (int j = 0; j < Lanes; ++j) {
        const std::int32_t c = col + j < width ? col + j : col + j - width;
        acc[j] += squared_difference(w, static_cast<double>(r[c]), v);
      }
    }
  }
  for (int j = 0; j < Lanes; ++j) out[j] = acc[j] / p.weight_sum;
}

// The errors of the offsets (x .. x + Lanes - 1, y) of a level, on the torus or not.
template <int Lanes>
void errors_of_lanes(const Level& level, std::int32_t x, std::int32_t y, double* out) {
  if (level.wrap) {
    errors_of_torus_run<Lanes>(level, x, y, out);
  } else {
    errors_of_run<Lanes>(level, to_size(y) * to_size(level.texture.width) + to_size(x), out);
  }
}

// The errors of `Lanes` offsets anywhere in a level (offset indices, y * offsets_x + x): each lane reads its own
// texels, and sums its terms in the template's raster order, so the errors are the same numbers errors_of_run gives.
// For the isolated offsets of a strided lattice or of sparse candidates, where a run of consecutive offsets would
// compute mostly lanes nobody asked for.
template <int Lanes>
[[gnu::always_inline]] inline void errors_of_scattered(const Level& level, const std::size_t* offsets, double* out) {
  const auto ox = to_size(level.offsets_x);
  const std::int32_t width = level.texture.width;
  const std::int32_t height = level.texture.height;
  const float* samples = level.texture.samples.data();
  const PixelList& p = level.pixels;
  std::int32_t xs[Lanes];
  std::int32_t ys[Lanes];
  for (int j = 0; j < Lanes; ++j) {
    xs[j] = static_cast<std::int32_t>(offsets[j] % ox);
    ys[j] = static_cast<std::int32_t>(offsets[j] / ox);
  }
  double acc[Lanes] = {};
  if (level.wrap) {
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double w = p.weight[k];
      const double v = p.value[k];
      for (int j = 0; j < Lanes; ++j) {
        std::int32_t col = p.col[k] + xs[j];
        col -= col >= width ? width : 0;
        std::int32_t row = p.row[k] + ys[j];
        row -= row >= height ? height : 0;
        acc[j] += squared_difference(w, static_cast<double>(samples[to_size(row) * to_size(width) + to_size(col)]), v);
      }
    }
  } else {
    std::size_t origin[Lanes];
    for (int j = 0; j < Lanes; ++j) origin[j] = to_size(ys[j]) * to_size(width) + to_size(xs[j]);
    for (std::size_t k = 0; k < p.size(); ++k) {
      const double w = p.weight[k];
      const double v = p.value[k];
      for (int j = 0; j < Lanes; ++j) {
        acc[j] += squared_difference(w, static_cast<double>(samples[origin[j] + to_size(p.texel[k])]), v);
      }
    }
  }
  for (int j = 0; j < Lanes; ++j) out[j] = acc[j] / p.weight_sum;
}

// The `count` (< Lanes) offsets of one row from offset (first, y) as a run of Lanes moved left to fit the row; the
// extra lanes' errors are dropped, the others are the same numbers either way.
template <int Lanes>
void errors_of_shifted_run(const Level& level, std::size_t first, std::int32_t y, std::size_t count, double* out) {
  const std::size_t start = std::min(first, to_size(level.offsets_x) - Lanes);
  double lanes[Lanes];
  errors_of_lanes<Lanes>(level, static_cast<std::int32_t>(start), y, lanes);
  std::copy_n(lanes + (first - start), count, out);
}

// Errors of `count` consecutive offsets of one row starting at offset (x, y). A remainder of fewer than 8 is
// summed as a run of 4 or 8 moved left to fit the row (a lone accumulator would wait on every addition; a refined
// candidate's children are rows of 4).
void errors_of_row_run(const Level& level, std::int32_t x, std::int32_t y, std::size_t count, double* out) {
  constexpr std::size_t kLanes = 8;
  const auto at = [x](std::size_t done) { return static_cast<std::int32_t>(to_size(x) + done); };
  std::size_t done = 0;
  for (; done + kLanes <= count; done += kLanes) errors_of_lanes<kLanes>(level, at(done), y, out + done);
  if (done == count) return;
  const std::size_t rest = count - done;
  if (rest <= 4 && to_size(level.offsets_x) >= 4) {
    errors_of_shifted_run<4>(level, to_size(x) + done, y, rest, out + done);
    return;
  }
  if (to_size(level.offsets_x) >= kLanes) {
    errors_of_shifted_run<kLanes>(level, to_size(x) + done, y, rest, out + done);
    return;
  }
  for (; done + 4 <= count; done += 4) errors_of_lanes<4>(level, at(done), y, out + done);
  for (; done < count; ++done) errors_of_lanes<1>(level, at(done), y, out + done);
}

// Offsets (0, y), (step, y), (2 step, y) ... of a row on the torus (`count` of them, count · step <= width + step - 1),
// pixel by pixel: each template pixel reads its texture row, at the stride, in two pieces either side of the wrap,
// and adds its term to every offset's sum. Each sum still takes the pixels in raster order from 0.0, so every error
// is the one placement_error computes; but the row and wrap are worked out once per pixel and row rather than once
// per run of 8 offsets, and the reads stream through the texture (a whole row, step 1: plain streams; a lattice's
// row: where eight lattice offsets gathered at a time had each missed the cache). `Step` is a compile-time 1 for
// whole rows, so those loops stay contiguous.
template <class Step>
void errors_of_torus_row(const Level& level, std::int32_t y, Step step, std::size_t count, double* out) {
  const std::size_t width = to_size(level.texture.width);
  const std::int32_t height = level.texture.height;
  std::fill_n(out, count, 0.0);  // (each sum starts at 0.0, as placement_error's)
  const PixelList& p = level.pixels;
  for (std::size_t k = 0; k < p.size(); ++k) {
    std::int32_t row = p.row[k] + y;
    row -= row >= height ? height : 0;
    const float* r = level.texture.samples.data() + to_size(row) * width;
    const std::size_t col = to_size(p.col[k]);
    const double w = p.weight[k];
    const double v = p.value[k];
    // Offset i reads column col + i step, less the width once past the edge (i step < width: one wrap at most).
    const std::size_t before_wrap = std::min(count, (width - col + step - 1) / step);
    std::size_t i = 0;
    for (; i < before_wrap; ++i) out[i] += squared_difference(w, static_cast<double>(r[col + i * step]), v);
    for (; i < count; ++i) out[i] += squared_difference(w, static_cast<double>(r[col + i * step - width]), v);
  }
  for (std::size_t i = 0; i < count; ++i) out[i] /= p.weight_sum;
}

using WholeRow = std::integral_constant<std::size_t, 1>;

// Every offset of a level, raster order.
std::vector<double> errors_of_all(const Level& level) {
  std::vector<double> errors(level.offset_count());
  using Rows = tbb::blocked_range<std::int32_t>;
  tbb::parallel_for(Rows(0, level.offsets_y), [&](const Rows& rows) {
    for (std::int32_t y = rows.begin(); y < rows.end(); ++y) {
      double* row = errors.data() + to_size(y) * to_size(level.offsets_x);
      if (level.wrap) {
        errors_of_torus_row(level, y, WholeRow{}, to_size(level.offsets_x), row);
      } else {
        errors_of_row_run(level, 0, y, to_size(level.offsets_x), row);
      }
    }
  });
  return errors;
}

#if defined(__x86_64__) && defined(__GNUC__)
// errors_of_scattered<8> on the torus with AVX2: the eight lanes' texel indices computed side by side and their
// samples gathered. The same operations on each lane as the generic code (no FMA), so the same bits.
__attribute__((target("avx2"))) void errors_of_torus_scattered8_avx2(const Level& level, const std::size_t* offsets,
                                                                     double* out) {
  const auto ox = to_size(level.offsets_x);
  alignas(32) std::int32_t xs[8];
  alignas(32) std::int32_t ys[8];
  for (int j = 0; j < 8; ++j) {
    xs[j] = static_cast<std::int32_t>(offsets[j] % ox);
    ys[j] = static_cast<std::int32_t>(offsets[j] / ox);
  }
  const __m256i x = _mm256_load_si256(reinterpret_cast<const __m256i*>(xs));
  const __m256i y = _mm256_load_si256(reinterpret_cast<const __m256i*>(ys));
  const __m256i width = _mm256_set1_epi32(level.texture.width);
  const __m256i height = _mm256_set1_epi32(level.texture.height);
  const __m256i last_col = _mm256_set1_epi32(level.texture.width - 1);
  const __m256i last_row = _mm256_set1_epi32(level.texture.height - 1);
  const float* samples = level.texture.samples.data();
  const PixelList& p = level.pixels;
  __m256d acc_lo = _mm256_setzero_pd();
  __m256d acc_hi = _mm256_setzero_pd();
  for (std::size_t k = 0; k < p.size(); ++k) {
    __m256i col = _mm256_add_epi32(_mm256_set1_epi32(p.col[k]), x);
    col = _mm256_sub_epi32(col, _mm256_and_si256(_mm256_cmpgt_epi32(col, last_col), width));
    __m256i row = _mm256_add_epi32(_mm256_set1_epi32(p.row[k]), y);
    row = _mm256_sub_epi32(row, _mm256_and_si256(_mm256_cmpgt_epi32(row, last_row), height));
    const __m256i index = _mm256_add_epi32(_mm256_mullo_epi32(row, width), col);
    const __m256 t = _mm256_i32gather_ps(samples, index, 4);
    const __m256d w = _mm256_set1_pd(p.weight[k]);
    const __m256d v = _mm256_set1_pd(p.value[k]);
    const __m256d d_lo = _mm256_sub_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(t)), v);
    const __m256d d_hi = _mm256_sub_pd(_mm256_cvtps_pd(_mm256_extractf128_ps(t, 1)), v);
    acc_lo = _mm256_add_pd(acc_lo, _mm256_mul_pd(_mm256_mul_pd(w, d_lo), d_lo));
    acc_hi = _mm256_add_pd(acc_hi, _mm256_mul_pd(_mm256_mul_pd(w, d_hi), d_hi));
  }
  const __m256d sum = _mm256_set1_pd(p.weight_sum);
  _mm256_storeu_pd(out, _mm256_div_pd(acc_lo, sum));
  _mm256_storeu_pd(out + 4, _mm256_div_pd(acc_hi, sum));
}

bool has_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
#endif

// Eight scattered offsets: AVX2 gathers on the torus where the processor has them (a texture of fewer than 2^31
// samples, as every texel index is then an int32), the generic code otherwise.
void errors_of_scattered8(const Level& level, const std::size_t* offsets, double* out) {
#if defined(__x86_64__) && defined(__GNUC__)
  const std::size_t samples = to_size(level.texture.width) * to_size(level.texture.height);
  if (level.wrap && has_avx2() && samples < (std::size_t{1} << 31)) {
    errors_of_torus_scattered8_avx2(level, offsets, out);
    return;
  }
#endif
  errors_of_scattered<8>(level, offsets, out);
}

// Runs shorter than this are summed with errors_of_scattered, eight offsets from anywhere at a time; longer ones as
// runs of eight consecutive offsets (errors_of_row_run), which read their texels side by side.
constexpr std::size_t kShortestRun = 4;

// The errors of a sorted list of offset indices (y * offsets_x + x): runs of consecutive indices in one row are
// summed together, the offsets of shorter runs eight at a time from wherever they are.
std::vector<double> errors_of_list(const Level& level, std::span<const std::size_t> offsets) {
  struct Run {
    std::size_t first;  // position in `offsets`
    std::size_t count;
  };
  std::vector<Run> long_runs;
  std::vector<std::size_t> scattered;  // positions in `offsets`
  const auto ox = to_size(level.offsets_x);
  for (std::size_t first = 0; first < offsets.size();) {
    std::size_t end = first + 1;
    while (end < offsets.size() && offsets[end] == offsets[end - 1] + 1 && offsets[end] % ox != 0) ++end;
    if (end - first >= kShortestRun) {
      long_runs.push_back({first, end - first});
    } else {
      for (std::size_t i = first; i < end; ++i) scattered.push_back(i);
    }
    first = end;
  }
  constexpr std::size_t kLanes = 8;
  const std::size_t groups = (scattered.size() + kLanes - 1) / kLanes;
  std::vector<double> errors(offsets.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, long_runs.size() + groups),
                    [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k < r.end(); ++k) {
      if (k < long_runs.size()) {
        const std::size_t o = offsets[long_runs[k].first];
        errors_of_row_run(level, static_cast<std::int32_t>(o % ox), static_cast<std::int32_t>(o / ox),
                          long_runs[k].count, errors.data() + long_runs[k].first);
        continue;
      }
      // A group of eight scattered offsets; the last one is filled up with its final offset, whose extra errors
      // are dropped.
      const std::size_t g = (k - long_runs.size()) * kLanes;
      std::size_t group[kLanes];
      for (std::size_t j = 0; j < kLanes; ++j) group[j] = offsets[scattered[std::min(g + j, scattered.size() - 1)]];
      double lanes[kLanes];
      errors_of_scattered8(level, group, lanes);
      for (std::size_t j = 0; j < kLanes && g + j < scattered.size(); ++j) errors[scattered[g + j]] = lanes[j];
    }
  });
  return errors;
}

// --- candidates ------------------------------------------------------------------------------------------------------

// The evaluated offsets of a level: indices ascending (all of them when `index` is empty) and their errors.
struct Evaluated {
  std::vector<std::size_t> index;
  std::vector<double> error;
  std::size_t offset_at(std::size_t position) const { return index.empty() ? position : index[position]; }
};

// The offsets a coarse level passes on to refinement (see PlacementOptions), as offset indices, ascending.
std::vector<std::size_t> keep_candidates(const Evaluated& e, const PlacementOptions& o, quilting::QuiltRng& rng) {
  std::vector<std::size_t> qualifying, kept;
  switch (detail::qualify_coarse(e.error, o.tolerance, o.min_candidates, o.max_candidates, qualifying)) {
    case detail::CoarseCandidates::TooFew:
      kept.resize(e.error.size());
      std::iota(kept.begin(), kept.end(), std::size_t{0});
      detail::keep_lowest(kept, e.error, o.min_candidates);
      break;
    case detail::CoarseCandidates::Qualifying:
      kept = std::move(qualifying);
      break;
    case detail::CoarseCandidates::TooMany: {
      // The min_candidates lowest, then a uniform sample of the other qualifying ones (partial Fisher-Yates over
      // them in ascending order, so the sample depends only on the set and the generator).
      kept = qualifying;
      detail::keep_lowest(kept, e.error, o.min_candidates);
      std::vector<std::size_t> rest;
      rest.reserve(qualifying.size() - kept.size());
      std::set_difference(qualifying.begin(), qualifying.end(), kept.begin(), kept.end(), std::back_inserter(rest));
      const std::size_t draws = o.max_candidates - kept.size();
      for (std::size_t i = 0; i < draws; ++i) {
        const std::size_t j = i + to_size(static_cast<std::int64_t>(rng.uniform_below(rest.size() - i)));
        std::swap(rest[i], rest[j]);
        kept.push_back(rest[i]);
      }
      std::sort(kept.begin(), kept.end());
      break;
    }
  }
  for (std::size_t& p : kept) p = e.offset_at(p);
  return kept;
}

// The offsets of the finer level under the coarse candidates c: 2c - 1 .. 2c + 2 per axis, clamped (wrapped on the
// torus); sorted, unique.
std::vector<std::size_t> children(std::span<const std::size_t> candidates, const Level& coarse, const Level& fine) {
  std::vector<std::size_t> out;
  detail::child_positions(candidates, {coarse.offsets_x, coarse.offsets_y}, {fine.offsets_x, fine.offsets_y},
                          detail::ChildWindow{2, 1, 2, fine.wrap}, out);
  detail::sort_unique(out);
  return out;
}

// --- the strided coarsest level ---------------------------------------------------------------------------------

// The smallest power-of-two lattice step whose offsets cost at most max_coarse_work (1: search every offset).
std::int32_t coarse_stride(const Level& level, const PlacementOptions& o) {
  const auto work = [&](std::int32_t step) {
    const auto cells = [step](std::int32_t n) { return to_size((n + step - 1) / step); };
    return cells(level.offsets_x) * cells(level.offsets_y) * level.pixels.size();
  };
  std::int32_t step = 1;
  while (work(step) > o.max_coarse_work && step < std::min(level.offsets_x, level.offsets_y)) step *= 2;
  return step;
}

// Every offset whose coordinates are multiples of `step`, ascending.
std::vector<std::size_t> lattice_offsets(const Level& level, std::int32_t step) {
  std::vector<std::size_t> out;
  for (std::int32_t y = 0; y < level.offsets_y; y += step) {
    for (std::int32_t x = 0; x < level.offsets_x; x += step) out.push_back(to_size(y) * to_size(level.offsets_x) + to_size(x));
  }
  return out;
}

// The errors of lattice_offsets(level, step) on the torus, in its order, a row of the lattice at a time.
std::vector<double> errors_of_torus_lattice(const Level& level, std::int32_t step) {
  const std::size_t per_row = to_size((level.offsets_x + step - 1) / step);
  const std::int32_t rows = (level.offsets_y + step - 1) / step;
  std::vector<double> errors(per_row * to_size(rows));
  using Rows = tbb::blocked_range<std::int32_t>;
  tbb::parallel_for(Rows(0, rows), [&](const Rows& r) {
    for (std::int32_t j = r.begin(); j < r.end(); ++j) {
      errors_of_torus_row(level, j * step, to_size(step), per_row, errors.data() + to_size(j) * per_row);
    }
  });
  return errors;
}

// The offsets c + (dx, dy) * step, dx and dy in {-1, 0, 1}, around every candidate c: the valid ones (all, wrapped,
// on the torus); sorted, unique.
std::vector<std::size_t> offsets_around(std::span<const std::size_t> candidates, const Level& level, std::int32_t step) {
  std::vector<std::size_t> out;
  const detail::PositionGrid grid{level.offsets_x, level.offsets_y};
  detail::child_positions(candidates, grid, grid, detail::ChildWindow{1, 1, 1, level.wrap, step}, out);
  detail::sort_unique(out);
  return out;
}

// The coarsest level: every offset, or, when that is more than max_coarse_work (a small template over a large
// texture, where the pyramid cannot go coarser), a lattice of offsets refined by halving its step around the kept
// candidates down to single offsets.
Evaluated search_coarsest(const Level& level, const PlacementOptions& o, quilting::QuiltRng& rng) {
  Evaluated e;
  const std::int32_t stride = coarse_stride(level, o);
  if (stride == 1) {
    e.error = errors_of_all(level);
    return e;
  }
  e.index = lattice_offsets(level, stride);
  e.error = level.wrap ? errors_of_torus_lattice(level, stride) : errors_of_list(level, e.index);
  for (std::int32_t step = stride / 2; step >= 1; step /= 2) {
    const std::vector<std::size_t> kept = keep_candidates(e, o, rng);
    e.index = offsets_around(kept, level, step);
    e.error = errors_of_list(level, e.index);
  }
  return e;
}

// The coarsest level (search_coarsest), then the children of each level's candidates down to full resolution.
Evaluated search_levels(const std::vector<Level>& levels, const PlacementOptions& o, quilting::QuiltRng& rng) {
  Evaluated e = search_coarsest(levels.back(), o, rng);
  for (std::size_t l = levels.size() - 1; l > 0; --l) {
    const std::vector<std::size_t> kept = keep_candidates(e, o, rng);
    e.index = children(kept, levels[l], levels[l - 1]);
    e.error = errors_of_list(levels[l - 1], e.index);
  }
  return e;
}

}  // namespace

Result<PlacementTexture> PlacementTexture::create(const HeightMap& texture) {
  GRAIN_TRY(check_texture(texture));
  PlacementTexture p;
  p.width_ = texture.width();
  p.height_ = texture.height();
  p.full_ = texture.samples();
  for (PlacementTextureLevel fine = p.level(0); fine.width >= 2 && fine.height >= 2;) {
    p.coarse_.push_back({fine.width / 2, fine.height / 2, halve_samples(fine)});
    fine = p.level(p.level_count() - 1);
  }
  return p;
}

PlacementTextureLevel PlacementTexture::level(std::size_t k) const {
  GRAIN_ASSERT(k < level_count());
  if (k == 0) return {width_, height_, full_};
  const Coarse& c = coarse_[k - 1];
  return {c.width, c.height, c.samples};
}

Result<Placement> find_placement(const HeightMap& texture, const PlacementTemplate& tmpl,
                                 const PlacementOptions& options, quilting::QuiltRng& rng) {
  GRAIN_TRY(check_options(options));
  auto prepared = PlacementTexture::create(texture);
  if (!prepared.ok()) return prepared.error();
  return find_placement(prepared.value(), tmpl, options, rng);
}

Result<Placement> find_placement(const PlacementTexture& texture, const PlacementTemplate& tmpl,
                                 const PlacementOptions& options, quilting::QuiltRng& rng) {
  GRAIN_TRY(check_options(options));
  GRAIN_TRY(check_template(texture.width(), texture.height(), tmpl, options.wrap));
  const std::vector<Level> levels = build_pyramid(texture, tmpl, options);
  const Evaluated e = search_levels(levels, options, rng);
  const auto choice = quilting::select_within_tolerance(e.error, options.tolerance, rng);
  if (!choice) return invalid("every squared difference overflows (heights too far from the texture's)");
  const std::size_t offset = e.offset_at(choice->index);
  const auto ox = to_size(levels.front().offsets_x);
  Placement p;
  p.offset_x = static_cast<std::int32_t>(offset % ox);
  p.offset_y = static_cast<std::int32_t>(offset / ox);
  p.error = e.error[choice->index];
  p.best_error = choice->best_error;
  p.candidate_count = choice->candidate_count;
  p.evaluated_offsets = e.error.size();
  p.levels = static_cast<std::int32_t>(levels.size());
  return p;
}

double placement_error(const HeightMap& texture, const PlacementTemplate& tmpl, std::int32_t x, std::int32_t y,
                       bool wrap) {
  if (wrap) {
    GRAIN_ASSERT(x >= 0 && y >= 0 && x < texture.width() && y < texture.height());
  } else {
    GRAIN_ASSERT(x >= 0 && y >= 0 && x <= texture.width() - tmpl.width && y <= texture.height() - tmpl.height);
  }
  GRAIN_ASSERT(tmpl.weight.size() == to_size(tmpl.width) * to_size(tmpl.height));
  GRAIN_ASSERT(tmpl.weighted_value.size() == tmpl.weight.size());
  double sum = 0.0;
  double weight_sum = 0.0;
  for (std::int32_t ty = 0; ty < tmpl.height; ++ty) {
    for (std::int32_t tx = 0; tx < tmpl.width; ++tx) {
      const std::size_t i = to_size(ty) * to_size(tmpl.width) + to_size(tx);
      const double w = tmpl.weight[i];
      if (!(w > 0.0)) continue;
      const std::int32_t col = wrap ? (x + tx) % texture.width() : x + tx;
      const std::int32_t row = wrap ? (y + ty) % texture.height() : y + ty;
      sum += squared_difference(w, static_cast<double>(texture.at(col, row)), tmpl.weighted_value[i] / w);
      weight_sum += w;
    }
  }
  GRAIN_ASSERT(weight_sum > 0.0);
  return sum / weight_sum;
}

}  // namespace grain
