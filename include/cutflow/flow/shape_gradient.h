#pragma once
/// \file shape_gradient.h
/// \brief The Dirichlet shape gradient on the cut (paper Eq. 13–15 and Sec. 6.2).

#include "cutflow/solve/yamabe.h"

namespace cutflow {

/// \brief Per crossing k: σ_k = (v⁰_k/ℓ_k)² − (v¹_k/ℓ_k)², the rate dφ/dt of steepest descent
/// of E_D at the cut for a distance function φ (negative on side 0).
/// \note Derivation: moving the cut with normal speed w along ∇φ (out of side 0) changes
/// E_D at the rate ∫ w [(∂u₀/∂n₀)² − (∂u₁/∂n₁)²] ds; hence a change δφ of the level set changes
/// E_D by −∫ σ δφ/|∇φ| ds, and δφ = τσ lowers it.
Eigen::VectorXd dirichlet_shape_gradient(const CutMesh& cut, const YamabeResult& yamabe);

/// \brief 1D Laplacian smoothing along the cut (Sec. 6.2): at cut vertices of sub-triangles whose
/// aspect ratio exceeds `max_aspect`, σ is replaced by the mean of its neighbours on the cut.
Eigen::VectorXd smooth_sliver_values(const CutMesh& cut, const Eigen::VectorXd& sigma,
                                     double max_aspect);

}  // namespace cutflow
