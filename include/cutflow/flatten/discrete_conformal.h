#pragma once
/// \file discrete_conformal.h
/// \brief Discrete conformal map of a disk that realises its scale factors exactly: conformal
/// equivalence of triangle meshes (Springborn, Schröder & Pinkall 2008, "Conformal equivalence of
/// triangle meshes"), with u = 0 on the boundary.
///
/// The new metric gives edge ij the length ℓ̃_ij = ℓ_ij e^{(u_i + u_j)/2}; u is found by Newton's
/// method on the convex energy whose gradient is the angle defect: every interior vertex's
/// angles in the new metric must sum to 2π. Its Hessian is the cotan Laplacian of the new metric
/// (PSD; positive definite with the boundary fixed), factored once symbolically and numerically
/// per iteration. The flat metric is then laid out face by face across edges, so each flat
/// triangle has exactly the edge lengths ℓ̃ (up to the Newton tolerance): its area is the
/// area the scale factors ask for, rather than a harmonic map's, which scatters around e^{2u} on
/// coarse meshes. Boundary edges keep their 3D length exactly (u = 0 there), so seams match.
///
/// Nothing here checks injectivity: the caller counts flips (none when every new triangle is
/// valid, up to rounding) and checks that the boundary polygon is simple.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of discrete_conformal_map().
struct DiscreteConformalOptions {
  int max_iterations = 12;  ///< Newton iterations at most (from the linear u it takes 3–7)
  double tolerance =
      1e-11;  ///< converged when every interior angle sum is within this of 2π (radians)
};

/// \brief Result of discrete_conformal_map().
struct DiscreteConformalResult {
  bool converged = false;       ///< Newton reached the tolerance with every triangle valid
  Eigen::VectorXd u;            ///< #V log scale factors (the start's on fixed vertices)
  Eigen::MatrixX2d uv;          ///< #V×2 layout of the new metric (valid only if converged)
  int iterations = 0;           ///< Newton iterations run
  double max_angle_defect = 0;  ///< max |Σ angles − 2π| over interior vertices at the end
  Eigen::VectorXd
      face_log_area;  ///< #F log(Ã/A) of the new metric's triangles (valid only if converged)
  std::string note;   ///< why it did not converge (empty if it did)
};

/// \brief The conformally equivalent flat metric with u fixed where fixed[i] != 0, from `u0`
/// (e.g. the linear Yamabe solution), and its layout in the plane.
/// \param disk a topological disk (one boundary loop), faces consistently oriented
/// \param fixed #V flags: 1 = keep u0 (the boundary), 0 = solve
/// \param u0 #V start; its fixed entries are kept
DiscreteConformalResult discrete_conformal_map(const TriangleMesh& disk,
                                               const std::vector<char>& fixed,
                                               const Eigen::VectorXd& u0,
                                               const DiscreteConformalOptions& options = {});

}  // namespace cutflow
