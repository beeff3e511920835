#pragma once
/// \file flow_options.h
/// \brief The options of the cut flow (MultiRegionFlow, N ≥ 2 regions; the plane inits run it
/// from [φ, −φ] with two_region_descent()) and its stop reasons.
///
/// Normalization: the flow runs on a copy of the mesh scaled to unit total area, so every weight
/// is dimensionless: E_total = E_D + α_L · ℓ/√A, with E_D = ∫|∇u|² (scale invariant) and ℓ/√A the
/// cut length measured against the square root of the surface area A. The time step τ is in
/// these units too (it has dimension length³ in general). E_hencky = ∫u² dA / A. Lengths in reports
/// are converted back to input units.

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flow/density.h"
#include "cutflow/flow/distortion_energy.h"
#include "cutflow/flow/length_smoothing.h"
#include "cutflow/flow/nucleation.h"
#include "cutflow/flow/one_sided_patch.h"
#include "cutflow/flow/step_control.h"

#include <limits>
#include <memory>
#include <string>

namespace cutflow {

class LevelSetSymmetrizer;

struct CutFlowOptions {
  DistortionEnergy energy = DistortionEnergy::Dirichlet;  ///< the distortion term E_distortion
  FeatureSizeOptions feature_size;  ///< rescaling a = r³ of the rescaled Dirichlet energy
  double length_weight = 1.0;  ///< α_L, weight of ℓ/√A against E_distortion (dimensionless)
  /// Largest τ, in unit-area units (the τ of StepControl::Fixed). 1/16: at the former 1e-3 the
  /// length step diffused φ by √(τα) ≈ 1/6 edge per step (Hencky, α 0.01, spot), so short seams
  /// took thousands of steps; the line search then reports "converged" while E_total still falls.
  double time_step = 0.0625;
  int max_iterations = 100;  ///< iterations (steps) at most
  /// How τ is chosen. Line search is the default: it reaches a given energy in fewer iterations
  /// and less time than the adaptive step (benchmarks/bench_convergence.cpp) and never accepts
  /// an energy increase unless its retries run out. MultiRegionFlow supports Adaptive and
  /// LineSearch (its energy guard, multi_region_flow.h).
  StepControl step_control = StepControl::LineSearch;
  /// Adaptive step: τ is halved (τ·2^−k) until the explicit step moves the cut at most this
  /// many mean edge lengths (95th percentile of |σ|; faster outliers are clipped).
  double max_move = 0.5;
  /// StepControl::LineSearch (see MultiRegionFlow::run()). τ stays time_step·2^−k, so the length step's
  /// factorizations are shared across steps (LengthSmootherCache).
  struct LineSearch {
    /// Safety bound, as max_move of the adaptive step: the first trial τ moves the cut at most
    /// this many mean edge lengths (95th percentile; faster outliers clipped). 0: max_move (the
    /// N-region inits' rule). The two-region inits use 2 (two_region_descent()): measured on spot
    /// (Dirichlet, a plane, 30 iterations) 2 reaches E_total 70.75 where 0.5 reaches 93.40, but
    /// with N = 8 regions it backtracked 58 of 60 iterations on spot Dirichlet (issue 18).
    double max_move = 0;
    /// Armijo constant c: accept E ≤ E_ref − c·τ·Σ_k ℓ_k σ̂_k² (+ round-off slack). 0: a
    /// non-increase test (N-region inits); the two-region inits use 1e-4. Measured decreases
    /// are 0.1–60% of the prediction τD, so c = 1e-4 is near a non-increase test.
    double armijo = 0;
    int max_retries = 4;  ///< halvings of τ per step; then the smallest trial is accepted
    /// M > 0: nonmonotone test (Grippo–Lampariello–Lucidi), against the largest E_total of the
    /// last M + 1 iterations instead of the previous one. 0: monotone.
    /// The cut's discrete length is rough along a step (crossings jump between edges), so a
    /// monotone test rejected 50–70% of the trials on real meshes. Default 30 (N-region inits;
    /// issue 15, with grow_after): over Hencky, normals:10, α 0.003–0.1, 200 iterations on spot,
    /// hand and fertility it rejects 3.0% of the trials (M = 10: 7.9%). Two-region inits: 10.
    int nonmonotone_window = 30;
    /// > 0 (N-region inits: 2): the first trial τ is the move bound's τ·2^−k, k carried from
    /// step to step (TrialLevel, step_control.h): k grows by the halvings a step needed (at most
    /// max_retries), shrinks by one after grow_after first-try acceptances, and is 0 after an
    /// exhausted search. The move bound's τ itself is not carried (it follows the 95th
    /// percentile of |σ|, which jumps 100x between steps). 0: off (two-region inits, carry_tau).
    int grow_after = 2;
    /// A probe (the step after k was lowered) that backtracks doubles the acceptances needed
    /// before the next, up to grow_after·2^probe_backoff; one that passes resets it
    /// (TrialLevel). 0: off.
    int probe_backoff = 2;
    /// The first step's trial level k (with grow_after > 0): a distortion target search passes
    /// each later stage the level its previous stage ended with (that stage's state is this one's
    /// start), instead of the move bound's τ again (issue 15).
    int start_level = 0;
    /// Halvings of a step whose origin came from an exhausted search (every halving failed):
    /// there the direction no longer descends at τ/16 (E_total at the flow's noise floor, or a
    /// barrier such as a strip that must vanish), and four more failing trials bought nothing.
    /// Negative: max_retries (two-region inits).
    int retries_after_exhausted = 1;
    /// The next iteration's first trial τ: false: the length step's cap (time_step) every
    /// iteration; true: doubled after a first-try acceptance, kept after a backtrack, time_step
    /// after an exhausted search, halved after a restore (two-region inits).
    bool carry_tau = false;
    /// An exhausted search (every halving failed) keeps its smallest trial unless E_total rose
    /// by more than this fraction over the step's origin (or a one-sided patch stopped being a
    /// disk): then φ is restored and re-evaluated. Infinite (N-region inits): always kept,
    /// measured better on spot with 10 regions (multi_region_flow.cpp); 0.01 for two-region inits
    /// (measured: +28% on face_bff, Hencky, a cut piece lost to the boundary).
    double restore_rise = std::numeric_limits<double>::infinity();
  } line_search;
  /// Converged when the lowest E_total so far fell by at most stop_tolerance·stop_window
  /// (relative) over the last stop_window iterations AND at most a quarter of them backtracked
  /// (a healthy step: a stall from rejected trials is not convergence); stop_test_converged. 0:
  /// off. Default 60 (N-region inits; two-region inits 30): it must outlast the nonmonotone
  /// window, over which accepted steps may sit above the best E_total. With 30 (issue 15) hand,
  /// Hencky, normals:10, α 0.03 stopped at iteration 104 on a plateau that 300 more iterations
  /// left 11% lower; with 60 it stops at 305 and 300 more lower it 0.26% (spot α 0.03 and 0.1:
  /// 0%, fertility α 0.003: 0.48%).
  int stop_window = 60;
  double stop_tolerance = 1e-5;  ///< per iteration, relative (see stop_window)
  /// Stalled at the noise floor (stalled_at_noise_floor): at least this many of the last 10
  /// line searches were exhausted and the lowest E_total fell by at most 10·stop_tolerance
  /// (relative). 0: off (two-region inits).
  int stall_exhausted = 8;
  /// At rest (at_rest()): at least rest_ascents of the last rest_window steps backtracked and
  /// still ended above their origin's E_total, and the lowest E_total fell by at most
  /// stop_tolerance·rest_window (relative): converged. The smoothed flow rests where Sσ = α_L λ
  /// (S the velocity smoothing, λ the length gradient), where its direction is no descent
  /// direction of E_total: every halving there fails, so its rejections are the convergence
  /// signal, not a step size to find (issue 15). 0: off (two-region inits).
  int rest_window = 4;
  int rest_ascents = 2;          ///< see rest_window
  double rest_tolerance = 1e-4;  ///< per iteration, relative (see rest_window)
  double rest_band = 0.02;       ///< the last E_total within this of the lowest (see rest_window)
  double sliver_aspect = 5.0;  ///< ρ₀ of Sec. 6.2: smooth σ at vertices of such sub-triangles
  /// Sobolev smoothing of σ along the cut over this many mean edge lengths (0: off), before the
  /// extension (sobolev_smooth_along_cut). The raw σ oscillates from cut vertex to cut vertex;
  /// moved by it the cut zigzags, which lengthened it at first order 4x faster than the move
  /// lowered the distortion (measured on spot, Hencky, 10 regions, α 0.01): the flow stalled where
  /// the implicit length step just undid that zigzag, and most trials were rejected.
  /// Negative (default): automatic, 2 for MultiRegionFlow with α_L ≤ 0.1, else 0 (measured on
  /// spot: the two-region flow, and the N-region flow at Dirichlet's α 1, reach a lower E_total
  /// with the raw σ, whose zigzag the stronger length step removes).
  double velocity_smoothing = -1;
  bool redistance = true;  ///< redistance after each step (Sec. 6.4)
  /// Narrow band of the redistancing, in mean edge lengths (0: everywhere). Beyond it φ is
  /// clamped to ±band: only the zero set matters, and a step moves it by at most max_move.
  double redistance_band = 8.0;
  CutMeshOptions cut;  ///< cut extraction
  /// η ≥ 0 per vertex (Sec. 7.1; empty: none): E_total gains E_η = ∫_γ η ds (normalized units,
  /// like α_L ℓ/√A) and the implicit length step's weight becomes α_L + η_i (vertex_penalty.h).
  Eigen::VectorXd length_penalty;
  PenaltyForm penalty_form = PenaltyForm::Divergence;  ///< how η enters the length step
  /// Symmetry (symmetry.h; null: none): φ is replaced by the mean of φ and its mapped images
  /// after every step (and once at the start), so the cut stays symmetric.
  std::shared_ptr<const LevelSetSymmetrizer> symmetry;
  /// The Yamabe source: Gaussian curvature (default), or a uniform or painted density with the
  /// same total 4π (space-filling curves, Sec. 7.4; density.h).
  DensityOptions density;
  /// Length schedule (Sec. 7.4): > 0 starts α_L here and lowers it to length_weight over the
  /// first length_schedule_span iterations (scheduled_length_weight); the stopping test only
  /// looks at the iterations after it. 0: off.
  double length_weight_start = 0;
  int length_schedule_span = 0;
  /// > 0: the explicit step also moves the cut by at most this fraction of the smallest edge
  /// length (τ from the 95th percentile of |σ|, faster cut vertices clipped to the bound), so
  /// the cut cannot jump over a vertex and merge spuriously (Sec. 7.4). 0: off.
  double min_edge_move = 0;
  /// One-sided patch (Fig. 14; one_sided_patch.h): E_distortion of side 0 only plus the area
  /// term; with the line search a trial that makes the patch other than a disk is rejected.
  OneSidedOptions one_sided;
  /// After each step, regions' islands smaller than this many mean vertex areas go to their
  /// neighbours (MultiRegionFlow::advance). 0: off (two-region inits, as the two-region flow).
  double island_area = 1.0;
  /// At the end of run(), patches (components of one region) under this fraction of the surface
  /// area that touch another region go to their neighbours, each kept while E_total stays within
  /// (1 + min_patch_rise) of the written state's (MultiRegionFlow::set_min_patch_area; three or
  /// more regions; a whole mesh component touches none and stays). Set here, every stage of a
  /// distortion target search hands over too. 0: off (default). Not on by default: at 0.005 and
  /// 0.02 on the default runs (issue 15) most hand-overs raised E_total 2-5x and were undone
  /// (spot's horn tip: 3.4x), and the ones kept moved fertility and pig past D = 0.1.
  double min_patch_area = 0;
  double min_patch_rise = 0.02;  ///< see min_patch_area
  /// run() ends at the record of lowest E_total (φ restored and re-evaluated), else at the last.
  /// Two-region inits: false (as the two-region flow).
  bool keep_best = true;
  /// New cuts from the topological derivative (nucleation.h; MultiRegionFlow::run()): small
  /// disk regions seeded at patches' largest |u| when that lowers E_total. Off by default
  /// (max_tries 0); not with a one-sided patch, symmetry or a length schedule.
  NucleationOptions nucleation;
};

/// \brief The descent of the plane/two-region inits (the former two-region flow's) on top of
/// `o`: line_search.max_move 2, armijo 1e-4, carry_tau, restore_rise 0.01, no island removal,
/// run() ends at the last record, velocity_smoothing 0 if automatic; nonmonotone_window 10,
/// grow_after 0, retries_after_exhausted −1, stall_exhausted 0 and stop_window 30 where `o`
/// holds the N-region defaults. MultiRegionFlow from [φ, −φ] with these options reproduces it.
CutFlowOptions two_region_descent(CutFlowOptions o);

/// \brief The redistancing band for a step τ, in normalized units: redistance_band mean edge
/// lengths, and at least 4√(τ α_L), four diffusion lengths of the implicit length step, so that
/// the clamped plateau never reaches the cut through the smoothing. Infinite when
/// redistance_band is 0.
double redistance_band_width(const CutFlowOptions& options, double mean_edge, double tau);

/// Interrupted: flow_interrupt_requested (flow/interrupt.h) was set. Converged: the stopping test
/// (CutFlowOptions::stop_window) at a healthy step; Stalled: trials backtracked often, and over
/// three stop windows the lowest E_total fell by less than the same tolerance, or most of the last
/// 10 line searches were exhausted without progress (CutFlowOptions::stall_exhausted).
enum class StopReason { MaxIterations, Converged, CutVanished, Interrupted, Stalled };
std::string to_string(StopReason r);

}  // namespace cutflow
