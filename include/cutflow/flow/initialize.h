#pragma once
/// \file initialize.h
/// \brief Initial level sets for the cut flow, selected by a `--init` specification.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>

namespace cutflow {

/// \brief φ(x) = (n·x − D)/|n| at every vertex: the signed distance to a plane.
/// \throws ArgumentError if n = 0.
Eigen::VectorXd plane_level_set(const TriangleMesh& tm, const Eigen::Vector3d& n, double D);

/// \brief Per connected component, the signed distance to the plane through that component's
/// vertex centroid, normal to the longest axis of that component's bounding box.
/// \note Every component gets its own cut, so small components are never missed by one global
///       plane (which would leave them uncut, or cut away in one step).
Eigen::VectorXd plane_per_component_level_set(const TriangleMesh& tm);

/// \brief Evaluates a two-region init spec (levelset/init_spec.h) on `tm`, in the input's
/// coordinates: "plane:NX,NY,NZ,D" (one global plane) or "plane-per-component". An empty spec
/// means the default: for a connected mesh, the plane through the centroid of the vertices,
/// normal to the axis of largest extent of the bounding box; for several components,
/// "plane-per-component" (that plane computed for each component on its own).
/// \throws ArgumentError on a malformed spec, an N-region spec, or a plane that misses the mesh.
Eigen::VectorXd initial_level_set(const TriangleMesh& tm, const std::string& spec);

/// \brief The effective spec of initial_level_set (the default spelled out), for reports:
/// "plane:..." for a connected mesh, "plane-per-component" for several components.
std::string effective_init_spec(const TriangleMesh& tm, const std::string& spec);

}  // namespace cutflow
