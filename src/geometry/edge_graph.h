#pragma once
// The edge graph of a triangle mesh (edges, the face sides using them, vertex adjacency), shared
// by the topology helpers (topology.h) and the flattening's edge paths (flatten/edge_paths.h).

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <vector>

namespace cutflow {

/// \brief The undirected edges of a face list: ends, the face sides using them, adjacency.
struct EdgeGraph {
  std::vector<std::array<int, 2>> ends;  // per edge: (min, max) vertex
  std::vector<std::vector<std::array<int, 2>>>
      sides;                   // per edge: (face, local edge k: corner k → k+1)
  std::vector<int> face_edge;  // 3f+k → edge
  std::vector<double> length;  // per edge, 3D
  std::vector<std::vector<std::array<int, 2>>> adj;  // per vertex: (neighbour, edge)
  bool boundary_edge(int e) const { return sides[e].size() == 1; }
  int other_end(int e, int v) const { return ends[e][0] == v ? ends[e][1] : ends[e][0]; }
};

EdgeGraph build_edge_graph(const TriangleMesh& tm);

/// \brief euler_characteristic() and boundary_loops() (geometry/topology.h) on an edge graph
/// already built for `tm`, so a caller needing both builds it once.
int euler_characteristic(const TriangleMesh& tm, const EdgeGraph& g);
std::vector<std::vector<int>> boundary_loops(const TriangleMesh& tm, const EdgeGraph& g);

}  // namespace cutflow
