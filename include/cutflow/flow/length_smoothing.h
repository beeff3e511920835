#pragma once
/// \file length_smoothing.h
/// \brief The implicit length step (paper Sec. 4.2 and 6.3, Eq. 29 with the mass matrix on both
/// sides): (W_V + τα_L L) φ⁺ = W_V φ̃, backward Euler for φ_t = −α_L Δφ, i.e. curve-shortening
/// of the level sets of a distance function.

#include "cutflow/solve/linear_solver.h"
#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

class LengthSmoother {
 public:
  /// \brief Factors W_V + τα L once; apply() then costs one solve.
  /// \param tau_alpha the product τ·α_L (> 0)
  LengthSmoother(const TriangleMesh& tm, double tau_alpha);
  Eigen::VectorXd apply(const Eigen::VectorXd& phi) const;
  double tau_alpha() const { return tau_alpha_; }

 private:
  double tau_alpha_;
  SparseMatrix mass_;
  PositiveDefiniteSolver solver_;
};

}  // namespace cutflow
