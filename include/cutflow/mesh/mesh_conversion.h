#pragma once
/// \file mesh_conversion.h
/// \brief Conversions between CGAL's Surface_mesh and the flat TriangleMesh arrays.

#include "cutflow/core/types.h"
#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief Copies a Surface_mesh into arrays. Vertex i of the result is the i-th vertex of `mesh`.
/// \pre `mesh` has no garbage (call collect_garbage()).
/// \throws InvalidInputError if a face is not a triangle.
TriangleMesh to_triangle_mesh(const Mesh& mesh);

/// \brief Builds a Surface_mesh from arrays (for output and for CGAL algorithms).
/// \throws TopologyError if CGAL refuses a face (non-manifold input).
Mesh to_surface_mesh(const TriangleMesh& tm);

}  // namespace cutflow
