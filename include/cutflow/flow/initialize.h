#pragma once
/// \file initialize.h
/// \brief Initial level sets for the cut flow, selected by a `--init` specification.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>

namespace cutflow {

/// \brief φ(x) = (n·x − D)/|n| at every vertex: the signed distance to a plane.
/// \throws ArgumentError if n = 0.
Eigen::VectorXd plane_level_set(const TriangleMesh& tm, const Eigen::Vector3d& n, double D);

/// \brief Parses an initialization spec and evaluates it on `tm` (in the input's coordinates).
/// Supported: "plane:NX,NY,NZ,D". An empty spec means the default: the plane through the
/// centroid of the vertices, normal to the axis of largest extent of the bounding box.
/// \throws ArgumentError on an unknown or malformed spec.
Eigen::VectorXd initial_level_set(const TriangleMesh& tm, const std::string& spec);

/// \brief The effective spec of initial_level_set (the default spelled out), for reports.
std::string effective_init_spec(const TriangleMesh& tm, const std::string& spec);

}  // namespace cutflow
