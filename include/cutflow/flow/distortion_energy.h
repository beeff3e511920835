#pragma once
/// \file distortion_energy.h
/// \brief The distortion energies of Table 1 and their shape gradients, with adjoints (Sec. 3.5,
/// 5.6): Dirichlet ∫|∇u|², rescaled Dirichlet ∫a|∇u|² and Hencky ∫u².
///
/// Derivation (see distortion_energy.cpp): for a side Ω with outward normal n and ∇·∇u = K,
/// u = 0 on ∂Ω, moving ∂Ω outward with speed w changes
///   ∫|∇u|²   at the rate ∮ (∂u/∂n)² w,
///   ∫a|∇u|²  at the rate ∮ [−a(∂u/∂n)² − ∂u/∂n ∂p/∂n] w,  ∇·∇p = 2Δ_a u = −2∇·(a∇u), p|∂Ω = 0,
///   ∫u²      at the rate ∮ [−∂u/∂n ∂p/∂n] w,             ∇·∇p = 2u, p|∂Ω = 0,
/// which are Table 1's rows (Δ = −∇·∇). Each adjoint reuses the Yamabe factorization.

#include "cutflow/solve/yamabe.h"

#include <string>

namespace cutflow {

enum class DistortionEnergy { Dirichlet, RescaledDirichlet, Hencky };

std::string to_string(DistortionEnergy e);  ///< "dirichlet", "rescaled", "hencky"
/// \throws ArgumentError for an unknown name.
DistortionEnergy parse_distortion_energy(const std::string& name);

/// \brief The default length weight α_L for each energy, chosen so that the distortion and
/// length terms are of comparable size on typical shapes (∫u² is much smaller than ∫|∇u|²).
double default_length_weight(DistortionEnergy e);

struct FeatureSizeOptions {
  double r_epsilon = 1.0;   ///< r_ε: r⁰ = 1/√(|K| + 1/r_ε), unit-area units
  double smoothing = 0.02;  ///< c of the backward-Euler heat step (W_V + cL) r = W_V r⁰
};

/// \brief The rescaling a = r³ per vertex (Sec. 3.5.1 and 5.6), divided by its area-weighted
/// mean so that the rescaled energy is comparable to E_D and weights stay dimensionless.
/// \param tm the surface scaled to unit area
Eigen::VectorXd feature_size_weights(const TriangleMesh& tm,
                                     const FeatureSizeOptions& options = {});

/// \brief Values at every cut-mesh vertex: the parent's at parent vertices, linear along the
/// crossed edge at crossings.
Eigen::VectorXd interpolate_to_cut(const CutMesh& cut, const Eigen::VectorXd& parent_values);

/// \brief ∫a|∇u|² per side (or region id in face_side): Σ_faces Σ_edges ½cot·(a_i + a_j)/2·(u_i −
/// u_j)².
Eigen::VectorXd weighted_dirichlet_energy(const CutMesh& cut, const Eigen::VectorXd& u,
                                          const Eigen::VectorXd& a_cut);
/// \brief The same with the cut mesh's cotangents given (YamabeResult::faces.cotan).
Eigen::VectorXd weighted_dirichlet_energy(const CutMesh& cut, const Eigen::MatrixX3d& cot,
                                          const Eigen::VectorXd& u, const Eigen::VectorXd& a_cut);

/// \brief Per crossing: the rate dφ/dt of steepest descent of the chosen energy at the cut,
/// σ = G⁰ − G¹ with G^s the side's gradient density (side 0 is φ < 0).
/// \param yamabe the Yamabe solve of this cut (its u, v and the cut mesh's face operators)
/// \param solver the factorization of the Yamabe solve of this cut (reused for the adjoint)
/// \param a_cut rescaling at cut-mesh vertices (only read for RescaledDirichlet)
/// \param side_weight σ = w₀G⁰ − w₁G¹: {1, 0} measures side 0 only (one-sided patches)
Eigen::VectorXd distortion_shape_gradient(DistortionEnergy energy, const CutMesh& cut,
                                          const YamabeResult& yamabe, const DirichletSolver& solver,
                                          const Eigen::VectorXd& a_cut,
                                          const std::array<double, 2>& side_weight = {1.0, 1.0});

}  // namespace cutflow
