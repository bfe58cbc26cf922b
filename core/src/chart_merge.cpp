// merge_charts: greedy pairwise merging of atoms into charts under a cone bound, largest chart and longest smooth
// border first, then the dissolution of charts squeezed between others; the cone tests it shares.
#include "grain/core/chart_merge.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <set>
#include <tuple>
#include <utility>

#include "grain/core/assert.hpp"
#include "grain/core/union_find.hpp"

namespace grain {

namespace {

// A border's rank weight: smooth length + crease_weight × crease length (a border along a crease hides its seam,
// so it is the last to be merged away).
double border_weight(std::int64_t length, std::int64_t crease_length, double crease_weight) {
  return static_cast<double>(length - crease_length) + crease_weight * static_cast<double>(crease_length);
}

struct SharedBorder {
  std::int64_t length = 0;
  std::int64_t crease_length = 0;
  bool refused = false;  ///< the two charts' union does not fit: stays so, as charts only grow
};

// Whether every direction lies within the bound (its cosine) of `axis`.
bool all_within(std::span<const Vec3d> directions, const Vec3d& axis, double cos_bound) {
  return std::all_of(directions.begin(), directions.end(), [&](const Vec3d& d) { return dot(d, axis) >= cos_bound; });
}

// A chart's normals as the union test needs them: directions that hold its support candidates, and its cone.
struct ConeSet {
  /// After quick unions (below), more directions than the support candidates, up to twice as many.
  std::vector<Vec3d> directions;
  /// None without directions. When `bounded`, every direction lies within the bound of its axis: then a union whose
  /// other side also does fits without computing its cone, and keeps this one (the exact cone is then no narrower).
  std::optional<DirectionCone> cone;
  bool bounded = false;
  bool exact = false;            ///< the cone is the smallest of the directions (not one kept by a quick union)
  std::size_t reduced_size = 0;  ///< directions after the last reduction to support candidates
};

ConeSet cone_set(std::span<const Vec3d> directions, double max_half_angle_rad) {
  ConeSet c{{directions.begin(), directions.end()}, std::nullopt, false, true, directions.size()};
  if (!c.directions.empty()) c.cone = smallest_enclosing_cone(c.directions);
  c.bounded = c.cone && c.cone->half_angle_rad <= max_half_angle_rad;
  return c;
}

// How far the axis of any cone of half angle `bound` that holds a set can be from the axis of the set's smallest
// cone (half angle h): the smallest cone's axis is a convex combination of its support directions, which all lie
// at h from it, so cos(h) cos(distance) >= cos(bound). Without a fitting cone (h > bound), -1.
double axis_reach_rad(double h, double bound) {
  if (h > bound) return -1;
  return std::acos(std::min(1.0, std::cos(bound) / std::cos(h)));
}

// Whether no cone of half angle `bound` can hold both sets, by their smallest cones alone: the union's axis must be
// within reach of both axes, and every direction of one side within the bound of a point within reach of the other.
bool surely_apart(const ConeSet& x, const ConeSet& y, double bound) {
  if (!x.exact || !y.exact || !x.cone || !y.cone) return false;
  double rx = axis_reach_rad(x.cone->half_angle_rad, bound), ry = axis_reach_rad(y.cone->half_angle_rad, bound);
  if (rx < 0 || ry < 0) return true;
  // A margin far above rounding, so that only unions that are clearly too wide are refused here.
  constexpr double kMargin = 1e-9;
  rx += kMargin;
  ry += kMargin;
  const double apart = std::acos(std::clamp(dot(x.cone->axis, y.cone->axis), -1.0, 1.0));
  if (apart > rx + ry) return true;
  constexpr double kPi = 3.14159265358979323846;
  if (bound + rx < kPi && !all_within(y.directions, x.cone->axis, std::cos(bound + rx))) return true;
  return bound + ry < kPi && !all_within(x.directions, y.cone->axis, std::cos(bound + ry));
}

// Joins y into x when their union fits the bound; false (x unchanged) when it does not. The quick test decides as
// the cone would: a union within the bound of one side's axis fits, and one that is not gets its exact cone.
bool join(ConeSet& x, const ConeSet& y, double max_half_angle_rad) {
  if (y.directions.empty()) return true;
  if (x.directions.empty()) {
    x = y;
    return true;
  }
  if (!x.cone || !y.cone) return false;
  const double cos_bound = std::cos(max_half_angle_rad);
  const bool x_holds = x.bounded && all_within(y.directions, x.cone->axis, cos_bound);
  if (x_holds || (y.bounded && all_within(x.directions, y.cone->axis, cos_bound))) {
    if (!x_holds) x.cone = y.cone;
    x.bounded = true;
    x.exact = false;
    x.directions.insert(x.directions.end(), y.directions.begin(), y.directions.end());
    if (x.directions.size() > 2 * x.reduced_size + 16) {  // keep the list near its support candidates
      x.directions = cone_support_candidates(x.directions, x.cone->axis);
      x.reduced_size = x.directions.size();
    }
    return true;
  }
  if (surely_apart(x, y, max_half_angle_rad)) return false;
  std::vector<Vec3d> all = x.directions;
  all.insert(all.end(), y.directions.begin(), y.directions.end());
  const Vec3d mid = x.cone->axis + y.cone->axis;
  const Vec3d centre = norm(mid) > 1e-9 ? normalized(mid) : x.cone->axis;
  std::vector<Vec3d> support = cone_support_candidates(all, centre);
  const std::optional<DirectionCone> cone = smallest_enclosing_cone(support);
  if (!cone || cone->half_angle_rad > max_half_angle_rad) return false;
  const std::size_t n = support.size();
  x = ConeSet{std::move(support), cone, true, true, n};
  return true;
}

// A chart's merge with a neighbour as the chart ranks them: the larger weighted border first, then the lower pair.
struct Rank {
  double weight = 0;
  std::uint32_t a = 0, b = 0;  ///< the pair, a < b
  std::uint32_t other = 0;
  bool operator<(const Rank& o) const { return std::tie(o.weight, a, b) < std::tie(weight, o.a, o.b); }
};

struct Chart {
  ConeSet normals;
  std::map<std::uint32_t, SharedBorder> neighbours;
  std::set<Rank> ranked;  ///< the neighbours not refused, best first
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
    // Each atom's cone on its own: in parallel (the rest of the merge is one sequence of decisions).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, directions.size()), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) charts_[i].normals = cone_set(directions[i], options.max_half_angle_rad);
    });
    for (const ChartBorder& b : borders) {
      GRAIN_ASSERT(b.a < charts_.size() && b.b < charts_.size() && b.a != b.b);
      GRAIN_ASSERT(b.crease_length >= 0 && b.crease_length <= b.length);
      for (const auto& [from, to] : {std::pair(b.a, b.b), std::pair(b.b, b.a)}) {
        SharedBorder& s = charts_[from].neighbours[to];
        s.length += b.length;
        s.crease_length += b.crease_length;
      }
    }
    for (std::uint32_t i = 0; i < charts_.size(); ++i) {
      for (const auto& [other, border] : charts_[i].neighbours) charts_[i].ranked.insert(rank(i, other, border));
    }
    for (std::uint32_t i = 0; i < charts_.size(); ++i) push_best(i);
  }

  // The grown charts' normals, by their lowest atom.
  const ConeSet& normals(std::uint32_t lowest_atom) const { return charts_[lowest_atom].normals; }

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
  double weight(const SharedBorder& s) const { return border_weight(s.length, s.crease_length, options_.crease_weight); }

  Rank rank(std::uint32_t x, std::uint32_t other, const SharedBorder& s) const {
    return {weight(s), std::min(x, other), std::max(x, other), other};
  }

  // x's border with `other` becomes s (a new one, or a longer or refused one).
  void set_border(std::uint32_t x, std::uint32_t other, const SharedBorder& s) {
    Chart& c = charts_[x];
    const auto [it, added] = c.neighbours.try_emplace(other, s);
    if (!added) {
      if (!it->second.refused) c.ranked.erase(rank(x, other, it->second));
      it->second = s;
    }
    if (!s.refused) c.ranked.insert(rank(x, other, s));
  }

  void erase_border(std::uint32_t x, std::uint32_t other) {
    Chart& c = charts_[x];
    const auto it = c.neighbours.find(other);
    if (it == c.neighbours.end()) return;
    if (!it->second.refused) c.ranked.erase(rank(x, other, it->second));
    c.neighbours.erase(it);
  }

  // Region growing, largest chart first: a merge is ranked under the larger of its charts (under both when they
  // are equal), so chart x's best is among its neighbours no larger than it, not refused.
  std::optional<Candidate> best_of(std::uint32_t x) const {
    for (const Rank& r : charts_[x].ranked) {
      if (area_[r.other] <= area_[x]) return Candidate{area_[x], r.weight, r.a, r.b};
    }
    return std::nullopt;
  }

  void push_best(std::uint32_t x) {
    if (const std::optional<Candidate> best = best_of(x)) queue_.push({*best, x});
  }

  // A chart is its lowest atom, the root UnionFind keeps (keep < gone in every merge).
  bool alive(std::uint32_t i) { return members_.find(i) == i; }

  bool try_merge(std::uint32_t keep, std::uint32_t gone) {
    if (!join(charts_[keep].normals, charts_[gone].normals, options_.max_half_angle_rad)) {
      for (const auto& [x, other] : {std::pair(keep, gone), std::pair(gone, keep)}) {
        SharedBorder s = charts_[x].neighbours.at(other);
        s.refused = true;
        set_border(x, other, s);
      }
      return false;
    }
    area_[keep] += area_[gone];
    erase_border(keep, gone);
    erase_border(gone, keep);
    for (const auto& [other, border] : charts_[gone].neighbours) {
      const auto mine = charts_[keep].neighbours.find(other);
      SharedBorder s = mine == charts_[keep].neighbours.end() ? SharedBorder{} : mine->second;
      s.length += border.length;
      s.crease_length += border.crease_length;
      s.refused = s.refused || border.refused;  // a part of the union refused: so does the union
      set_border(keep, other, s);
      erase_border(other, gone);
      set_border(other, keep, s);
    }
    Chart& g = charts_[gone];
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

// After the growth: charts dissolved into their neighbours, smallest first. Greedy growth leaves small charts
// squeezed between large ones whose cones each have room for part of them; giving every atom of such a chart to a
// neighbouring chart that still fits removes a chart and its border. An atom goes to the neighbour it shares the most
// weighted border with, among those whose cone still fits with it; a chart goes only whole (else nothing changes),
// and every atom joins a chart it touches, so charts stay connected.
class ChartDissolver {
 public:
  ChartDissolver(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
                 std::span<const ChartBorder> borders, const ChartMergeOptions& options,
                 std::span<const std::uint32_t> chart_of_atom, const ChartMerger& grown)
      : options_(options), directions_(directions), links_(area.size()), chart_(chart_of_atom.begin(), chart_of_atom.end()),
        members_(area.size()), normals_(area.size()), area_(area.size(), 0),
        atom_area_(area.begin(), area.end()) {
    std::vector<std::vector<ChartBorder>> sides(area.size());
    for (const ChartBorder& b : borders) {
      sides[b.a].push_back({b.a, b.b, b.length, b.crease_length});
      sides[b.b].push_back({b.b, b.a, b.length, b.crease_length});
    }
    for (std::uint32_t a = 0; a < sides.size(); ++a) {  // one link per neighbour, in atom order, lengths summed
      std::vector<ChartBorder>& l = sides[a];
      std::sort(l.begin(), l.end(), [](const ChartBorder& x, const ChartBorder& y) { return x.b < y.b; });
      for (std::size_t i = 0; i < l.size();) {
        std::int64_t length = 0, crease = 0;
        const std::uint32_t other = l[i].b;
        for (; i < l.size() && l[i].b == other; ++i) {
          length += l[i].length;
          crease += l[i].crease_length;
        }
        links_[a].push_back({other, border_weight(length, crease, options.crease_weight)});
      }
    }
    for (std::uint32_t a = 0; a < chart_.size(); ++a) {
      members_[chart_[a]].push_back(a);
      area_[chart_[a]] += area[a];
    }
    tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, static_cast<std::uint32_t>(members_.size())), [&](const auto& r) {
      for (std::uint32_t c = r.begin(); c < r.end(); ++c) {
        if (members_[c].empty()) continue;
        normals_[c] = grown.normals(c);
        ConeSet& n = normals_[c];
        if (n.cone && !n.exact) {  // the smallest cone again, for surely_apart()
          n.directions = cone_support_candidates(n.directions, n.cone->axis);
          n.cone = smallest_enclosing_cone(n.directions);
          n.exact = true;
          n.reduced_size = n.directions.size();
        }
      }
    });
  }

  // Tries every chart once, smallest first; returns how many dissolved.
  std::uint64_t run() {
    std::vector<std::uint32_t> order;
    for (std::uint32_t c = 0; c < members_.size(); ++c) {
      if (!members_[c].empty()) order.push_back(c);
    }
    std::sort(order.begin(), order.end(),
              [&](std::uint32_t x, std::uint32_t y) { return std::tie(area_[x], x) < std::tie(area_[y], y); });
    std::uint64_t dissolved = 0;
    for (const std::uint32_t c : order) {
      if (dissolve(c)) ++dissolved;
    }
    return dissolved;
  }

  // Per atom, the lowest atom of its chart.
  std::vector<std::uint32_t> chart_of_atom() const {
    std::vector<std::uint32_t> out(chart_.size());
    for (const std::vector<std::uint32_t>& m : members_) {
      if (m.empty()) continue;
      const std::uint32_t lowest = *std::min_element(m.begin(), m.end());
      for (const std::uint32_t a : m) out[a] = lowest;
    }
    return out;
  }

 private:
  struct Link {
    std::uint32_t atom = 0;
    double weight = 0;
  };
  // A neighbouring chart as it would be with the atoms given to it so far.
  struct Grown {
    ConeSet normals;
    std::vector<std::uint32_t> atoms;
  };

  // Whether chart `g` (as grown) holds atom a (its normals `own`) within the bound; if so it takes it.
  bool take(Grown& g, std::uint32_t a, const ConeSet& own) const {
    if (!join(g.normals, own, options_.max_half_angle_rad)) return false;
    g.atoms.push_back(a);
    return true;
  }

  bool dissolve(std::uint32_t c) {
    const std::vector<std::uint32_t>& atoms = members_[c];
    std::map<std::uint32_t, std::uint32_t> target;  // c's atoms given away so far: atom -> chart
    std::map<std::uint32_t, Grown> grown;
    std::vector<std::uint32_t> queue(atoms.begin(), atoms.end());
    std::map<std::uint32_t, bool> queued;
    for (const std::uint32_t a : atoms) queued[a] = true;
    for (std::size_t next = 0; next < queue.size(); ++next) {
      const std::uint32_t a = queue[next];
      queued[a] = false;
      if (target.count(a)) continue;
      const std::optional<std::uint32_t> to = place(a, c, target, grown);
      if (!to) continue;
      target[a] = *to;
      for (const Link& l : links_[a]) {  // c's neighbours of a may now touch a chart
        if (chart_[l.atom] == c && !target.count(l.atom) && !queued[l.atom]) {
          queued[l.atom] = true;
          queue.push_back(l.atom);
        }
      }
    }
    if (target.size() != atoms.size()) return false;
    for (auto& [chart, g] : grown) {
      for (const std::uint32_t a : g.atoms) {
        chart_[a] = chart;
        members_[chart].push_back(a);
        area_[chart] += atom_area_[a];
      }
      normals_[chart] = std::move(g.normals);
    }
    members_[c].clear();
    area_[c] = 0;
    normals_[c] = {};
    return true;
  }

  // The chart atom a (of chart c) goes to: the touching chart with the most weighted border to a that still fits.
  std::optional<std::uint32_t> place(std::uint32_t a, std::uint32_t c, const std::map<std::uint32_t, std::uint32_t>& target,
                                     std::map<std::uint32_t, Grown>& grown) {
    std::map<std::uint32_t, double> border;
    for (const Link& l : links_[a]) {
      std::uint32_t t = chart_[l.atom];
      if (t == c) {
        const auto it = target.find(l.atom);
        if (it == target.end()) continue;
        t = it->second;
      }
      border[t] += l.weight;
    }
    std::vector<std::pair<double, std::uint32_t>> ranked;
    for (const auto& [t, w] : border) ranked.push_back({-w, t});
    std::sort(ranked.begin(), ranked.end());
    const ConeSet own = cone_set(directions_[a], options_.max_half_angle_rad);  // once for every candidate
    for (const auto& [w, t] : ranked) {
      auto [it, added] = grown.try_emplace(t);
      if (added) it->second = Grown{normals_[t], {}};
      if (take(it->second, a, own)) return t;
    }
    return std::nullopt;
  }

  ChartMergeOptions options_;
  std::span<const std::vector<Vec3d>> directions_;
  std::vector<std::vector<Link>> links_;  ///< per atom: its neighbours and the weighted border with each
  std::vector<std::uint32_t> chart_;      ///< per atom: its chart (the id of a member list)
  std::vector<std::vector<std::uint32_t>> members_;
  std::vector<ConeSet> normals_;  ///< per chart
  std::vector<std::int64_t> area_;       ///< per chart
  std::vector<std::int64_t> atom_area_;
};


}  // namespace

ChartMergeResult merge_charts(std::span<const std::int64_t> area, std::span<const std::vector<Vec3d>> directions,
                              std::span<const ChartBorder> borders, const ChartMergeOptions& options) {
  GRAIN_ASSERT(options.max_half_angle_rad > 0 && options.max_half_angle_rad < 1.5707963267948966);
  GRAIN_ASSERT(area.size() == directions.size());
  ChartMerger grower(area, directions, borders, options);
  ChartMergeResult result = grower.run();
  if (!options.dissolve) return result;
  ChartDissolver dissolver(area, directions, borders, options, result.chart_of_atom, grower);
  result.dissolved = dissolver.run();
  result.chart_of_atom = dissolver.chart_of_atom();
  return result;
}

}  // namespace grain
