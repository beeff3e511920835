#include "edge_paths.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <queue>
#include <unordered_map>

namespace cutflow {

void shortest_edge_paths(const EdgeGraph& g, const std::vector<int>& sources,
                         const std::function<bool(int)>& expand,
                         const std::function<bool(int, int, int)>& usable,
                         std::vector<double>& dist, std::vector<int>& parent_edge) {
  const int n = static_cast<int>(g.adj.size());
  dist.assign(n, std::numeric_limits<double>::infinity());
  parent_edge.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int s : sources) {
    dist[s] = 0;
    queue.push({0.0, s});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    if (parent_edge[v] >= 0 && expand && !expand(v)) continue;  // a reached vertex that stops paths
    for (const auto& [w, e] : g.adj[v]) {
      if (usable && !usable(v, w, e)) continue;
      if (d + g.length[e] < dist[w]) {
        dist[w] = d + g.length[e];
        parent_edge[w] = e;
        queue.push({dist[w], w});
      }
    }
  }
}

}  // namespace cutflow
