// merge_small_regions: smallest first, into the neighbour with the longest shared boundary, on integer measures.
#include "grain/core/region_merge.hpp"

#include <algorithm>
#include <functional>
#include <optional>
#include <queue>
#include <tuple>

#include "grain/core/assert.hpp"
#include "grain/core/union_find.hpp"

namespace grain {

namespace {

// A boundary from a region to another, as the region was when the link was made.
struct Link {
  std::uint32_t other = 0;
  std::int64_t length = 0;
};

class Merger {
 public:
  Merger(std::span<const std::int64_t> area, std::span<const RegionBoundary> boundaries, std::int64_t min_area,
         std::span<const std::uint8_t> must_merge, const MergeHooks& hooks)
      : area_(area.begin(), area.end()),
        must_(area.size(), 0),
        alive_(area.size(), 1),
        stuck_(area.size(), 0),
        representative_(area.size()),
        links_(area.size()),
        compacted_size_(area.size(), 0),
        min_area_(min_area),
        hooks_(hooks) {
    GRAIN_ASSERT(must_merge.empty() || must_merge.size() == area.size());
    for (std::size_t i = 0; i < must_merge.size(); ++i) must_[i] = must_merge[i] != 0 ? 1 : 0;
    for (const RegionBoundary& b : boundaries) {
      GRAIN_ASSERT(b.a < area.size() && b.b < area.size() && b.a != b.b);
      links_[b.a].push_back({b.b, b.length});
      links_[b.b].push_back({b.a, b.length});
    }
    for (std::uint32_t i = 0; i < area_.size(); ++i) push_if_candidate(i);
  }

  std::vector<std::uint32_t> run() {
    while (!queue_.empty()) {
      const auto [region_area, region] = queue_.top();
      queue_.pop();
      if (!alive_[region] || stuck_[region] || region_area != area_[region] || !is_candidate(region)) continue;
      const std::optional<std::uint32_t> host = best_host(region);
      if (!host) {
        stuck_[region] = 1;
        continue;
      }
      merge(region, *host);
    }
    std::vector<std::uint32_t> out(area_.size());
    for (std::uint32_t i = 0; i < out.size(); ++i) out[i] = representative_.find(i);
    return out;
  }

 private:
  bool is_candidate(std::uint32_t i) const { return must_[i] != 0 || area_[i] < min_area_; }

  void push_if_candidate(std::uint32_t i) {
    if (alive_[i] && is_candidate(i)) queue_.emplace(area_[i], i);
  }

  // A region's links, resolved: one per neighbouring representative, ascending, lengths summed, no link to itself.
  // Links keep the region they were made to, which may have merged since (into its host, the root now); resolving
  // them when they are read, instead of rewriting every neighbour's links at each merge, keeps 16 B a link where a
  // map per region took about 64.
  const std::vector<Link>& neighbours(std::uint32_t region) {
    std::vector<Link>& l = links_[region];
    for (Link& k : l) k.other = representative_.find(k.other);
    std::sort(l.begin(), l.end(), [](const Link& x, const Link& y) { return x.other < y.other; });
    std::size_t kept = 0;
    for (const Link& k : l) {
      if (k.other == region) continue;
      if (kept > 0 && l[kept - 1].other == k.other) {
        l[kept - 1].length += k.length;
      } else {
        l[kept++] = k;
      }
    }
    l.resize(kept);
    l.shrink_to_fit();
    compacted_size_[region] = kept;
    return l;
  }

  // The neighbour with the longest boundary (ties: larger area, then lower index) that the hook allows.
  std::optional<std::uint32_t> best_host(std::uint32_t region) {
    std::optional<std::uint32_t> best;
    std::int64_t best_length = 0;
    for (const auto& [other, length] : neighbours(region)) {
      if (best) {
        const auto key = [&](std::uint32_t r, std::int64_t l) { return std::tuple(l, area_[r], -std::int64_t{r}); };
        if (key(other, length) <= key(*best, best_length)) continue;
      }
      if (hooks_.can_merge && !hooks_.can_merge(region, other)) continue;
      best = other;
      best_length = length;
    }
    return best;
  }

  void merge(std::uint32_t small, std::uint32_t host) {
    const std::vector<Link> moved = neighbours(small);
    links_[small] = {};
    alive_[small] = 0;
    representative_.merge_into(small, host);
    area_[host] += area_[small];
    // The neighbours' links to `small` now resolve to host; host takes small's links to the others.
    std::vector<Link>& to = links_[host];
    for (const Link& k : moved) {
      if (k.other == host) continue;
      to.push_back(k);
      stuck_[k.other] = 0;  // its choice of hosts changed
      push_if_candidate(k.other);
    }
    if (to.size() > 2 * compacted_size_[host] + 16) neighbours(host);  // bound the unresolved links
    stuck_[host] = 0;
    if (hooks_.merged) hooks_.merged(small, host);
    push_if_candidate(host);
  }

  using Entry = std::pair<std::int64_t, std::uint32_t>;  // (area, index): smallest first
  std::vector<std::int64_t> area_;
  std::vector<std::uint8_t> must_, alive_, stuck_;
  UnionFind representative_;  // alive regions are roots; the host stays root when a region merges
  std::vector<std::vector<Link>> links_;       ///< per region, to regions as they were (see neighbours())
  std::vector<std::size_t> compacted_size_;  ///< per region, its links after the last resolution
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue_;
  const std::int64_t min_area_;
  const MergeHooks& hooks_;
};

}  // namespace

std::vector<std::uint32_t> merge_small_regions(std::span<const std::int64_t> area,
                                               std::span<const RegionBoundary> boundaries, std::int64_t min_area,
                                               std::span<const std::uint8_t> must_merge, const MergeHooks& hooks) {
  return Merger(area, boundaries, min_area, must_merge, hooks).run();
}

}  // namespace grain
