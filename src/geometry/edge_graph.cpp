#include "edge_graph.h"

#include <algorithm>
#include <cstdint>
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
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                                static_cast<std::uint32_t>(std::max(a, b));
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

}  // namespace cutflow
