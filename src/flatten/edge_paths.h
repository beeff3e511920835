#pragma once
// Shortest edge paths on a triangle mesh's edge graph (3D edge lengths), shared by cut_to_disk()
// (joining boundary loops, the tree–cotree) and split_chart (interior split paths).

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <functional>
#include <vector>

namespace cutflow {

/// \brief The undirected edges of a face list: ends, the face sides using them, adjacency.
struct EdgeGraph {
  std::vector<std::array<int, 2>> ends;                // per edge: (min, max) vertex
  std::vector<std::vector<std::array<int, 2>>> sides;  // per edge: (face, local edge k: corner k → k+1)
  std::vector<int> face_edge;                          // 3f+k → edge
  std::vector<double> length;                          // per edge, 3D
  std::vector<std::vector<std::array<int, 2>>> adj;    // per vertex: (neighbour, edge)
  bool boundary_edge(int e) const { return sides[e].size() == 1; }
  int other_end(int e, int v) const { return ends[e][0] == v ? ends[e][1] : ends[e][0]; }
};

EdgeGraph build_edge_graph(const TriangleMesh& tm);

/// \brief euler_characteristic() and boundary_loops() (cut_to_disk.h) on an edge graph already
/// built for `tm`, so a caller needing both builds it once.
int euler_characteristic(const TriangleMesh& tm, const EdgeGraph& g);
std::vector<std::vector<int>> boundary_loops(const TriangleMesh& tm, const EdgeGraph& g);

/// \brief Multi-source Dijkstra on the edge lengths. A reached vertex that is not a source is
/// expanded only if `expand(v)` (empty: always); an edge e from v to w is relaxed only if
/// `usable(v, w, e)` (empty: always). Writes dist (∞ if unreached) and the edge to the parent
/// (−1 at sources and unreached vertices).
void shortest_edge_paths(const EdgeGraph& g, const std::vector<int>& sources, const std::function<bool(int)>& expand,
                         const std::function<bool(int, int, int)>& usable, std::vector<double>& dist,
                         std::vector<int>& parent_edge);

}  // namespace cutflow
