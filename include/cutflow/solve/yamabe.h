#pragma once
/// \file yamabe.h
/// \brief The Yamabe equation on both sides of a cut (paper Sec. 3.2 and 5.5, Eq. 28).
///
/// Sign conventions (derived in yamabe.cpp and proved by test/solve/test_yamabe.cpp):
///  - Δ is the positive semidefinite Laplacian, so Δu = −K means ∇·∇u = K: on a sphere cap u ≤ 0
///    inside (the flattening shrinks the interior) and u = 0 on the rim.
///  - Discretely L_II u_I = −(W_F K)_I with u = 0 on the cut and on the mesh boundary.
///  - The integrated outward normal derivative at a cut vertex k of side s is
///    v_k^s = (L^s u)_k + (W_F^s K)_k, where L^s, W_F^s are assembled from the faces of side s;
///    it is positive where the side needs to shrink along the cut (the rim of a positively curved cap).

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <array>

namespace cutflow {

/// \brief Scale factors and Neumann data of one cut.
struct YamabeResult {
  Eigen::VectorXd u;                          ///< per cut-mesh vertex; 0 on cut and boundary
  std::array<Eigen::VectorXd, 2> v;           ///< per crossing k, side s: v_k^s (integrated)
  std::array<double, 2> dirichlet_energy{};   ///< ∫|∇u|² over each side
  std::array<double, 2> hencky_energy{};      ///< ∫u² over each side (vertex-lumped)
  int uncut_closed_components = 0;            ///< components with no Dirichlet vertex (u = 0)
  std::vector<char> fixed;                    ///< per cut-mesh vertex: Dirichlet (cut/boundary)

  double total_dirichlet_energy() const { return dirichlet_energy[0] + dirichlet_energy[1]; }
};

/// \brief The Yamabe problem's Dirichlet set on a cut mesh: every cut vertex (index ≥
/// num_parent_vertices) and the mesh's own boundary. A component reaching neither is a closed
/// surface the cut misses: it cannot be flattened, so it is pinned too (u = 0) and counted.
/// \param uncut_closed_components receives the number of pinned components
std::vector<char> yamabe_dirichlet_set(const TriangleMesh& tm, int num_parent_vertices,
                                       int* uncut_closed_components);

/// \brief Per cut-mesh face: integrated Gaussian curvature, the parent face's pointwise
/// curvature K_f times the sub-face area (Sec. 5.2, so curvature moves continuously with the cut).
/// \param parent_face_curvature #F_parent pointwise curvature K_f = Θ_f / 𝒜_f
Eigen::VectorXd cut_face_curvature(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature);

/// \brief Solves the Yamabe equation on both sides of `cut`.
/// \param parent_face_curvature #F_parent pointwise curvature K_f
/// \param solver receives the factorization of L_II (reusable by the caller for more solves
///        with the same Dirichlet set, e.g. the harmonic extension on a closed mesh). If
///        solver.analyze_parent() was called with the parent of `cut`, only a numeric
///        factorization is done (every cut vertex is fixed here); otherwise L_II is analyzed too.
/// \throws SolverError on a failed factorization or non-finite values.
YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver);

/// \brief Per side s and crossing k: (L^s_a x)_k, the row of the side's (weighted) cotan
/// stiffness matrix at a cut vertex applied to x.
/// \param a per cut-mesh vertex weights (edge weight (a_i + a_j)/2); empty means a ≡ 1
std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut, const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a = {});

/// \brief Integrated outward normal derivatives v_k^s of x with ∇·∇x = source, where `face_source`
/// holds the source integrated per cut-mesh face: v = L^s x + W_F^s source.
std::array<Eigen::VectorXd, 2> cut_normal_derivatives(const CutMesh& cut, const Eigen::VectorXd& x,
                                                      const Eigen::VectorXd& face_source);

}  // namespace cutflow
