// Efros & Freeman 2001 §2.1: the minimum-error boundary cut through a block's overlap by dynamic programming, the
// vertical and horizontal paths of an L-shaped overlap joined at the corner.
#include <algorithm>
#include <limits>

#include "grain/core/quilting.hpp"

namespace grain::quilting {

namespace {

std::size_t index_of(std::int32_t x, std::int32_t y, std::int32_t width) {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
}

// cost[y][x] for x < band: the least summed error of an 8-connected path from (x, y) down to the last row.
std::vector<double> cost_to_bottom(ErrorGrid grid, std::int32_t band) {
  std::vector<double> cost(static_cast<std::size_t>(band) * static_cast<std::size_t>(grid.height));
  for (std::int32_t y = grid.height - 1; y >= 0; --y) {
    for (std::int32_t x = 0; x < band; ++x) {
      double below = 0.0;
      if (y + 1 < grid.height) {
        below = std::numeric_limits<double>::infinity();
        for (std::int32_t dx = -1; dx <= 1; ++dx) {
          const std::int32_t nx = x + dx;
          if (nx >= 0 && nx < band) below = std::min(below, cost[index_of(nx, y + 1, band)]);
        }
      }
      cost[index_of(x, y, band)] = grid.at(x, y) + below;
    }
  }
  return cost;
}

// Follows the cheapest continuation from (x, y0) to the last row; ties to the smaller column. Returns the columns of
// rows y0 .. height - 1.
std::vector<std::int32_t> trace_down(const std::vector<double>& cost, std::int32_t band, std::int32_t height,
                                     std::int32_t x, std::int32_t y0) {
  std::vector<std::int32_t> path;
  path.reserve(static_cast<std::size_t>(height - y0));
  path.push_back(x);
  for (std::int32_t y = y0 + 1; y < height; ++y) {
    std::int32_t best_x = x;
    double best = std::numeric_limits<double>::infinity();
    for (std::int32_t dx = -1; dx <= 1; ++dx) {
      const std::int32_t nx = x + dx;
      if (nx >= 0 && nx < band && cost[index_of(nx, y, band)] < best) {
        best = cost[index_of(nx, y, band)];
        best_x = nx;
      }
    }
    x = best_x;
    path.push_back(x);
  }
  return path;
}

std::int32_t argmin_in_row(const std::vector<double>& cost, std::int32_t band, std::int32_t y) {
  std::int32_t best_x = 0;
  for (std::int32_t x = 1; x < band; ++x) {
    if (cost[index_of(x, y, band)] < cost[index_of(best_x, y, band)]) best_x = x;
  }
  return best_x;
}

// The grid with rows and columns exchanged, so the horizontal band is handled by the vertical code.
std::vector<double> transposed(ErrorGrid grid) {
  std::vector<double> t(grid.errors.size());
  for (std::int32_t y = 0; y < grid.height; ++y) {
    for (std::int32_t x = 0; x < grid.width; ++x) t[index_of(y, x, grid.height)] = grid.at(x, y);
  }
  return t;
}

}  // namespace

std::vector<std::int32_t> vertical_min_error_path(ErrorGrid grid, std::int32_t band_width) {
  GRAIN_ASSERT(band_width >= 1 && band_width <= grid.width && grid.height >= 1);
  GRAIN_ASSERT(grid.errors.size() == static_cast<std::size_t>(grid.width) * static_cast<std::size_t>(grid.height));
  const std::vector<double> cost = cost_to_bottom(grid, band_width);
  return trace_down(cost, band_width, grid.height, argmin_in_row(cost, band_width, 0), 0);
}

BlockCut min_error_boundary_cut(ErrorGrid grid, std::int32_t left_overlap, std::int32_t top_overlap) {
  const std::int32_t w = grid.width;
  const std::int32_t h = grid.height;
  GRAIN_ASSERT(grid.errors.size() == static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  GRAIN_ASSERT(left_overlap >= 0 && left_overlap <= w && top_overlap >= 0 && top_overlap <= h);
  BlockCut cut;
  // Boundary columns per row (cv) and rows per column (ch): new pixels satisfy x >= cv[y] and y >= ch[x].
  std::vector<std::int32_t> cv(static_cast<std::size_t>(h), 0);
  std::vector<std::int32_t> ch(static_cast<std::size_t>(w), 0);
  const std::vector<double> t = top_overlap > 0 ? transposed(grid) : std::vector<double>{};
  const ErrorGrid tgrid{t, h, w};
  if (left_overlap > 0 && top_overlap > 0) {
    const std::vector<double> down = cost_to_bottom(grid, left_overlap);
    const std::vector<double> right = cost_to_bottom(tgrid, top_overlap);  // indexed [x][y] of the block
    // Junction: the corner pixel whose best paths down and right cost least together.
    std::int32_t jx = 0;
    std::int32_t jy = 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::int32_t y = 0; y < std::min(top_overlap, h); ++y) {
      for (std::int32_t x = 0; x < std::min(left_overlap, w); ++x) {
        const double c = down[index_of(x, y, left_overlap)] + right[index_of(y, x, top_overlap)] - grid.at(x, y);
        if (c < best) {
          best = c;
          jx = x;
          jy = y;
        }
      }
    }
    const std::vector<std::int32_t> vpath = trace_down(down, left_overlap, h, jx, jy);
    const std::vector<std::int32_t> hpath = trace_down(right, top_overlap, w, jy, jx);
    for (std::int32_t y = 0; y < h; ++y) cv[static_cast<std::size_t>(y)] = y >= jy ? vpath[static_cast<std::size_t>(y - jy)] : jx;
    for (std::int32_t x = 0; x < w; ++x) ch[static_cast<std::size_t>(x)] = x >= jx ? hpath[static_cast<std::size_t>(x - jx)] : jy;
    for (std::int32_t y = jy; y < h; ++y) cut.seam_error += grid.at(cv[static_cast<std::size_t>(y)], y);
    for (std::int32_t x = jx + 1; x < w; ++x) cut.seam_error += grid.at(x, ch[static_cast<std::size_t>(x)]);
  } else if (left_overlap > 0) {
    cv = vertical_min_error_path(grid, left_overlap);
    for (std::int32_t y = 0; y < h; ++y) cut.seam_error += grid.at(cv[static_cast<std::size_t>(y)], y);
  } else if (top_overlap > 0) {
    ch = vertical_min_error_path(tgrid, top_overlap);
    for (std::int32_t x = 0; x < w; ++x) cut.seam_error += grid.at(x, ch[static_cast<std::size_t>(x)]);
  }
  cut.is_new.resize(grid.errors.size());
  for (std::int32_t y = 0; y < h; ++y) {
    for (std::int32_t x = 0; x < w; ++x) {
      cut.is_new[index_of(x, y, w)] = x >= cv[static_cast<std::size_t>(y)] && y >= ch[static_cast<std::size_t>(x)];
    }
  }
  return cut;
}

}  // namespace grain::quilting
