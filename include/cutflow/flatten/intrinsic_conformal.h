#pragma once
/// \file intrinsic_conformal.h
/// \brief The exact discrete conformal map of a disk on an intrinsic Delaunay triangulation, so
/// that Newton cannot stall at a triangle inequality (Gillespie, Springborn & Crane 2021,
/// "Discrete conformal equivalence of polyhedral surfaces"; Springborn 2020).
///
/// discrete_conformal_map() keeps the mesh's triangulation: ℓ̃_ij = ℓ_ij e^{(u_i+u_j)/2} on every
/// edge, which for some u breaks a triangle inequality, and Newton then stops short. Here the
/// lengths are Penner coordinates on a triangulation that changes with u: before the angles are
/// measured, every interior edge whose two opposite "angles" (in lengths, (b² + c² − a²)/(bc) on
/// each side) sum below zero is flipped, the new diagonal getting the Ptolemy length
/// ℓ_kl = (ℓ_ki ℓ_lj + ℓ_il ℓ_jk)/ℓ_ij (invariant under the vertex scaling, so it is stored at
/// u = 0). The energy stays convex and C¹ across flips; its gradient is the interior angle defect
/// and its Hessian the cotan Laplacian of the current (Delaunay) triangulation.
///
/// The boundary stays as it is: u = 0 there and boundary edges are never flipped, so every
/// boundary edge keeps its 3D length (seams match). Hence the Delaunay condition holds on
/// interior edges only, and a triangle with a boundary edge can still reach a triangle
/// inequality; the line search refuses such a step.
///
/// The vertices are the mesh's own (flips add none), so the flat metric is laid out on the
/// intrinsic triangulation and every mesh vertex gets a position. The mesh's faces are then the
/// straight triangles between those positions: not exactly the metric's (piecewise projective)
/// map where edges were flipped, so the caller must still count flipped faces of the mesh.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of intrinsic_conformal_map().
struct IntrinsicConformalOptions {
  int max_iterations = 30;  ///< Newton iterations at most
  double tolerance =
      1e-11;  ///< converged when every interior angle sum is within this of 2π (radians)
  int max_halvings = 20;  ///< step halvings per Newton iteration
};

/// \brief Result of intrinsic_conformal_map().
struct IntrinsicConformalResult {
  bool converged = false;       ///< Newton reached the tolerance and the layout reached every face
  Eigen::VectorXd u;            ///< #V log scale factors (the start's on fixed vertices)
  Eigen::MatrixX2d uv;          ///< #V×2 layout of the flat metric (valid only if converged)
  int iterations = 0;           ///< Newton iterations run
  int flipped_edges = 0;        ///< edges of the final triangulation that are not mesh edges
  double max_angle_defect = 0;  ///< max |Σ angles − 2π| over interior vertices at the end
  /// #F log(Ã/A) of the mesh's faces mapped straight between the laid-out vertices (NaN for a
  /// face that is flipped or degenerate there); valid only if converged.
  Eigen::VectorXd face_log_area;
  std::string note;  ///< why it did not converge (empty if it did)
};

/// \brief The flat metric conformally equivalent (with flips) to the disk's, u fixed where
/// fixed[i] != 0, from `u0`, and its layout at the mesh's vertices.
/// \param disk a topological disk (one boundary loop), faces consistently oriented
/// \param fixed #V flags: 1 = keep u0 (the boundary), 0 = solve
/// \param u0 #V start; its fixed entries are kept (boundary edges with both ends fixed keep
///        ℓ e^{(u_i+u_j)/2})
IntrinsicConformalResult intrinsic_conformal_map(const TriangleMesh& disk,
                                                 const std::vector<char>& fixed,
                                                 const Eigen::VectorXd& u0,
                                                 const IntrinsicConformalOptions& options = {});

}  // namespace cutflow
