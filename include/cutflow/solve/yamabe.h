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
///    it is positive where the side needs to shrink along the cut (the rim of a positively curved
///    cap).

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <array>

namespace cutflow {

/// \brief What every iteration's Yamabe solve reuses from the parent mesh (computed once per run):
/// its faces and their cotangents and areas (a cut mesh copies those of its unsplit faces), its
/// boundary and its components (a cut mesh has the parent's: cut vertices lie on parent faces).
struct YamabeParent {
  explicit YamabeParent(const TriangleMesh& parent);
  Eigen::MatrixX3i F;          ///< the parent's faces
  FaceOperators faces;         ///< face_operators(parent)
  std::vector<char> boundary;  ///< per parent vertex: on the mesh boundary
  std::vector<int> component;  ///< per parent vertex: connected component
  int num_components = 0;
};

/// \brief Scale factors and Neumann data of one cut.
struct YamabeResult {
  Eigen::VectorXd u;                         ///< per cut-mesh vertex; 0 on cut and boundary
  std::array<Eigen::VectorXd, 2> v;          ///< per crossing k, side s: v_k^s (integrated)
  std::array<double, 2> dirichlet_energy{};  ///< ∫|∇u|² over each side
  std::array<double, 2> hencky_energy{};     ///< ∫u² over each side (vertex-lumped)
  int uncut_closed_components = 0;           ///< components with no Dirichlet vertex (u = 0)
  std::vector<char> fixed;                   ///< per cut-mesh vertex: Dirichlet (cut/boundary)
  FaceOperators faces;                       ///< cotangents and areas of the cut mesh's faces

  double total_dirichlet_energy() const { return dirichlet_energy[0] + dirichlet_energy[1]; }
};

/// \brief The Yamabe problem's Dirichlet set on a cut mesh: every cut vertex (index ≥
/// num_parent_vertices) and the mesh's own boundary. A component reaching neither is a closed
/// surface the cut misses: it cannot be flattened, so it is pinned too (u = 0) and counted.
/// \param uncut_closed_components receives the number of pinned components
std::vector<char> yamabe_dirichlet_set(const TriangleMesh& tm, int num_parent_vertices,
                                       int* uncut_closed_components);
/// \brief The same set from the parent's cached boundary and components, in one pass over the
/// faces (no sorting, no union–find).
/// \param face_parent per cut-mesh face: its parent face
/// \param fix_boundary false leaves the mesh boundary free (the velocity extension's set: cut
///        vertices, and every vertex of a component the cut misses)
std::vector<char> yamabe_dirichlet_set(const TriangleMesh& tm, int num_parent_vertices,
                                       const std::vector<int>& face_parent,
                                       const YamabeParent& parent, int* uncut_closed_components,
                                       bool fix_boundary = true);

/// \brief Solves the Yamabe equation on both sides of `cut`.
/// \param parent_face_curvature #F_parent pointwise curvature K_f
/// \param solver receives the factorization of L_II (reusable by the caller for more solves
///        with the same Dirichlet set, e.g. the harmonic extension on a closed mesh). If
///        solver.set_parent() was called with the parent of `cut`, L_II is factored by blocks
///        (every cut vertex is fixed here, see dirichlet_solver.h); otherwise as one matrix.
/// \throws SolverError on a failed factorization or non-finite values.
YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver);
/// \brief solve_yamabe() reusing the parent's cached geometry and topology (the flows' path):
/// only the split faces' cotangents are computed, and L is assembled straight into the solver.
YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver, const YamabeParent& parent);

/// \brief Per side s and crossing k: (L^s_a x)_k, the row of the side's (weighted) cotan
/// stiffness matrix at a cut vertex applied to x.
/// \param a per cut-mesh vertex weights (edge weight (a_i + a_j)/2); empty means a ≡ 1
std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut, const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a = {});
/// \brief The same with the cut mesh's cotangents given (corner_cotans(cut.tm)).
std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut,
                                                     const Eigen::MatrixX3d& cot,
                                                     const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a = {});

/// \brief Integrated outward normal derivatives v_k^s of x with ∇·∇x = source, where `face_source`
/// holds the source integrated per cut-mesh face: v = L^s x + W_F^s source.
/// \param cot corner_cotans(cut.tm)
std::array<Eigen::VectorXd, 2> cut_normal_derivatives(const CutMesh& cut,
                                                      const Eigen::MatrixX3d& cot,
                                                      const Eigen::VectorXd& x,
                                                      const Eigen::VectorXd& face_source);

}  // namespace cutflow
