#include "cutflow/flow/distortion_target.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/distortion_energy.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cutflow {

double predicted_mean_abs_log_area(const Eigen::VectorXd& u, const TriangleMesh& cut_mesh,
                                   const FaceOperators& faces) {
  CUTFLOW_CHECK(u.size() == cut_mesh.num_vertices() && faces.area.size() == cut_mesh.num_faces(),
                "predicted distortion: scale factor or face areas do not match the cut mesh");
  double weighted = 0, area = 0;
  for (int f = 0; f < cut_mesh.num_faces(); ++f) {
    const double a = faces.area[f];
    if (!(a > 0)) continue;
    double s = 0;
    for (int c = 0; c < 3; ++c) s += std::abs(2.0 * u[cut_mesh.F(f, c)]);
    weighted += a * s / 3.0;
    area += a;
  }
  return area > 0 ? weighted / area : 0.0;
}

double search_penalty_scale(DistortionEnergy energy) {
  return 0.06 * default_length_weight(energy);
}

double retarget(double predicted_target, double predicted, double flattened) {
  CUTFLOW_CHECK(predicted_target > 0, "distortion target: the predicted target must be positive");
  if (!(flattened > 0) || !(predicted > 0)) return predicted_target;
  return 0.95 * predicted_target * std::min(1.0, predicted / flattened);
}

namespace {

const TriangleMesh& cut_mesh_of(const MultiRegionFlow& f) { return f.cut().tm; }
// The record whose state the flow holds after run() (MultiRegionFlow: its lowest E_total).
int written_record(const MultiRegionFlow& f) { return f.iteration_written(); }

// A stage's options at length weight α. A seam penalty η (--penalty, --hide-from) is the paper's
// α + s η at every stage, scaled by the constant s = search_penalty_scale() (0.003 for Hencky):
// weak against the large α of the first stages, where the seams of the start are sorted, strong
// once the search has lowered α. Measured (example 04's camera, W 10, normals:8, Hencky, D 0.1,
// visible cut and flattened mean |log area| against the free run, three rescalings of the mesh
// by 1, 1 + 1e-12 and 1 + 2^-48): spot 32% at 1.23x, 46% at 1.09x, 32% at 1.24x; hand.off 33% at
// 1.21x, 59% at 0.98x, 48% at 1.04x. Scaled by max(α, 0.001) instead (before, issue 19): spot
// 54% at 1.19x, 57% at 1.07x; hand 48% at 1.26x, 41% at 1.05x. s = 0.002: spot 40% at 1.16x,
// hand 54% at 1.08x. Unscaled (s = 1) η took over as the search lowered α (knight 3.9x);
// fully relative (α(1 + η)) it vanished with α (spot 80% visible). `penalty_factor` < 1: the
// relaxation stages (DistortionTargetOptions::penalty_relaxation).
CutFlowOptions with_length_weight(const CutFlowOptions& options, double alpha,
                                  double penalty_factor = 1) {
  CutFlowOptions o = options;
  o.length_weight = alpha;
  if (o.length_penalty.size() > 0)
    o.length_penalty *= penalty_factor * search_penalty_scale(options.energy);
  return o;
}

template <class Flow, class Phi, class Record>
DistortionTargetResult search(const TriangleMesh& tm, const Phi& phi0,
                              const CutFlowOptions& options, const DistortionTargetOptions& target,
                              std::unique_ptr<Flow>& out,
                              const std::function<void(const Record&)>& on_iteration,
                              const std::function<void(const AlphaStage&)>& on_stage) {
  CUTFLOW_CHECK(target.max_distortion > 0 && std::isfinite(target.max_distortion),
                "--max-distortion must be a positive number");
  CUTFLOW_CHECK(target.predicted_target >= 0 && target.alpha_start >= 0 &&
                    target.stage_iterations > 0 && target.max_stages > 0 && target.growth > 1 &&
                    target.bracket_ratio > 1 && target.penalty_factor > 0 &&
                    target.relaxation_stages >= 0 && target.penalty_relaxation > 0 &&
                    target.penalty_relaxation < 1,
                "distortion target: bad search settings");
  const double goal = target.predicted_target > 0 ? target.predicted_target : target.max_distortion;
  double alpha =
      target.alpha_start > 0 ? target.alpha_start : default_length_weight(options.energy);
  CUTFLOW_CHECK(alpha > 0, "distortion target: the first length weight must be positive");

  DistortionTargetResult result;
  std::vector<Phi> ends;  // each stage's final level set (input units)
  // Each stage's records up to its final state, as many as the nonmonotone window reaches.
  std::vector<std::vector<Record>> tails;
  double alpha_meet = 0, alpha_fail = std::numeric_limits<double>::infinity();
  Phi start = phi0;
  int start_stage = -1;  // the stage whose end `start` is (-1: phi0)
  // Runs one stage at (α, penalty factor) from `from` (the end of stage `from_stage`; -1: not a
  // stage's end) and records it. A later stage continues its start stage's trajectory: its line
  // search starts at the trial level the last stage ended with, and its nonmonotone reference
  // reaches back into the start stage's records.
  auto run_stage = [&](double a, double factor, const Phi& from, bool later,
                       int from_stage = -1) -> const AlphaStage& {
    CutFlowOptions o = with_length_weight(options, a, factor);
    if (later) o.max_iterations = std::min(options.max_iterations, target.stage_iterations);
    if (later && out) o.line_search.start_level = out->trial_level();
    out = std::make_unique<Flow>(tm, from, o);
    if (later && from_stage >= 0)  // at this stage's penalty; α is re-scored by the flow
      out->set_prior_records(with_penalty_scaled(
          tails[static_cast<size_t>(from_stage)],
          factor / result.path[static_cast<size_t>(from_stage)].penalty_factor));
    const StopReason why = out->run(on_iteration);
    result.last_stop = why;
    const int written = written_record(*out);
    const Record& last = out->history()[static_cast<size_t>(written)];
    AlphaStage s;
    s.iteration_written = written;
    s.alpha = a;
    s.penalty_factor = factor;
    s.iterations = static_cast<int>(out->history().size()) - 1;
    s.stop_reason = to_string(why);
    s.predicted_distortion =
        predicted_mean_abs_log_area(out->yamabe().u, cut_mesh_of(*out), out->yamabe().faces);
    s.cut_length_normalized = last.cut_length_normalized;
    s.E_total = last.E_total;
    // A vanished cut leaves a closed surface unflattenable: never a solution.
    s.has_cut = why != StopReason::CutVanished && last.crossings > 0;
    s.meets = s.has_cut && s.predicted_distortion <= goal;
    result.path.push_back(s);
    ends.push_back(out->phi());
    const auto& h = out->history();
    const size_t window = static_cast<size_t>(std::max(0, o.line_search.nonmonotone_window)) + 1;
    const size_t end = static_cast<size_t>(written) + 1;
    tails.emplace_back(h.begin() + static_cast<std::ptrdiff_t>(end - std::min(window, end)),
                       h.begin() + static_cast<std::ptrdiff_t>(end));
    if (on_stage) on_stage(s);
    return result.path.back();
  };
  for (int stage = 0; stage < target.max_stages; ++stage) {
    const AlphaStage& s = run_stage(alpha, target.penalty_factor, start, stage > 0, start_stage);
    if (s.stop_reason == to_string(StopReason::Interrupted)) break;

    if (s.meets)
      alpha_meet = std::max(alpha_meet, alpha);
    else
      alpha_fail = std::min(alpha_fail, alpha);
    // The next stage starts from the longest-seamed state that met the target at the largest α
    // (shortening seams is the flow's natural direction), else from the least distorted one.
    int from = -1;
    for (int k = 0; k < static_cast<int>(result.path.size()); ++k) {
      const AlphaStage& p = result.path[k];
      if (from < 0) {
        from = k;
        continue;
      }
      const AlphaStage& q = result.path[from];
      const bool better = alpha_meet > 0 ? (p.meets && (!q.meets || p.alpha > q.alpha))
                                         : p.predicted_distortion < q.predicted_distortion;
      if (better) from = k;
    }
    start = ends[from];
    start_stage = from;
    // Lowering α no longer pays: the prediction fell by less than 2% over the last stage (the
    // flow moves the cuts it has and adds none, so the seams stop growing).
    const size_t m = result.path.size();
    if (alpha_meet == 0 && m >= 2 && !result.path[m - 2].meets &&
        result.path[m - 1].alpha < result.path[m - 2].alpha &&
        result.path[m - 1].predicted_distortion > 0.98 * result.path[m - 2].predicted_distortion)
      break;
    if (!std::isfinite(alpha_fail))
      alpha *= target.growth;
    else if (alpha_meet == 0)
      alpha /= target.growth;
    else if (alpha_fail / alpha_meet < target.bracket_ratio)
      break;
    else
      alpha = std::sqrt(alpha_meet * alpha_fail);
  }

  // No stage met the target with the seam penalty: relax the penalty by penalty_relaxation per
  // stage at the least distorted stage's α, each stage continuing from the last, until one meets
  // it. Starting from the penalized state keeps the seams where the penalty put them; only the
  // ones the distortion needs come back (hidden from example 04's camera at the defaults: spot
  // 39%-43% of the free run's visible cut at 1.17x-1.21x its distortion, D met, at three
  // rescalings of the mesh; without the relaxation 32%-35% at 1.23x-1.26x, D missed).
  if (options.length_penalty.size() > 0 && alpha_meet == 0 && !result.path.empty() &&
      result.last_stop != StopReason::Interrupted) {
    int best = 0;
    for (int k = 1; k < static_cast<int>(result.path.size()); ++k)
      if (result.path[k].predicted_distortion < result.path[best].predicted_distortion) best = k;
    const double a = result.path[best].alpha;
    double factor = result.path[best].penalty_factor;
    Phi from = ends[best];
    // Each relaxation stage continues its start stage's trajectory (issue 15: hidden from example
    // 04's camera, rejected trials in these stages spot 7 -> 2 of 82, hand 7 -> 5 of 82).
    int from_stage = best;
    for (int k = 0; k < target.relaxation_stages; ++k) {
      factor *= target.penalty_relaxation;
      const AlphaStage& s = run_stage(a, factor, from, true, from_stage);
      if (s.stop_reason == to_string(StopReason::Interrupted) || s.meets) break;
      from = ends.back();
      from_stage = static_cast<int>(result.path.size()) - 1;
    }
  }

  // The shortest seams that meet the target, else the least distortion.
  int chosen = 0;
  for (int k = 1; k < static_cast<int>(result.path.size()); ++k) {
    const AlphaStage& p = result.path[k];
    const AlphaStage& q = result.path[chosen];
    const bool better = p.meets != q.meets ? p.meets
                        : p.meets          ? p.cut_length_normalized < q.cut_length_normalized
                                           : p.predicted_distortion < q.predicted_distortion;
    if (better) chosen = k;
  }
  result.chosen = chosen;
  result.final_alpha = result.path[chosen].alpha;
  result.reached = result.path[chosen].meets;
  result.stage_phi = std::move(ends);
  if (chosen != static_cast<int>(result.path.size()) - 1)
    restore_stage(tm, options, result, chosen, out);
  return result;
}

}  // namespace

void restore_stage(const TriangleMesh& tm, const CutFlowOptions& options,
                   const DistortionTargetResult& found, int k,
                   std::unique_ptr<MultiRegionFlow>& flow) {
  CUTFLOW_CHECK(k >= 0 && k < static_cast<int>(found.path.size()) &&
                    found.stage_phi.size() == found.path.size(),
                "distortion target: no such stage to restore");
  const AlphaStage& s = found.path[static_cast<size_t>(k)];
  // A stage's level set is a redistanced distance function, so the constructor's redistancing
  // keeps its zero set.
  flow = std::make_unique<MultiRegionFlow>(tm, found.stage_phi[static_cast<size_t>(k)],
                                           with_length_weight(options, s.alpha, s.penalty_factor));
  flow->evaluate();
}

int shortest_flattened_within(std::vector<AlphaStage>& path, int chosen, double D,
                              const std::function<StageFlattening(int)>& flatten) {
  CUTFLOW_CHECK(chosen >= 0 && chosen < static_cast<int>(path.size()) &&
                    !std::isnan(path[static_cast<size_t>(chosen)].flattened_distortion) &&
                    !std::isnan(path[static_cast<size_t>(chosen)].flattened_seam),
                "distortion target: the chosen stage's flattening must be measured");
  const AlphaStage& c = path[static_cast<size_t>(chosen)];
  const bool chosen_meets = c.flattened_distortion <= D;
  std::vector<int> candidates;
  for (int k = 0; k < static_cast<int>(path.size()); ++k) {
    const AlphaStage& p = path[static_cast<size_t>(k)];
    if (k != chosen && p.has_cut && p.predicted_distortion <= D &&
        (!chosen_meets || p.cut_length_normalized < c.cut_length_normalized))
      candidates.push_back(k);
  }
  std::stable_sort(candidates.begin(), candidates.end(), [&](int a, int b) {
    return path[static_cast<size_t>(a)].cut_length_normalized <
           path[static_cast<size_t>(b)].cut_length_normalized;
  });
  // Bisection for the shortest candidate that meets D, about log2 of their number of
  // flattenings; a chosen stage that meets D stands above the longest.
  size_t lo = 0, hi = candidates.size();
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    AlphaStage& p = path[static_cast<size_t>(candidates[mid])];
    const StageFlattening f = flatten(candidates[mid]);
    p.flattened_distortion = f.distortion;
    p.flattened_seam = f.seam;
    if (f.distortion <= D)
      hi = mid;
    else
      lo = mid + 1;
  }
  int best = -1;  // of the flattenings that meet D, the shortest seam
  for (int k = 0; k < static_cast<int>(path.size()); ++k) {
    const AlphaStage& p = path[static_cast<size_t>(k)];
    if (p.flattened_distortion <= D &&
        (best < 0 || p.flattened_seam < path[static_cast<size_t>(best)].flattened_seam))
      best = k;
  }
  if (best >= 0) return best;
  best = chosen;  // none meets D: the closest result
  for (int k = 0; k < static_cast<int>(path.size()); ++k)
    if (path[static_cast<size_t>(k)].flattened_distortion <
        path[static_cast<size_t>(best)].flattened_distortion)
      best = k;
  return best;
}

DistortionTargetResult cut_to_distortion_target(
    const TriangleMesh& tm, const Eigen::MatrixXd& phi, const CutFlowOptions& options,
    const DistortionTargetOptions& target, std::unique_ptr<MultiRegionFlow>& flow,
    const std::function<void(const MultiRegionRecord&)>& on_iteration,
    const std::function<void(const AlphaStage&)>& on_stage) {
  return search<MultiRegionFlow, Eigen::MatrixXd, MultiRegionRecord>(tm, phi, options, target, flow,
                                                                     on_iteration, on_stage);
}

}  // namespace cutflow
