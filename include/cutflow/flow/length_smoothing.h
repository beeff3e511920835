#pragma once
/// \file length_smoothing.h
/// \brief The implicit length step (paper Sec. 4.2 and 6.3, Eq. 29 with the mass matrix on both
/// sides): (W_V + τα_L L) φ⁺ = W_V φ̃, backward Euler for φ_t = −α_L Δφ, i.e. curve-shortening
/// of the level sets of a distance function.

#include "cutflow/solve/linear_solver.h"
#include "cutflow/geometry/triangle_mesh.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cutflow {

class LengthSmoother {
 public:
  /// \brief Factors W_V + τα L once; apply() then costs one solve.
  /// \param tau_alpha the product τ·α_L (> 0)
  LengthSmoother(const TriangleMesh& tm, double tau_alpha);
  /// \brief The same from W_V and L given, numeric factorization only when `analyzed` holds the
  /// symbolic analysis of their pattern (see PositiveDefiniteSolver::adopt_analysis).
  LengthSmoother(const SparseMatrix& mass, const SparseMatrix& laplacian, double tau_alpha,
                 const PositiveDefiniteSolver* analyzed = nullptr);
  Eigen::VectorXd apply(const Eigen::VectorXd& phi) const;
  /// \brief apply() to every column in one multi-column solve (BLAS-3 in the supernodal solve).
  Eigen::MatrixXd apply(const Eigen::MatrixXd& phi) const;
  double tau_alpha() const { return tau_alpha_; }

 private:
  double tau_alpha_;
  SparseMatrix mass_;
  PositiveDefiniteSolver solver_;
};

/// \brief Length smoothers by step size: the steps are τ·2^−k, so few distinct values occur.
/// W_V, L and the symbolic analysis of their pattern are computed once per run; each τ costs one
/// numeric factorization, and the most recently used kMaxCached are kept (a bound on memory:
/// on a million faces each factor holds hundreds of MB).
class LengthSmootherCache {
 public:
  static constexpr int kMaxCached = 4;
  /// \param tm the mesh (kept by reference; must outlive the cache)
  /// \param alpha the length weight α_L
  LengthSmootherCache(const TriangleMesh& tm, double alpha) : tm_(tm), alpha_(alpha) {}
  const LengthSmoother& at(double tau);
  /// \brief A new α_L (a length schedule): the factorizations of the old one are dropped; W_V, L
  /// and the pattern's analysis are kept.
  void set_alpha(double alpha) {
    if (alpha != alpha_) smoothers_.clear();
    alpha_ = alpha;
  }
  double alpha() const { return alpha_; }
  int size() const { return static_cast<int>(smoothers_.size()); }

 private:
  const TriangleMesh& tm_;
  double alpha_;
  SparseMatrix mass_, laplacian_;    // built on the first at()
  PositiveDefiniteSolver analyzed_;  // the pattern's analysis, never factored
  long clock_ = 0;                   // use counter for the least-recently-used eviction
  struct Entry {
    std::unique_ptr<LengthSmoother> smoother;
    long last_use = 0;
  };
  std::map<double, Entry> smoothers_;
};

/// \brief How the two-region flow chooses its step size τ (CutFlowOptions::step_control).
/// - Fixed: τ = time_step every step, σ not clipped (the paper's plain explicit scheme, Sec. 6).
/// - Adaptive: τ = time_step·2^−k, halved until the cut moves ≤ max_move mean edge lengths at the
///   95th percentile of |σ| (faster outliers clipped). The default.
/// - LineSearch: backtracking on E_total (a true objective), see CutFlow::run().
enum class StepControl { Fixed, Adaptive, LineSearch };
/// "fixed", "adaptive", "line-search".
std::string to_string(StepControl c);
/// \brief Inverse of to_string (also accepts "line_search").
/// \throws ArgumentError for any other name.
StepControl parse_step_control(const std::string& name);

/// \brief The adaptive step (shared by both flows): τ is halved from `tau_max` until
/// τ·speed ≤ max_move_length at the 95th percentile of `speeds`, at most 30 times.
double adaptive_time_step(std::vector<double> speeds, double tau_max, double max_move_length);

/// \brief The stopping test: E changed by at most tolerance·window relative over `window` steps.
bool window_converged(double E_before, double E_now, int window, double tolerance);

/// \brief The flows' stopping test (CutFlowOptions::stop_window): over the last `window` records
/// (E[0] the initial cut's E_total, rejected[i] the trials record i rejected), the lowest E_total
/// so far fell by at most tolerance·window relative, and at most the fraction `max_backtracked`
/// of those iterations backtracked (a healthy step: a run stalled by rejections has not converged).
bool stop_test_converged(const std::vector<double>& E, const std::vector<int>& rejected,
                         int window, double tolerance, double max_backtracked = 0.25);

}  // namespace cutflow
