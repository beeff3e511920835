#pragma once
// Shortest edge paths on a triangle mesh's edge graph (3D edge lengths), shared by cut_to_disk()
// (joining boundary loops, the tree–cotree) and split_chart (interior split paths).

#include "../geometry/edge_graph.h"

#include <array>
#include <functional>
#include <vector>

namespace cutflow {

/// \brief Multi-source Dijkstra on the edge lengths. A reached vertex that is not a source is
/// expanded only if `expand(v)` (empty: always); an edge e from v to w is relaxed only if
/// `usable(v, w, e)` (empty: always). Writes dist (∞ if unreached) and the edge to the parent
/// (−1 at sources and unreached vertices).
void shortest_edge_paths(const EdgeGraph& g, const std::vector<int>& sources,
                         const std::function<bool(int)>& expand,
                         const std::function<bool(int, int, int)>& usable,
                         std::vector<double>& dist, std::vector<int>& parent_edge);

}  // namespace cutflow
