#include "edge_paths.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <queue>
#include <unordered_map>

namespace cutflow {

EdgeGraph build_edge_graph(const TriangleMesh& tm) {
  EdgeGraph g;
  g.face_edge.resize(static_cast<size_t>(tm.num_faces()) * 3);
  g.adj.resize(tm.num_vertices());
  std::unordered_map<std::uint64_t, int> id;
  id.reserve(g.face_edge.size());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = tm.F(f, k), b = tm.F(f, (k + 1) % 3);
      const std::uint64_t key =
          (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      auto [it, inserted] = id.emplace(key, static_cast<int>(g.ends.size()));
      if (inserted) {
        const int e = it->second;
        g.ends.push_back({std::min(a, b), std::max(a, b)});
        g.sides.emplace_back();
        g.length.push_back((tm.V.row(a) - tm.V.row(b)).norm());
        g.adj[a].push_back({b, e});
        g.adj[b].push_back({a, e});
      }
      g.sides[it->second].push_back({f, k});
      g.face_edge[3 * f + k] = it->second;
    }
  return g;
}

void shortest_edge_paths(const EdgeGraph& g, const std::vector<int>& sources, const std::function<bool(int)>& expand,
                         const std::function<bool(int, int, int)>& usable, std::vector<double>& dist,
                         std::vector<int>& parent_edge) {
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
