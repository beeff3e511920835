#include <string>

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/linear_solver.h"
#include "support/mesh_generators.h"

#include <doctest/doctest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

using namespace cutflow;

namespace {

// L + c·W_V on a sphere: symmetric positive definite with a Laplacian's pattern.
SparseMatrix laplacian_plus_mass(const TriangleMesh& tm, double c) {
  return SparseMatrix(cotan_laplacian(tm) + c * vertex_mass_matrix(tm));
}

std::vector<SolverBackend> available_backends() {
  std::vector<SolverBackend> b = {SolverBackend::EigenLDLT};
  if (PositiveDefiniteSolver::has_cholmod()) b.push_back(SolverBackend::Cholmod);
  return b;
}

}  // namespace

TEST_CASE("solver: backend selection") {
  PositiveDefiniteSolver automatic;
  CHECK(automatic.backend() == (PositiveDefiniteSolver::has_cholmod() ? SolverBackend::Cholmod
                                                                      : SolverBackend::EigenLDLT));
  CHECK(automatic.rows() == 0);
  CHECK(PositiveDefiniteSolver(SolverBackend::EigenLDLT).backend() == SolverBackend::EigenLDLT);
  if (!PositiveDefiniteSolver::has_cholmod())
    CHECK_THROWS_AS(PositiveDefiniteSolver(SolverBackend::Cholmod), SolverError);
}

TEST_CASE("solver: CHOLMOD and Eigen LDLT agree on a Laplacian + mass system") {
  if (!PositiveDefiniteSolver::has_cholmod()) {
    MESSAGE("built without CHOLMOD: cross-check skipped");
    return;
  }
  const TriangleMesh s = test::icosphere(4);
  const SparseMatrix A = laplacian_plus_mass(s, 1.0);
  const Eigen::MatrixXd b = test::wavy_columns(A.rows(), 3);
  PositiveDefiniteSolver chol(SolverBackend::Cholmod), ldlt(SolverBackend::EigenLDLT);
  chol.compute(A);
  ldlt.compute(A);
  const Eigen::MatrixXd x1 = chol.solve(b), x2 = ldlt.solve(b);
  // Condition number of L + M on this mesh is ~1e3, so both direct solves are accurate to
  // ~1e-13 relative; 1e-10 leaves margin yet catches a wrong triangle or a wrong permutation.
  CHECK((x1 - x2).norm() <= 1e-10 * x2.norm());
  CHECK((A * x1 - b).norm() <= 1e-10 * b.norm());
  CHECK(chol.rows() == A.rows());
}

TEST_CASE("solver: analyze once, factorize twice on the same pattern") {
  const TriangleMesh s = test::icosphere(3);
  const SparseMatrix A1 = laplacian_plus_mass(s, 1.0);
  const SparseMatrix A2 = laplacian_plus_mass(s, 7.5);  // same pattern, other values
  REQUIRE(A1.nonZeros() == A2.nonZeros());
  const Eigen::VectorXd b = test::wavy_columns(A1.rows(), 1).col(0);
  for (SolverBackend backend : available_backends()) {
    CAPTURE(static_cast<int>(backend));
    PositiveDefiniteSolver solver(backend);
    solver.set_context("test");
    solver.analyze(A1);
    solver.factorize(A1);
    const Eigen::VectorXd x1 = solver.solve(b);
    solver.factorize(A2);
    const Eigen::VectorXd x2 = solver.solve(b);
    // Backward errors of a stable Cholesky solve: ~1e-15·cond; 1e-10 is a wide margin.
    CHECK((A1 * x1 - b).norm() <= 1e-10 * b.norm());
    CHECK((A2 * x2 - b).norm() <= 1e-10 * b.norm());
    CHECK((x1 - x2).norm() > 1e-3 * x1.norm());  // really a different matrix was used

    // A matrix with another pattern (a principal submatrix) is re-analyzed, still correct.
    std::vector<int> idx;
    for (int i = 0; i < A1.rows(); i += 2) idx.push_back(i);
    const SparseMatrix S = principal_submatrix(A1, idx);
    solver.factorize(S);
    const Eigen::VectorXd bs = Eigen::VectorXd::Ones(S.rows());
    CHECK((S * solver.solve(bs) - bs).norm() <= 1e-10 * bs.norm());
    CHECK(solver.rows() == S.rows());
  }
}

TEST_CASE("solver: analysis with a given fill-reducing order") {
  const TriangleMesh s = test::icosphere(4);
  const SparseMatrix A = laplacian_plus_mass(s, 1.0);
  const int n = static_cast<int>(A.rows());
  const Eigen::MatrixXd b = test::wavy_columns(n, 2);
  for (SolverBackend backend : available_backends()) {
    CAPTURE(static_cast<int>(backend));
    PositiveDefiniteSolver own(backend), given(backend);
    own.compute(A);
    const std::vector<int> order = own.order();
    if (backend == SolverBackend::Cholmod) {
      REQUIRE(static_cast<int>(order.size()) == n);
      std::vector<int> sorted = order;
      std::sort(sorted.begin(), sorted.end());
      for (int i = 0; i < n; ++i) REQUIRE(sorted[i] == i);  // a permutation
    } else {
      CHECK(order.empty());
    }
    // The natural order (no fill reduction) still factors correctly, just with more fill.
    std::vector<int> natural(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) natural[i] = i;
    given.analyze(A, natural);
    given.factorize(A);
    const Eigen::MatrixXd x = given.solve(b);
    CHECK((x - own.solve(b)).norm() <= 1e-10 * x.norm());
    CHECK((A * x - b).norm() <= 1e-10 * b.norm());
  }
  PositiveDefiniteSolver bad;
  CHECK_THROWS_AS(bad.analyze(A, std::vector<int>(3, 0)), InvalidInputError);
}

TEST_CASE("solver: failures throw SolverError") {
  const TriangleMesh s = test::icosphere(2);
  const SparseMatrix A = laplacian_plus_mass(s, 1.0);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(A.rows());
  for (SolverBackend backend : available_backends()) {
    CAPTURE(static_cast<int>(backend));
    PositiveDefiniteSolver solver(backend);
    solver.set_context("failure test");
    CHECK_THROWS_AS(solver.solve(b), SolverError);  // nothing factored yet

    // Negative definite: L + M with the sign flipped.
    const SparseMatrix neg = -A;
    CHECK_THROWS_AS(solver.compute(neg), SolverError);
    // Indefinite: L − λ M with λ beyond the first nonzero eigenvalue of the sphere (2).
    const SparseMatrix indef = SparseMatrix(cotan_laplacian(s) - 3.0 * vertex_mass_matrix(s));
    CHECK_THROWS_AS(solver.compute(indef), SolverError);
    // The error message names the context and the size.
    try {
      solver.compute(neg);
    } catch (const SolverError& e) {
      const std::string what = e.what();
      CHECK(what.find("failure test") != std::string::npos);
      CHECK(what.find(std::to_string(A.rows())) != std::string::npos);
    }

    // Non-finite matrix entry.
    SparseMatrix nan_matrix = A;
    nan_matrix.coeffRef(3, 3) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(solver.compute(nan_matrix), SolverError);

    // After a failure a good matrix factors again; then bad right-hand sides throw.
    solver.compute(A);
    Eigen::VectorXd bad = b;
    bad[5] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(solver.solve(bad), SolverError);
    bad[5] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(solver.solve(bad), SolverError);
    CHECK_THROWS_AS(solver.solve(Eigen::VectorXd(Eigen::VectorXd::Ones(A.rows() + 1))),
                    SolverError);
    CHECK_NOTHROW(solver.solve(b));
  }
}

TEST_CASE("solver: move keeps the factorization") {
  const SparseMatrix A = laplacian_plus_mass(test::icosphere(1), 1.0);
  PositiveDefiniteSolver a;
  a.compute(A);
  PositiveDefiniteSolver b(std::move(a));
  const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(A.rows());
  CHECK((A * b.solve(rhs) - rhs).norm() <= 1e-10 * rhs.norm());  // stable solve, see above
  PositiveDefiniteSolver c(SolverBackend::EigenLDLT);
  c = std::move(b);
  CHECK(c.rows() == A.rows());
}

TEST_CASE("principal_submatrix: matches dense indexing, any order") {
  const SparseMatrix A = laplacian_plus_mass(test::icosphere(1), 2.0);
  const Eigen::MatrixXd D(A);
  const std::vector<int> idx = {7, 2, 30, 0, 11, 41};
  const SparseMatrix S = principal_submatrix(A, idx);
  REQUIRE(S.rows() == 6);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) CHECK(S.coeff(r, c) == D(idx[r], idx[c]));  // copies: exact
  CHECK(principal_submatrix(A, {}).rows() == 0);
  CHECK_THROWS_AS(principal_submatrix(A, {1, 1}), InvalidInputError);
  CHECK_THROWS_AS(principal_submatrix(A, {-1}), InvalidInputError);
  CHECK_THROWS_AS(principal_submatrix(A, {static_cast<int>(A.rows())}), InvalidInputError);
}
