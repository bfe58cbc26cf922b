// The seeded generator, tolerance selection, seam distances and blend weights of quilting.hpp.
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "grain/core/quilting.hpp"

namespace grain::quilting {

namespace {

std::uint64_t splitmix_finalise(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

QuiltRng QuiltRng::for_stream(std::uint64_t seed, std::uint64_t stream) {
  // Two finalisations so that neighbouring (seed, stream) pairs give unrelated states.
  return QuiltRng(splitmix_finalise(splitmix_finalise(seed) ^ (stream * 0x9e3779b97f4a7c15ULL + 0x632be59bd9b4e019ULL)));
}

std::uint64_t QuiltRng::next() {
  state_ += 0x9e3779b97f4a7c15ULL;
  return splitmix_finalise(state_);
}

std::uint64_t QuiltRng::uniform_below(std::uint64_t n) {
  GRAIN_ASSERT(n > 0);
  // Reject the 2^64 mod n smallest values: the rest are a whole number of periods of n, so x % n is uniform.
  const std::uint64_t reject_below = (0 - n) % n;
  for (;;) {
    const std::uint64_t x = next();
    if (x >= reject_below) return x % n;
  }
}

std::optional<ToleranceChoice> select_within_tolerance(std::span<const double> errors, double tolerance,
                                                       QuiltRng& rng) {
  GRAIN_ASSERT(std::isfinite(tolerance) && tolerance >= 0.0);
  double best = std::numeric_limits<double>::infinity();
  for (const double e : errors) {
    if (std::isfinite(e)) {
      GRAIN_ASSERT(e >= 0.0);
      best = std::min(best, e);
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  const double threshold = (1.0 + tolerance) * best;
  std::size_t count = 0;
  for (const double e : errors) count += std::isfinite(e) && e <= threshold ? 1 : 0;
  const std::uint64_t pick = rng.uniform_below(count);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (!(std::isfinite(errors[i]) && errors[i] <= threshold)) continue;
    if (seen++ == pick) return ToleranceChoice{i, count, best, threshold};
  }
  GRAIN_ASSERT(false);
  return std::nullopt;
}

std::vector<double> seam_distances(const SeamGraph& graph, std::span<const std::uint8_t> is_new) {
  const std::size_t n = graph.node_count();
  GRAIN_ASSERT(is_new.size() == n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> hops(n, kInf);
  std::deque<std::uint32_t> queue;
  // Nodes with a neighbour on the other side sit next to the seam, half an edge from it.
  for (std::uint32_t v = 0; v < n; ++v) {
    for (std::uint64_t k = graph.adjacency_offsets[v]; k < graph.adjacency_offsets[v + 1]; ++k) {
      if (is_new[graph.adjacency[k]] != is_new[v]) {
        hops[v] = 0.5;
        queue.push_back(v);
        break;
      }
    }
  }
  while (!queue.empty()) {
    const std::uint32_t v = queue.front();
    queue.pop_front();
    for (std::uint64_t k = graph.adjacency_offsets[v]; k < graph.adjacency_offsets[v + 1]; ++k) {
      const std::uint32_t w = graph.adjacency[k];
      if (is_new[w] == is_new[v] && hops[w] == kInf) {
        hops[w] = hops[v] + 1.0;
        queue.push_back(w);
      }
    }
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (!is_new[v]) hops[v] = -hops[v];
  }
  return hops;
}

double blend_weight(double signed_distance, double blend_width) {
  if (!(blend_width > 0.0)) return signed_distance > 0.0 ? 1.0 : 0.0;
  const double t = std::clamp((signed_distance + blend_width) / (2.0 * blend_width), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace grain::quilting
