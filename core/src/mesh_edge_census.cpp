// Edge counting in bounded memory: passes over key ranges of the undirected edges, each sorted and run-counted.
#include <algorithm>
#include <limits>
#include <new>
#include <string>

#include <tbb/parallel_sort.h>

#include "mesh_analysis_parts.hpp"

namespace grain::detail {
namespace {

// Buffer entry: ((smaller - pass base) << 33) | (larger << 1) | (1 if the triangle runs larger -> smaller). The
// pass's smaller ids span less than 2^31, so 31 + 32 + 1 bits fit; entries sort by undirected edge first.
constexpr std::uint64_t kKeyEnd = std::numeric_limits<std::uint64_t>::max();  // no edge key reaches it
constexpr std::uint64_t kPassSpan = std::uint64_t{1} << 31;

std::uint64_t undirected(std::uint64_t entry) { return entry >> 1; }

// Absolute key (smaller << 32 | larger) of an entry's relative undirected key.
std::uint64_t absolute_key(std::uint64_t relative, std::uint64_t base) {
  return (((relative >> 32) + base) << 32) | (relative & 0xFFFFFFFFu);
}

// The buffer is full: lowers the pass's end key so that about half the entries are dropped (they come back in a
// later pass) and returns the new end. Fails when every entry is one and the same edge.
Result<std::uint64_t> shrink_pass(std::vector<std::uint64_t>& buffer, std::uint64_t base) {
  const auto middle = buffer.begin() + static_cast<std::ptrdiff_t>(buffer.size() / 2);
  std::nth_element(buffer.begin(), middle, buffer.end());
  std::uint64_t split = undirected(*middle);
  const std::uint64_t smallest = undirected(*std::min_element(buffer.begin(), buffer.end()));
  if (split == smallest) {  // the lower half is one edge: keep it whole, drop everything above it
    std::uint64_t next = kKeyEnd;
    for (std::uint64_t e : buffer) {
      if (undirected(e) > split) next = std::min(next, undirected(e));
    }
    if (next == kKeyEnd) {
      return Error{ErrorCode::TooLarge, "mesh analysis: one edge is used by more than " +
                                            std::to_string(buffer.size()) +
                                            " triangles, more than the memory budget's edge buffer holds"};
    }
    split = next;
  }
  buffer.erase(std::remove_if(buffer.begin(), buffer.end(), [split](std::uint64_t e) { return undirected(e) >= split; }),
               buffer.end());
  return absolute_key(split, base);
}

void count_runs(const std::vector<std::uint64_t>& buffer, std::uint64_t base, EdgeCensus& census,
                UnionFind& boundary_graph) {
  for (std::size_t i = 0; i < buffer.size();) {
    const std::uint64_t edge = undirected(buffer[i]);
    std::uint64_t forward = 0, backward = 0;
    std::size_t j = i;
    for (; j < buffer.size() && undirected(buffer[j]) == edge; ++j) ((buffer[j] & 1) ? backward : forward) += 1;
    const std::uint64_t uses = j - i;
    ++census.edges;
    if (uses == 1) {
      ++census.boundary;
      const std::uint64_t key = absolute_key(edge, base);
      boundary_graph.unite(static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key & 0xFFFFFFFFu));
    }
    if (uses > 2) ++census.non_manifold;
    if (forward > 1 || backward > 1) ++census.inconsistent;
    i = j;
  }
}

}  // namespace

Result<EdgeCensus> count_edges(std::span<const TriangleIds> triangles, std::uint64_t budget_bytes,
                               UnionFind& boundary_graph) {
  const std::size_t capacity = static_cast<std::size_t>(std::max<std::uint64_t>(budget_bytes / 8, 8));
  std::vector<std::uint64_t> buffer;
  try {
    buffer.reserve(capacity);
  } catch (const std::bad_alloc&) {
    return Error{ErrorCode::TooLarge, "mesh analysis: cannot allocate the edge buffer of " +
                                          std::to_string(budget_bytes) + " bytes"};
  }
  EdgeCensus census;
  std::uint64_t begin = 0;
  while (true) {
    const std::uint64_t base = begin >> 32;
    std::uint64_t end = base + kPassSpan > 0xFFFFFFFFu ? kKeyEnd : (base + kPassSpan) << 32;
    std::uint64_t largest_key = 0;  // over all edges: once a pass ends above it, nothing is left
    buffer.clear();
    for (const TriangleIds& t : triangles) {
      if (is_collapsed(t)) continue;
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t a = t[c], b = t[(c + 1) % 3];
        const std::uint64_t smaller = std::min(a, b), larger = std::max(a, b);
        const std::uint64_t key = (smaller << 32) | larger;
        largest_key = std::max(largest_key, key);
        if (key < begin || key >= end) continue;
        if (buffer.size() == capacity) {
          Result<std::uint64_t> lowered = shrink_pass(buffer, base);
          if (!lowered.ok()) return lowered.error();
          end = lowered.value();
          if (key >= end) continue;
        }
        buffer.push_back(((smaller - base) << 33) | (larger << 1) | (a > b ? 1u : 0u));
      }
    }
    tbb::parallel_sort(buffer.begin(), buffer.end());  // plain integers: the sorted order is unique
    count_runs(buffer, base, census, boundary_graph);
    ++census.passes;
    if (end == kKeyEnd || end > largest_key) break;
    begin = end;
  }
  return census;
}

}  // namespace grain::detail
