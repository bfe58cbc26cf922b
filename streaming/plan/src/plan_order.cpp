// The texturing order of the plan stage (Miura 2011 §4.2): an initial region per connected part, then fronts of the
// regions sharing the longest boundaries with what is already textured.
#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <tuple>

#include "grain/streaming/plan.hpp"

namespace grain::streaming {

namespace {

// The start of a part: the largest region of the polar cap's bin, else the largest (ties: lower id).
std::uint32_t initial_region(const std::vector<RegionRecord>& regions, const std::vector<std::uint32_t>& members) {
  const auto better = [&](std::uint32_t a, std::uint32_t b) {
    const bool cap_a = regions[a].bin == 0, cap_b = regions[b].bin == 0;
    if (cap_a != cap_b) return cap_a;
    if (regions[a].area_mm2 != regions[b].area_mm2) return regions[a].area_mm2 > regions[b].area_mm2;
    return a < b;
  };
  return *std::min_element(members.begin(), members.end(), better);
}

// One part, in fronts: the unprocessed regions sharing boundary with the textured set, by that length (longest
// first), each taken unless it borders one already taken in the same front; then the textured set grows by the
// whole front. Regions of a front do not touch one another, so most of them can be planned side by side.
void order_part(const std::vector<RegionRecord>& regions, const std::vector<std::uint32_t>& members, RegionOrder& out) {
  // Priority key: (shared length, area, -id), largest first.
  using Key = std::tuple<double, double, std::int64_t>;
  std::map<std::uint32_t, double> shared;  // unprocessed region -> length shared with the textured set
  std::set<Key> queue;
  std::set<std::uint32_t> waiting(members.begin(), members.end());
  const auto key = [&](std::uint32_t r) { return Key{shared[r], regions[r].area_mm2, -static_cast<std::int64_t>(r)}; };
  const auto take = [&](std::uint32_t r, bool initial) {
    out.sequence.push_back(r);
    out.initial[r] = initial;
    waiting.erase(r);
  };
  const auto textured = [&](std::uint32_t r) {
    for (const RegionNeighbour& n : regions[r].neighbours) {
      if (!waiting.contains(n.region)) continue;
      queue.erase(key(n.region));
      shared[n.region] += n.shared_length_mm;
      queue.insert(key(n.region));
    }
  };
  while (!waiting.empty()) {
    if (queue.empty() || std::get<0>(*queue.rbegin()) <= 0) {
      queue.clear();  // what is left touches nothing textured: start again there
      const std::vector<std::uint32_t> rest(waiting.begin(), waiting.end());
      const std::uint32_t start = initial_region(regions, rest);
      for (const std::uint32_t r : rest) {
        if (r != start && shared[r] > 0) queue.insert(key(r));
      }
      take(start, true);
      textured(start);
      continue;
    }
    std::vector<std::uint32_t> front;
    std::set<std::uint32_t> beside_front;
    for (auto it = queue.rbegin(); it != queue.rend() && std::get<0>(*it) > 0; ++it) {
      const auto r = static_cast<std::uint32_t>(-std::get<2>(*it));
      if (beside_front.contains(r)) continue;
      front.push_back(r);
      for (const RegionNeighbour& n : regions[r].neighbours) beside_front.insert(n.region);
    }
    for (const std::uint32_t r : front) {
      queue.erase(key(r));
      take(r, false);
    }
    for (const std::uint32_t r : front) textured(r);
  }
}

}  // namespace

RegionOrder plan_region_order(const std::vector<RegionRecord>& regions) {
  RegionOrder out;
  out.initial.assign(regions.size(), 0);
  std::map<std::uint32_t, std::vector<std::uint32_t>> parts;
  for (const RegionRecord& r : regions) parts[r.part].push_back(r.id);
  for (const auto& [part, members] : parts) order_part(regions, members, out);
  return out;
}

}  // namespace grain::streaming
