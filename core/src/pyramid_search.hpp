// Private to the coarse-to-fine searches of 2D synthesis (image_quilting.cpp) and 3D placement (placement.cpp): the
// rule for which coarse windows are refined, and the finer windows each of them reaches.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace grain::detail {

/// The order of candidates at one level: lower error first, ties by lower position (so a set of the k first is
/// unique, whatever the algorithm that picks it).
struct LowerError {
  std::span<const double> errors;
  bool operator()(std::size_t a, std::size_t b) const {
    return errors[a] < errors[b] || (errors[a] == errors[b] && a < b);
  }
};

/// Reduces `positions` (distinct indices into errors) to its `count` first by LowerError (all of them when fewer),
/// sorted ascending by position.
void keep_lowest(std::vector<std::size_t>& positions, std::span<const double> errors, std::size_t count);

/// Which of the coarse windows qualify for refinement, and what the caller does about them.
enum class CoarseCandidates {
  TooFew,      ///< fewer than min_count qualify: refine the min_count lowest of all windows
  Qualifying,  ///< min_count .. max_count qualify: refine them all
  TooMany,     ///< more than max_count qualify: refine max_count of them, chosen by the caller's rule
};

/// The coarse-level rule both searches share (Efros & Freeman's tolerance, doubled because coarse errors only
/// estimate the fine ones): `qualifying` receives, ascending, every position whose error is at most
/// (1 + 2 tolerance) times the lowest. errors must not be empty and hold no NaN; min_count <= max_count.
CoarseCandidates qualify_coarse(std::span<const double> errors, double tolerance, std::size_t min_count,
                                std::size_t max_count, std::vector<std::size_t>& qualifying);

/// The finer windows under coarse position c: per axis scale * c + k * step for k from -before to after, those off
/// the finer grid left out. Placement: 2, 1, 2 (4 x 4 children); 2D synthesis: 2^L, 2^(L-1), 2^(L-1) (within half a cell);
/// placement's lattice refinement: the same grid, 1, 1, 1 and the lattice's step (3 x 3 around each candidate).
/// With `wrap` the finer grid is a torus (placement on a tileable texture): positions past an edge wrap around
/// instead of being clamped.
struct ChildWindow {
  std::int32_t scale = 1;
  std::int32_t before = 0;
  std::int32_t after = 0;
  bool wrap = false;
  std::int32_t step = 1;
};

/// Window positions of one level's grid, v * width + u.
struct PositionGrid {
  std::int32_t width = 0;
  std::int32_t height = 0;
};

/// `out` receives the finer positions under each of `coarse` (positions of the `from` grid) in the `to` grid, in the
/// order of `coarse`, each window row by row; the windows of neighbours overlap, so positions may repeat.
void child_positions(std::span<const std::size_t> coarse, PositionGrid from, PositionGrid to, const ChildWindow& window,
                     std::vector<std::size_t>& out);

/// Sorts ascending and drops repeats.
void sort_unique(std::vector<std::size_t>& positions);

}  // namespace grain::detail
