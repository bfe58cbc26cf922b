// merge_charts: greedy pairwise merging of atoms into charts under a cone bound, longest smooth border first.
#include "grain/core/chart_merge.hpp"

#include <algorithm>
#include <map>
#include <queue>
#include <tuple>
#include <utility>

#include "grain/core/assert.hpp"
#include "grain/core/union_find.hpp"

namespace grain {

namespace {

struct SharedBorder {
  std::int64_t length = 0;
  std::int64_t crease_length = 0;
  bool refused = false;  ///< the two charts' union does not fit: stays so, as charts only grow
};

struct Chart {
  std::vector<Vec3d> directions;  ///< the support candidates of its normals
  std::optional<DirectionCone> cone;  ///< none without directions
  std::map<std::uint32_t, SharedBorder> neighbours;
};

// A merge of charts a < b, ranked by the larger chart's area, then the weighted border, then the lower pair.
struct Candidate {
  std::int64_t larger_area = 0;
  double weight = 0;
  std::uint32_t a = 0, b = 0;
  bool operator<(const Candidate& o) const {  // max-heap: larger chart first, larger weight, then the lower pair
    return std::tie(larger_area, weight, o.a, o.b) < std::tie(o.larger_area, o.weight, a, b);
  }
  bool operator==(const Candidate&) const = default;
};

// A chart's best merge as it was when pushed. Every chart's current best is at most one of its entries (a best that
// may have grown is pushed again), so the top entry, once checked against its chart's best now, is the best merge
// of all; an entry whose chart's best has fallen is pushed again at the lower rank.
struct Entry {
  Candidate best;
  std::uint32_t chart = 0;
  bool operator<(const Entry& o) const { return best < o.best; }
};

class ChartMerger {
 public:
  ChartMerger(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
              std::span<const ChartBorder> borders, const ChartMergeOptions& options)
      : options_(options), area_(area.begin(), area.end()), charts_(directions.size()), members_(directions.size()) {
    for (std::size_t i = 0; i < directions.size(); ++i) {
      charts_[i].directions = directions[i];
      if (!directions[i].empty()) charts_[i].cone = smallest_enclosing_cone(directions[i]);
    }
    for (const ChartBorder& b : borders) {
      GRAIN_ASSERT(b.a < charts_.size() && b.b < charts_.size() && b.a != b.b);
      GRAIN_ASSERT(b.crease_length >= 0 && b.crease_length <= b.length);
      for (const auto& [from, to] : {std::pair(b.a, b.b), std::pair(b.b, b.a)}) {
        SharedBorder& s = charts_[from].neighbours[to];
        s.length += b.length;
        s.crease_length += b.crease_length;
      }
    }
    for (std::uint32_t i = 0; i < charts_.size(); ++i) push_best(i);
  }

  ChartMergeResult run() {
    ChartMergeResult result;
    while (!queue_.empty()) {
      const Entry e = queue_.top();
      queue_.pop();
      if (!alive(e.chart)) continue;
      const std::optional<Candidate> best = best_of(e.chart);
      if (!best) continue;
      if (!(*best == e.best)) {
        queue_.push({*best, e.chart});
        continue;
      }
      if (try_merge(best->a, best->b)) {
        ++result.merges;
      } else {
        ++result.rejected;
        push_best(e.chart);
      }
    }
    result.chart_of_atom.resize(charts_.size());
    for (std::uint32_t i = 0; i < charts_.size(); ++i) result.chart_of_atom[i] = members_.find(i);
    return result;
  }

 private:
  double weight(const SharedBorder& s) const {
    const auto smooth = static_cast<double>(s.length - s.crease_length);
    return smooth + options_.crease_weight * static_cast<double>(s.crease_length);
  }

  // Region growing, largest chart first: a merge is ranked under the larger of its charts (under both when they
  // are equal), so chart x's best is among its neighbours no larger than it, not refused.
  std::optional<Candidate> best_of(std::uint32_t x) const {
    std::optional<Candidate> best;
    for (const auto& [other, border] : charts_[x].neighbours) {
      if (border.refused || area_[other] > area_[x]) continue;
      const Candidate c{area_[x], weight(border), std::min(x, other), std::max(x, other)};
      if (!best || *best < c) best = c;
    }
    return best;
  }

  void push_best(std::uint32_t x) {
    if (const std::optional<Candidate> best = best_of(x)) queue_.push({*best, x});
  }

  // A chart is its lowest atom, the root UnionFind keeps (keep < gone in every merge).
  bool alive(std::uint32_t i) { return members_.find(i) == i; }

  // The union's directions and cone when it fits the bound.
  struct Union {
    std::vector<Vec3d> directions;
    std::optional<DirectionCone> cone;
  };
  std::optional<Union> fitting_union(const Chart& x, const Chart& y) const {
    if (x.directions.empty()) return Union{y.directions, y.cone};
    if (y.directions.empty()) return Union{x.directions, x.cone};
    if (!x.cone || !y.cone) return std::nullopt;
    std::vector<Vec3d> all = x.directions;
    all.insert(all.end(), y.directions.begin(), y.directions.end());
    const Vec3d mid = x.cone->axis + y.cone->axis;
    const Vec3d centre = norm(mid) > 1e-9 ? normalized(mid) : x.cone->axis;
    Union u{cone_support_candidates(all, centre), std::nullopt};
    u.cone = smallest_enclosing_cone(u.directions);
    if (!u.cone || u.cone->half_angle_rad > options_.max_half_angle_rad) return std::nullopt;
    return u;
  }

  bool try_merge(std::uint32_t keep, std::uint32_t gone) {
    auto joined = fitting_union(charts_[keep], charts_[gone]);
    if (!joined) {
      charts_[keep].neighbours[gone].refused = true;
      charts_[gone].neighbours[keep].refused = true;
      return false;
    }
    Chart& k = charts_[keep];
    Chart& g = charts_[gone];
    area_[keep] += area_[gone];
    k.directions = std::move(joined->directions);
    k.cone = joined->cone;
    k.neighbours.erase(gone);
    g.neighbours.erase(keep);
    for (const auto& [other, border] : g.neighbours) {
      SharedBorder& s = k.neighbours[other];
      s.length += border.length;
      s.crease_length += border.crease_length;
      s.refused = s.refused || border.refused;  // a part of the union refused: so does the union
      auto& theirs = charts_[other].neighbours;
      theirs.erase(gone);
      theirs[keep] = s;
    }
    // The merged chart's best may have grown, and so may those of gone's neighbours (a longer or a new border with
    // keep); the bests of keep's other neighbours can only have fallen (keep grew past them), left to the check.
    std::vector<std::uint32_t> touched;
    for (const auto& [other, border] : g.neighbours) touched.push_back(other);
    g = Chart{};
    members_.unite(keep, gone);
    push_best(keep);
    for (const std::uint32_t other : touched) push_best(other);
    return true;
  }

  ChartMergeOptions options_;
  std::vector<std::int64_t> area_;
  std::vector<Chart> charts_;
  UnionFind members_;  ///< atoms by chart
  std::priority_queue<Entry> queue_;
};

}  // namespace

ChartMergeResult merge_charts(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
                              std::span<const ChartBorder> borders, const ChartMergeOptions& options) {
  GRAIN_ASSERT(options.max_half_angle_rad > 0 && options.max_half_angle_rad < 1.5707963267948966);
  GRAIN_ASSERT(area.size() == directions.size());
  return ChartMerger(area, directions, borders, options).run();
}

}  // namespace grain
