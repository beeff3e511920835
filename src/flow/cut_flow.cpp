#include "cutflow/flow/cut_flow.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/smooth_along_cut.h"
#include "cutflow/flow/symmetry.h"
#include "cutflow/flow/vertex_penalty.h"
#include "cutflow/geometry/operators.h"
#include "flow_common.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace cutflow {

// Sign of the velocity. Side 0 is Ω₀ = {φ < 0}; its outward normal along the cut is n = ∇φ/|∇φ|.
// Moving the cut with normal speed w along n grows Ω₀ and shrinks Ω₁, and by the shape
// derivative of the Dirichlet energy (Eq. 13; each side with its own outward normal)
//   dE_D/dt = ∫_γ w [ (∂u₀/∂n₀)² − (∂u₁/∂n₁)² ] ds.
// Gradient descent takes w = −[(∂u₀/∂n₀)² − (∂u₁/∂n₁)²], and the level set moves by
// φ_t = −w |∇φ| = (∂u₀/∂n₀)² − (∂u₁/∂n₁)² for a distance function: the side that is harder to
// flatten gives up area. The length term αℓ has gradient ακ with κ = ∇·n = −Δφ, so
// φ_t = −αΔφ, integrated implicitly. test/flow/test_cut_flow.cpp checks both signs numerically.

using internal::Clock;
using internal::seconds_since;

CutFlow::CutFlow(const TriangleMesh& tm, const Eigen::VectorXd& phi, const CutFlowOptions& options)
    : options_(options), tm_(tm) {
  // The two-region flow's own rule where the options leave the line search to the N-region one.
  if (!(options_.line_search.max_move > 0)) options_.line_search.max_move = 2.0;
  if (options_.line_search.armijo == 0) options_.line_search.armijo = 1e-4;
  CUTFLOW_CHECK(phi.size() == tm.num_vertices(),
                "cut flow: level set has " + std::to_string(phi.size()) + " values for " +
                    std::to_string(tm.num_vertices()) + " vertices");
  CUTFLOW_CHECK(phi.allFinite(), "cut flow: level set has non-finite values");
  scale_ = internal::scale_to_unit_area(tm_, options_, "cut flow");
  phi_ = phi / scale_;
  mean_edge_ = mean_edge_length(tm_);
  final_length_weight_ = options_.length_weight;
  if (options_.length_weight_start > 0 && options_.length_schedule_span > 0) {
    options_.length_weight = scheduled_length_weight(
        options_.length_weight_start, final_length_weight_, options_.length_schedule_span, 0);
    length_smoothers_.set_alpha(options_.length_weight);
  }
  if (options_.min_edge_move > 0) {
    const Eigen::MatrixX3d lengths = face_edge_lengths(tm_);
    min_edge_ = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < lengths.size(); ++i)
      if (lengths.data()[i] > 0) min_edge_ = std::min(min_edge_, lengths.data()[i]);
  }
  face_curvature_ = yamabe_face_source(tm_, options_.density);  // K, or the density (Sec. 7.4)
  if (options_.energy == DistortionEnergy::RescaledDirichlet)
    rescaling_ = feature_size_weights(tm_, options_.feature_size);
  parent_ = std::make_unique<YamabeParent>(tm_);  // after scaling: its areas are normalized
  internal::set_solver_parents(tm_, dirichlet_, extension_, "cut flow");
  // Start from a distance function with the same zero set.
  band_.max_distance = redistance_band_width(options_, mean_edge_, 0.0);
  redistancer_ = std::make_unique<Redistancer>(tm_);
  if (options_.redistance) phi_ = redistancer_->redistance(phi_, band_);
  if (options_.symmetry) options_.symmetry->apply(phi_);
}

CutFlow::~CutFlow() = default;

Eigen::VectorXd CutFlow::phi() const { return phi_ * scale_; }

TriangleMesh CutFlow::cut_mesh_input_units() const {
  TriangleMesh out = cut_.tm;
  out.V *= scale_;
  return out;
}

Eigen::VectorXd CutFlow::parent_u() const { return yamabe_.u.head(cut_.num_parent_vertices); }

const IterationRecord& CutFlow::evaluate() {
  IterationRecord rec;
  rec.iter = static_cast<int>(history_.size());
  rec.stages = pending_stages_;
  rec.tau = last_tau_;
  auto t0 = Clock::now();
  cut_ = extract_cut_mesh(tm_, phi_, options_.cut);  // reads φ; writes the split mesh
  rec.stages["extract"] = seconds_since(t0);

  t0 = Clock::now();
  yamabe_ = solve_yamabe(cut_, face_curvature_, dirichlet_, *parent_);  // reads cut, K; writes u, v
  rec.stages["yamabe"] = seconds_since(t0);

  rec.E_dirichlet = yamabe_.total_dirichlet_energy();
  rec.E_hencky = yamabe_.hencky_energy[0] + yamabe_.hencky_energy[1];  // area is 1
  rec.cut_length_normalized = cut_length(cut_);
  rec.cut_length = rec.cut_length_normalized * scale_;
  switch (options_.energy) {
    case DistortionEnergy::Dirichlet:
      rec.E_distortion = rec.E_dirichlet;
      break;
    case DistortionEnergy::Hencky:
      rec.E_distortion = rec.E_hencky;
      break;
    case DistortionEnergy::RescaledDirichlet: {
      const auto e = weighted_dirichlet_energy(cut_, yamabe_.faces.cotan, yamabe_.u,
                                               interpolate_to_cut(cut_, rescaling_));
      rec.E_distortion = e.sum();
      break;
    }
  }
  if (options_.length_penalty.size() > 0)
    rec.E_penalty = penalized_cut_length(tm_, cut_, options_.length_penalty);
  if (options_.one_sided.enabled) {  // side 0 only, plus the area term (one_sided_patch.h)
    switch (options_.energy) {
      case DistortionEnergy::Dirichlet:
        rec.E_distortion = yamabe_.dirichlet_energy[0];
        break;
      case DistortionEnergy::Hencky:
        rec.E_distortion = yamabe_.hencky_energy[0];
        break;
      case DistortionEnergy::RescaledDirichlet:
        rec.E_distortion = weighted_dirichlet_energy(cut_, yamabe_.faces.cotan, yamabe_.u,
                                                     interpolate_to_cut(cut_, rescaling_))[0];
        break;
    }
    const double A = side_area(cut_, yamabe_.faces.area, 0);
    rec.patch_area = A * scale_ * scale_;
    rec.E_area = area_energy(options_.one_sided, A);
    rec.patch_is_disk = side_topology(cut_, 0).is_disk();
  }
  rec.E_total = rec.E_distortion + options_.length_weight * rec.cut_length_normalized +
                rec.E_penalty + rec.E_area;
  rec.length_weight = options_.length_weight;
  bool side_used[2] = {false, false};
  for (int s : cut_.face_side) side_used[s] = true;
  rec.regions = side_used[0] + side_used[1];
  rec.crossings = cut_.num_crossings();
  for (const auto& line : cut_polylines(cut_)) {
    if (line.size() > 1 && line.front() == line.back())
      ++rec.cut_loops;
    else
      ++rec.cut_open_chains;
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
  const StepControl control = options_.step_control;

  auto t0 = Clock::now();
  // reads v on both sides; writes σ on the cut
  const Eigen::VectorXd a_cut = options_.energy == DistortionEnergy::RescaledDirichlet
                                    ? interpolate_to_cut(cut_, rescaling_)
                                    : Eigen::VectorXd();
  const bool one_sided = options_.one_sided.enabled;
  sigma_ =
      smooth_sliver_values(cut_,
                           distortion_shape_gradient(options_.energy, cut_, yamabe_, dirichlet_,
                                                     a_cut, {1.0, one_sided ? 0.0 : 1.0}),
                           options_.sliver_aspect);
  const double patch_area = one_sided ? side_area(cut_, yamabe_.faces.area, 0) : 0.0;
  const double area_speed = one_sided ? area_gradient(options_.one_sided, patch_area) : 0.0;
  if (one_sided)
    sigma_.array() += area_speed;  // dE_area/dA along the whole rim (one_sided_patch.h)
  if (options_.velocity_smoothing > 0)
    sigma_ = sobolev_smooth_along_cut(
        cut_.tm, n0, cut_.segments, sigma_,
        Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic>::Ones(sigma_.size(), 1),
        options_.velocity_smoothing * mean_edge_);
  // Adaptive step: τ is halved until the cut moves at most max_move mean edge lengths at the
  // 95th percentile of |σ| (outliers beyond are clipped, which keeps a descent direction). The
  // step is quantized to τ·2^−k so the length step's factorizations are few and cached.
  // Fixed: τ = time_step, no clipping (a move beyond the redistancing band would leave the
  // clamped plateau; such a τ is unstable anyway). Line search: the same bound with
  // line_search.max_move, from the trial τ run() carries over (also time_step·2^−k).
  double tau = options_.time_step;
  Eigen::VectorXd sigma_step = sigma_;
  double speed_limit = std::numeric_limits<double>::infinity();  // |σ̂| ≤ this (the clipping)
  if (control != StepControl::Fixed) {
    const bool ls = control == StepControl::LineSearch;
    const double move = (ls ? options_.line_search.max_move : options_.max_move) * mean_edge_;
    const double cap = internal::length_step_cap(options_, mean_edge_);
    const double tau_max = std::min(ls && ls_tau_ > 0 ? ls_tau_ : options_.time_step, cap);
    const Eigen::VectorXd speed = sigma_.cwiseAbs();
    tau = adaptive_time_step(std::vector<double>(speed.data(), speed.data() + speed.size()),
                             tau_max, move);
    speed_limit = move / tau;
    sigma_step = sigma_.cwiseMax(-speed_limit).cwiseMin(speed_limit);
  }
  // Sec. 7.4: no cut vertex moves more than min_edge_move smallest edges. As for max_move, τ
  // (still time_step·2^−k) lets the 95th percentile of |σ| move that far and the faster
  // outliers are clipped to it, so the bound holds at every cut vertex.
  if (options_.min_edge_move > 0 && sigma_step.size() > 0) {
    const double bound = options_.min_edge_move * min_edge_;
    const Eigen::VectorXd speed = sigma_step.cwiseAbs();
    tau = adaptive_time_step(std::vector<double>(speed.data(), speed.data() + speed.size()), tau,
                             bound);
    speed_limit = std::min(speed_limit, bound / tau);
    sigma_step = sigma_step.cwiseMax(-speed_limit).cwiseMin(speed_limit);
  }
  // One-sided area term: its part of σ moves the whole rim by τc, which changes A by about −τcℓ
  // (ℓ the rim length). Beyond |A − A_t| that overshoots the target, and the flow zig-zags
  // around it (measured on a unit-sphere cap, target 1.5, W = 10: 0.73 → 1.81 → 0.82 → 1.80 …,
  // every step accepted by the nonmonotone line search). So c is capped to reach A_t in one
  // step at this τ (the Newton step of E_area along a uniform move); the line search only
  // lowers τ, so the cap holds for every trial.
  if (one_sided && area_speed != 0) {
    const double rim = cut_length(cut_);
    const double cap =
        rim > 0 ? std::abs(patch_area - options_.one_sided.target_area) / (tau * rim) : 0;
    if (std::abs(area_speed) > cap) {
      const Eigen::VectorXd capped = sigma_.array() - area_speed + std::copysign(cap, area_speed);
      sigma_step = capped.cwiseMax(-speed_limit).cwiseMin(speed_limit);
    }
  }
  pending_stages_["gradient"] = seconds_since(t0);
  widen_band(tau);

  // Harmonic extension of σ to every vertex (Sec. 5.3.1): Dirichlet data on the cut; the mesh
  // boundary is free (natural condition). Reuses the Yamabe factorization when the Dirichlet
  // sets agree (closed meshes); otherwise one numeric factorization on the parent analysis.
  t0 = Clock::now();
  // Dirichlet set: the cut, and every vertex of a component the cut misses (velocity 0 there).
  const std::vector<char> fixed = yamabe_dirichlet_set(cut_.tm, n0, cut_.face_parent, *parent_,
                                                       nullptr, /*fix_boundary=*/false);
  const DirichletSolver* ext = &dirichlet_;
  if (fixed != dirichlet_.fixed()) {
    extension_.factor(cut_.tm, yamabe_.faces, fixed, "velocity extension");
    ext = &extension_;
  }
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  g.tail(n - n0) = sigma_step;
  const Eigen::VectorXd velocity = ext->solve(Eigen::VectorXd::Zero(n), g).col(0).head(n0);
  pending_stages_["extend"] = seconds_since(t0);

  if (control == StepControl::LineSearch) {
    // What a retry needs: the step's origin and direction, and the predicted rate of decrease
    // D = Σ ℓ_k σ̂_k² of E_distortion: the cut moves by τσ̂, so dE/dτ = −Σ ℓ_k σ_k σ̂_k at τ = 0
    // (see the sign note above); σσ̂ ≥ σ̂², and σ̂² ignores the clipped outliers, whose σ is
    // the least accurate (slivers), so D is the conservative prediction.
    const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut_);
    ls_rate_ = (ell.array() * sigma_step.array().square()).sum();
    ls_phi_before_ = phi_;
    ls_velocity_ = velocity;
    ls_direction_stages_ = pending_stages_;
  }
  advance(tau, velocity);
}

// Explicit distortion step, then the implicit length step (W_V + τα L)φ = W_V φ̃, then the
// redistancing: steps (5)–(7) from the current φ along an extended velocity.
void CutFlow::advance(double tau, const Eigen::VectorXd& velocity) {
  auto t0 = Clock::now();
  Eigen::VectorXd phi_tilde = phi_ + tau * velocity;
  phi_ =
      internal::has_length_step(options_) ? length_smoothers_.at(tau).apply(phi_tilde) : phi_tilde;
  pending_stages_["advect"] = seconds_since(t0);
  last_tau_ = tau;

  t0 = Clock::now();
  // The band for the next step, which may double τ (line search).
  band_.max_distance =
      redistance_band_width(options_, mean_edge_, std::min(2 * tau, options_.time_step));
  if (options_.redistance) phi_ = redistancer_->redistance(phi_, band_);
  pending_stages_["redistance"] = seconds_since(t0);
  if (options_.symmetry) {  // after the redistancing: the zero set is what must be symmetric
    t0 = Clock::now();
    options_.symmetry->apply(phi_);
    pending_stages_["symmetrize"] = seconds_since(t0);
  }
  if (!phi_.allFinite()) throw SolverError("cut flow: level set became non-finite");
}

// The length step of τ diffuses φ over √(τα): the clamped plateau beyond the band must stay
// farther than a few diffusion lengths from the cut (see widen_band_for_step).
void CutFlow::widen_band(double tau) {
  const auto t0 = Clock::now();
  if (!internal::widen_band_for_step(options_, mean_edge_, tau, band_)) return;
  phi_ = redistancer_->redistance(phi_, band_);
  pending_stages_["redistance_widen"] = seconds_since(t0);
}

bool CutFlow::line_search_accepts(size_t k) const {
  // Armijo on E_total with the distortion part's first-order prediction; the slack only absorbs
  // round-off (equal energies), not discretization noise. A vanished cut is never accepted.
  // Nonmonotone (M > 0): the reference is the largest E_total of the last M + 1 records.
  // Under a length schedule the earlier records are compared at the current α_L.
  const IterationRecord& after = history_[k];
  double reference = total_at_current_weight(history_[k - 1]);
  const size_t M = static_cast<size_t>(std::max(0, options_.line_search.nonmonotone_window));
  for (size_t i = k - 1 > M ? k - 1 - M : 0; i + 1 < k; ++i)
    reference = std::max(reference, total_at_current_weight(history_[i]));
  const double bound =
      reference - options_.line_search.armijo * after.tau * ls_rate_ + 1e-12 * std::abs(reference);
  if (options_.one_sided.enabled && !after.patch_is_disk) return false;  // the patch stays a disk
  return std::isfinite(after.E_total) && after.crossings > 0 && after.E_total <= bound;
}

void CutFlow::line_search() {
  const size_t k = history_.size() - 1;  // the trial's record; k − 1 is the step's origin
  // A retry keeps the direction (gradient, extension): its seconds are not rejected work.
  double direction_seconds = 0;
  for (const auto& [name, sec] : ls_direction_stages_) direction_seconds += sec;
  const double tau = internal::backtrack(
      history_, last_tau_, options_.line_search.max_retries, direction_seconds,
      [&](const IterationRecord&) { return line_search_accepts(k); },
      [&](double t) {
        phi_ = ls_phi_before_;
        pending_stages_ = ls_direction_stages_;
        advance(t, ls_velocity_);
        evaluate();  // overwrites the cut, the Yamabe result and its factorization
      });
  bool restored = false;
  if (!line_search_accepts(k)) {
    // Exhausted: the smallest trial is accepted only if E_total rose by at most 1% over the
    // reference; a larger jump (measured: +28% on face_bff, Hencky, a cut piece lost to the
    // boundary) is undone, φ restored and re-evaluated (one more evaluation).
    const double E_origin = total_at_current_weight(history_[k - 1]);
    restored =
        !(history_[k].E_total <= E_origin + 0.01 * std::abs(E_origin)) ||
        (options_.one_sided.enabled && !history_[k].patch_is_disk && history_[k - 1].patch_is_disk);
    if (restored) {
      const IterationRecord tried = history_[k];
      history_.pop_back();
      phi_ = ls_phi_before_;
      pending_stages_ = {};
      last_tau_ = tau;
      evaluate();
      IterationRecord& back = history_[k];
      back.rejected_steps = tried.rejected_steps + 1;
      back.stages["rejected_trials"] = tried.seconds;
      back.seconds += tried.seconds;
    }
  }
  IterationRecord& r = history_[k];
  r.line_search_exhausted = !line_search_accepts(k);
  // Grow after a first-try acceptance, keep τ after a backtrack (so that a step which needed
  // τ/2 does not alternate between rejected and accepted), all capped by time_step. After an
  // exhausted search restart from time_step (the max_move bound then decides): otherwise τ only
  // ratchets down where the discrete energy is noisy.
  // After a restore φ is unchanged, so is the direction: continue down the ladder instead.
  if (restored)
    ls_tau_ = std::max(tau / 2, options_.time_step * std::ldexp(1.0, -30));
  else if (r.line_search_exhausted)
    ls_tau_ = options_.time_step;
  else
    ls_tau_ = r.rejected_steps == 0 ? std::min(2 * tau, options_.time_step) : tau;
}

double CutFlow::total_at_current_weight(const IterationRecord& r) const {
  return r.E_total + (options_.length_weight - r.length_weight) * r.cut_length_normalized;
}

void CutFlow::schedule_length_weight() {
  if (!(options_.length_weight_start > 0) || options_.length_schedule_span <= 0) return;
  const double alpha =
      scheduled_length_weight(options_.length_weight_start, final_length_weight_,
                              options_.length_schedule_span, static_cast<int>(history_.size()));
  if (alpha == options_.length_weight) return;
  options_.length_weight = alpha;
  length_smoothers_.set_alpha(alpha);
}

StopReason CutFlow::run(const std::function<void(const IterationRecord&)>& on_iteration) {
  const int first_stop_record =
      options_.length_weight_start > 0 ? options_.length_schedule_span : 0;
  return internal::run_iterations(
      options_, history_, [&] { evaluate(); },
      [&] {
        schedule_length_weight();
        step();
        evaluate();
        if (options_.step_control == StepControl::LineSearch) line_search();
      },
      [&](const IterationRecord& r) {
        if (on_iteration) on_iteration(r);
      },
      first_stop_record);
}

}  // namespace cutflow
