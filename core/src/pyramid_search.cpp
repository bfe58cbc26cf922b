// The shared steps of the coarse-to-fine searches: the qualifying coarse windows, the lowest k, the child windows.
#include "pyramid_search.hpp"

#include <algorithm>
#include <optional>

#include "grain/core/assert.hpp"

namespace grain::detail {

void keep_lowest(std::vector<std::size_t>& positions, std::span<const double> errors, std::size_t count) {
  if (count < positions.size()) {
    std::nth_element(positions.begin(), positions.begin() + static_cast<std::ptrdiff_t>(count), positions.end(),
                     LowerError{errors});
    positions.resize(count);
  }
  std::sort(positions.begin(), positions.end());
}

CoarseCandidates qualify_coarse(std::span<const double> errors, double tolerance, std::size_t min_count,
                                std::size_t max_count, std::vector<std::size_t>& qualifying) {
  GRAIN_ASSERT(!errors.empty() && min_count <= max_count);
  const double best = *std::min_element(errors.begin(), errors.end());
  const double limit = (1.0 + 2.0 * tolerance) * best;
  qualifying.clear();
  for (std::size_t p = 0; p < errors.size(); ++p) {
    if (errors[p] <= limit) qualifying.push_back(p);
  }
  if (qualifying.size() < min_count) return CoarseCandidates::TooFew;
  return qualifying.size() <= max_count ? CoarseCandidates::Qualifying : CoarseCandidates::TooMany;
}

void child_positions(std::span<const std::size_t> coarse, PositionGrid from, PositionGrid to, const ChildWindow& window,
                     std::vector<std::size_t>& out) {
  out.clear();
  const auto span = static_cast<std::size_t>(window.before + window.after + 1);
  out.reserve(coarse.size() * span * span);
  const auto from_width = static_cast<std::size_t>(from.width);
  // A position past an edge wraps on a torus, else is left out.
  const auto place = [&window](std::int32_t i, std::int32_t n) -> std::optional<std::size_t> {
    if (window.wrap) return static_cast<std::size_t>(((i % n) + n) % n);
    if (i < 0 || i >= n) return std::nullopt;
    return static_cast<std::size_t>(i);
  };
  for (const std::size_t c : coarse) {
    const auto cu = static_cast<std::int32_t>(c % from_width) * window.scale;
    const auto cv = static_cast<std::int32_t>(c / from_width) * window.scale;
    for (std::int32_t dv = -window.before; dv <= window.after; ++dv) {
      const auto v = place(cv + dv * window.step, to.height);
      if (!v) continue;
      for (std::int32_t du = -window.before; du <= window.after; ++du) {
        const auto u = place(cu + du * window.step, to.width);
        if (u) out.push_back(*v * static_cast<std::size_t>(to.width) + *u);
      }
    }
  }
}

void sort_unique(std::vector<std::size_t>& positions) {
  std::sort(positions.begin(), positions.end());
  positions.erase(std::unique(positions.begin(), positions.end()), positions.end());
}

}  // namespace grain::detail
