#pragma once
/// \file operators.h
/// \brief Discrete geometry of a triangle mesh (paper Sec. 5.1 and 5.3): lengths, angles, areas,
/// the cotan Laplacian and the mass matrices.
///
/// Robustness contract: no NaN or infinity leaves this layer. Degenerate triangles (zero area,
/// repeated vertices) contribute zero area and zero cotan weight; cotangents are clamped to
/// ±kMaxCotan so that needle triangles cannot produce unbounded weights.

#include "cutflow/geometry/triangle_mesh.h"

#include <vector>

namespace cutflow {

/// Largest magnitude a cotangent weight may take (an angle of about 1e-6 rad).
constexpr double kMaxCotan = 1e6;

/// \brief #F×3 edge lengths; entry (f, k) is the length of the edge opposite corner k of face f.
Eigen::MatrixX3d face_edge_lengths(const TriangleMesh& tm);

/// \brief #F×3 interior angles θ (radians); entry (f, k) is the angle at corner k of face f.
/// Degenerate faces get angles that still sum to π (π at the widest corner, 0 elsewhere).
Eigen::MatrixX3d corner_angles(const TriangleMesh& tm);

/// \brief #F face areas 𝒜_ijk (Heron's formula in its stable form; 0 for degenerate faces).
Eigen::VectorXd face_areas(const TriangleMesh& tm);

/// \brief #V barycentric dual areas 𝒜_i = Σ 𝒜_ijk / 3 (Sec. 5.1).
Eigen::VectorXd vertex_dual_areas(const TriangleMesh& tm);

/// \brief #F×3 cotangents; entry (f, k) is cot of the angle at corner k, clamped to ±kMaxCotan.
/// \note Clamping scales the three cotangents of a face by one common factor (so the face's
///       stiffness stays PSD); degenerate faces get three zeros.
Eigen::MatrixX3d corner_cotans(const TriangleMesh& tm);

/// \brief What the Laplacian and the lumped mass need per face, computed in one pass.
struct FaceOperators {
  Eigen::MatrixX3d cotan;  ///< #F×3, as corner_cotans()
  Eigen::VectorXd area;    ///< #F, as face_areas()
};

/// \brief corner_cotans() and face_areas() together (the angles are not computed: cheaper).
FaceOperators face_operators(const TriangleMesh& tm);

/// \brief face_operators() of a refinement of `parent` whose faces know their parent face: a face
/// with the same three corners as its parent face copies the parent's values, the others are
/// computed. Identical to face_operators(refined) when the refinement keeps the parent's vertex
/// positions and indices (a cut mesh does), at the cost of the split faces only.
/// \param face_parent #F(refined) parent face per face
/// \param parent_F the parent's faces
/// \param parent_faces face_operators(parent)
FaceOperators refined_face_operators(const TriangleMesh& refined,
                                     const std::vector<int>& face_parent,
                                     const Eigen::MatrixX3i& parent_F,
                                     const FaceOperators& parent_faces);

/// \brief The cotan Laplacian L, #V×#V (Eq. 25).
/// \note L is symmetric POSITIVE semidefinite: L_ij = −½ Σ cot θ_k^{ij} (i≠j), L_ii = −Σ_j L_ij.
///       With this sign, uᵀLu = ∫|∇u|² for piecewise linear u, and L·1 = 0.
SparseMatrix cotan_laplacian(const TriangleMesh& tm);

/// \brief cotan_laplacian() from precomputed face_operators(tm) (same matrix, no geometry work).
SparseMatrix cotan_laplacian(const TriangleMesh& tm, const FaceOperators& faces);

/// \brief L_a x computed face by face from precomputed cotangents, without forming L_a
/// (edge weights (a_i + a_j)/2, the convention of cotan_laplacian(tm, a)).
Eigen::VectorXd weighted_laplacian_times(const TriangleMesh& tm, const Eigen::MatrixX3d& cot,
                                         const Eigen::VectorXd& a, const Eigen::VectorXd& x);

/// \brief vertex_dual_areas() from precomputed face areas.
Eigen::VectorXd vertex_dual_areas(const TriangleMesh& tm, const FaceOperators& faces);

/// \brief The inhomogeneous Laplacian L_a for Δ_a = −∇·a∇: cotans scaled by (a_i + a_j)/2.
/// \param a #V positive vertex weights.
SparseMatrix cotan_laplacian(const TriangleMesh& tm, const Eigen::VectorXd& a);

/// \brief Diagonal vertex mass matrix W_V, (W_V)_ii = 𝒜_i.
SparseMatrix vertex_mass_matrix(const TriangleMesh& tm);

/// \brief Rectangular #V×#F face mass matrix W_F, (W_F)_{i,ijk} = 𝒜_ijk / 3.
SparseMatrix face_mass_matrix(const TriangleMesh& tm);

/// \brief Mean edge length over all edges (each interior edge counted once).
double mean_edge_length(const TriangleMesh& tm);

/// \brief #F aspect ratios (longest edge over shortest altitude, ≥ 2/√3; +inf-free: degenerate
/// faces get kMaxCotan).
Eigen::VectorXd face_aspect_ratios(const TriangleMesh& tm);
/// \brief face_aspect_ratios() of one face (no validation: f and its indices must be valid).
double face_aspect_ratio(const TriangleMesh& tm, int f);

}  // namespace cutflow
