#include "cutflow/flow/multi_region_flow.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/smooth_along_cut.h"
#include "cutflow/flow/symmetry.h"
#include "cutflow/flow/vertex_penalty.h"
#include "cutflow/geometry/operators.h"
#include "flow_common.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace cutflow {
namespace {

// Islands below this many mean vertex areas are removed after each step (advance()).
constexpr double kIslandVertexAreas = 1.0;

using internal::Clock;
using internal::seconds_since;

// Values at every cut-mesh vertex: linear along crossed edges; a triple point takes the mean of
// its parent face's corners.
Eigen::VectorXd multi_cut_values(const MultiCutMesh& cut, const TriangleMesh& parent,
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

// Sliver smoothing (Sec. 6.2) per region: at cut vertices of sub-triangles with aspect ratio
// above max_aspect, σ_{·,k} becomes the mean over its cut neighbours that also meet region k.
Eigen::MatrixXd smooth_multi_slivers(const MultiCutMesh& cut, const Eigen::MatrixXd& sigma,
                                     double max_aspect) {
  const int m = cut.num_cut_vertices(), n0 = cut.num_parent_vertices;
  const std::vector<char> sliver = sliver_cut_vertices(cut.tm, n0, m, max_aspect);
  std::vector<std::vector<int>> nbr(m);
  for (const auto& s : cut.segments) {
    nbr[s[0] - n0].push_back(s[1] - n0);
    nbr[s[1] - n0].push_back(s[0] - n0);
  }
  Eigen::MatrixXd out = sigma;
  for (int c = 0; c < m; ++c) {
    if (!sliver[c]) continue;
    for (int k : cut.cut_vertex_regions(c)) {
      double sum = 0;
      int count = 0;
      for (int j : nbr[c]) {
        const auto R = cut.cut_vertex_regions(j);
        if (std::find(R.begin(), R.end(), k) != R.end()) sum += sigma(j, k), ++count;
      }
      if (count > 0) out(c, k) = sum / count;
    }
  }
  return out;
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

}  // namespace

// === the flow ====================================================================================

MultiRegionFlow::MultiRegionFlow(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                                 const CutFlowOptions& options)
    : options_(options), tm_(tm) {
  CUTFLOW_CHECK(phi.rows() == tm.num_vertices(),
                "multi-region flow: level set has " + std::to_string(phi.rows()) + " rows for " +
                    std::to_string(tm.num_vertices()) + " vertices");
  CUTFLOW_CHECK(phi.cols() >= 2, "multi-region flow: need at least two regions");
  CUTFLOW_CHECK(phi.allFinite(), "multi-region flow: level set has non-finite values");
  scale_ = internal::scale_to_unit_area(tm_, options_, "multi-region flow");
  phi_ = phi / scale_;
  mean_edge_ = mean_edge_length(tm_);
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
  rec.E_total =
      rec.E_distortion + options_.length_weight * rec.cut_length_normalized + rec.E_penalty;
  rec.region_patches = region_patch_counts(cut_);
  for (int p : rec.region_patches) rec.regions += p > 0, rec.patches += p;
  rec.triple_points = cut_.num_triple_points();
  rec.crossings = cut_.num_crossings();
  if (!history_.empty()) {
    const auto& before = history_.back();
    for (int k = 0; k < num_regions(); ++k)
      rec.topology_events += before.region_patches[k] != rec.region_patches[k];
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
  const Eigen::MatrixXd density =
      gradient_density(options_.energy, cut_, yamabe_, dirichlet_, a_cut);
  sigma_ = smooth_multi_slivers(cut_, multi_shape_gradient(cut_, density), options_.sliver_aspect);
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
  // One speed per cut vertex: on a crossing both regions' rates have the same magnitude, so
  // this matches CutFlow's per-crossing |σ| for two regions.
  std::vector<double> speeds(static_cast<size_t>(sigma_.rows()));
  for (Eigen::Index c = 0; c < sigma_.rows(); ++c) speeds[c] = sigma_.row(c).cwiseAbs().maxCoeff();
  const double tau = adaptive_time_step(speeds, internal::length_step_cap(options_, mean_edge_),
                                        options_.max_move * mean_edge_);
  const double limit = options_.max_move * mean_edge_ / tau;  // clip outliers, as CutFlow
  const Eigen::MatrixXd sigma_step = sigma_.cwiseMax(-limit).cwiseMin(limit);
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
  pending_islands_ = islands_->remove(phi_, kIslandVertexAreas / tm_.num_vertices());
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
  double E_ref = origin.E_total;
  {
    const size_t M = static_cast<size_t>(std::max(0, options_.line_search.nonmonotone_window));
    for (size_t i = k - 1 > M ? k - 1 - M : 0; i < k - 1; ++i)
      E_ref = std::max(E_ref, history_[i].E_total);
  }
  const auto accepts = [&](const MultiRegionRecord& r) {
    return std::isfinite(r.E_total) && r.E_total <= E_ref + 1e-12 * std::abs(E_ref);
  };
  double tau = history_.back().tau;
  int rejected = 0;
  double rejected_seconds = 0;
  bool exhausted = false;
  while (!accepts(history_[k])) {
    if (rejected == options_.line_search.max_retries) {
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
  if (rejected > 0) {
    r.stages["rejected_trials"] = rejected_seconds;
    r.seconds += rejected_seconds;
  }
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
  if (best_record_ < 0 || best_record_ == last) return;
  phi_ = best_phi_;
  evaluate();
  history_.pop_back();
  written_record_ = best_record_;
}

StopReason MultiRegionFlow::run(const std::function<void(const MultiRegionRecord&)>& on_iteration) {
  best_record_ = -1;
  keep_if_best();  // a state evaluated before run()
  StopReason why;
  try {
    why = internal::run_iterations(
        options_, history_, [&] { evaluate(); },
        [&] {
          step();
          evaluate();
          if (options_.step_control == StepControl::LineSearch) guard_step();
        },
        [&](const MultiRegionRecord& r) {
          keep_if_best();
          if (on_iteration) on_iteration(r);
        });
  } catch (...) {  // an interrupting callback: the best state is still the one to write
    try {
      restore_best();
    } catch (...) {
    }
    throw;
  }
  restore_best();
  return why;
}

}  // namespace cutflow
