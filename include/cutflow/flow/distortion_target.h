#pragma once
/// \file distortion_target.h
/// \brief A distortion target instead of a length weight: the flow anneals α_L to find the
/// shortest seams whose distortion stays within a bound D (issue 15, `--max-distortion`).
///
/// The measure is the mean |log area ratio| of a flattening, Σ A|log(A₂/A₃)| / Σ A. During the
/// search it is predicted cheaply from the flow's own Yamabe solution: a conformal flattening
/// with scale factor u has log area ratio 2u, so the prediction is the area-weighted mean of |2u|
/// over the cut mesh (what tools/fieldcheck.py reads from fields.ply). The caller flattens the
/// final cut and checks the real value; when the flattening loses more than predicted it calls
/// again with a lower `predicted_target` (see retarget()), and keeps that search's
/// shortest-seamed stage whose flattening meets D (shortest_flattened_within()).
///
/// Controller (continuation on α from long seams to short): stage 0 runs the flow at
/// alpha_start for options.max_iterations (with the flow's own stopping test). Every later stage
/// starts from the previous stage's level set and runs at most stage_iterations:
/// - while no stage has exceeded the target, α grows by `growth` (shorter seams);
/// - once one has, α is the geometric mean of the largest α that met the target and the
///   smallest α that did not (bisection in log α), or α/growth while none has met it yet;
/// - the search ends when that bracket is narrower than `bracket_ratio`, after max_stages, or
///   when no stage has met the target and lowering α improved the prediction by less than 2%
///   (the flow only moves the cuts it has: measured on spot, normals:10, Hencky, α 1.2e-5 →
///   3e-9 lowered it from 0.070 to 0.063 only).
/// The result is the stage that met the target with the shortest seams; when none did, the
/// stage with the lowest predicted distortion, and `reached` is false.
///
/// A seam penalty η (CutFlowOptions::length_penalty) is scaled by a constant during the search:
/// every stage runs with the paper's weight α + s η, s = search_penalty_scale() (unscaled, η = 10
/// took over as the search lowered α; scaled by α it vanished with α; issue 19). When no stage
/// meets the target with it, the penalty is relaxed from the least distorted state
/// (DistortionTargetOptions::relaxation_stages): the target D comes first.

#include "cutflow/flow/multi_region_flow.h"

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace cutflow {

struct DistortionTargetOptions {
  double max_distortion = 0.1;  ///< D, mean |log area ratio| of the final flattening (> 0)
  /// The bound the prediction is held to (0: max_distortion). retarget() lowers it.
  double predicted_target = 0;
  double alpha_start = 0;      ///< first α (0: the energy's default length weight)
  int stage_iterations = 40;   ///< iteration budget of every stage after the first
  int max_stages = 7;          ///< stages at most, the first included
  double growth = 4.0;         ///< α factor while the bracket is open (> 1)
  double bracket_ratio = 1.5;  ///< stop when α_fail / α_meet < this (> 1)
  /// The seam penalty's factor at the first stage (a second search starts from the first's).
  double penalty_factor = 1;
  /// With a seam penalty and no stage meeting the target: at most this many more stages at the
  /// least distorted stage's α, the penalty's factor times penalty_relaxation at each, until one
  /// meets it (0: none).
  int relaxation_stages = 6;
  double penalty_relaxation = 0.7;  ///< in (0, 1)
};

/// \brief One stage of the α search.
struct AlphaStage {
  double alpha = 0;                  ///< α_L of the stage
  double penalty_factor = 1;         ///< the seam penalty's factor (< 1: a relaxation stage)
  int iterations = 0;                ///< flow steps of the stage
  std::string stop_reason;           ///< the stage's StopReason
  double predicted_distortion = 0;   ///< area-weighted mean |2u| at the stage's end
  double cut_length_normalized = 0;  ///< ℓ/√A at the stage's end
  double E_total = 0;                ///< of the stage's state, with the stage's α
  /// The record (index in the stage flow's history) of the state the stage ended on: the
  /// N-region flow's lowest E_total, the two-region flow's last; the fields above are its
  int iteration_written = 0;
  bool has_cut = false;  ///< the state has a cut (not vanished): it can be flattened
  bool meets = false;    ///< has_cut and predicted_distortion ≤ the predicted target
  /// Mean |log area| of the stage's flattening where the caller measured it (NaN: not measured),
  /// and that flattening's seam/√A (its charts' cut, with the cuts to disks it adds).
  double flattened_distortion = std::numeric_limits<double>::quiet_NaN();
  double flattened_seam = std::numeric_limits<double>::quiet_NaN();
};

struct DistortionTargetResult {
  std::vector<AlphaStage> path;  ///< every stage, in order
  int chosen = -1;               ///< index in path of the returned state
  double final_alpha = 0;        ///< path[chosen].alpha
  bool reached = false;          ///< whether the chosen stage meets the predicted target
  StopReason last_stop = StopReason::MaxIterations;  ///< Interrupted ends the search at once
  /// Each stage's final level set (input units), as path: restore_stage() rebuilds one.
  std::vector<Eigen::MatrixXd> stage_phi;
};

/// \brief The scale s of a seam penalty during the search (weight α + s η at every α): 0.06 of
/// the energy's default length weight (0.003 for Hencky, 0.06 for Dirichlet).
double search_penalty_scale(DistortionEnergy energy);

/// \brief The flow's predicted distortion: Σ_f A_f·(|2u_a|+|2u_b|+|2u_c|)/3 / Σ_f A_f over the
/// cut mesh's faces (u of the last evaluation).
double predicted_mean_abs_log_area(const Eigen::VectorXd& u, const TriangleMesh& cut_mesh,
                                   const FaceOperators& faces);

/// \brief Runs the α search from `phi` (input units) with `options` (its length_weight is
/// replaced per stage). `flow` receives the chosen stage's flow, evaluated, ready for the
/// outputs. `on_iteration` sees every record of every stage, `on_stage` every finished stage.
/// \throws InvalidInputError on bad target options.
/// The plane inits pass [φ, −φ] and two_region_descent() options.
DistortionTargetResult cut_to_distortion_target(
    const TriangleMesh& tm, const Eigen::MatrixXd& phi, const CutFlowOptions& options,
    const DistortionTargetOptions& target, std::unique_ptr<MultiRegionFlow>& flow,
    const std::function<void(const MultiRegionRecord&)>& on_iteration = {},
    const std::function<void(const AlphaStage&)>& on_stage = {});

/// \brief Rebuilds stage `k` of `found` into `flow`, evaluated: its level set at its α and
/// penalty factor, with the `options` the search ran with.
void restore_stage(const TriangleMesh& tm, const CutFlowOptions& options,
                   const DistortionTargetResult& found, int k,
                   std::unique_ptr<MultiRegionFlow>& flow);

/// \brief After a retargeted search, the stage to keep by its flattening rather than its
/// prediction: the shortest-seamed stage whose flattened mean |log area| is ≤ D.
///
/// Why: the retargeted bound is the prediction's stand-in for D, lowered by a margin and by the
/// loss measured on another state, so a stage that meets it flattens well below D, with longer
/// seams than D needs. Fertility at the defaults (69f99fe): the bound 0.0888 picked seam/√A 10.5
/// at a prediction of 0.0850, flattened 0.0899, while the stage at 9.3 (predicted 0.0918)
/// flattens to 0.0973.
///
/// `path[chosen]`'s flattening must be measured. The candidates are the other stages with a cut
/// whose prediction is ≤ D (a flattening measures about its prediction or more), and, when the
/// chosen stage's flattening meets D, shorter seams than its. They are searched in order of seam
/// length by bisection, longer seams assumed less distorted: `flatten(k)` flattens stage k and
/// returns its mean |log area| and seam/√A, stored in path[k]. Returns, of the stages flattened,
/// the one whose flattening meets D with the shortest seam (the output's: the flattening's cuts
/// to disks differ between stages); when none meets D, the least distorted.
struct StageFlattening {
  double distortion = 0;  ///< mean |log area|
  double seam = 0;        ///< seam/√A
};
int shortest_flattened_within(std::vector<AlphaStage>& path, int chosen, double D,
                              const std::function<StageFlattening(int)>& flatten);

/// \brief The predicted target for a second search when the flattening of the first result
/// measured `flattened` against its prediction `predicted`: the old target scaled by
/// predicted / flattened (the flattening's loss assumed proportional), times 0.95.
double retarget(double predicted_target, double predicted, double flattened);

}  // namespace cutflow
