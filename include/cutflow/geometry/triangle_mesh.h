#pragma once
/// \file triangle_mesh.h
/// \brief Flat index arrays of a triangle mesh: what the numerical stages read.
///
/// The numerical layers (operators, solves, fast marching) work on contiguous arrays rather than
/// on the halfedge structure, so they run on the input mesh and on every cut mesh alike.

#include "cutflow/core/eigen_types.h"

#include <vector>

namespace cutflow {

/// \brief A triangle mesh as arrays: #V×3 positions and #F×3 vertex indices (counter-clockwise).
struct TriangleMesh {
  Eigen::MatrixX3d V;  ///< #V×3 vertex positions
  Eigen::MatrixX3i F;  ///< #F×3 vertex indices per face, consistently oriented

  int num_vertices() const { return static_cast<int>(V.rows()); }
  int num_faces() const { return static_cast<int>(F.rows()); }
};

/// \brief Throws InvalidInputError naming \p where and the face unless every face index is a
/// vertex of \p tm: what the stages check once before indexing without checks.
void check_face_indices(const TriangleMesh& tm, const char* where);

/// \brief Per vertex: true if it lies on the mesh boundary (incident to an edge with one face).
std::vector<char> boundary_vertex_flags(const TriangleMesh& tm);

/// \brief Per vertex: the index of its connected component (0-based), and the count in `count`.
std::vector<int> vertex_components(const TriangleMesh& tm, int* count = nullptr);

}  // namespace cutflow
