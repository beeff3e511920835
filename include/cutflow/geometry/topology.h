#pragma once
/// \file topology.h
/// \brief Topology of a triangle mesh: Euler characteristic and ordered boundary loops.

#include "cutflow/geometry/triangle_mesh.h"

#include <vector>

namespace cutflow {

/// \brief χ = V − E + F, counting only vertices that some face uses.
int euler_characteristic(const TriangleMesh& tm);

/// \brief The boundary loops as vertex cycles, each walked along the face orientation (the
/// surface lies to the left), first vertex not repeated. Loops are ordered by their lowest
/// boundary halfedge.
/// \throws TopologyError if a boundary vertex has more than one outgoing boundary edge
///         (a pinched boundary cannot be walked unambiguously).
std::vector<std::vector<int>> boundary_loops(const TriangleMesh& tm);

}  // namespace cutflow
