#pragma once
/// \file multi_yamabe.h
/// \brief The Yamabe problem (Eq. 28) on every patch of an N-region cut at once, and the
/// per-region Neumann data the shape derivative needs.

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/dirichlet_solver.h"
#include "cutflow/solve/yamabe.h"

#include <vector>

namespace cutflow {

/// \brief Scale factors and Neumann data of an N-region cut.
struct MultiYamabeResult {
  Eigen::VectorXd u;                 ///< per cut-mesh vertex; 0 on the cut and mesh boundary
  Eigen::MatrixXd v;                 ///< #cut-vertices × N integrated outward ∂u/∂n per region
  Eigen::VectorXd dirichlet_energy;  ///< N: ∫|∇u|² over each region
  Eigen::VectorXd hencky_energy;     ///< N: ∫u² over each region (vertex-lumped)
  int uncut_closed_components = 0;   ///< components with no Dirichlet vertex (pinned, u = 0)
  std::vector<char> fixed;           ///< per cut-mesh vertex: Dirichlet
  FaceOperators faces;               ///< cotangents and areas of the cut mesh's faces
};

/// \brief Solves L_II u_I = −(W_F K)_I on the cut mesh (sign conventions of yamabe.h) and the
/// Neumann data v_{c,k} = (L^k u)_c + (W_F^k K)_c from the faces of region k.
/// \param parent_face_curvature #F_parent pointwise curvature K_f
/// \param parent the cut's parent mesh, cached (only split faces' cotangents are computed)
/// \throws SolverError on a failed factorization or non-finite values.
MultiYamabeResult solve_multi_yamabe(const MultiCutMesh& cut,
                                     const Eigen::VectorXd& parent_face_curvature,
                                     DirichletSolver& solver, const YamabeParent& parent);

}  // namespace cutflow
