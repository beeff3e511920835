#include "cutflow/flow/cut_flow.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/shape_gradient.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace cutflow {

// Sign of the velocity. Side 0 is Ω₀ = {φ < 0}; its outward normal along the cut is n = ∇φ/|∇φ|.
// Moving the cut with normal speed w along n grows Ω₀ and shrinks Ω₁, and by the shape
// derivative of the Dirichlet energy (Eq. 13; each side with its own outward normal)
//   dE_D/dt = ∫_γ w [ (∂u₀/∂n₀)² − (∂u₁/∂n₁)² ] ds.
// Gradient descent takes w = −[(∂u₀/∂n₀)² − (∂u₁/∂n₁)²], and the level set moves by
// φ_t = −w |∇φ| = (∂u₀/∂n₀)² − (∂u₁/∂n₁)² for a distance function: the side that is harder to
// flatten gives up area. The length term αℓ has gradient ακ with κ = ∇·n = −Δφ, so
// φ_t = −αΔφ, integrated implicitly. test/flow/test_cut_flow.cpp checks both signs numerically.

std::string to_string(StopReason r) {
  switch (r) {
    case StopReason::MaxIterations: return "max_iterations";
    case StopReason::Converged: return "converged";
    case StopReason::CutVanished: return "cut_vanished";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

CutFlow::CutFlow(const TriangleMesh& tm, const Eigen::VectorXd& phi, const CutFlowOptions& options)
    : options_(options), tm_(tm) {
  CUTFLOW_CHECK(phi.size() == tm.num_vertices(), "cut flow: level set has " +
                std::to_string(phi.size()) + " values for " + std::to_string(tm.num_vertices()) +
                " vertices");
  CUTFLOW_CHECK(phi.allFinite(), "cut flow: level set has non-finite values");
  CUTFLOW_CHECK(options.time_step > 0 && std::isfinite(options.time_step),
                "cut flow: time step must be positive");
  CUTFLOW_CHECK(options.length_weight >= 0 && std::isfinite(options.length_weight),
                "cut flow: length weight must be non-negative");
  const double area = face_areas(tm).sum();
  CUTFLOW_CHECK(area > 0 && std::isfinite(area), "cut flow: mesh has zero area");
  scale_ = std::sqrt(area);
  tm_.V /= scale_;
  phi_ = phi / scale_;
  mean_edge_ = mean_edge_length(tm_);

  // Pointwise face curvature K_f = Θ_f / 𝒜_f (Eq. 24), split later by sub-face area.
  const Eigen::VectorXd theta = face_gaussian_curvature(tm_);
  const Eigen::VectorXd areas = face_areas(tm_);
  face_curvature_ = Eigen::VectorXd::Zero(tm_.num_faces());
  for (int f = 0; f < tm_.num_faces(); ++f)
    if (areas[f] > 0) face_curvature_[f] = theta[f] / areas[f];

  if (options_.energy == DistortionEnergy::RescaledDirichlet)
    rescaling_ = feature_size_weights(tm_, options_.feature_size);
  // One symbolic analysis of the parent's pattern for the whole run: every cut vertex is fixed
  // in the Yamabe and extension problems, so each iteration only factors numerically (see
  // dirichlet_solver.h). The Yamabe factorization also serves the adjoint solves and, on closed
  // meshes, the extension; with a mesh boundary the extension frees the boundary vertices, a
  // second numeric factorization on its own (identical) analysis.
  dirichlet_.analyze_parent(tm_, "yamabe");
  const std::vector<char> on_boundary = boundary_vertex_flags(tm_);
  if (std::find(on_boundary.begin(), on_boundary.end(), char(1)) != on_boundary.end())
    extension_.analyze_parent(tm_, "velocity extension");
  // Start from a distance function with the same zero set.
  if (options_.redistance) phi_ = redistance(tm_, phi_);
}

CutFlow::~CutFlow() = default;

Eigen::VectorXd CutFlow::phi() const { return phi_ * scale_; }

TriangleMesh CutFlow::cut_mesh_input_units() const {
  TriangleMesh out = cut_.tm;
  out.V *= scale_;
  return out;
}

Eigen::VectorXd CutFlow::parent_u() const {
  return yamabe_.u.head(cut_.num_parent_vertices);
}

const IterationRecord& CutFlow::evaluate() {
  IterationRecord rec;
  rec.iter = static_cast<int>(history_.size());
  rec.stages = pending_stages_;
  rec.tau = last_tau_;
  auto t0 = Clock::now();
  cut_ = extract_cut_mesh(tm_, phi_, options_.cut);  // reads φ; writes the split mesh
  rec.stages["extract"] = seconds_since(t0);

  t0 = Clock::now();
  yamabe_ = solve_yamabe(cut_, face_curvature_, dirichlet_);  // reads cut, K; writes u, v
  rec.stages["yamabe"] = seconds_since(t0);

  rec.E_dirichlet = yamabe_.total_dirichlet_energy();
  rec.E_hencky = yamabe_.hencky_energy[0] + yamabe_.hencky_energy[1];  // area is 1
  rec.cut_length_normalized = cut_length(cut_);
  rec.cut_length = rec.cut_length_normalized * scale_;
  switch (options_.energy) {
    case DistortionEnergy::Dirichlet: rec.E_distortion = rec.E_dirichlet; break;
    case DistortionEnergy::Hencky: rec.E_distortion = rec.E_hencky; break;
    case DistortionEnergy::RescaledDirichlet: {
      const auto e = weighted_dirichlet_energy(cut_, yamabe_.u, interpolate_to_cut(cut_, rescaling_));
      rec.E_distortion = e.sum();
      break;
    }
  }
  rec.E_total = rec.E_distortion + options_.length_weight * rec.cut_length_normalized;
  bool side_used[2] = {false, false};
  for (int s : cut_.face_side) side_used[s] = true;
  rec.regions = side_used[0] + side_used[1];
  rec.crossings = cut_.num_crossings();
  for (const auto& line : cut_polylines(cut_)) {
    if (line.size() > 1 && line.front() == line.back()) ++rec.cut_loops;
    else ++rec.cut_open_chains;
  }
  double eval = 0;
  for (const auto& [name, sec] : rec.stages) eval += sec;
  rec.seconds = eval;
  pending_stages_.clear();
  history_.push_back(rec);
  return history_.back();
}

void CutFlow::step() {
  if (history_.empty()) throw Error("cut flow: step() before evaluate()");
  const int n0 = cut_.num_parent_vertices;
  const int n = cut_.tm.num_vertices();

  auto t0 = Clock::now();
  // reads v on both sides; writes σ on the cut
  const Eigen::VectorXd a_cut = options_.energy == DistortionEnergy::RescaledDirichlet
                                    ? interpolate_to_cut(cut_, rescaling_)
                                    : Eigen::VectorXd();
  sigma_ = smooth_sliver_values(
      cut_, distortion_shape_gradient(options_.energy, cut_, yamabe_, dirichlet_, a_cut),
      options_.sliver_aspect);
  // Adaptive step: τ is halved until the cut moves at most max_move mean edge lengths at the
  // 95th percentile of |σ| (outliers beyond are clipped, which keeps a descent direction). The
  // step is quantized to τ·2^−k so the length step's factorizations are few and cached.
  const Eigen::VectorXd speed = sigma_.cwiseAbs();
  const double tau = adaptive_time_step(std::vector<double>(speed.data(), speed.data() + speed.size()),
                                        options_.time_step, options_.max_move * mean_edge_);
  const double limit = options_.max_move * mean_edge_ / tau;
  const Eigen::VectorXd sigma_step = sigma_.cwiseMax(-limit).cwiseMin(limit);
  pending_stages_["gradient"] = seconds_since(t0);

  // Harmonic extension of σ to every vertex (Sec. 5.3.1): Dirichlet data on the cut; the mesh
  // boundary is free (natural condition). Reuses the Yamabe factorization when the Dirichlet
  // sets agree (closed meshes); otherwise one numeric factorization on the parent analysis.
  t0 = Clock::now();
  std::vector<char> fixed(n, 0);
  for (int i = n0; i < n; ++i) fixed[i] = 1;
  int num_components = 0;
  const std::vector<int> comp = vertex_components(cut_.tm, &num_components);
  std::vector<char> comp_cut(num_components, 0);
  for (int i = n0; i < n; ++i) comp_cut[comp[i]] = 1;
  for (int i = 0; i < n0; ++i)
    if (!comp_cut[comp[i]]) fixed[i] = 1;  // no cut in this component: velocity 0
  const DirichletSolver* ext = &dirichlet_;
  if (fixed != dirichlet_.fixed()) {
    extension_.factor(cotan_laplacian(cut_.tm), fixed, "velocity extension");
    ext = &extension_;
  }
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  g.tail(n - n0) = sigma_step;
  const Eigen::VectorXd velocity = ext->solve(Eigen::VectorXd::Zero(n), g).col(0).head(n0);
  pending_stages_["extend"] = seconds_since(t0);

  // Explicit distortion step, then the implicit length step (W_V + τα L)φ = W_V φ̃.
  t0 = Clock::now();
  Eigen::VectorXd phi_tilde = phi_ + tau * velocity;
  phi_ = options_.length_weight > 0 ? length_smoothers_.at(tau).apply(phi_tilde) : phi_tilde;
  pending_stages_["advect"] = seconds_since(t0);
  last_tau_ = tau;

  t0 = Clock::now();
  if (options_.redistance) phi_ = redistance(tm_, phi_);
  pending_stages_["redistance"] = seconds_since(t0);
  if (!phi_.allFinite()) throw SolverError("cut flow: level set became non-finite");
}

StopReason CutFlow::run(const std::function<void(const IterationRecord&)>& on_iteration) {
  auto report = [&](const IterationRecord& r) {
    if (on_iteration) on_iteration(r);
  };
  if (history_.empty()) report(evaluate());
  for (int it = 0; it < options_.max_iterations; ++it) {
    if (history_.back().crossings == 0) return StopReason::CutVanished;
    step();
    report(evaluate());
    const int w = options_.stop_window, k = static_cast<int>(history_.size()) - 1;
    if (k >= w && window_converged(history_[k - w].E_total, history_[k].E_total, w,
                                   options_.stop_tolerance))
      return StopReason::Converged;
  }
  return history_.back().crossings == 0 ? StopReason::CutVanished : StopReason::MaxIterations;
}

}  // namespace cutflow
