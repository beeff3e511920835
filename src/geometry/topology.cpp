#include "cutflow/geometry/topology.h"

#include "cutflow/core/errors.h"
#include "edge_graph.h"

#include <algorithm>
#include <string>

namespace cutflow {

int euler_characteristic(const TriangleMesh& tm) {
  return euler_characteristic(tm, build_edge_graph(tm));
}

int euler_characteristic(const TriangleMesh& tm, const EdgeGraph& t) {
  std::vector<char> used(static_cast<size_t>(tm.num_vertices()), 0);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) used[tm.F(f, k)] = 1;
  const int nv = static_cast<int>(std::count(used.begin(), used.end(), 1));
  return nv - static_cast<int>(t.ends.size()) + tm.num_faces();
}

std::vector<std::vector<int>> boundary_loops(const TriangleMesh& tm) {
  return boundary_loops(tm, build_edge_graph(tm));
}

std::vector<std::vector<int>> boundary_loops(const TriangleMesh& tm, const EdgeGraph& t) {
  // Boundary halfedges a→b in face orientation: the face lies to their left.
  std::vector<int> next(static_cast<size_t>(tm.num_vertices()), -1);
  std::vector<int> starts;
  for (size_t e = 0; e < t.ends.size(); ++e) {
    if (t.sides[e].size() != 1) continue;
    const auto [f, k] = t.sides[e][0];
    const int a = tm.F(f, k), b = tm.F(f, (k + 1) % 3);
    if (next[a] >= 0)
      throw TopologyError("boundary_loops: vertex " + std::to_string(a) +
                          " has two outgoing boundary edges (pinched boundary)");
    next[a] = b;
    starts.push_back(a);
  }
  std::sort(starts.begin(), starts.end());
  std::vector<char> seen(static_cast<size_t>(tm.num_vertices()), 0);
  std::vector<std::vector<int>> loops;
  for (int s : starts) {
    if (seen[s]) continue;
    std::vector<int> loop;
    for (int v = s; !seen[v]; v = next[v]) {
      if (next[v] < 0)
        throw TopologyError("boundary_loops: open boundary chain at vertex " + std::to_string(v));
      seen[v] = 1;
      loop.push_back(v);
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace cutflow
