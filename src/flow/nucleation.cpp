#include "cutflow/flow/nucleation.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"
#include "flow_common.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace cutflow {
namespace {

using internal::Clock;
using internal::seconds_since;

// E_distortion restricted to the faces of `region` (only those change when a disk is seeded in
// one of its patches), per energy as in solve_multi_yamabe / weighted_dirichlet_energy.
double region_energy(DistortionEnergy energy, const MultiCutMesh& cut, const MultiYamabeResult& y,
                     const Eigen::VectorXd& a_cut, int region, const Eigen::VectorXd& u) {
  const Eigen::MatrixX3d& cot = y.faces.cotan;
  double e = 0;
  for (int f = 0; f < cut.tm.num_faces(); ++f) {
    if (cut.face_region[f] != region) continue;
    for (int c = 0; c < 3; ++c) {
      const int i = cut.tm.F(f, c), j = cut.tm.F(f, (c + 1) % 3), k = cut.tm.F(f, (c + 2) % 3);
      switch (energy) {
        case DistortionEnergy::Dirichlet:
          e += 0.5 * cot(f, c) * (u[j] - u[k]) * (u[j] - u[k]);
          break;
        case DistortionEnergy::RescaledDirichlet:
          e += 0.5 * cot(f, c) * 0.5 * (a_cut[j] + a_cut[k]) * (u[j] - u[k]) * (u[j] - u[k]);
          break;
        case DistortionEnergy::Hencky:
          e += y.faces.area[f] / 3.0 * u[i] * u[i];
          break;
      }
    }
  }
  return e;
}

// The patches (components of equally labelled parent vertices joined by edges) of `labels`.
std::vector<std::vector<int>> label_components(const TriangleMesh& tm,
                                               const std::vector<int>& labels) {
  const int n = tm.num_vertices();
  std::vector<std::vector<int>> nbr(static_cast<size_t>(n));
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = tm.F(f, c), b = tm.F(f, (c + 1) % 3);
      if (labels[a] == labels[b]) nbr[a].push_back(b), nbr[b].push_back(a);
    }
  std::vector<char> seen(static_cast<size_t>(n), 0);
  std::vector<std::vector<int>> out;
  for (int s = 0; s < n; ++s) {
    if (seen[s]) continue;
    std::vector<int> queue{s};
    seen[s] = 1;
    for (size_t h = 0; h < queue.size(); ++h)
      for (int v : nbr[queue[h]])
        if (!seen[v]) seen[v] = 1, queue.push_back(v);
    out.push_back(std::move(queue));
  }
  return out;
}

// The level set d = r inside faces whose corners all have finite d: its length and the
// length-weighted means of per-vertex values along it.
struct Rim {
  double length = 0;
  std::vector<double> integrals;  // ∫ value ds per field
};
Rim rim_integrals(const TriangleMesh& tm, const Eigen::VectorXd& d, double r,
                  const std::vector<const Eigen::VectorXd*>& fields,
                  const std::vector<int>& faces) {
  Rim rim;
  rim.integrals.assign(fields.size(), 0.0);
  for (int f : faces) {
    Eigen::Vector3d p[2];
    double val[2][4] = {};
    int m = 0;
    for (int c = 0; c < 3 && m < 2; ++c) {
      const int a = tm.F(f, c), b = tm.F(f, (c + 1) % 3);
      if ((d[a] < r) == (d[b] < r)) continue;
      const double t = (r - d[a]) / (d[b] - d[a]);
      p[m] = (1 - t) * tm.V.row(a).transpose() + t * tm.V.row(b).transpose();
      for (size_t k = 0; k < fields.size(); ++k)
        val[m][k] = (1 - t) * (*fields[k])[a] + t * (*fields[k])[b];
      ++m;
    }
    if (m < 2) continue;
    const double len = (p[1] - p[0]).norm();
    rim.length += len;
    for (size_t k = 0; k < fields.size(); ++k)
      rim.integrals[k] += len * 0.5 * (val[0][k] + val[1][k]);
  }
  return rim;
}

}  // namespace

std::vector<NucleationCandidate> nucleation_candidates(
    const TriangleMesh& tm, const Redistancer& redistancer, const MultiCutMesh& cut,
    const MultiYamabeResult& y, const DirichletSolver& solver, DistortionEnergy energy,
    const Eigen::VectorXd& a_cut, double length_weight, const Eigen::VectorXd& eta,
    double mean_edge, const NucleationOptions& options) {
  std::vector<NucleationCandidate> out;
  const int n0 = cut.num_parent_vertices, n = cut.tm.num_vertices();
  if (n0 != tm.num_vertices() || y.u.size() != n || options.candidates <= 0) return out;
  const Eigen::VectorXd& u = y.u;
  const std::vector<int>& label = cut.vertex_region;
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  const std::vector<char> boundary = boundary_vertex_flags(tm);

  // Each patch's vertex of largest |u|, ranked by ū² (Dirichlet: the gain ū²/ḡ, ḡ varying only
  // logarithmically) or ū²·area (Hencky: ∫u² over the patch responds, not only near x₀).
  struct Peak {
    int vertex;
    double score;
  };
  std::vector<Peak> peaks;
  for (const auto& patch : label_components(tm, label)) {
    int best = -1;
    double patch_area = 0;
    for (int v : patch) {
      patch_area += area[v];
      if (!y.fixed[v] && !boundary[v] && (best < 0 || std::abs(u[v]) > std::abs(u[best]))) best = v;
    }
    if (best < 0 || !(std::abs(u[best]) > 0)) continue;
    const double s = u[best] * u[best] * (energy == DistortionEnergy::Hencky ? patch_area : 1.0);
    peaks.push_back({best, s});
  }
  std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
    return a.score > b.score || (a.score == b.score && a.vertex < b.vertex);
  });
  if (static_cast<int>(peaks.size()) > options.candidates) peaks.resize(options.candidates);

  const double r_min = options.min_radius * mean_edge, r_max = options.max_radius * mean_edge;
  const double clearance_margin = 1.5 * mean_edge;
  for (const Peak& peak : peaks) {
    const int x0 = peak.vertex, k = label[x0];
    FastMarchingOptions fm;
    fm.max_distance = r_max + clearance_margin + 2 * mean_edge;
    const Eigen::VectorXd d = redistancer.distance({x0}, {0.0}, fm);
    // Room for the disk: its rim at least 1.5 edges from another region and the boundary.
    double clearance = std::numeric_limits<double>::infinity();
    for (int v = 0; v < n0; ++v) {
      if (!std::isfinite(d[v])) continue;
      if (label[v] != k || boundary[v]) clearance = std::min(clearance, d[v]);
    }
    const double r_hi = std::min(r_max, clearance - clearance_margin);
    if (!(r_hi >= r_min)) continue;
    std::vector<int> faces;
    for (int f = 0; f < tm.num_faces(); ++f)
      if (std::isfinite(d[tm.F(f, 0)]) && std::isfinite(d[tm.F(f, 1)]) &&
          std::isfinite(d[tm.F(f, 2)]))
        faces.push_back(f);
    // The Green's function of the cut's Yamabe operator at x₀ (one back-substitution).
    Eigen::MatrixXd source = Eigen::MatrixXd::Zero(n, 1);
    source(x0, 0) = 1.0;
    const Eigen::VectorXd g = solver.solve(source, Eigen::MatrixXd::Zero(n, 1)).col(0);
    const Eigen::VectorXd u_parent = u.head(n0), g_parent = g.head(n0);
    const Eigen::VectorXd eta_parent =
        eta.size() == n0 ? Eigen::VectorXd(eta) : Eigen::VectorXd::Zero(n0);
    const double E0 = region_energy(energy, cut, y, a_cut, k, u);
    NucleationCandidate best;
    best.predicted_change = std::numeric_limits<double>::infinity();
    for (double r = r_min; r <= r_hi * (1 + 1e-12); r *= 1.25) {
      const Rim rim = rim_integrals(tm, d, r, {&g_parent, &u_parent, &eta_parent}, faces);
      if (!(rim.length > 0)) continue;
      NucleationCandidate c;
      c.vertex = x0;
      c.region = k;
      c.u = u[x0];
      c.radius = r;
      c.rim_length = rim.length;
      c.green_rim = rim.integrals[0] / rim.length;
      c.u_rim = rim.integrals[1] / rim.length;
      if (!(c.green_rim > 0)) continue;
      c.predicted_dirichlet_change = -c.u_rim * c.u_rim / c.green_rim;
      Eigen::VectorXd u_new = u;
      for (int v = 0; v < n0; ++v)  // g vanishes outside x₀'s patch (its own block)
        if (label[v] == k) u_new[v] -= c.u_rim * std::clamp(g[v] / c.green_rim, 0.0, 1.0);
      c.predicted_distortion_change = region_energy(energy, cut, y, a_cut, k, u_new) - E0;
      c.added_length_cost = length_weight * rim.length + rim.integrals[2];
      c.predicted_change = c.predicted_distortion_change + c.added_length_cost;
      if (c.predicted_change < best.predicted_change) best = c;
    }
    if (best.vertex >= 0) out.push_back(best);
  }
  std::sort(out.begin(), out.end(), [](const NucleationCandidate& a, const NucleationCandidate& b) {
    return a.predicted_change < b.predicted_change;
  });
  return out;
}

Eigen::MatrixXd nucleated_level_sets(const Eigen::MatrixXd& phi, const Eigen::VectorXd& distance,
                                     double radius, int host, int column) {
  CUTFLOW_CHECK(distance.size() == phi.rows(), "nucleation: distance has the wrong size");
  CUTFLOW_CHECK(
      host >= 0 && host < phi.cols() && column >= 0 && column <= phi.cols() && column != host,
      "nucleation: bad region or column");
  Eigen::MatrixXd out = phi;
  if (column == phi.cols()) out.conservativeResize(Eigen::NoChange, phi.cols() + 1);
  const double far = 1.0 + 4.0 * std::max(phi.cwiseAbs().maxCoeff(), radius);
  for (Eigen::Index v = 0; v < out.rows(); ++v) {
    const double d = distance[v];
    out(v, column) = std::isfinite(d) ? std::min(d - radius, far) : far;
    if (d < radius) out(v, host) = std::max(out(v, host), radius - d);
  }
  return out;
}

// === MultiRegionFlow's nucleation step (run()) ===================================================

std::vector<NucleationCandidate> MultiRegionFlow::nucleation_candidates() const {
  if (history_.empty()) throw Error("multi-region flow: nucleation_candidates() before evaluate()");
  const Eigen::VectorXd a_cut = options_.energy == DistortionEnergy::RescaledDirichlet
                                    ? internal::multi_cut_values(cut_, tm_, rescaling_)
                                    : Eigen::VectorXd();
  return cutflow::nucleation_candidates(tm_, *redistancer_, cut_, yamabe_, dirichlet_,
                                        options_.energy, a_cut, options_.length_weight,
                                        options_.length_penalty, mean_edge_, options_.nucleation);
}

// Before a step of run(): every nucleation.interval iterations (with nucleation.stagnation only
// once the flow's progress over that many records is under it), the candidates of the current state
// (nucleation_candidates); the best with a predicted decrease is evaluated as a trial (its φ: the
// disk in a free column, projected, redistanced) and kept when its E_total is below the current
// record's. A kept trial is this iteration's record (no step is taken, so the record count is as
// without nucleation); an undone one goes back to the state before it without re-solving (the
// factorization is swapped back) and the step follows. Off with a one-sided patch (its one region 0
// is the patch), symmetry and a length schedule.
bool MultiRegionFlow::try_nucleation() {
  const NucleationOptions& opt = options_.nucleation;
  if (opt.max_tries <= 0 || nucleation_tries_ >= opt.max_tries || options_.one_sided.enabled ||
      options_.symmetry || options_.length_weight_start > 0 || history_.empty())
    return false;
  if (nucleation_wait_ > 0) {
    --nucleation_wait_;
    return false;
  }
  if (opt.stagnation > 0) {  // only where the flow makes little progress
    const size_t m = history_.size(), w = static_cast<size_t>(std::max(1, opt.interval));
    if (m <= w) return false;
    double recent = std::numeric_limits<double>::infinity(), earlier = recent;
    for (size_t i = 0; i < m; ++i)
      (i + w >= m ? recent : earlier) =
          std::min(i + w >= m ? recent : earlier, total_at_current_weight(history_[i]));
    if (recent < earlier - opt.stagnation * std::abs(earlier)) return false;
  }
  nucleation_wait_ = std::max(0, opt.interval - 1);
  const auto t0 = Clock::now();
  const std::vector<NucleationCandidate> candidates = nucleation_candidates();
  const double predict_seconds = seconds_since(t0);
  if (candidates.empty() || !(candidates.front().predicted_change < 0)) {
    pending_stages_["nucleation_check"] = predict_seconds;
    return false;
  }
  const NucleationCandidate& c = candidates.front();
  const MultiRegionRecord before = history_.back();
  // A column of a region that owns no vertex, else a new one.
  int column = num_regions();
  {
    std::vector<char> used(static_cast<size_t>(num_regions()), 0);
    for (int l : region_labels(phi_)) used[static_cast<size_t>(l)] = 1;
    for (int k = 0; k < num_regions(); ++k)
      if (!used[k]) {
        column = k;
        break;
      }
  }
  FastMarchingOptions fm;
  fm.max_distance = c.radius + band_.max_distance;
  Eigen::MatrixXd phi = nucleated_level_sets(phi_, redistancer_->distance({c.vertex}, {0.0}, fm),
                                             c.radius, c.region, column);
  project_level_set(phi);
  if (options_.redistance) phi = redistance_multi(*redistancer_, phi, band_);

  // The trial: evaluated like a step's, into a second solver so that an undone trial needs no
  // re-solve of the state before it.
  Eigen::MatrixXd phi_before = phi_;
  MultiCutMesh cut_before = cut_;
  MultiYamabeResult yamabe_before = yamabe_;
  const double tau_before = last_tau_;
  DirichletSolver trial;
  trial.set_parent(dirichlet_);
  std::swap(trial, dirichlet_);
  ++nucleation_tries_;
  phi_ = phi;
  last_tau_ = 0;
  pending_stages_["nucleation_check"] = predict_seconds;
  const MultiRegionRecord& r = evaluate();
  NucleationTry log;
  log.record = r.iter;
  log.candidate = c;
  log.E_before = total_at_current_weight(before);
  log.E_after = r.E_total;
  log.E_distortion_before = before.E_distortion;
  log.E_distortion_after = r.E_distortion;
  log.length_before = before.cut_length_normalized;
  log.length_after = r.cut_length_normalized;
  const bool added = column < static_cast<int>(r.region_patches.size()) &&
                     r.region_patches[static_cast<size_t>(column)] > 0;
  log.kept = added && std::isfinite(r.E_total) && r.crossings > 0 &&
             r.E_total < log.E_before - 1e-12 * std::abs(log.E_before);
  nucleation_log_.push_back(log);
  if (log.kept) {
    history_.back().nucleated = true;
    nucleation_wait_ = std::max(0, opt.interval - 1);
    return true;
  }
  // Undone: the state before the trial, its factorization swapped back.
  const double trial_seconds = history_.back().seconds;
  history_.pop_back();
  written_record_ = static_cast<int>(history_.size()) - 1;
  std::swap(trial, dirichlet_);
  phi_ = std::move(phi_before);
  cut_ = std::move(cut_before);
  yamabe_ = std::move(yamabe_before);
  last_tau_ = tau_before;
  pending_stages_.clear();
  pending_islands_ = 0;
  pending_stages_["nucleation_trial"] = trial_seconds;
  return false;
}

}  // namespace cutflow
