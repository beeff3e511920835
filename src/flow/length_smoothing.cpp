#include "cutflow/flow/length_smoothing.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"

namespace cutflow {

LengthSmoother::LengthSmoother(const TriangleMesh& tm, double tau_alpha)
    : tau_alpha_(tau_alpha), mass_(vertex_mass_matrix(tm)) {
  CUTFLOW_CHECK(tau_alpha > 0, "length step: tau * alpha must be positive");
  solver_.set_context("length step");
  solver_.compute(SparseMatrix(mass_ + tau_alpha * cotan_laplacian(tm)));
}

Eigen::VectorXd LengthSmoother::apply(const Eigen::VectorXd& phi) const {
  return solver_.solve(Eigen::VectorXd(mass_ * phi));
}

}  // namespace cutflow
