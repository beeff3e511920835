#pragma once
/// \file transfer_fields.h
/// \brief Vertex fields carried from one triangulation of a surface to another: each target
/// point takes the barycentric interpolation of the source's values at its closest point on the
/// source (CGAL's AABB tree, closest_point.h). Used to bring the final level set from a remeshed
/// surface back to the loaded input (Options::output_on) and per-vertex inputs (penalty,
/// density) onto a remeshed surface.

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief What a transfer did: how far the target points lie from the source surface.
struct FieldTransferStats {
  double max_distance = 0;   ///< largest closest-point distance
  double mean_distance = 0;  ///< mean closest-point distance
};

/// \brief The values of `values` (#V_source × k, one row per source vertex) at `points`
/// (#P × 3): per point, its closest point on `source` and the barycentric interpolation of the
/// three corners' rows there.
/// \returns #P × k.
/// \throws InvalidInputError if `values` has the wrong number of rows or `source` has no faces.
Eigen::MatrixXd transfer_vertex_fields(const TriangleMesh& source, const Eigen::MatrixXd& values,
                                       const Eigen::MatrixXd& points,
                                       FieldTransferStats* stats = nullptr);

}  // namespace cutflow
