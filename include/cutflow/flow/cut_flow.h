#pragma once
/// \file cut_flow.h
/// \brief The conformal cut flow for two regions (paper Fig. 9) with the Dirichlet, rescaled
/// Dirichlet or Hencky energy.
///
/// Normalization: the flow runs on a copy of the mesh scaled to unit total area, so every weight
/// is dimensionless: E_total = E_D + α_L · ℓ/√A, with E_D = ∫|∇u|² (scale invariant) and ℓ/√A the
/// cut length measured against the square root of the surface area A. The time step τ is in
/// these units too (it has dimension length³ in general). E_hencky = ∫u² dA / A. Lengths in reports
/// are converted back to input units.
///
/// Each step: (1) extract the cut mesh from φ; (2) Yamabe solve on both sides; (3) velocity
/// σ = (v⁰/ℓ)² − (v¹/ℓ)² on the cut, where side 0 is φ < 0 (derived in cut_flow.cpp), sliver
/// smoothing; (4) harmonic extension; (5) explicit step φ̃ = φ + τσ; (6) implicit length step
/// (W_V + τα_L L)φ = W_V φ̃ (Eq. 29); (7) redistancing.

#include "cutflow/flow/flow_options.h"
#include "cutflow/redistance/redistance.h"
#include "cutflow/solve/yamabe.h"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cutflow {

/// \brief What one evaluation of the current cut gives (an entry of report.json "iterations").
struct IterationRecord {
  int iter = 0;
  double E_dirichlet = 0;  ///< ∫|∇u|² over both sides
  double E_hencky = 0;     ///< ∫u² over both sides, divided by the area (dimensionless)
  double cut_length = 0;   ///< in input units
  double cut_length_normalized = 0;  ///< ℓ/√A
  double E_distortion = 0;           ///< the chosen energy (rescaled: ∫a|∇u|², a of mean 1)
  double E_total = 0;                ///< E_distortion + α_L ℓ/√A + E_penalty
  double E_penalty = 0;       ///< ∫_γ η ds of CutFlowOptions::length_penalty (0 without one)
  int regions = 0;            ///< non-empty sides
  int crossings = 0;          ///< cut vertices
  int cut_loops = 0;          ///< closed cut polylines
  int cut_open_chains = 0;    ///< open cut polylines (ending on the mesh boundary)
  double tau = 0;             ///< step size of the step that led here (0 for the initial cut)
  double length_weight = 0;   ///< α_L of E_total (varies under a length schedule)
  double patch_area = 0;      ///< one-sided: area of side 0, input units²
  double E_area = 0;          ///< one-sided: the area term (in E_total)
  bool patch_is_disk = true;  ///< one-sided: side 0 is one disk
  /// Line search: trial steps rejected before this one (each cost an extra evaluation).
  int rejected_steps = 0;
  /// Line search: this step did not pass the decrease test, but the retries were exhausted and
  /// the smallest trial was accepted anyway (E_total may have increased).
  bool line_search_exhausted = false;
  /// Wall time of this iteration: evaluation + the step before it, including every rejected
  /// trial (stage "rejected_trials").
  double seconds = 0;
  std::map<std::string, double> stages;  ///< seconds per stage
};

/// \brief A flow in progress: owns the normalized mesh, the level set and the factorizations
/// that persist across iterations (the length step's, once per (τ, α_L)).
///
/// Linear algebra per iteration: ONE factorization of Yamabe's L_II, assembled into the parent's
/// pattern and factored by its diagonal blocks (the pieces of the surface between cuts, on all
/// cores; see dirichlet_solver.h), serves the Yamabe solve, the adjoint solve (rescaled/Hencky)
/// and, on closed meshes, the harmonic extension. On a mesh with boundary the extension frees
/// the boundary vertices, so it costs a second factorization.
class CutFlow {
 public:
  /// \param tm the input mesh (input units)
  /// \param phi #V initial level set in input units (negative on side 0)
  /// \throws InvalidInputError if phi has the wrong size or is not finite.
  CutFlow(const TriangleMesh& tm, const Eigen::VectorXd& phi, const CutFlowOptions& options = {});
  ~CutFlow();

  /// \brief Extracts the cut of the current φ and solves Yamabe; returns the record.
  const IterationRecord& evaluate();
  /// \brief One flow step from the last evaluation (evaluate() must have been called), with the
  /// τ of options().step_control. With LineSearch this is one trial step with the current trial
  /// τ; the backtracking (and the growth of τ) happens in run().
  void step();
  /// \brief evaluate(); then up to max_iterations × (step(); evaluate()) with the stopping test.
  ///
  /// With StepControl::LineSearch each iteration is a backtracking line search along the fixed
  /// direction of step(): the trial φ(τ) is evaluated and accepted when
  ///   E_total(τ) ≤ E_total(0) − c·τ·D + 1e-12·|E_total(0)|,  D = Σ_k ℓ_k σ̂_k² ≥ 0
  /// (c = line_search.armijo, ℓ_k the dual length of cut vertex k, σ̂ the clipped σ the cut
  /// moves with; −τD is the first-order change of E_distortion along σ̂, up to the clipped
  /// outliers, and the implicit length step only shortens the cut further).
  /// Otherwise φ is restored and the step retried with τ/2 (evaluate() overwrites the cut and
  /// Yamabe state; the rejected record is removed from history), at most line_search.max_retries
  /// times, after which the smallest trial is accepted and flagged line_search_exhausted. The
  /// next iteration's trial τ doubles after a first-try acceptance (up to time_step), stays after
  /// a backtrack, restarts at time_step after an exhausted search; line_search.max_move bounds
  /// every first trial. The rejected trials' seconds are in the record (stage rejected_trials).
  /// \param on_iteration called after every evaluation (progress reporting)
  StopReason run(const std::function<void(const IterationRecord&)>& on_iteration = {});

  const std::vector<IterationRecord>& history() const { return history_; }
  Eigen::VectorXd phi() const;                 ///< #V level set, input units
  const CutMesh& cut() const { return cut_; }  ///< normalized coordinates
  const YamabeResult& yamabe() const { return yamabe_; }
  double scale() const { return scale_; }  ///< √A: input units per normalized unit
  const CutFlowOptions& options() const { return options_; }
  /// \brief The cut mesh in input units.
  TriangleMesh cut_mesh_input_units() const;
  /// \brief u at the parent's vertices.
  Eigen::VectorXd parent_u() const;

 private:
  CutFlowOptions options_;
  TriangleMesh tm_;                 // scaled to unit area
  double scale_ = 1;                // √A of the input
  double mean_edge_ = 0;            // normalized units
  double min_edge_ = 0;             // smallest positive edge length (min_edge_move), normalized
  double final_length_weight_ = 0;  // the length schedule's end (options.length_weight)
  void schedule_length_weight();    // before a step: α_L of the length schedule
  double total_at_current_weight(const IterationRecord& r) const;  // r's E_total at today's α_L
  FastMarchingOptions band_;                        // the redistancing band (normalized units)
  std::unique_ptr<const Redistancer> redistancer_;  // adjacency of tm_, built once
  void widen_band(double tau);      // before a step: the band this τ's length step needs
  Eigen::VectorXd phi_;             // normalized units
  Eigen::VectorXd face_curvature_;  // pointwise K_f per parent face
  Eigen::VectorXd rescaling_;       // a per parent vertex (rescaled energy only)
  std::unique_ptr<const YamabeParent> parent_;  // cached parent geometry/topology for the solves
  LengthSmootherCache length_smoothers_{tm_, options_.length_weight, options_.length_penalty,
                                        options_.penalty_form};  // W_V + τ D L per τ
  double last_tau_ = 0;
  CutMesh cut_;
  YamabeResult yamabe_;
  DirichletSolver dirichlet_;  // L_II of the current cut mesh (Yamabe), parent pattern
  DirichletSolver extension_;  // harmonic extension when its Dirichlet set differs (boundary)
  Eigen::VectorXd sigma_;
  std::vector<IterationRecord> history_;
  std::map<std::string, double> pending_stages_;  // step stages, reported with the next record

  // Line search (StepControl::LineSearch): the state step() leaves for the retries in run().
  void advance(double tau, const Eigen::VectorXd& velocity);  // steps (5)–(7) from phi_
  bool line_search_accepts(size_t k) const;  // whether history_[k] passes the decrease test
  void line_search();                        // backtracks until the last record is accepted
  double ls_tau_ = 0;                        // next trial τ (0: time_step)
  double ls_rate_ = 0;                       // D = Σ ℓ σ̂² of the last step
  Eigen::VectorXd ls_phi_before_;            // φ before the last step
  Eigen::VectorXd ls_velocity_;              // extended (clipped) velocity of the last step
  std::map<std::string, double> ls_direction_stages_;  // gradient + extension seconds
};

}  // namespace cutflow
