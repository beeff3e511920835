#pragma once
/// \file remesh.h
/// \brief Preprocessing of the input triangulation (paper Sec. 6.1): isotropic remeshing to a
/// uniform edge length, and local refinement until the integrated face curvature is bounded.

#include "cutflow/core/types.h"
#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief Options of remesh_isotropic.
struct RemeshOptions {
  double target_factor = 1.0;    ///< target edge length = target_factor × mean input edge length
  int iterations = 3;            ///< split/collapse/flip/relax/project rounds
  bool protect_boundary = true;  ///< boundary vertices stay put (boundary edges only split)
};

/// \brief What remesh_isotropic did.
struct RemeshResult {
  Mesh mesh;                      ///< the remeshed surface (no garbage)
  double target_edge_length = 0;  ///< in input units
  long vertices_before = 0, faces_before = 0;
  long vertices_after = 0, faces_after = 0;
  double mean_edge_before = 0, mean_edge_after = 0;
};

/// \brief CGAL isotropic remeshing of `mesh` to target_factor × its mean edge length.
/// Boundary edges are constrained: first split to at most 4/3 of the target (the remesher's own
/// split threshold) so the boundary geometry is kept exactly, then protected.
/// \throws ArgumentError if target_factor or iterations are not positive.
RemeshResult remesh_isotropic(const Mesh& mesh, const RemeshOptions& options = {});

/// \brief Options of refine_curvature.
struct CurvatureRefineOptions {
  double bound = 0.1;  ///< target: |Θ_ijk| < bound for every face (radians, scale-free)
  /// Never grow beyond this many faces; 0 means max(4 × input faces, 50000).
  long max_faces = 0;
  int max_rounds = 200;  ///< rounds of independent edge splits
};

/// \brief What refine_curvature did.
struct CurvatureRefineResult {
  TriangleMesh mesh;
  long faces_before = 0, faces_after = 0;
  double max_abs_curvature_before = 0, max_abs_curvature_after = 0;
  int rounds = 0;
  long splits = 0;
  bool cap_hit = false;    ///< stopped by max_faces (or max_rounds) before reaching the bound
  bool converged = false;  ///< every face is below the bound
};

/// \brief Splits edges at their midpoints until every face's integrated curvature |Θ_ijk|
/// (face_gaussian_curvature) is below options.bound, or the face cap is reached.
/// \note The positions of old vertices never move and new vertices lie on straight edges, so the
///       surface (and its curvature, concentrated at the old vertices) is unchanged; only the
///       corner angles at curved vertices, and thus each face's share, get smaller. Hence each
///       offending face is split across the edge opposite its most curved corner.
/// \throws ArgumentError if bound is not positive.
CurvatureRefineResult refine_curvature(const TriangleMesh& tm,
                                       const CurvatureRefineOptions& options = {});

}  // namespace cutflow
