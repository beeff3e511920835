#include "cutflow/flow/multi_region_flow.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/one_sided_patch.h"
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
namespace {

using internal::Clock;
using internal::multi_cut_values;
using internal::seconds_since;

// Per cut vertex c and region r: (L_a^r x)_c, the row of region r's (weighted) stiffness matrix.
Eigen::MatrixXd region_stiffness_at_cut(const MultiCutMesh& cut, const Eigen::MatrixX3d& cot,
                                        const Eigen::VectorXd& x, const Eigen::VectorXd& a = {}) {
  const int n0 = cut.num_parent_vertices;
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(cut.num_cut_vertices(), cut.num_regions);
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = cut.tm.F(f, c);
      if (i < n0) continue;
      const int j = cut.tm.F(f, (c + 1) % 3), k = cut.tm.F(f, (c + 2) % 3);
      double wij = 0.5 * cot(f, (c + 2) % 3), wik = 0.5 * cot(f, (c + 1) % 3);
      if (a.size() > 0) wij *= 0.5 * (a[i] + a[j]), wik *= 0.5 * (a[i] + a[k]);
      out(i - n0, cut.face_region[f]) += wij * (x[i] - x[j]) + wik * (x[i] - x[k]);
    }
  return out;
}

// Per cut vertex c and adjacent region r: the shape-gradient density G_r of the chosen energy
// (distortion_energy.h): g² (Dirichlet), −a g² − g q (rescaled), −g q (Hencky), with g and q the
// pointwise normal derivatives of u and of the adjoint p. The adjoint reuses the Yamabe solver.
Eigen::MatrixXd gradient_density(DistortionEnergy energy, const MultiCutMesh& cut,
                                 const MultiYamabeResult& y, const DirichletSolver& solver,
                                 const Eigen::VectorXd& a_cut) {
  const int n0 = cut.num_parent_vertices, n = cut.tm.num_vertices();
  const Eigen::VectorXd& u = y.u;
  const Eigen::MatrixX3d& cot = y.faces.cotan;
  Eigen::MatrixXd q;
  if (energy == DistortionEnergy::RescaledDirichlet) {
    const Eigen::VectorXd La_u = weighted_laplacian_times(cut.tm, cot, a_cut, u);
    const Eigen::VectorXd p = solver.solve(-2.0 * La_u, Eigen::VectorXd::Zero(n)).col(0);
    q = region_stiffness_at_cut(cut, cot, p) + 2.0 * region_stiffness_at_cut(cut, cot, u, a_cut);
    for (int c = 0; c < cut.num_cut_vertices(); ++c) q.row(c) -= 2.0 * a_cut[n0 + c] * y.v.row(c);
  } else if (energy == DistortionEnergy::Hencky) {
    const Eigen::VectorXd mass = vertex_dual_areas(cut.tm, y.faces);
    const Eigen::VectorXd source = -2.0 * mass.cwiseProduct(u);
    q = region_stiffness_at_cut(cut, cot, solver.solve(source, Eigen::VectorXd::Zero(n)).col(0));
  }
  const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(cut.num_cut_vertices(), cut.num_regions);
  for (int c = 0; c < cut.num_cut_vertices(); ++c)
    for (int r = 0; r < cut.num_regions; ++r) {
      if (!(ell(c, r) > 0)) continue;
      const double g = y.v(c, r) / ell(c, r);
      switch (energy) {
        case DistortionEnergy::Dirichlet:
          D(c, r) = g * g;
          break;
        case DistortionEnergy::RescaledDirichlet:
          D(c, r) = -a_cut[n0 + c] * g * g - g * q(c, r) / ell(c, r);
          break;
        case DistortionEnergy::Hencky:
          D(c, r) = -g * q(c, r) / ell(c, r);
          break;
      }
    }
  return D;
}

// σ_{c,k} per cut vertex and adjacent region (see the header for the rule), from the gradient
// densities D. A cut vertex with a zero dual length for some region (an isolated crossing at a
// boundary corner) gets no velocity, as in the two-region flow.
Eigen::MatrixXd multi_shape_gradient(const MultiCutMesh& cut, const Eigen::MatrixXd& D) {
  const int m = cut.num_cut_vertices();
  const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
  Eigen::MatrixXd sigma = Eigen::MatrixXd::Zero(m, cut.num_regions);
  for (int c = 0; c < m; ++c) {
    const std::vector<int> R = cut.cut_vertex_regions(c);
    bool ok = true;
    for (int r : R) ok = ok && ell(c, r) > 0;
    if (!ok) continue;
    for (int k : R) {
      double others = 0;
      for (int j : R)
        if (j != k) others += D(c, j);
      sigma(c, k) = D(c, k) - others / static_cast<double>(R.size() - 1);
    }
  }
  return sigma;
}

// A region that owns no vertex is gone for good: its column is set to a constant far above every
// other value, so that neither the projection's row shifts nor the other columns' moves (the
// redistancing clamps them to the band) let it win a vertex again. Without this, such columns
// drifted with the projections and the region reappeared as a one-vertex patch every few steps
// (spot, Hencky, normals:10, alpha 0.01: regions 2, 4 and 8 flickered 0 -> 1 -> 0 for hundreds of
// iterations, each reappearance a topology event that raised E_total and was backtracked).
// Returns how many regions are retired.
int retire_empty_regions(Eigen::MatrixXd& phi) {
  const int N = static_cast<int>(phi.cols());
  std::vector<char> used(static_cast<size_t>(N), 0);
  for (int l : region_labels(phi)) used[static_cast<size_t>(l)] = 1;
  double top = 0;
  for (int k = 0; k < N; ++k)
    if (used[k]) top = std::max(top, phi.col(k).cwiseAbs().maxCoeff());
  const double far = 1.0 + 4.0 * top;
  int retired = 0;
  for (int k = 0; k < N; ++k)
    if (!used[k]) phi.col(k).setConstant(far), ++retired;
  return retired;
}

// The smallest positive edge length of `tm` (min_edge_move).
double smallest_edge_length(const TriangleMesh& tm) {
  const Eigen::MatrixX3d lengths = face_edge_lengths(tm);
  double out = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < lengths.size(); ++i)
    if (lengths.data()[i] > 0) out = std::min(out, lengths.data()[i]);
  return out;
}

}  // namespace

Eigen::VectorXd internal::multi_cut_values(const MultiCutMesh& cut, const TriangleMesh& parent,
                                           const Eigen::VectorXd& values) {
  const int n0 = cut.num_parent_vertices;
  Eigen::VectorXd out(cut.tm.num_vertices());
  out.head(n0) = values.head(n0);
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    out[n0 + k] = (1 - cut.crossing_t[k]) * values[a] + cut.crossing_t[k] * values[b];
  }
  for (int t = 0; t < cut.num_triple_points(); ++t) {
    const int f = cut.triple_point_face[t];
    out[cut.triple_point_vertex(t)] =
        (values[parent.F(f, 0)] + values[parent.F(f, 1)] + values[parent.F(f, 2)]) / 3.0;
  }
  return out;
}

std::vector<MultiRegionRecord> with_penalty_scaled(std::vector<MultiRegionRecord> records,
                                                   double ratio) {
  for (MultiRegionRecord& r : records) {
    r.E_total += (ratio - 1) * r.E_penalty;
    r.E_penalty *= ratio;
  }
  return records;
}

// === the flow ====================================================================================

MultiRegionFlow::MultiRegionFlow(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                                 const CutFlowOptions& options)
    : options_(options), tm_(tm) {
  CUTFLOW_CHECK(phi.rows() == tm.num_vertices(),
                "multi-region flow: level set has " + std::to_string(phi.rows()) + " rows for " +
                    std::to_string(tm.num_vertices()) + " vertices");
  CUTFLOW_CHECK(phi.cols() >= 2, "multi-region flow: need at least two regions");
  CUTFLOW_CHECK(phi.allFinite(), "multi-region flow: level set has non-finite values");
  CUTFLOW_CHECK(!options_.one_sided.enabled || phi.cols() == 2,
                "multi-region flow: a one-sided patch needs two regions");
  scale_ = internal::scale_to_unit_area(tm_, options_, "multi-region flow");
  CUTFLOW_CHECK(
      options_.min_patch_area >= 0 && options_.min_patch_area < 1 && options_.min_patch_rise >= 0,
      "multi-region flow: min_patch_area must be in [0, 1), min_patch_rise >= 0");
  set_min_patch_area(options_.min_patch_area, options_.min_patch_rise);
  trial_level_.level = std::clamp(options_.line_search.start_level, 0,
                                  std::max(0, options_.line_search.max_retries));
  phi_ = phi / scale_;
  mean_edge_ = mean_edge_length(tm_);
  final_length_weight_ = options_.length_weight;
  if (options_.length_weight_start > 0 && options_.length_schedule_span > 0) {
    options_.length_weight = scheduled_length_weight(
        options_.length_weight_start, final_length_weight_, options_.length_schedule_span, 0);
    length_smoothers_.set_alpha(options_.length_weight);
  }
  if (options_.min_edge_move > 0) min_edge_ = smallest_edge_length(tm_);
  face_curvature_ = yamabe_face_source(tm_, options_.density);  // K, or the density (Sec. 7.4)

  band_.max_distance = redistance_band_width(options_, mean_edge_, 0.0);
  redistancer_ = std::make_unique<Redistancer>(tm_);
  islands_ = std::make_unique<IslandRemover>(tm_);
  if (options_.redistance)
    phi_ = redistance_multi(*redistancer_, phi_, band_);
  else
    project_level_set(phi_);
  if (options_.symmetry) options_.symmetry->apply(phi_);
  retire_empty_regions(phi_);
  parent_ = std::make_unique<YamabeParent>(tm_);  // after scaling: its areas are normalized
  if (options_.energy == DistortionEnergy::RescaledDirichlet)
    rescaling_ = feature_size_weights(tm_, options_.feature_size);
  internal::set_solver_parents(tm_, dirichlet_, extension_, "multi-region flow");
}

MultiRegionFlow::~MultiRegionFlow() = default;

TriangleMesh MultiRegionFlow::cut_mesh_input_units() const {
  TriangleMesh out = cut_.tm;
  out.V *= scale_;
  return out;
}

const MultiRegionRecord& MultiRegionFlow::evaluate() {
  MultiRegionRecord rec;
  rec.iter = static_cast<int>(history_.size());
  rec.stages = pending_stages_;
  rec.tau = last_tau_;
  rec.islands_removed = pending_islands_;
  pending_islands_ = 0;
  auto t0 = Clock::now();
  cut_ = extract_multi_cut_mesh(tm_, phi_, options_.cut);  // reads φ; writes the split mesh
  rec.stages["extract"] = seconds_since(t0);

  t0 = Clock::now();
  yamabe_ = solve_multi_yamabe(cut_, face_curvature_, dirichlet_, *parent_);  // writes u, v
  rec.stages["yamabe"] = seconds_since(t0);

  rec.E_dirichlet = yamabe_.dirichlet_energy.sum();
  rec.E_hencky = yamabe_.hencky_energy.sum();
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
      const auto e = weighted_dirichlet_energy(as_cut_mesh(cut_), yamabe_.faces.cotan, yamabe_.u,
                                               multi_cut_values(cut_, tm_, rescaling_));
      rec.E_distortion = e.sum();  // as_cut_mesh keeps the region ids as sides
      break;
    }
  }
  if (options_.length_penalty.size() > 0)
    rec.E_penalty = penalized_cut_length(tm_, cut_, options_.length_penalty);
  if (options_.one_sided.enabled) one_sided_terms(rec);
  rec.E_total = rec.E_distortion + options_.length_weight * rec.cut_length_normalized +
                rec.E_penalty + rec.E_area;
  rec.length_weight = options_.length_weight;
  for (const auto& line : cut_polylines(cut_))
    ++(line.size() > 1 && line.front() == line.back() ? rec.cut_loops : rec.cut_open_chains);
  rec.region_patches = region_patch_counts(cut_);
  for (int p : rec.region_patches) rec.regions += p > 0, rec.patches += p;
  rec.triple_points = cut_.num_triple_points();
  rec.crossings = cut_.num_crossings();
  if (!history_.empty()) {
    const auto& before = history_.back();
    // Nucleation (or restoring a state before one) changes the number of columns.
    const auto& a = before.region_patches;
    const auto& b = rec.region_patches;
    for (size_t k = 0; k < std::max(a.size(), b.size()); ++k)
      rec.topology_events += (k < a.size() ? a[k] : 0) != (k < b.size() ? b[k] : 0);
    rec.total_topology_events = before.total_topology_events + rec.topology_events;
  }
  for (const auto& [name, sec] : rec.stages) rec.seconds += sec;
  pending_stages_.clear();
  history_.push_back(rec);
  written_record_ = static_cast<int>(history_.size()) - 1;
  return history_.back();
}

void MultiRegionFlow::step() {
  if (history_.empty()) throw Error("multi-region flow: step() before evaluate()");
  const int n0 = cut_.num_parent_vertices, n = cut_.tm.num_vertices(), N = num_regions();

  auto t0 = Clock::now();
  const Eigen::VectorXd a_cut = options_.energy == DistortionEnergy::RescaledDirichlet
                                    ? multi_cut_values(cut_, tm_, rescaling_)
                                    : Eigen::VectorXd();
  Eigen::MatrixXd density = gradient_density(options_.energy, cut_, yamabe_, dirichlet_, a_cut);
  const bool one_sided = options_.one_sided.enabled;
  if (one_sided) density.col(1).setZero();  // the distortion of region 0 only
  sigma_ = smooth_sliver_values(cut_, multi_shape_gradient(cut_, density), options_.sliver_aspect);
  const double patch_area = one_sided ? side_area(as_cut_mesh(cut_), yamabe_.faces.area, 0) : 0.0;
  const double area_speed = one_sided ? area_gradient(options_.one_sided, patch_area) : 0.0;
  if (one_sided) {  // dE_area/dA along the whole rim (one_sided_patch.h)
    sigma_.col(0).array() += area_speed;
    sigma_.col(1).array() -= area_speed;
  }
  const double smoothing = options_.velocity_smoothing >= 0 ? options_.velocity_smoothing
                           : options_.length_weight <= 0.1  ? 2.0
                                                            : 0.0;
  if (smoothing > 0) {
    Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic> active =
        Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic>::Zero(sigma_.rows(), N);
    for (Eigen::Index c = 0; c < sigma_.rows(); ++c)
      for (int k : cut_.cut_vertex_regions(static_cast<int>(c))) active(c, k) = 1;
    sigma_ = sobolev_smooth_along_cut(cut_.tm, n0, cut_.segments, sigma_, active,
                                      smoothing * mean_edge_);
  }
  Eigen::MatrixXd sigma_step = sigma_;
  double speed_limit = std::numeric_limits<double>::infinity();
  const double tau = step_size(sigma_step, speed_limit);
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
      Eigen::MatrixXd capped = sigma_;
      capped.col(0).array() += std::copysign(cap, area_speed) - area_speed;
      capped.col(1) = -capped.col(0);
      sigma_step = capped.cwiseMax(-speed_limit).cwiseMin(speed_limit);
    }
  }
  if (options_.line_search.armijo > 0) {
    // The predicted rate of decrease D = Σ_c ½ Σ_r ℓ_{c,r} σ̂_{c,r}² of E_distortion (for two
    // regions Σ_k ℓ_k σ̂_k²: the cut moves by τσ̂, so dE/dτ = −Σ ℓ_k σ_k σ̂_k at τ = 0, and
    // σσ̂ ≥ σ̂²; σ̂² ignores the clipped outliers, whose σ is least accurate).
    const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut_);
    ls_rate_ = 0.5 * (ell.array() * sigma_step.array().square()).sum();
  }
  pending_stages_["gradient"] = seconds_since(t0);

  // Extension (App. A.3): N columns, Dirichlet on every cut vertex (and on components without a
  // cut, velocity 0); the mesh boundary is free. Column r is read only inside region r, where
  // every Dirichlet vertex meets r, so the substitution dφ_j/dt := −dφ_r/dt fills the rest.
  t0 = Clock::now();
  const std::vector<char> fixed = yamabe_dirichlet_set(cut_.tm, n0, cut_.face_parent, *parent_,
                                                       nullptr, /*fix_boundary=*/false);
  const DirichletSolver* ext = &dirichlet_;
  if (fixed != dirichlet_.fixed()) {
    extension_.factor(cut_.tm, yamabe_.faces, fixed, "multi-region velocity extension");
    ext = &extension_;
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, N);
  G.bottomRows(n - n0) = sigma_step;
  const std::vector<int>& label = cut_.vertex_region;
  std::vector<int> column(label);
  column.resize(static_cast<size_t>(n), 0);  // cut vertices: Dirichlet, not read
  const Eigen::VectorXd X = ext->solve_entries(Eigen::MatrixXd::Zero(n, N), G, column);
  std::vector<char> empty(N, 1);
  for (int l : label) empty[l] = 0;
  Eigen::MatrixXd velocity(n0, N);
  for (int x = 0; x < n0; ++x) {
    const double rate = X[x];
    for (int k = 0; k < N; ++k) velocity(x, k) = empty[k] ? 0.0 : (k == label[x] ? rate : -rate);
  }
  pending_stages_["extend"] = seconds_since(t0);

  t0 = Clock::now();
  if (internal::widen_band_for_step(options_, mean_edge_, tau, band_)) {
    phi_ = redistance_multi(*redistancer_, phi_, band_);
    pending_stages_["redistance_widen"] = seconds_since(t0);
  }
  step_origin_ = phi_;
  step_velocity_ = velocity;
  step_frozen_ = empty;
  advance(tau);
}

// Steps (5)–(7) from step_origin_ along step_velocity_ with step τ: explicit distortion step,
// implicit length step, redistancing, then removal of sub-resolution islands.
void MultiRegionFlow::advance(double tau) {
  const int N = num_regions();
  auto t0 = Clock::now();
  const Eigen::MatrixXd& phi_old = step_origin_;
  const Eigen::MatrixXd phi_tilde = phi_old + tau * step_velocity_;
  if (internal::has_length_step(options_)) {
    // One factorization, one N-column solve (frozen columns are restored below).
    phi_ = length_smoothers_.at(tau).apply(phi_tilde);
  } else {
    phi_ = phi_tilde;
  }
  for (int k = 0; k < N; ++k)
    if (step_frozen_[k]) phi_.col(k) = phi_old.col(k);  // an empty region stays frozen
  pending_stages_["advect"] = seconds_since(t0);
  last_tau_ = tau;

  t0 = Clock::now();
  // The band for the next step, which may take up to twice this τ.
  band_.max_distance =
      redistance_band_width(options_, mean_edge_, std::min(2 * tau, options_.time_step));
  if (options_.redistance)
    phi_ = redistance_multi(*redistancer_, phi_, band_);
  else
    project_level_set(phi_);
  // Islands smaller than one mean vertex area (a single vertex whose region barely reaches
  // it) are below the resolution of φ: their crossings sit at t ≈ δ, so their dual lengths are
  // tiny and their σ are the flow's worst outliers (measured up to 10⁵× the clip limit); left
  // alone they flicker in and out every other step (see issue 4). Hand them to their
  // neighbours and redistance again.
  pending_islands_ = options_.island_area > 0
                         ? islands_->remove(phi_, options_.island_area / tm_.num_vertices())
                         : 0;
  if (pending_islands_ > 0 && options_.redistance)
    phi_ = redistance_multi(*redistancer_, phi_, band_);
  pending_stages_["redistance"] = seconds_since(t0);
  if (options_.symmetry) {  // after the redistancing: the zero set is what must be symmetric
    t0 = Clock::now();
    options_.symmetry->apply(phi_);
    pending_stages_["symmetrize"] = seconds_since(t0);
  }
  retire_empty_regions(phi_);
  if (!phi_.allFinite()) throw SolverError("multi-region flow: level set became non-finite");
}

void MultiRegionFlow::guard_step() {
  // Nonmonotone (Grippo–Lampariello–Lucidi) reference: the largest E_total of the step's origin
  // and the M records before it (M = line_search.nonmonotone_window; 0: the origin's).
  const size_t k = history_.size() - 1;
  const MultiRegionRecord origin = history_[k - 1];  // a copy: the retries push to history_
  const double E_origin = total_at_current_weight(origin);
  double E_ref = E_origin;
  {
    const size_t M = static_cast<size_t>(std::max(0, options_.line_search.nonmonotone_window));
    for (size_t i = k - 1 > M ? k - 1 - M : 0; i < k - 1; ++i)
      E_ref = std::max(E_ref, total_at_current_weight(history_[i]));
    // A continued trajectory (set_prior_records()): the window reaches back into its records.
    const size_t more = std::min(prior_.size(), k <= M ? M + 1 - k : 0);
    for (size_t i = prior_.size() - more; i < prior_.size(); ++i)
      E_ref = std::max(E_ref, total_at_current_weight(prior_[i]));
  }
  // Under a length schedule the earlier records are compared at the current α_L (for a fixed
  // α_L this is E_total itself). Armijo (line_search.armijo > 0): the bound is lowered by
  // c·τ·D, D the step's predicted rate (step()); the slack only absorbs round-off. A vanished
  // cut, or a one-sided patch that is no longer a disk, is never accepted.
  const auto accepts = [&](const MultiRegionRecord& r) {
    if (options_.one_sided.enabled && !r.patch_is_disk) return false;
    const double armijo =
        options_.line_search.armijo > 0 ? options_.line_search.armijo * r.tau * ls_rate_ : 0.0;
    return std::isfinite(r.E_total) && r.crossings > 0 &&
           r.E_total <= E_ref - armijo + 1e-12 * std::abs(E_ref);
  };
  double tau = history_.back().tau;
  int rejected = 0;
  double rejected_seconds = 0;
  bool exhausted = false;
  const int max_retries = line_search_retries(options_.line_search.max_retries,
                                              options_.line_search.retries_after_exhausted,
                                              origin.line_search_exhausted);
  while (!accepts(history_[k])) {
    if (rejected == max_retries) {
      // The smallest trial failed too: it is kept (E_total rose), flagged, and the run's report
      // counts such steps (a note in its summary). Going back to the origin and
      // stopping instead was measured worse: on spot (Hencky, normals:10, α 0.01) the first
      // exhausted search is a topology step at iteration 93 (two patches of one region merging
      // raises E_distortion 10x); stopping there left E_total at 0.0781, while keeping the trial
      // lets the flow re-split and reach 0.0672.
      exhausted = true;
      break;
    }
    rejected_seconds += history_[k].seconds;
    history_.pop_back();
    ++rejected;
    tau *= 0.5;
    advance(tau);
    evaluate();  // overwrites the cut, the Yamabe result and its factorization
  }
  MultiRegionRecord& r = history_[k];
  r.rejected_steps = rejected;
  r.line_search_exhausted = exhausted;
  r.ascent = rejected > 0 && r.E_total > E_origin + 1e-12 * std::abs(E_origin);
  if (rejected > 0) {
    r.stages["rejected_trials"] = rejected_seconds;
    r.seconds += rejected_seconds;
  }
  const bool restored = exhausted && restore_origin(origin, tau);
  if (restored) history_[k].line_search_exhausted = !accepts(history_[k]);
  if (options_.line_search.carry_tau)
    carry_trial_tau(history_[k], tau, restored);
  else if (options_.line_search.grow_after > 0)
    trial_level_.update(history_[k].rejected_steps, history_[k].line_search_exhausted,
                        options_.line_search.grow_after, options_.line_search.max_retries,
                        options_.line_search.probe_backoff);
}

// An exhausted search's kept trial is undone when E_total rose by more than
// line_search.restore_rise over the step's origin, or a one-sided patch stopped being a disk:
// φ goes back to the origin and is re-evaluated (one more evaluation; the record counts the
// undone trial as rejected). Returns whether it did.
bool MultiRegionFlow::restore_origin(const MultiRegionRecord& origin, double tau) {
  const size_t k = history_.size() - 1;
  const double E_origin = total_at_current_weight(origin);
  const double rise = options_.line_search.restore_rise;
  const bool lost_disk =
      options_.one_sided.enabled && !history_[k].patch_is_disk && origin.patch_is_disk;
  if (!lost_disk &&
      !(std::isfinite(rise) && !(history_[k].E_total <= E_origin + rise * std::abs(E_origin))))
    return false;
  const MultiRegionRecord tried = history_[k];
  history_.pop_back();
  phi_ = step_origin_;
  pending_stages_ = {};
  pending_islands_ = 0;
  last_tau_ = tau;
  evaluate();
  MultiRegionRecord& back = history_[k];
  back.rejected_steps = tried.rejected_steps + 1;
  back.stages["rejected_trials"] = tried.seconds;
  back.seconds += tried.seconds;
  return true;
}

// line_search.carry_tau: the next first trial τ grows after a first-try acceptance and stays
// after a backtrack (so that a step which needed τ/2 does not alternate between rejected and
// accepted), all capped by time_step. After an exhausted search it restarts from time_step (the
// move bound then decides): otherwise τ only ratchets down where the discrete energy is noisy.
// After a restore φ is unchanged, so is the direction: continue down the ladder instead.
void MultiRegionFlow::carry_trial_tau(const MultiRegionRecord& r, double tau, bool restored) {
  if (restored)
    ls_tau_ = std::max(tau / 2, options_.time_step * std::ldexp(1.0, -30));
  else if (r.line_search_exhausted)
    ls_tau_ = options_.time_step;
  else
    ls_tau_ = r.rejected_steps == 0 ? std::min(2 * tau, options_.time_step) : tau;
}

// The first trial's τ (time_step·2^−k, so the length step's factorizations are cached) and the
// clipped velocity `sigma_step` it moves with (|σ̂| ≤ speed_limit). Adaptive: τ is halved until
// the cut moves at most max_move mean edge lengths at the 95th percentile of |σ| (outliers
// beyond are clipped, which keeps a descent direction). Line search: the same with
// line_search.max_move (0: max_move), from the carried trial τ (line_search.carry_tau), or
// the move bound's τ·2^−k of the carried trial level with σ clipped at that τ, so that every cut
// vertex moves at most the bound (line_search_first_trial). Fixed:
// τ = time_step, no clipping. Then min_edge_move (Sec. 7.4): no cut vertex moves more than that
// many smallest edges (τ and the clipping as for max_move).
double MultiRegionFlow::step_size(Eigen::MatrixXd& sigma_step, double& speed_limit) const {
  const StepControl control = options_.step_control;
  double tau = options_.time_step;
  // One speed per cut vertex: on a crossing both regions' rates have the same magnitude.
  auto speeds = [&] {
    std::vector<double> out(static_cast<size_t>(sigma_step.rows()));
    for (Eigen::Index c = 0; c < sigma_step.rows(); ++c)
      out[c] = sigma_step.row(c).cwiseAbs().maxCoeff();
    return out;
  };
  if (control != StepControl::Fixed) {
    const bool ls = control == StepControl::LineSearch;
    const double bound =
        ls && options_.line_search.max_move > 0 ? options_.line_search.max_move : options_.max_move;
    const double move = bound * mean_edge_;
    const double cap = internal::length_step_cap(options_, mean_edge_);
    const double tau_max = std::min(ls && ls_tau_ > 0 ? ls_tau_ : options_.time_step, cap);
    const int level = ls && !options_.line_search.carry_tau ? trial_level_.level : 0;
    const FirstTrial first = line_search_first_trial(speeds(), tau_max, move, level);
    tau = first.tau;
    speed_limit = first.speed_limit;  // at this τ: a box of `move` around the cut
    sigma_step = sigma_step.cwiseMax(-speed_limit).cwiseMin(speed_limit);
  }
  if (options_.min_edge_move > 0 && sigma_step.rows() > 0) {
    const double bound = options_.min_edge_move * min_edge_;
    tau = adaptive_time_step(speeds(), tau, bound);
    speed_limit = std::min(speed_limit, bound / tau);
    sigma_step = sigma_step.cwiseMax(-speed_limit).cwiseMin(speed_limit);
  }
  return tau;
}

// evaluate() with a one-sided patch: E_distortion of region 0 only, its area and area term, and
// whether it is one disk (one_sided_patch.h).
void MultiRegionFlow::one_sided_terms(MultiRegionRecord& rec) const {
  const CutMesh patch = as_cut_mesh(cut_);
  switch (options_.energy) {
    case DistortionEnergy::Dirichlet:
      rec.E_distortion = yamabe_.dirichlet_energy[0];
      break;
    case DistortionEnergy::Hencky:
      rec.E_distortion = yamabe_.hencky_energy[0];
      break;
    case DistortionEnergy::RescaledDirichlet:
      rec.E_distortion = weighted_dirichlet_energy(patch, yamabe_.faces.cotan, yamabe_.u,
                                                   multi_cut_values(cut_, tm_, rescaling_))[0];
      break;
  }
  const double A = side_area(patch, yamabe_.faces.area, 0);
  rec.patch_area = A * scale_ * scale_;
  rec.E_area = area_energy(options_.one_sided, A);
  rec.patch_is_disk = side_topology(patch, 0).is_disk();
}

double MultiRegionFlow::total_at_current_weight(const MultiRegionRecord& r) const {
  return r.E_total + (options_.length_weight - r.length_weight) * r.cut_length_normalized;
}

// Length schedule (CutFlowOptions::length_weight_start): α_L before the next step.
void MultiRegionFlow::schedule_length_weight() {
  if (!(options_.length_weight_start > 0) || options_.length_schedule_span <= 0) return;
  const double alpha =
      scheduled_length_weight(options_.length_weight_start, final_length_weight_,
                              options_.length_schedule_span, static_cast<int>(history_.size()));
  if (alpha == options_.length_weight) return;
  options_.length_weight = alpha;
  length_smoothers_.set_alpha(alpha);
}

// run(): remembers φ when the last record has the lowest finite E_total of the run.
void MultiRegionFlow::keep_if_best() {
  const int k = static_cast<int>(history_.size()) - 1;
  if (k < 0 || !std::isfinite(history_[k].E_total)) return;
  if (best_record_ >= 0 && !(history_[k].E_total < history_[best_record_].E_total)) return;
  best_record_ = k;
  best_phi_ = phi_;
}

// Back to the best record's state: φ, then its cut and Yamabe solution (deterministic, so the
// same E_total); the re-evaluation's record is dropped.
void MultiRegionFlow::restore_best() {
  const int last = static_cast<int>(history_.size()) - 1;
  if (!options_.keep_best || best_record_ < 0 || best_record_ == last) return;
  phi_ = best_phi_;
  evaluate();
  history_.pop_back();
  written_record_ = best_record_;
}

namespace {

// The components of equal labels over the edges of `tm`, each as its vertices in breadth-first
// order from its lowest one, and per component whether it touches another label.
std::vector<std::vector<int>> label_components(const TriangleMesh& tm, const std::vector<int>& label,
                                               std::vector<char>& touches_other) {
  std::vector<std::vector<int>> nbr(static_cast<size_t>(tm.num_vertices()));
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) nbr[tm.F(f, c)].push_back(tm.F(f, (c + 1) % 3));
  std::vector<int> comp(label.size(), -1);
  std::vector<std::vector<int>> out;
  touches_other.clear();
  for (int s = 0; s < static_cast<int>(label.size()); ++s) {
    if (comp[s] >= 0) continue;
    std::vector<int> queue{s};
    comp[s] = s;
    bool other = false;
    for (size_t h = 0; h < queue.size(); ++h)
      for (int u : nbr[queue[h]]) {
        if (label[u] != label[s])
          other = true;
        else if (comp[u] < 0)
          comp[u] = s, queue.push_back(u);
      }
    out.push_back(std::move(queue));
    touches_other.push_back(other);
  }
  return out;
}

}  // namespace

// run(), at the end: patches (components of one region) covering less than min_patch_area() of
// the surface go to their neighbours one at a time, smallest first (each vertex to its
// second-lowest level set, as the islands after a step). A hand-over is kept when E_total stays
// within (1 + min_patch_rise()) of the written state's, else undone, so a small patch that
// relieves much distortion stays (spot, α 0.00055, normals:8: handing over all 11 small patches
// at once raised E_total by 34%). Such patches become charts nobody would cut out (spot, default
// run: two charts of 0.09% and 0.10% of the area). One evaluation per small patch, and one more
// if the last is undone (tries capped below); the kept state is a new record. Not for two regions
// (the plane inits keep the two-region flow's behaviour). Off unless set_min_patch_area() turns it
// on: every caller counting records would see one more. Returns whether it kept a hand-over.
bool MultiRegionFlow::absorb_small_patches() {
  const int before = written_record_;
  if (!(min_patch_area_ > 0) || before < 0 || num_regions() <= 2) return false;
  const double E_bound = history_[static_cast<size_t>(before)].E_total +
                         min_patch_rise_ * std::abs(history_[static_cast<size_t>(before)].E_total);
  const Eigen::VectorXd area = vertex_dual_areas(tm_);  // unit total
  std::vector<std::pair<int, int>> tried;  // (vertex, region) of patches whose hand-over failed
  Eigen::MatrixXd accepted = phi_;
  MultiRegionRecord kept;
  int absorbed = 0, tries = 0;
  // Each try is one evaluation (a Yamabe factorization): at most one per step the run took, and
  // 20 in all, so a mesh of many small pieces (motorbike: hundreds) does not outlast its flow.
  const int max_tries = std::clamp(static_cast<int>(history_.size()) - 1, 1, 20);
  bool last_kept = false;
  while (tries < max_tries) {
    // The smallest untried patch under the bound that touches another region.
    const std::vector<int> label = region_labels(accepted);
    std::vector<char> touches;
    const std::vector<std::vector<int>> comps = label_components(tm_, label, touches);
    std::vector<int> best;
    double best_area = min_patch_area_;
    for (size_t c = 0; c < comps.size(); ++c) {
      if (!touches[c]) continue;
      bool untried = true;
      double sum = 0;
      for (int v : comps[c]) {
        sum += area[v];
        for (const auto& t : tried) untried = untried && !(t.first == v && t.second == label[v]);
      }
      if (untried && sum < best_area) best_area = sum, best = comps[c];
    }
    if (best.empty()) break;
    const int k = label[best[0]];
    const Eigen::MatrixXd phi = handed_over(accepted, best, k);
    phi_ = phi;
    pending_stages_.clear();
    pending_islands_ = 0;
    last_tau_ = 0;
    evaluate();
    ++tries;
    const MultiRegionRecord r = history_.back();
    history_.pop_back();
    last_kept = std::isfinite(r.E_total) && r.crossings > 0 && r.E_total <= E_bound;
    if (last_kept)
      accepted = phi, kept = r, ++absorbed;
    else
      tried.emplace_back(best[0], k);
  }
  if (tries == 0) return false;
  if (absorbed > 0 && last_kept) {  // the state held is the kept record's
    history_.push_back(kept);
  } else {  // the last try was undone: back to the accepted state
    phi_ = accepted;
    pending_stages_.clear();
    evaluate();
    if (absorbed == 0) {  // the written state itself
      history_.pop_back();
      written_record_ = before;
      return false;
    }
  }
  written_record_ = static_cast<int>(history_.size()) - 1;
  history_.back().patches_absorbed = absorbed;
  return true;
}

Eigen::MatrixXd MultiRegionFlow::handed_over(Eigen::MatrixXd phi, const std::vector<int>& patch,
                                             int k) const {
  for (int v : patch) {
    double second = std::numeric_limits<double>::infinity();
    for (int r = 0; r < phi.cols(); ++r)
      if (r != k) second = std::min(second, phi(v, r));
    phi(v, k) = second + std::abs(second) + 1e-12;
  }
  project_level_set(phi);
  if (options_.redistance) phi = redistance_multi(*redistancer_, phi, band_);
  if (options_.symmetry) options_.symmetry->apply(phi);
  retire_empty_regions(phi);
  return phi;
}

std::vector<MultiRegionFlow::Patch> MultiRegionFlow::small_patches(double max_area) const {
  const std::vector<int> label = region_labels(phi_);
  std::vector<char> touches;
  const std::vector<std::vector<int>> comps = label_components(tm_, label, touches);
  // Parent faces -> their cut faces, whose areas (unit total) measure a patch as it is cut: the
  // dual areas of its vertices can be twice that for a thin patch.
  std::vector<std::vector<int>> pieces(static_cast<size_t>(tm_.num_faces()));
  for (int f = 0; f < static_cast<int>(cut_.face_parent.size()); ++f)
    pieces[cut_.face_parent[f]].push_back(f);
  std::vector<std::vector<int>> faces_of(static_cast<size_t>(tm_.num_vertices()));
  for (int f = 0; f < tm_.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) faces_of[tm_.F(f, c)].push_back(f);
  std::vector<int> seen(static_cast<size_t>(tm_.num_faces()), -1);
  std::vector<Patch> out;
  for (size_t c = 0; c < comps.size(); ++c) {
    if (!touches[c]) continue;
    Patch p;
    p.seed = comps[c].front();
    p.region = label[p.seed];
    p.vertices = static_cast<int>(comps[c].size());
    // Its region's part of every parent face at one of its vertices.
    for (int v : comps[c])
      for (int f : faces_of[v]) {
        if (seen[f] == static_cast<int>(c)) continue;
        seen[f] = static_cast<int>(c);
        for (int g : pieces[f])
          if (cut_.face_region[g] == p.region) p.area += yamabe_.faces.area[g];
      }
    if (p.area < max_area) out.push_back(p);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Patch& a, const Patch& b) { return a.area < b.area; });
  return out;
}

const MultiRegionRecord& MultiRegionFlow::hand_over_patch(int seed) {
  CUTFLOW_CHECK(seed >= 0 && seed < tm_.num_vertices(), "hand_over_patch: no such vertex");
  const std::vector<int> label = region_labels(phi_);
  std::vector<char> touches;
  for (const std::vector<int>& c : label_components(tm_, label, touches))
    if (std::find(c.begin(), c.end(), seed) != c.end()) {
      phi_ = handed_over(phi_, c, label[seed]);
      break;
    }
  pending_stages_.clear();
  pending_islands_ = 0;
  last_tau_ = 0;
  return evaluate();
}

const MultiRegionRecord& MultiRegionFlow::restore_state(const Eigen::MatrixXd& state) {
  CUTFLOW_CHECK(state.rows() == phi_.rows() && state.cols() == phi_.cols() && state.allFinite(),
                "restore_state: the level set does not match the flow's");
  phi_ = state;
  pending_stages_.clear();
  pending_islands_ = 0;
  last_tau_ = 0;
  return evaluate();
}

StopReason MultiRegionFlow::run(const std::function<void(const MultiRegionRecord&)>& on_iteration) {
  best_record_ = -1;
  keep_if_best();  // a state evaluated before run()
  StopReason why;
  try {
    why = internal::run_iterations(
        options_, history_, [&] { evaluate(); },
        [&] {
          schedule_length_weight();
          if (try_nucleation()) return;  // a kept nucleation is this iteration's record
          step();
          evaluate();
          if (options_.step_control == StepControl::LineSearch) guard_step();
        },
        [&](const MultiRegionRecord& r) {
          keep_if_best();
          if (on_iteration) on_iteration(r);
        },
        options_.length_weight_start > 0 ? options_.length_schedule_span : 0);
  } catch (...) {  // an interrupting callback: the best state is still the one to write
    try {
      restore_best();
    } catch (...) {
    }
    throw;
  }
  restore_best();
  if (absorb_small_patches() && on_iteration) on_iteration(history_.back());
  return why;
}

}  // namespace cutflow
