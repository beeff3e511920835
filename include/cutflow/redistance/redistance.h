#pragma once
/// \file redistance.h
/// \brief Geodesic distance by fast marching on a triangle mesh (Kimmel & Sethian 1998), used
/// to turn an advected level set back into a signed distance function (paper Sec. 6.4).

#include "cutflow/geometry/triangle_mesh.h"

#include <vector>

namespace cutflow {

struct FastMarchingOptions {
  /// Stop marching beyond this distance (in mesh units); vertices farther keep +inf in the
  /// result. infinity = march everywhere.
  double max_distance = std::numeric_limits<double>::infinity();
};

/// \brief Unsigned geodesic distance from seed vertices with given initial distances.
/// \param seeds vertex indices whose distance is fixed
/// \param seed_values their distances (≥ 0)
/// \returns #V distances; +inf at vertices not reached (other components, beyond max_distance).
/// \note Triangle updates use the planar wavefront through two known corners when the update
///       direction lies inside the triangle, and edge (Dijkstra) updates otherwise, so obtuse
///       triangles never produce a value below the true distance along the mesh.
Eigen::VectorXd fast_marching_distance(const TriangleMesh& tm, const std::vector<int>& seeds,
                                       const std::vector<double>& seed_values,
                                       const FastMarchingOptions& options = {});

/// \brief Redistances a two-region level set φ (negative on one side): vertices adjacent to the
/// zero crossing (an endpoint of an edge whose ends differ in sign class, φ < 0 vs φ ≥ 0) keep
/// their value; every other vertex gets ±(geodesic distance), with its own sign kept.
/// Vertices in components without any crossing keep their value.
/// \param phi #V level-set values
Eigen::VectorXd redistance(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                           const FastMarchingOptions& options = {});

}  // namespace cutflow
