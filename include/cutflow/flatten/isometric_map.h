#pragma once
/// \file isometric_map.h
/// \brief `--map isometric`: a flip-free, overlap-free map of a disk that minimizes the symmetric
/// Dirichlet energy, started from an injective map (the true-scale conformal one).
///
/// Energy: E(x) = Σ_f A_f (|J_f|² + |J_f⁻¹|²) + w Σ_{(i,e)} A_ℓ b(d(x_i, e)), J_f the Jacobian of
/// face f from its own 3D frame to the plane (σ1² + σ2² + σ1⁻² + σ2⁻², 4 for an isometry, the
/// measure OptCuts reports). The second sum is the boundary barrier of Smith & Schaefer 2015
/// (Bijective parameterization with free boundaries): over every boundary vertex i and boundary
/// edge e not incident to it, b(d) = (ε/d − 1)² for d < ε and 0 beyond, d the distance from x_i
/// to the segment e, ε a quarter of the mean 3D boundary edge length but less than half the
/// closest such pair of the start map (so the barrier is zero at the start: it only keeps parts
/// from coming closer than they were), A_ℓ = ε²: it rises to infinity before two boundary
/// parts can touch.
///
/// Method: projected Newton. Per face the 4×4 Hessian of |J|²(1 + det J⁻²) in J is made positive
/// semi-definite by clamping its eigenvalues (Teran et al. 2005; in closed form,
/// symmetric_dirichlet_projected_hessian()), mapped to the face's 6 coordinates and written into
/// a lower-triangle pattern fixed once (one CHOLMOD analysis per chart); the barrier contributes
/// its Gauss–Newton term b''(d) ∇d∇dᵀ on each vertex's own 2×2 block (so the sparsity pattern, and
/// CHOLMOD's analysis, stays that of the mesh). The boundary is free. Line search: the step is
/// capped at 0.8 × the first step at which a triangle's signed area reaches zero (a quadratic per
/// face), then halved until the energy decreases (Armijo) AND the trial map is flip-free
/// (face_is_flipped(), exact) AND its boundary polygon is simple (polygon_is_simple(), exact
/// predicates). A flip-free map of a disk with a simple boundary polygon is injective, so every
/// accepted iterate is injective, whatever the barrier did.
///
/// The boundary is not held at its 3D lengths: seams no longer match their partners edge for
/// edge (flatten_cut() reports the mismatch).

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of isometric_map().
struct IsometricMapOptions {
  int max_iterations = 200;  ///< Newton iterations
  /// Stop when an iteration lowers the area-weighted mean symmetric Dirichlet energy by less
  /// than this (absolute; the energy is ≥ 4).
  double tolerance = 1e-6;
  /// ε of the boundary barrier, relative to the mean 3D boundary edge length; 0: no barrier
  /// (the exact overlap check of the line search still holds).
  double barrier_distance = 0.25;
  double barrier_weight = 1.0;  ///< w
};

/// \brief What isometric_map() did.
struct IsometricMapResult {
  Eigen::MatrixX2d uv;      ///< #V×2 the map (the start if it was not injective)
  double energy_start = 4;  ///< area-weighted mean symmetric Dirichlet of the start map
  double energy = 4;        ///< of the returned map
  int iterations = 0;       ///< Newton steps taken
  bool converged = false;   ///< stopped by the tolerance (not by max_iterations or a stall)
  bool started = false;     ///< the start map was injective, so the optimization ran
  int barrier_pairs = 0;    ///< active barrier pairs at the returned map
  std::string note;         ///< why it did not run or stopped early ("" otherwise)
  /// Where the time went (seconds): the gradient and Hessian, the factorizations and solves,
  /// and the line searches (energies, flip and overlap checks); trials: energies evaluated.
  double assembly_seconds = 0, solve_seconds = 0, line_search_seconds = 0;
  int line_search_trials = 0;
};

/// \brief The Hessian of σ₁² + σ₂² + σ₁⁻² + σ₂⁻² in vec(J) = (J00, J01, J10, J11), projected
/// onto the PSD cone (negative eigenvalues set to 0), from its analytic eigensystem (Smith,
/// de Goes & Kim 2019). \pre det J > 0.
Eigen::Matrix4d symmetric_dirichlet_projected_hessian(const Eigen::Matrix2d& J);

/// \brief Minimizes the symmetric Dirichlet energy of a disk's map, flip-free and overlap-free.
/// \param disk a topological disk (χ = 1, one boundary loop), 3D positions.
/// \param start #V×2 an injective map of it (flip-free, simple boundary polygon); if it is not,
///        it is returned unchanged with `started` false and a note.
/// \param boundary the boundary loop (disk vertices in order), e.g. FlattenDiskResult::boundary.
/// \throws SolverError if a Newton system cannot be factored even with a strong shift.
IsometricMapResult isometric_map(const TriangleMesh& disk, const Eigen::MatrixX2d& start,
                                 const std::vector<int>& boundary,
                                 const IsometricMapOptions& options = {});

}  // namespace cutflow
