// The general (graph) form of the seam: a minimum s-t cut with Kwatra et al. 2003's costs (Boost.Graph's
// Boykov-Kolmogorov max flow on integer-scaled capacities, exact and deterministic) and a node-weighted shortest path
// (Dijkstra).
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/range/iterator_range.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <queue>
#include <string>

#include "grain/core/pair_sort.hpp"
#include "grain/core/quilting.hpp"

namespace grain::quilting {

namespace {

Error bad_graph(const std::string& what) { return error_in(ErrorCode::InvalidArgument, "seam graph", what); }

Status check_graph(const SeamGraph& graph) {
  const std::size_t n = graph.node_count();
  if (n >= std::numeric_limits<std::uint32_t>::max()) return bad_graph("more than 2^32 - 2 nodes");
  if (graph.adjacency_offsets.size() != n + 1 || graph.adjacency_offsets[0] != 0 ||
      graph.adjacency_offsets[n] != graph.adjacency.size()) {
    return bad_graph("adjacency offsets do not match the node count and adjacency size");
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (graph.adjacency_offsets[v] > graph.adjacency_offsets[v + 1]) return bad_graph("adjacency offsets decrease");
    if (!std::isfinite(graph.node_error[v]) || graph.node_error[v] < 0.0) {
      return bad_graph("node " + std::to_string(v) + " has a negative or non-finite error");
    }
  }
  for (const std::uint32_t w : graph.adjacency) {
    if (w >= n) return bad_graph("neighbour index " + std::to_string(w) + " out of range");
  }
  return {};
}

Status check_nodes(std::span<const std::uint32_t> nodes, std::size_t n, const char* which) {
  for (const std::uint32_t v : nodes) {
    if (v >= n) return bad_graph(std::string(which) + " node " + std::to_string(v) + " out of range");
  }
  return {};
}

std::span<const std::uint32_t> neighbours_of(const SeamGraph& graph, std::uint32_t v) {
  return graph.adjacency.subspan(graph.adjacency_offsets[v], graph.adjacency_offsets[v + 1] - graph.adjacency_offsets[v]);
}

bool lists_ascend(const SeamGraph& graph) {
  for (std::uint32_t v = 0; v < graph.node_count(); ++v) {
    const auto list = neighbours_of(graph, v);
    if (!std::is_sorted(list.begin(), list.end())) return false;
  }
  return true;
}

// Each undirected edge once as (smaller, larger), ascending, checking that it is listed from both ends as often.
// With ascending neighbour lists (make_seam_adjacency's) the pairs come out sorted and each arc's reverse is found
// by binary search; otherwise both directions are sorted and compared.
Result<std::vector<std::pair<std::uint32_t, std::uint32_t>>> undirected_edges(const SeamGraph& graph) {
  const Error one_sided = bad_graph("an edge is listed from one end only (the graph must be undirected)");
  std::vector<std::pair<std::uint32_t, std::uint32_t>> forward;
  if (lists_ascend(graph)) {
    for (std::uint32_t v = 0; v < graph.node_count(); ++v) {
      const auto list = neighbours_of(graph, v);
      for (std::size_t k = 0; k < list.size();) {
        const std::uint32_t w = list[k];
        std::size_t copies = 1;
        while (k + copies < list.size() && list[k + copies] == w) ++copies;
        k += copies;
        if (w == v) continue;
        const auto back = neighbours_of(graph, w);
        const auto [first, last] = std::equal_range(back.begin(), back.end(), v);
        if (static_cast<std::size_t>(last - first) != copies) return one_sided;
        if (v < w) forward.emplace_back(v, w);
      }
    }
    return forward;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> backward;
  for (std::uint32_t v = 0; v < graph.node_count(); ++v) {
    for (const std::uint32_t w : neighbours_of(graph, v)) {
      if (v < w) forward.emplace_back(v, w);
      if (w < v) backward.emplace_back(w, v);
    }
  }
  sort_node_pairs(forward, graph.node_count());
  sort_node_pairs(backward, graph.node_count());
  if (forward != backward) return one_sided;
  forward.erase(std::unique(forward.begin(), forward.end()), forward.end());
  return forward;
}

// An s-t flow network on integer capacities, solved by Boost.Graph's Boykov-Kolmogorov max flow (the algorithm made
// for graph cuts on image and mesh grids). Arcs are added in pairs, each the other's reverse.
class FlowNetwork {
 public:
  explicit FlowNetwork(std::size_t node_count) : node_count_(node_count) {}

  void add_edge(std::uint32_t from, std::uint32_t to, std::int64_t cap_forward, std::int64_t cap_backward) {
    arcs_.push_back({from, to, cap_forward});
    arcs_.push_back({to, from, cap_backward});
  }

  // The maximum flow from source to sink; then the nodes reachable from the source in the residual network, the
  // source side of the minimum cut. That set is the same for every maximum flow (the smallest minimum cut's source
  // side), so the cut does not depend on how the solver found its flow.
  std::vector<std::uint8_t> min_cut_source_side(std::uint32_t source, std::uint32_t sink) {
    using Graph = boost::compressed_sparse_row_graph<boost::directedS>;
    using Edge = boost::graph_traits<Graph>::edge_descriptor;
    // The arcs by tail (a stable counting sort), as the graph stores them; reverse[k]: the sorted index of k's pair.
    const std::size_t m = arcs_.size();
    std::vector<std::size_t> start(node_count_ + 1, 0);
    for (const Arc& a : arcs_) ++start[a.from + 1];
    for (std::size_t v = 0; v < node_count_; ++v) start[v + 1] += start[v];
    std::vector<std::size_t> position(m);
    for (std::size_t k = 0; k < m; ++k) position[k] = start[arcs_[k].from]++;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> ends(m);
    std::vector<std::int64_t> capacity(m);
    std::vector<std::size_t> reverse(m);
    for (std::size_t k = 0; k < m; ++k) {
      ends[position[k]] = {arcs_[k].from, arcs_[k].to};
      capacity[position[k]] = arcs_[k].cap;
      reverse[position[k]] = position[k ^ 1];
    }
    arcs_ = {};
    const Graph g(boost::edges_are_sorted, ends.begin(), ends.end(), node_count_);
    const auto edge_index = get(boost::edge_index, g);
    std::vector<Edge> edge_at(m);
    for (const Edge e : boost::make_iterator_range(edges(g))) edge_at[get(edge_index, e)] = e;
    std::vector<Edge> reverse_edge(m);
    for (std::size_t k = 0; k < m; ++k) reverse_edge[k] = edge_at[reverse[k]];
    std::vector<std::int64_t> residual(m);
    std::vector<Edge> predecessor(node_count_);
    std::vector<boost::default_color_type> color(node_count_);
    std::vector<std::int64_t> distance(node_count_);
    const auto vertex_index = get(boost::vertex_index, g);
    boost::boykov_kolmogorov_max_flow(
        g, boost::make_iterator_property_map(capacity.begin(), edge_index),
        boost::make_iterator_property_map(residual.begin(), edge_index),
        boost::make_iterator_property_map(reverse_edge.begin(), edge_index),
        boost::make_iterator_property_map(predecessor.begin(), vertex_index),
        boost::make_iterator_property_map(color.begin(), vertex_index),
        boost::make_iterator_property_map(distance.begin(), vertex_index), vertex_index, source, sink);
    std::vector<std::uint8_t> seen(node_count_, 0);
    std::deque<std::uint32_t> queue{source};
    seen[source] = 1;
    while (!queue.empty()) {
      const std::uint32_t v = queue.front();
      queue.pop_front();
      for (const Edge e : boost::make_iterator_range(out_edges(Graph::vertex_descriptor{v}, g))) {
        const auto w = static_cast<std::uint32_t>(target(e, g));
        if (residual[get(edge_index, e)] > 0 && !seen[w]) {
          seen[w] = 1;
          queue.push_back(w);
        }
      }
    }
    return seen;
  }

 private:
  struct Arc {
    std::uint32_t from;
    std::uint32_t to;
    std::int64_t cap;
  };
  std::size_t node_count_;
  std::vector<Arc> arcs_;
};

}  // namespace

SeamAdjacency make_seam_adjacency(std::size_t node_count,
                                  std::span<const std::pair<std::uint32_t, std::uint32_t>> edges) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> directed;
  directed.reserve(2 * edges.size());
  for (const auto& [a, b] : edges) {
    GRAIN_ASSERT(a < node_count && b < node_count);
    if (a == b) continue;
    directed.emplace_back(a, b);
    directed.emplace_back(b, a);
  }
  sort_unique_node_pairs(directed, node_count);
  SeamAdjacency adjacency;
  adjacency.offsets.assign(node_count + 1, 0);
  adjacency.neighbours.reserve(directed.size());
  for (const auto& [a, b] : directed) {
    ++adjacency.offsets[a + 1];
    adjacency.neighbours.push_back(b);
  }
  for (std::size_t v = 0; v < node_count; ++v) adjacency.offsets[v + 1] += adjacency.offsets[v];
  return adjacency;
}

Result<GraphCut> minimum_error_cut(const SeamGraph& graph, std::span<const std::uint32_t> old_nodes,
                                   std::span<const std::uint32_t> new_nodes) {
  GRAIN_TRY(check_graph(graph));
  const std::size_t n = graph.node_count();
  GRAIN_TRY(check_nodes(old_nodes, n, "old"));
  GRAIN_TRY(check_nodes(new_nodes, n, "new"));
  std::vector<std::uint8_t> forced(n, 0);  // 1 old, 2 new
  for (const std::uint32_t v : old_nodes) forced[v] = 1;
  for (const std::uint32_t v : new_nodes) {
    if (forced[v] == 1) return bad_graph("node " + std::to_string(v) + " is in both the old and the new set");
    forced[v] = 2;
  }
  auto edges = undirected_edges(graph);
  GRAIN_TRY(edges);

  // Integer capacities: the total cost maps to 2^50, so sums never overflow and ties are exact.
  double total = 0.0;
  for (const auto& [a, b] : edges.value()) total += graph.node_error[a] + graph.node_error[b];
  const double scale = total > 0.0 ? std::ldexp(1.0, 50) / total : 1.0;
  constexpr std::int64_t kForced = std::int64_t{1} << 60;
  const auto source = static_cast<std::uint32_t>(n);
  const auto sink = static_cast<std::uint32_t>(n + 1);
  FlowNetwork network(n + 2);
  for (const auto& [a, b] : edges.value()) {
    const auto cap = static_cast<std::int64_t>(std::llround((graph.node_error[a] + graph.node_error[b]) * scale));
    network.add_edge(a, b, cap, cap);
  }
  for (std::uint32_t v = 0; v < n; ++v) {
    if (forced[v] == 1) network.add_edge(source, v, kForced, 0);
    if (forced[v] == 2) network.add_edge(v, sink, kForced, 0);
  }
  const std::vector<std::uint8_t> old_side = network.min_cut_source_side(source, sink);

  GraphCut cut;
  cut.is_new.resize(n);
  for (std::size_t v = 0; v < n; ++v) cut.is_new[v] = old_side[v] ? 0 : 1;
  for (const auto& [a, b] : edges.value()) {
    if (cut.is_new[a] != cut.is_new[b]) {
      cut.cut_error += graph.node_error[a] + graph.node_error[b];
      ++cut.cut_edge_count;
    }
  }
  return cut;
}

Result<SeamPath> minimum_error_path(const SeamGraph& graph, std::span<const std::uint32_t> start,
                                    std::span<const std::uint32_t> end) {
  GRAIN_TRY(check_graph(graph));
  const std::size_t n = graph.node_count();
  GRAIN_TRY(check_nodes(start, n, "start"));
  GRAIN_TRY(check_nodes(end, n, "end"));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<double> cost(n, kInf);
  std::vector<std::uint32_t> previous(n, kNone);
  std::vector<std::uint8_t> is_end(n, 0);
  std::vector<std::uint8_t> done(n, 0);
  for (const std::uint32_t v : end) is_end[v] = 1;
  using Entry = std::pair<double, std::uint32_t>;  // (cost, node): ties pop the smaller node first
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (const std::uint32_t v : start) {
    cost[v] = graph.node_error[v];
    queue.emplace(cost[v], v);
  }
  while (!queue.empty()) {
    const auto [c, v] = queue.top();
    queue.pop();
    if (done[v] || c > cost[v]) continue;
    done[v] = 1;
    if (is_end[v]) {
      SeamPath path;
      path.error = c;
      for (std::uint32_t u = v; u != kNone; u = previous[u]) path.nodes.push_back(u);
      std::reverse(path.nodes.begin(), path.nodes.end());
      return path;
    }
    for (std::uint64_t k = graph.adjacency_offsets[v]; k < graph.adjacency_offsets[v + 1]; ++k) {
      const std::uint32_t w = graph.adjacency[k];
      const double candidate = c + graph.node_error[w];
      if (!done[w] && candidate < cost[w]) {
        cost[w] = candidate;
        previous[w] = v;
        queue.emplace(candidate, w);
      }
    }
  }
  return error_in(ErrorCode::Malformed, "seam graph", "no path from the start nodes to the end nodes");
}

}  // namespace grain::quilting
