#include "cutflow/flow/length_smoothing.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace cutflow {

namespace {

std::atomic<long> g_factorizations{0}, g_solves{0};
std::atomic<long long> g_factorization_cpu_ns{0}, g_solve_cpu_ns{0};

// Counts one unit of work and its thread CPU time.
struct Counted {
  std::atomic<long long>& sum;
  long long start = thread_cpu_ns();
  Counted(std::atomic<long>& count, std::atomic<long long>& s) : sum(s) { ++count; }
  ~Counted() { sum += thread_cpu_ns() - start; }
};

// −∇·(w∇) with w constant on each face (the mean of its corners'): Σ_f w_f L_f, each face's
// stiffness L_f PSD, so W_V + τ L_w is positive definite for any τ. Weighting each edge by the
// mean of its ends (the default: on decimated_knight hidden from a camera it kept the distortion
// at 1.01x the free run's, against 1.29x with face weights) is not PSD where cotangents are
// negative: with η ≫ α_L (--hide-from --max-distortion, Hencky, normals:8) CHOLMOD refused the
// length step (issue 19). Then the face weights are used. w_f ≥ 1e-12 max w keeps every face in
// the pattern the analysis was made for.
SparseMatrix face_weighted_laplacian(const TriangleMesh& tm, const Eigen::VectorXd& w) {
  FaceOperators faces = face_operators(tm);
  const double floor = 1e-12 * std::max(w.maxCoeff(), 0.0);
  for (int f = 0; f < tm.num_faces(); ++f)
    faces.cotan.row(f) *= std::max((w[tm.F(f, 0)] + w[tm.F(f, 1)] + w[tm.F(f, 2)]) / 3.0, floor);
  return cotan_laplacian(tm, faces);
}

}  // namespace

LengthStepStatistics length_step_statistics() {
  LengthStepStatistics s;
  s.factorizations = g_factorizations.load();
  s.solves = g_solves.load();
  s.factorization_cpu_seconds = 1e-9 * static_cast<double>(g_factorization_cpu_ns.load());
  s.solve_cpu_seconds = 1e-9 * static_cast<double>(g_solve_cpu_ns.load());
  return s;
}

LengthSmoother::LengthSmoother(const TriangleMesh& tm, double tau_alpha)
    : LengthSmoother(vertex_mass_matrix(tm), cotan_laplacian(tm), tau_alpha) {}

LengthSmoother::LengthSmoother(const SparseMatrix& mass, const SparseMatrix& laplacian,
                               double tau_alpha, const PositiveDefiniteSolver* analyzed)
    : tau_alpha_(tau_alpha), mass_(mass) {
  CUTFLOW_CHECK(tau_alpha > 0, "length step: tau * alpha must be positive");
  solver_.set_context("length step");
  if (analyzed) solver_.adopt_analysis(*analyzed);
  const Counted counted(g_factorizations, g_factorization_cpu_ns);
  solver_.factorize(SparseMatrix(mass_ + tau_alpha * laplacian));  // analyzes if not adopted
}

Eigen::VectorXd LengthSmoother::apply(const Eigen::VectorXd& phi) const {
  const Counted counted(g_solves, g_solve_cpu_ns);
  return solver_.solve(Eigen::VectorXd(mass_ * phi));
}

Eigen::MatrixXd LengthSmoother::apply(const Eigen::MatrixXd& phi) const {
  const Counted counted(g_solves, g_solve_cpu_ns);
  return solver_.solve(Eigen::MatrixXd(mass_ * phi));
}

const LengthSmoother& LengthSmootherCache::at(double tau) {
  ++clock_;
  auto it = smoothers_.find(tau);
  if (it != smoothers_.end()) {
    it->second.last_use = clock_;
    return *it->second.smoother;
  }
  if (mass_.rows() == 0) {
    mass_ = vertex_mass_matrix(tm_);
    laplacian_ = cotan_laplacian(tm_);
    analyzed_.set_context("length step");
    analyzed_.analyze(SparseMatrix(mass_ + laplacian_));  // the pattern of every τ
  }
  if (static_cast<int>(smoothers_.size()) >= kMaxCached) {
    auto oldest = smoothers_.begin();
    for (auto e = smoothers_.begin(); e != smoothers_.end(); ++e)
      if (e->second.last_use < oldest->second.last_use) oldest = e;
    smoothers_.erase(oldest);
  }
  if (penalty_.size() > 0 && form_ == PenaltyForm::Diagonal && weighted_for_ != alpha_) {
    // D_ii = α_L + η_i (Sec. 7.1): W_V D⁻¹ + τL, both sides scaled by max D.
    CUTFLOW_CHECK(penalty_.size() == tm_.num_vertices(), "length step: penalty size mismatch");
    const Eigen::ArrayXd d = alpha_ + penalty_.array();
    weight_ = d.maxCoeff();
    const Eigen::VectorXd s = (weight_ / d.max(1e-9 * weight_)).matrix();
    weighted_mass_ = SparseMatrix(s.asDiagonal() * mass_);
    weighted_for_ = alpha_;
  }
  const bool weighted = penalty_.size() > 0;
  if (weighted && form_ == PenaltyForm::Divergence) {
    // W_V + τ L_w, L_w the cotan Laplacian of −∇·(w∇) with w = α_L + η (edge weights the mean
    // of their ends); its pattern is L's, so the analysis is shared.
    if (divergence_for_ != alpha_) {
      divergence_laplacian_ =
          cotan_laplacian(tm_, Eigen::VectorXd((alpha_ + penalty_.array()).matrix()));
      divergence_for_ = alpha_;
    }
    std::unique_ptr<LengthSmoother> smoother;
    try {
      smoother = std::make_unique<LengthSmoother>(mass_, divergence_laplacian_, tau, &analyzed_);
    } catch (const SolverError&) {  // edge weights made L_w indefinite: the PSD face weights
      divergence_laplacian_ = face_weighted_laplacian(tm_, (alpha_ + penalty_.array()).matrix());
      smoother = std::make_unique<LengthSmoother>(mass_, divergence_laplacian_, tau, &analyzed_);
    }
    Entry e{std::move(smoother), clock_};
    return *smoothers_.emplace(tau, std::move(e)).first->second.smoother;
  }
  Entry entry{std::make_unique<LengthSmoother>(weighted ? weighted_mass_ : mass_, laplacian_,
                                               tau * (weighted ? weight_ : alpha_), &analyzed_),
              clock_};
  return *smoothers_.emplace(tau, std::move(entry)).first->second.smoother;
}

}  // namespace cutflow
