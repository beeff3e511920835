#include "cutflow/solve/dirichlet_solver.h"

#include "cutflow/core/errors.h"

namespace cutflow {

void DirichletSolver::factor(const SparseMatrix& L, const std::vector<char>& fixed,
                             const std::string& context) {
  const int n = static_cast<int>(L.rows());
  if (static_cast<int>(fixed.size()) != n) throw Error(context + ": fixed mask has wrong size");
  fixed_ = fixed;
  interior_.clear();
  interior_of_.assign(n, -1);
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) {
      interior_of_[i] = static_cast<int>(interior_.size());
      interior_.push_back(i);
    }
  // Split L into L_II (to factor) and L_IB (to move Dirichlet data to the right-hand side).
  std::vector<Triplet> ii, ib;
  for (int col = 0; col < n; ++col)
    for (SparseMatrix::InnerIterator it(L, col); it; ++it) {
      const int r = interior_of_[it.row()];
      if (r < 0) continue;
      if (fixed[col]) ib.emplace_back(r, col, it.value());
      else ii.emplace_back(r, interior_of_[col], it.value());
    }
  const int m = static_cast<int>(interior_.size());
  SparseMatrix LII(m, m);
  LII.setFromTriplets(ii.begin(), ii.end());
  L_IB_ = SparseMatrix(m, n);
  L_IB_.setFromTriplets(ib.begin(), ib.end());
  solver_.set_context(context);
  factored_ = false;
  if (m > 0) solver_.compute(LII);
  factored_ = true;
}

Eigen::MatrixXd DirichletSolver::solve(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const {
  if (!factored_) throw SolverError("DirichletSolver::solve called before factor");
  const int n = static_cast<int>(fixed_.size());
  if (f.rows() != n || g.rows() != n || f.cols() != g.cols())
    throw SolverError("DirichletSolver::solve: right-hand side has the wrong shape");
  Eigen::MatrixXd gB = g;
  for (int i = 0; i < n; ++i)
    if (!fixed_[i]) gB.row(i).setZero();
  Eigen::MatrixXd x = gB;
  const int m = static_cast<int>(interior_.size());
  if (m == 0) return x;
  Eigen::MatrixXd rhs = -(L_IB_ * gB);
  for (int r = 0; r < m; ++r) rhs.row(r) += f.row(interior_[r]);
  const Eigen::MatrixXd xI = solver_.solve(rhs);
  for (int r = 0; r < m; ++r) x.row(interior_[r]) = xI.row(r);
  return x;
}

}  // namespace cutflow
