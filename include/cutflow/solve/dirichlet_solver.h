#pragma once
/// \file dirichlet_solver.h
/// \brief Poisson problems L x = f with Dirichlet values on a vertex subset (paper Eq. 26–27):
/// factors L_II once and solves many right-hand sides, in one multi-column solve.

#include "cutflow/solve/linear_solver.h"

#include <vector>

namespace cutflow {

class DirichletSolver {
 public:
  /// \brief Factors the interior block L_II of `L` for the vertices with fixed[i] == 0.
  /// \param L #V×#V symmetric PSD matrix (cotan Laplacian); L_II must be positive definite, i.e.
  ///        every connected component must hold a fixed vertex.
  /// \throws SolverError if L_II is not positive definite.
  void factor(const SparseMatrix& L, const std::vector<char>& fixed, const std::string& context);

  /// \brief Solves L_II x_I = f_I − L_IB g_B for every column; x_B = g_B.
  /// \param f #V×k integrated sources (only interior rows are read)
  /// \param g #V×k Dirichlet values (only fixed rows are read)
  /// \returns #V×k solutions.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& f, const Eigen::MatrixXd& g) const;

  const std::vector<char>& fixed() const { return fixed_; }
  int num_interior() const { return static_cast<int>(interior_.size()); }
  bool is_factored() const { return factored_; }

 private:
  std::vector<char> fixed_;
  std::vector<int> interior_;       // interior index → vertex
  std::vector<int> interior_of_;    // vertex → interior index or −1
  SparseMatrix L_IB_;               // |I|×#V, columns of interior vertices zeroed
  PositiveDefiniteSolver solver_;
  bool factored_ = false;
};

}  // namespace cutflow
