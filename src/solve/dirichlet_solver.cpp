#include "cutflow/solve/dirichlet_solver.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>

namespace cutflow {

void DirichletSolver::analyze_parent(const TriangleMesh& parent, const std::string& context) {
  const int n0 = parent.num_vertices();
  // Lower triangle of the vertex adjacency: the diagonal and every edge of every face.
  std::vector<Triplet> t;
  t.reserve(static_cast<size_t>(n0) + 3 * static_cast<size_t>(parent.num_faces()));
  for (int i = 0; i < n0; ++i) t.emplace_back(i, i, 1.0);
  for (int f = 0; f < parent.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = parent.F(f, c), b = parent.F(f, (c + 1) % 3);
      CUTFLOW_CHECK(a >= 0 && a < n0 && b >= 0 && b < n0,
                    context + ": face index out of range in the parent mesh");
      if (a != b) t.emplace_back(std::max(a, b), std::min(a, b), 1.0);
    }
  parent_A_ = SparseMatrix(n0, n0);
  parent_A_.setFromTriplets(t.begin(), t.end());
  parent_A_.makeCompressed();
  parent_n_ = n0;
  solver_.set_context(context);
  solver_.analyze(parent_A_);  // the one symbolic analysis; factor() only factors numerically
  factored_ = false;
  use_parent_ = false;
}

// Assembles L restricted to the parent vertices into the analyzed pattern straight from the
// faces' cotangents, without forming L: each face adds its stiffness ½cot(θ_k) on edge (i, j) to
// the pattern (free–free couplings and diagonals) or to L_IB (free–fixed, rows: free parent
// vertices); fixed parent vertices get identity rows. Returns false, leaving the solver
// unchanged, when L does not fit (a free cut vertex, a coupling that is not a parent edge).
bool DirichletSolver::assemble_parent_from_faces(const TriangleMesh& tm, const Eigen::MatrixX3d& cot,
                                                 const std::vector<char>& fixed) {
  const int n0 = parent_n_, n = tm.num_vertices();
  if (n0 < 0 || n < n0) return false;
  for (int i = n0; i < n; ++i)
    if (!fixed[i]) return false;
  const auto* outer = parent_A_.outerIndexPtr();
  const auto* inner = parent_A_.innerIndexPtr();
  std::vector<double> values(static_cast<size_t>(parent_A_.nonZeros()), 0.0);
  for (int j = 0; j < n0; ++j)
    if (fixed[j]) values[outer[j]] = 1.0;  // the lower column j starts at its diagonal
  std::vector<Triplet> ib;
  for (int f = 0; f < tm.num_faces(); ++f) {
    if (cot(f, 0) == 0.0 && cot(f, 1) == 0.0 && cot(f, 2) == 0.0) continue;  // degenerate face
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, (k + 1) % 3), j = tm.F(f, (k + 2) % 3);
      const double w = 0.5 * cot(f, k);
      const bool free_i = !fixed[i], free_j = !fixed[j];  // free implies a parent vertex
      if (free_i) values[outer[i]] += w;
      if (free_j) values[outer[j]] += w;
      if (free_i && free_j) {
        const int lo = std::min(i, j), hi = std::max(i, j);
        const auto* first = inner + outer[lo];
        const auto* last = inner + outer[lo + 1];
        const auto* pos = std::lower_bound(first, last, hi);
        if (pos == last || *pos != hi) return false;
        values[pos - inner] -= w;
      } else if (free_i) {
        ib.emplace_back(i, j, -w);
      } else if (free_j) {
        ib.emplace_back(j, i, -w);
      }
    }
  }
  std::copy(values.begin(), values.end(), parent_A_.valuePtr());
  L_IB_ = SparseMatrix(n0, n);
  L_IB_.setFromTriplets(ib.begin(), ib.end());
  return true;
}

void DirichletSolver::factor_general(const SparseMatrix& L, const std::vector<char>& fixed) {
  const int n = static_cast<int>(L.rows());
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
  // compute() analyzes again: L_II's pattern is not the one analyze_parent() saw, if any.
  if (m > 0) solver_.compute(LII);
}

// What both factor() paths do first: validate and record the Dirichlet set.
void DirichletSolver::begin_factor(int n, const std::vector<char>& fixed,
                                   const std::string& context) {
  if (static_cast<int>(fixed.size()) != n) throw Error(context + ": fixed mask has wrong size");
  factored_ = false;
  fixed_ = fixed;
  num_interior_ = static_cast<int>(std::count(fixed.begin(), fixed.end(), char(0)));
  solver_.set_context(context);
}

void DirichletSolver::factor(const SparseMatrix& L, const std::vector<char>& fixed,
                             const std::string& context) {
  CUTFLOW_CHECK(L.rows() == L.cols(), context + ": matrix is not square");
  begin_factor(static_cast<int>(L.rows()), fixed, context);
  // The general path replaces any parent analysis; analyze_parent() is needed to return to it.
  use_parent_ = false;
  factor_general(L, fixed);
  factored_ = true;
}

void DirichletSolver::factor(const TriangleMesh& tm, const FaceOperators& faces,
                             const std::vector<char>& fixed, const std::string& context) {
  CUTFLOW_CHECK(faces.cotan.rows() == tm.num_faces(),
                context + ": face cotangents do not match the mesh");
  begin_factor(tm.num_vertices(), fixed, context);
  use_parent_ = assemble_parent_from_faces(tm, faces.cotan, fixed);
  if (use_parent_) solver_.factorize(parent_A_);  // same pattern as analyzed: numeric only
  else factor_general(cotan_laplacian(tm, faces), fixed);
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
  if (use_parent_) {
    const int n0 = parent_n_;
    Eigen::MatrixXd rhs = -(L_IB_ * gB);  // n₀×k, zero on fixed rows
    for (int i = 0; i < n0; ++i) {
      if (fixed_[i]) rhs.row(i) = gB.row(i);  // identity row: x_i = g_i
      else rhs.row(i) += f.row(i);
    }
    const Eigen::MatrixXd xP = solver_.solve(rhs);
    for (int i = 0; i < n0; ++i)
      if (!fixed_[i]) x.row(i) = xP.row(i);
    return x;
  }
  const int m = static_cast<int>(interior_.size());
  if (m == 0) return x;
  Eigen::MatrixXd rhs = -(L_IB_ * gB);
  for (int r = 0; r < m; ++r) rhs.row(r) += f.row(interior_[r]);
  const Eigen::MatrixXd xI = solver_.solve(rhs);
  for (int r = 0; r < m; ++r) x.row(interior_[r]) = xI.row(r);
  return x;
}

}  // namespace cutflow
