#pragma once
/// \file length_smoothing.h
/// \brief The implicit length step (paper Sec. 4.2 and 6.3, Eq. 29 with the mass matrix on both
/// sides): (W_V + τα_L L) φ⁺ = W_V φ̃, backward Euler for φ_t = −α_L Δφ, i.e. curve-shortening
/// of the level sets of a distance function.

#include "cutflow/geometry/triangle_mesh.h"
#include "cutflow/solve/linear_solver.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cutflow {

/// \brief Process-wide counts of the length step's work (every LengthSmoother; for benchmarks):
/// numeric factorizations of W_V + τα L and apply() calls, with their thread CPU seconds.
struct LengthStepStatistics {
  long factorizations = 0;
  long solves = 0;
  double factorization_cpu_seconds = 0;
  double solve_cpu_seconds = 0;
};
LengthStepStatistics length_step_statistics();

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

/// \brief How a per-vertex length penalty η (Sec. 7.1, E_η = ∫_γ η ds) enters the implicit length
/// step, with the weight w = α_L + η:
/// - Diagonal: the paper's Eq. 29 with α_L replaced by the diagonal D_ii = w_i,
///   (W_V + τ D L) φ⁺ = W_V φ̃, solved as the symmetric (W_V D⁻¹ + τ L) φ⁺ = W_V D⁻¹ φ̃ (both
///   sides scaled by max D). Its velocity is wκ: the paper's "shape derivative ηκ", exact only
///   where η is constant across the cut.
/// - Divergence (default): (W_V + τ L_w) φ⁺ = W_V φ̃, L_w discretizing −∇·(w∇φ) (cotans scaled
///   by the mean w of the edge's ends; where that is indefinite, each face's by the mean w of
///   its corners, which is PSD). For a distance function ∇·(w∇φ) = wΔφ + ∂w/∂n, so the
///   velocity is wκ + ∂η/∂n, the whole shape derivative of ∫_γ w ds: the cut is also pushed
///   down the penalty's gradient, not only straightened where it is high (test_vertex_penalty
///   checks both derivatives by finite differences; on spot with η = 50 on x > 0 the cut's
///   share of length there fell from 0.42 to 0.083 with it, to 0.19 with Diagonal).
/// Both equal the plain step when η is constant.
enum class PenaltyForm { Divergence, Diagonal };

/// \brief Length smoothers by step size: the steps are τ·2^−k, so few distinct values occur.
/// W_V, L and the symbolic analysis of their pattern are computed once per run; each τ costs one
/// numeric factorization, and the most recently used kMaxCached are kept (a bound on memory:
/// on a million faces each factor holds hundreds of MB).
class LengthSmootherCache {
 public:
  static constexpr int kMaxCached = 4;
  /// \param tm the mesh (kept by reference; must outlive the cache)
  /// \param alpha the length weight α_L
  /// \param penalty η ≥ 0 per vertex (Sec. 7.1; empty: none), weight w = α_L + η, see PenaltyForm
  LengthSmootherCache(const TriangleMesh& tm, double alpha, Eigen::VectorXd penalty = {},
                      PenaltyForm form = PenaltyForm::Divergence)
      : tm_(tm), alpha_(alpha), penalty_(std::move(penalty)), form_(form) {}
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
  Eigen::VectorXd penalty_;        // η per vertex, or empty
  SparseMatrix mass_, laplacian_;  // built on the first at()
  // With a penalty: W_V · max(D) D⁻¹ and max(D) = max_i (α_L + η_i) for the α_L `weighted_for_`.
  SparseMatrix weighted_mass_;
  double weight_ = 0, weighted_for_ = -1;
  PenaltyForm form_;
  SparseMatrix divergence_laplacian_;  // PenaltyForm::Divergence: L_w for α_L `divergence_for_`
  double divergence_for_ = -1;
  PositiveDefiniteSolver analyzed_;  // the pattern's analysis, never factored
  long clock_ = 0;                   // use counter for the least-recently-used eviction
  struct Entry {
    std::unique_ptr<LengthSmoother> smoother;
    long last_use = 0;
  };
  std::map<double, Entry> smoothers_;
};

}  // namespace cutflow
