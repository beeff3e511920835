#pragma once
/// \file multi_region_flow.h
/// \brief The conformal cut flow for N ≥ 2 regions (paper Fig. 9 and App. A) with the Dirichlet,
/// rescaled Dirichlet or Hencky energy; two regions (the plane inits) are N = 2 from [φ, −φ].
///
/// Normalization (flow_options.h): a unit-area copy of the mesh, E_total = E_D + α ℓ/√A; per
/// iteration:
///  (1) extract_multi_cut_mesh() from the #V×N matrix φ;
///  (2) one Yamabe solve on the whole cut mesh, u = 0 on every cut vertex and on the mesh
///      boundary: the patches (components of one region's faces) decouple, so one factorization
///      of L_II serves all of them; Neumann data v_{c,k} per cut vertex c and adjacent region k;
///  (3) velocity per cut vertex and adjacent region, the two-region rule with side 0 = region k:
///      σ_{c,k} = g_k² − g_j² on a k|j crossing, g_r = v_{c,r}/ℓ_{c,r}; at a triple point the
///      mean over the two other regions, σ_{c,k} = g_k² − ½(g_i² + g_j²) (a choice: it is the
///      average of the two boundaries meeting there, and the three rates sum to zero);
///  (4) extension (App. A.3): column k of one N-column harmonic solve takes σ_{·,k} on the cut
///      vertices of region k; region r's vertices read dφ_r/dt from column r and substitute
///      dφ_j/dt := −dφ_r/dt for every other j. All columns share the Dirichlet set (every cut
///      vertex), hence one factorization — the Yamabe one on closed meshes (factored by blocks,
///      one per piece of a region, dirichlet_solver.h); each vertex solves only its own column;
///  (5) φ̃ = φ + τ·velocity, (W_V + τα L) φ = W_V φ̃ per column (one factorization);
///  (6) redistance_multi(): fast marching per column with the Losasso projection; then
///      remove_small_islands() hands islands smaller than one mean vertex area to their
///      neighbours (and redistances again if any was removed);
///  (7) run() only, with StepControl::LineSearch (the default; Adaptive and Fixed skip it): an
///      energy guard. If E_total rose (Armijo with line_search.armijo > 0), the step is retried
///      from the same φ along the same (clipped) velocity with τ halved, up to
///      line_search.max_retries (4) times; the last trial is kept (or undone, see
///      line_search.restore_rise). The direction (Yamabe, σ, extension) is not recomputed, so the
///      extension still costs one factorization per iteration; each retry costs one extraction
///      and one Yamabe solve.
/// With N = 2 from [φ, −φ] and two_region_descent() options this is the two-region flow (Fig. 9),
/// including its length schedule, min_edge_move and one-sided patch (region 0 is the patch).
/// Why (7): σ is heavy-tailed on small patches (95th percentile ≈ 40× the median on spot
/// normals:8), so τ is set by them and their clipped outliers move a full max_move each step;
/// without the guard such patches pulse and E_D jumps by up to 30% between iterations.
/// A region that owns no vertex is retired: its column is set to a constant far above the others
/// after every step, so it never reappears (before, it drifted with the projections and came back
/// as a one-vertex patch every few steps). Topology events
/// (a region's patch count changing, including vanishing) are counted per evaluation.

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flow/flow_options.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/redistance/redistance.h"
#include "cutflow/solve/multi_yamabe.h"
#include "cutflow/solve/yamabe.h"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace cutflow {

/// \brief One evaluation of an N-region cut.
struct MultiRegionRecord {
  int iter = 0;
  double E_dirichlet = 0;            ///< ∫|∇u|² over all regions
  double E_hencky = 0;               ///< ∫u² over all regions (unit area)
  double cut_length = 0;             ///< input units
  double cut_length_normalized = 0;  ///< ℓ/√A
  double E_distortion = 0;           ///< the chosen energy (options.energy)
  double E_total = 0;                ///< E_distortion + α_L ℓ/√A + E_penalty
  double E_penalty = 0;              ///< ∫_γ η ds (CutFlowOptions::length_penalty)
  int regions = 0;                   ///< non-empty regions
  int patches = 0;                   ///< patches over all regions
  std::vector<int> region_patches;   ///< N: patches per region (0 = empty)
  int triple_points = 0;
  int crossings = 0;
  int topology_events = 0;        ///< regions whose patch count changed since the last record
  int total_topology_events = 0;  ///< cumulative
  int islands_removed = 0;        ///< sub-resolution islands removed by the step (advance)
  int rejected_steps = 0;         ///< trial steps rejected by the energy guard
  /// Every trial failed the guard (line_search.max_retries halvings) and the smallest was kept:
  /// E_total may have risen above the reference (report.json: this field and a note).
  bool line_search_exhausted = false;
  /// The step backtracked and its kept trial still ended above its origin's E_total (at_rest()).
  bool ascent = false;
  /// run()'s last record only: patches under min_patch_area() given to their neighbours.
  int patches_absorbed = 0;
  /// run(): this record's state is a kept nucleation (a new disk region, nucleation.h), not a step.
  bool nucleated = false;
  double tau = 0;             ///< step leading here (0 for the initial cut)
  int cut_loops = 0;          ///< closed cut polylines
  int cut_open_chains = 0;    ///< open cut polylines (between triple points or boundary ends)
  double length_weight = 0;   ///< α_L of E_total (varies under a length schedule)
  double patch_area = 0;      ///< one-sided: area of region 0, input units²
  double E_area = 0;          ///< one-sided: the area term (in E_total)
  bool patch_is_disk = true;  ///< one-sided: region 0 is one disk
  double seconds = 0;         ///< wall time of the evaluation and the step before it
  std::map<std::string, double> stages;  ///< seconds per stage
};

/// \brief `records` as a flow whose seam penalty is `ratio` times theirs scores them: E_penalty
/// (linear in the penalty) times `ratio`, E_total changed by the difference. A distortion target
/// search's relaxation stage (the penalty lowered by a factor) continues its start stage's
/// trajectory with its records scored so (MultiRegionFlow::set_prior_records()).
std::vector<MultiRegionRecord> with_penalty_scaled(std::vector<MultiRegionRecord> records,
                                                   double ratio);

class MultiRegionFlow {
 public:
  /// \param tm the input mesh (input units)
  /// \param phi #V×N initial level sets in input units (N ≥ 2), negative inside each region;
  ///        need not be distances (they are projected and redistanced)
  /// \param options see flow_options.h (units: the unit-area copy)
  /// \throws InvalidInputError if phi has the wrong shape or is not finite, or bad options.
  MultiRegionFlow(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                  const CutFlowOptions& options = {});
  ~MultiRegionFlow();

  /// \brief Extracts the cut of the current φ, solves Yamabe; appends and returns the record.
  const MultiRegionRecord& evaluate();
  /// \brief One flow step from the last evaluation.
  /// \throws Error if evaluate() was not called.
  void step();
  /// \brief evaluate(); then up to max_iterations × (step(); evaluate(); energy guard, see (7))
  /// with the stopping test (CutFlowOptions::stop_window); CutVanished when a single region is
  /// left. At the end (also when on_iteration throws) the flow goes back to the record of lowest
  /// E_total seen by this run (φ restored, cut and Yamabe re-evaluated, no record added): the line
  /// search's nonmonotone acceptance and kept exhausted trials leave the last record up to ~2%
  /// above it.
  StopReason run(const std::function<void(const MultiRegionRecord&)>& on_iteration = {});
  /// \brief The index in history() of the record whose state φ, cut() and yamabe() hold: after
  /// run() the lowest E_total, else the last evaluation.
  int iteration_written() const { return written_record_; }
  /// \brief The line search's carried trial level k (CutFlowOptions::LineSearch::start_level).
  int trial_level() const { return trial_level_.level; }
  /// \brief The records of another flow whose trajectory this one continues (a distortion
  /// target search's later stage: its start stage's records up to the state this flow starts
  /// from, oldest first). The nonmonotone reference of the first steps reaches back into them,
  /// compared at this flow's α_L, as it would within one run. Issue 15: a later stage starts at
  /// its start stage's noise floor; with that start as the only reference its first steps
  /// rejected rises of 0.01–0.5% until every halving failed.
  void set_prior_records(std::vector<MultiRegionRecord> records) { prior_ = std::move(records); }
  /// \brief At the end of run(), patches (components of one region) covering less than
  /// `fraction` of the surface go to their neighbours one at a time, smallest first; each
  /// hand-over is kept while E_total stays within (1 + rise) of the written state's, else undone.
  /// The result is a new record (on_iteration sees it). Default 0.005 and 0.02; 0: off. Only with
  /// three or more regions.
  void set_min_patch_area(double fraction, double rise) {
    min_patch_area_ = fraction, min_patch_rise_ = rise;
  }
  double min_patch_area() const { return min_patch_area_; }
  double min_patch_rise() const { return min_patch_rise_; }
  /// \brief A patch: a component of one region's vertices (on the flow's mesh).
  struct Patch {
    int seed = -1;      ///< its lowest vertex index
    int region = -1;    ///< its region
    double area = 0;    ///< its area as cut (the last evaluation), a fraction of the surface's
    int vertices = 0;   ///< how many vertices it has
  };
  /// \brief The patches under `max_area` (a fraction of the surface) that touch another region,
  /// smallest first (a whole mesh component touches none). \pre evaluate() was called.
  std::vector<Patch> small_patches(double max_area) const;
  /// \brief Hands the patch holding vertex `seed` to its neighbours (each of its vertices to its
  /// second-lowest level set, as absorb_small_patches() does), then evaluate(): a new record.
  const MultiRegionRecord& hand_over_patch(int seed);
  /// \brief The level set in the flow's own (unit-area) units, for restore_state().
  const Eigen::MatrixXd& state() const { return phi_; }
  /// \brief φ := `state` (as state() returned it), then evaluate(): a new record.
  const MultiRegionRecord& restore_state(const Eigen::MatrixXd& state);
  /// \brief The nucleation predictions of the current state (nucleation.h) with the flow's
  /// energy, α_L, penalty and options.nucleation, best first. \pre evaluate() was called.
  std::vector<NucleationCandidate> nucleation_candidates() const;
  /// \brief run()'s nucleation trials (CutFlowOptions::nucleation), kept or undone.
  const std::vector<NucleationTry>& nucleation_log() const { return nucleation_log_; }

  const std::vector<MultiRegionRecord>& history() const { return history_; }
  int num_regions() const { return static_cast<int>(phi_.cols()); }
  Eigen::MatrixXd phi() const { return phi_ * scale_; }                    ///< #V×N, input units
  std::vector<int> vertex_regions() const { return region_labels(phi_); }  ///< #V labels
  const MultiCutMesh& cut() const { return cut_; }  ///< normalized coordinates
  TriangleMesh cut_mesh_input_units() const;
  const MultiYamabeResult& yamabe() const { return yamabe_; }
  double scale() const { return scale_; }  ///< √A: input units per normalized unit
  const CutFlowOptions& options() const { return options_; }
  /// \brief u at the parent's vertices.
  Eigen::VectorXd parent_u() const { return yamabe_.u.head(cut_.num_parent_vertices); }

 private:
  CutFlowOptions options_;
  TriangleMesh tm_;  // unit area
  double scale_ = 1;
  double mean_edge_ = 0;
  double min_edge_ = 0;             // smallest positive edge length (min_edge_move), normalized
  double final_length_weight_ = 0;  // the length schedule's end (options.length_weight)
  double ls_tau_ = 0;               // line_search.carry_tau: the next first trial τ (0: none)
  double ls_rate_ = 0;              // line_search.armijo: the step's predicted rate D
  TrialLevel trial_level_;          // line_search.grow_after: the first trial's carried level
  void schedule_length_weight();    // before a step: α_L of the length schedule
  double total_at_current_weight(const MultiRegionRecord& r) const;  // E_total at today's α_L
  double step_size(Eigen::MatrixXd& sigma_step, double& speed_limit) const;  // τ; clips σ
  void one_sided_terms(MultiRegionRecord& rec) const;  // evaluate(): region 0 and the area term
  Eigen::MatrixXd phi_;                                // normalized units
  Eigen::VectorXd face_curvature_;                     // pointwise K_f per parent face
  Eigen::VectorXd rescaling_;                          // a per parent vertex (rescaled energy only)
  FastMarchingOptions band_;                           // the redistancing band (normalized units)
  std::unique_ptr<const Redistancer> redistancer_;     // adjacency of tm_, built once
  std::unique_ptr<const IslandRemover> islands_;       // adjacency and areas of tm_
  std::unique_ptr<const YamabeParent> parent_;         // cached parent geometry/topology
  LengthSmootherCache length_smoothers_{tm_, options_.length_weight, options_.length_penalty,
                                        options_.penalty_form};  // W_V + τ D L per τ
  double last_tau_ = 0;
  MultiCutMesh cut_;
  MultiYamabeResult yamabe_;
  DirichletSolver dirichlet_;  // Yamabe's L_II
  DirichletSolver extension_;  // when the extension's Dirichlet set differs
  Eigen::MatrixXd sigma_;
  std::vector<MultiRegionRecord> history_;
  std::vector<MultiRegionRecord> prior_;  // set_prior_records()
  Eigen::MatrixXd step_origin_;    // φ before the step (a retry restarts from it)
  Eigen::MatrixXd step_velocity_;  // #V×N extended, clipped velocity of the step
  std::vector<char> step_frozen_;  // per region: empty at the step's origin
  int pending_islands_ = 0;
  int written_record_ = -1;  // iteration_written()
  int best_record_ = -1;     // run(): the lowest E_total so far, and its φ
  Eigen::MatrixXd best_phi_;
  void keep_if_best();
  void restore_best();
  double min_patch_area_ = 0, min_patch_rise_ = 0.02;  // set_min_patch_area(); off by default
  bool absorb_small_patches();
  // φ with the vertices `patch` (all of region k) handed to their second-lowest level sets,
  // projected, redistanced, symmetrized, empty regions retired (normalized units).
  Eigen::MatrixXd handed_over(Eigen::MatrixXd phi, const std::vector<int>& patch, int k) const;
  bool try_nucleation();  // nucleation.cpp: before a step of run()
  int nucleation_tries_ = 0, nucleation_wait_ = 0;
  std::vector<NucleationTry> nucleation_log_;
  void advance(double tau);
  void guard_step();
  bool restore_origin(const MultiRegionRecord& origin, double tau);  // line_search.restore_rise
  void carry_trial_tau(const MultiRegionRecord& r, double tau, bool restored);
  std::map<std::string, double> pending_stages_;
};

}  // namespace cutflow
