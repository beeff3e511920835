#pragma once
/// \file linear_solver.h
/// \brief A sparse symmetric positive-definite solver: CHOLMOD supernodal Cholesky when available,
/// Eigen's SimplicialLDLT otherwise. The symbolic analysis is kept and reused by every numeric
/// factorization of a matrix with the same sparsity pattern.

#include "cutflow/core/eigen_types.h"

#include <vector>

#include <memory>
#include <string>

namespace cutflow {

enum class SolverBackend { Auto, Cholmod, EigenLDLT };

/// \brief Process-wide counts of the work done by every PositiveDefiniteSolver (for benchmarks
/// and tests of the reuse of symbolic analyses).
struct SolverStatistics {
  long analyses = 0;        ///< symbolic analyses (explicit, or forced by a changed pattern)
  long factorizations = 0;  ///< numeric factorizations
  long solves = 0;          ///< solve() calls (any number of columns)
  double factorization_seconds = 0;  ///< wall time spent in numeric factorizations
  /// Thread CPU time summed over every thread (steady on a loaded machine, and parallel work is
  /// counted once per thread): in analyze() (ordering and symbolic factorization), in numeric
  /// factorizations, and in solve().
  double analysis_cpu_seconds = 0;
  double factorization_cpu_seconds = 0;
  double solve_cpu_seconds = 0;
};

/// Thread CPU time of the calling thread in nanoseconds (CLOCK_THREAD_CPUTIME_ID): steady on a
/// loaded machine, for the solvers' CPU counters.
long long thread_cpu_ns();

class PositiveDefiniteSolver {
 public:
  /// \param backend Auto picks CHOLMOD when cutflow was built with it.
  /// \throws SolverError if Cholmod is requested but not built in.
  explicit PositiveDefiniteSolver(SolverBackend backend = SolverBackend::Auto);
  ~PositiveDefiniteSolver();
  PositiveDefiniteSolver(PositiveDefiniteSolver&&) noexcept;
  PositiveDefiniteSolver& operator=(PositiveDefiniteSolver&&) noexcept;

  /// \brief Symbolic analysis (ordering, elimination tree) of the pattern of `A` (lower triangle
  /// read).
  void analyze(const SparseMatrix& A);
  /// \brief analyze() with a given fill-reducing order (order[k] = the row eliminated k-th),
  /// skipping the ordering step (CHOLMOD; the Eigen backend orders by itself).
  /// \pre order is a permutation of [0, #rows).
  void analyze(const SparseMatrix& A, const std::vector<int>& order);
  /// \brief The fill-reducing order of the last CHOLMOD analysis (empty with the Eigen backend
  /// or before an analysis).
  std::vector<int> order() const;
  /// \brief Takes a copy of `analyzed`'s symbolic analysis (CHOLMOD only), so that factorize()
  /// of a matrix with that pattern is numeric only. `analyzed` should be analyzed but not
  /// factored (a factored one is copied with its numbers, which costs memory).
  /// \returns false, changing nothing, when there is no CHOLMOD analysis to adopt (the next
  ///          factorize() then analyzes by itself).
  bool adopt_analysis(const PositiveDefiniteSolver& analyzed);
  /// \brief Numeric factorization; reuses the last analysis (analyzes first if there is none).
  /// \note Reuse needs `A` to have the pattern given to analyze(); a matrix with another pattern
  ///       is analyzed again (correct, but it costs the symbolic analysis).
  /// \throws SolverError if `A` is not positive definite or has non-finite entries.
  void factorize(const SparseMatrix& A);
  /// \brief analyze() then factorize().
  void compute(const SparseMatrix& A);
  /// \brief Solves A x = b for every column of b.
  /// \throws SolverError if nothing is factored, b is non-finite, or x is non-finite.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

  SolverBackend backend() const;  ///< the backend actually in use (never Auto)
  int rows() const;               ///< size of the factored matrix, 0 if none
  /// \brief Whether cutflow was built with CHOLMOD.
  static bool has_cholmod();
  /// \brief Counts since the start of the process (thread-safe).
  static SolverStatistics statistics();
  /// \brief Set a context string ("yamabe", "length step", …) used in error messages.
  void set_context(std::string context);
  /// \brief With CHOLMOD, the next analyze() chooses a simplicial (LDLᵀ, column by column)
  /// instead of a supernodal factorization. Supernodal LLᵀ spends its time in one BLAS call per
  /// supernode, and on a mesh Laplacian of a few thousand rows those calls' overhead dominates:
  /// measured on kitten blocks (thread CPU, one thread) simplicial is 7× faster at 500 rows, 3×
  /// at 2000, 1.3× at 8000, even at 12000 and 1.8× slower at 53000. The Eigen backend is
  /// simplicial anyway.
  void set_simplicial(bool simplicial);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// \brief While alive, the numeric factorizations of every PositiveDefiniteSolver, on any thread,
/// count their wall time as a whole: the scope's duration is added to
/// SolverStatistics::factorization_seconds once, instead of each factorization's own time (which
/// would count twice when they run in parallel).
class FactorizationPhase {
 public:
  FactorizationPhase();
  ~FactorizationPhase();
  FactorizationPhase(const FactorizationPhase&) = delete;
  FactorizationPhase& operator=(const FactorizationPhase&) = delete;

 private:
  long long start_ns_;
};

/// \brief Threads of the BLAS under CHOLMOD's supernodal factorization (OpenBLAS), process-wide.
/// Default 1: outputs are then byte-identical on every machine; more threads factor faster on
/// large meshes but change the last bits of the results with the thread count.
void set_solver_threads(int threads);
int solver_threads();

/// \brief Principal submatrix A(idx, idx) for the index list `idx` (sorted or not).
SparseMatrix principal_submatrix(const SparseMatrix& A, const std::vector<int>& idx);

}  // namespace cutflow
