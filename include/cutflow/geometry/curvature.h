#pragma once
/// \file curvature.h
/// \brief Discrete Gaussian curvature per vertex (Eq. 23) and per face (Eq. 24).

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief #V angle sums Θ_i = Σ θ_i^{jk}.
Eigen::VectorXd vertex_angle_sums(const TriangleMesh& tm);

/// \brief #V integrated angle defects: 2π − Θ_i at interior vertices, π − Θ_i at boundary
/// vertices (there it is the discrete geodesic curvature of the boundary).
Eigen::VectorXd vertex_angle_defects(const TriangleMesh& tm);

/// \brief #V pointwise Gaussian curvature K_i = (2π − Θ_i)/𝒜_i (Eq. 23); 0 at boundary vertices
/// and where 𝒜_i = 0.
Eigen::VectorXd vertex_gaussian_curvature(const TriangleMesh& tm);

/// \brief #F integrated face curvature Θ_ijk (Eq. 24, with the sign fixed so that a sphere is
/// positive): Θ_ijk = θ̃_i + θ̃_j + θ̃_k − π, with augmented angles θ̃_i = 2π θ_i / Θ_i at interior
/// vertices and θ̃_i = θ_i at boundary vertices.
/// \note Σ_f Θ_f = 2πχ − Σ_{boundary} (π − Θ_i): Gauss–Bonnet minus the boundary's geodesic
///       curvature, so only interior curvature enters the Yamabe equation.
Eigen::VectorXd face_gaussian_curvature(const TriangleMesh& tm);

}  // namespace cutflow
