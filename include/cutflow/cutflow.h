#pragma once
/// \file cutflow.h
/// \brief The one-call API: load (with repairs) → preprocess → cut flow → flatten, and the files
/// `cutflow flow` writes. The CLI is argument parsing plus these calls.
///
///     cutflow::Options opt;
///     opt.init = "normals:8";
///     opt.energy = "hencky";
///     opt.max_iterations = 50;
///     cutflow::Result r = cutflow::cut_file("spot.obj", opt);
///     cutflow::write_outputs(r, "out");   // r.status is "ok" or "warning"

#include "cutflow/core/types.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/pack_atlas.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/mesh/load_mesh.h"

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cutflow {

/// The distortion target a run gets when it names no length weight (Options::max_distortion).
inline constexpr double kDefaultMaxDistortion = 0.1;
/// The initial cut a run gets by default (Options::init): 8 regions clustered by normals (on a
/// mesh with fewer than 8 vertices, one region per vertex, said in the notes).
inline constexpr const char* kDefaultInit = "normals:8";
/// Options::nucleation when unset (trials per flow; 0: off).
inline constexpr int kDefaultNucleation = 0;
/// Options::preprocessing.remesh by default (the CLI's and `cutflow batch`'s too): remesh
/// adaptively only a poor triangulation (over 1% slivers); report.json input.remesh_decision
/// says whether and why.
inline constexpr const char* kDefaultRemesh = "auto";

/// \brief Everything a run takes; the defaults are the CLI's. Field names are report.json's
/// `options`; README.md maps each CLI flag to its field.
struct Options {
  /// Initial cut: normals:K (default normals:8) | random:K[,SEED] | meancurv:K | patch:X,Y,Z,R |
  /// labels:FILE (N regions), plane:NX,NY,NZ,D | plane-per-component or "" (two regions: a
  /// plane per component).
  std::string init = kDefaultInit;
  std::string energy = "hencky";  ///< hencky (default) | dirichlet | rescaled
  /// α_L on length/√area: a fixed weight, and then no distortion target. Unset: searched for
  /// max_distortion; without a target 0.05 (hencky) or 1 (dirichlet, rescaled).
  std::optional<double> length_weight;
  /// A distortion target instead of a length weight: the mean |log area ratio| of the final
  /// flattening the seams may cost at most; α_L is searched (distortion_target.h). Exclusive
  /// with length_weight and length_schedule; needs the flow. Unset: kDefaultMaxDistortion when
  /// none of length_weight, length_schedule, one_sided is given, the flow runs and
  /// max_iterations > 0 (see effective_max_distortion()); else no target (a fixed weight).
  std::optional<double> max_distortion;
  int max_iterations = 100;                  ///< 0: the initial cut only
  double time_step = 0.0625;                 ///< largest τ, unit-area units
  double max_move = 0.5;                     ///< mean edge lengths per step (adaptive)
  std::string step_control = "line-search";  ///< line-search | adaptive | fixed (two regions)
  double stop_tolerance = 1e-5;              ///< relative decrease per iteration (stop test)
  /// Sobolev smoothing of the velocity along the cut, mean edge lengths; unset: 2 with N regions
  /// and length_weight <= 0.1, else 0
  std::optional<double> velocity_smoothing;
  double redistance_band = 8;  ///< mean edge lengths; 0: everywhere
  /// The Yamabe source (space-filling curves, Sec. 7.4): "curvature" (K, the paper's flow),
  /// "uniform" (a constant of total 4π) or a file path: one weight >= 0 per vertex, scaled to
  /// the same total (a painted density). Not with preprocessing for a file.
  std::string density = "curvature";
  /// "FROM:TO" (two regions): α_L lowered geometrically from FROM to TO over the first half of
  /// max_iterations, then TO; the stop test only looks at the second half. Not with
  /// length_weight or max_distortion. "": off.
  std::string length_schedule;
  /// Two regions: a step moves the cut by at most this fraction of the smallest edge length;
  /// unset: 0.5 with a density other than curvature or a length schedule, else no such bound.
  std::optional<double> min_edge_move;
  /// N-region inits: nucleation of new cuts (flow/nucleation.h), at most this many trials per
  /// flow (each one Yamabe factorization): a small disk region at a patch's largest |u|, kept
  /// when E_total falls. 0: off. Unset: kDefaultNucleation; off for two-region and one-sided
  /// runs and with symmetry (explicit > 0 there is an error).
  std::optional<int> nucleation;
  /// One-sided patch (Fig. 14, bandages; needs init patch:X,Y,Z,R): the distortion is measured
  /// inside the patch only, the outside is free; cut_mesh.obj, the pattern and the metrics hold
  /// only the patch. The line search rejects a step that makes it other than one disk.
  bool one_sided = false;
  /// one_sided: the patch's target area (input units²); the area term W·(A/A_t − 1)², A and A_t
  /// as fractions of the surface area, grows or shrinks it. Unset: no area term.
  std::optional<double> target_area;
  std::optional<double> area_weight;  ///< one_sided: W of the area term; unset: 30
  /// Seam control (Sec. 7.1): a file of one penalty η >= 0 per input vertex (the file's vertex
  /// order, carried through the loader's repairs: merged vertices take the maximum), or
  /// "PATH.ply:NAME", the scalar vertex property NAME of a PLY (the input itself, or one with
  /// its vertices in its order; vertex_penalty.h), added to
  /// α_L in the cut's length term: E_total gains ∫_γ η ds/√A. Under max_distortion it is
  /// scaled: the weight is α_L + s η at every α_L the search tries, s 0.003 for Hencky
  /// (distortion_target.h, search_penalty_scale()).
  /// "": none. After preprocessing,
  /// carried onto the preprocessed surface by closest point (transfer_fields.h).
  std::string penalty;
  /// How the penalty enters the length step (length_smoothing.h, PenaltyForm): "divergence"
  /// (−∇·(w∇φ), the whole shape derivative ηκ + ∂η/∂n) or "diagonal" (the paper's Eq. 29 with
  /// D_ii = α_L + η_i: ηκ only).
  std::string penalty_form = "divergence";
  /// Seam control (Sec. 7.1, Fig. 11): cameras to hide the seams from, each "X,Y,Z" (input
  /// units) or "views:K" (K cameras around the object); η_i = hide_weight · v_i n_i·E_i (the
  /// largest over the cameras, visibility.h) is added to `penalty`. Empty: none.
  std::vector<std::string> hide_from;
  double hide_weight = 10;  ///< the visibility penalty's scale (η ≤ hide_weight)
  /// Symmetric cuts (symmetry.h): "" none, "auto" (the best mirror plane, refused above
  /// symmetry_tolerance), "plane:NX,NY,NZ,D" (n·x = D) or "rotation:AX,AY,AZ,K" (K-fold about
  /// an axis through the area centroid). report.json final.symmetry records it.
  std::string symmetry;
  double symmetry_tolerance = 1;  ///< auto: largest mirror residual accepted, mean edge lengths
  int threads = 1;                ///< BLAS threads (1: byte-identical everywhere)
  struct Preprocessing {
    /// "auto" (the default, kDefaultRemesh): adaptive remeshing only when more than 1% of the
    /// faces are slivers (aspect ratio > 20), a clean mesh is left as it is | "none" |
    /// "adaptive[:TOL]" (TOL: chord error / bbox diagonal, default 1e-3) | a number: uniform
    /// isotropic remeshing to that × the mean edge length
    std::string remesh = kDefaultRemesh;
    /// adaptive: the edge-length range as fractions of the bbox diagonal; unset: 0.002, 0.03
    std::optional<std::array<double, 2>> remesh_size;
    double feature_angle = 60;  ///< adaptive: dihedral angle (degrees) above which an edge is kept
    std::optional<double> refine_curvature;  ///< split edges until every |K_f| < this
  } preprocessing;
  /// After remeshing or refinement (preprocessing), the surface the outputs are on: "input" (the
  /// loaded mesh: the final level set carried there by closest point, the cut extracted and
  /// flattened there; every input vertex keeps its index and position in cut_mesh.obj) or
  /// "remeshed" (the flow's surface). Without preprocessing the two are the same.
  std::string output_on = "input";
  /// false: no flow; the initial cut (e.g. labels:FILE, one label included) is flattened as given
  bool flow = true;
  bool flatten = true;  ///< cut into disks, flatten, pattern; false: the cut only
  struct Pattern {
    std::string units;                ///< mm | cm | m | in: true size; "": fit one sheet
    std::string sheet = "A4";         ///< A4..A0 | letter | WxHmm
    std::optional<double> svg_scale;  ///< mm on paper per input unit (overrides units and fit)
    double seam_allowance = 0;        ///< input units; 0: none
  } pattern;
  /// cut_mesh.obj's texture coordinates: "layout" (the true-scale layout of the pattern) or
  /// "atlas" (the charts packed into [0,1]² for texturing, see pack_atlas.h)
  std::string uv = "layout";
  /// Each chart's map: "conformal" (true scale, every seam edge at its 3D length) or "isometric"
  /// (least symmetric Dirichlet energy from the conformal map, flip- and overlap-free; seam
  /// lengths then differ between partner sides, see final.seam_mismatch_max)
  std::string map = "conformal";
  /// map "isometric": glue charts back together along their seams while the pattern's
  /// area-weighted mean symmetric Dirichlet energy stays <= this (> 4; glue_charts.h); unset: off
  std::optional<double> glue;
  std::optional<int> atlas_resolution;  ///< uv "atlas": texels per side; unset: 1024
  std::optional<int> atlas_padding;     ///< uv "atlas": texels between charts; unset: 4
  bool verbose = false;  ///< progress and warning lines on stderr (the CLI without --quiet)
};

/// \brief Checks every value (before anything is loaded). \throws ArgumentError naming the
/// field and its CLI flag, e.g. "max_iterations (--iters) must be >= 0".
void validate(const Options& options);

/// \brief The distortion target the run uses: Options::max_distortion when set; else
/// kDefaultMaxDistortion unless length_weight or length_schedule is given, one_sided is on, the
/// flow is off or max_iterations is 0 (those runs keep a fixed weight and no target).
std::optional<double> effective_max_distortion(const Options& options);

/// \brief One iteration of the flow, as passed to the callback and kept in Result::iterations.
struct Iteration {
  int iter = 0;
  double E_total = 0, E_distortion = 0, cut_length = 0;  ///< cut_length in input units
  int regions = 0, cut_vertices = 0;
  double tau = 0, seconds = 0;
  std::string json;  ///< the whole record, as in report.json "iterations"
};

/// Called after every evaluation; return false to stop (stop reason "interrupted").
using IterationCallback = std::function<bool(const Iteration&)>;

/// \brief What a run produced. Lengths and positions are in input units, on the loaded input,
/// or on the preprocessed surface with Options::output_on "remeshed".
struct Result {
  std::string status = "ok";  ///< ok | warning (a degraded output) | interrupted | error
  std::string error;          ///< the message, when status is "error"
  Options options;            ///< effective: init spelled out, length_weight filled in
  bool multi_region = false;  ///< the N-region flow ran (regions_mode "multi")
  std::string input_path;
  std::optional<MeshReport> input;          ///< what the loader found and repaired
  std::string quality_json;                 ///< assess_mesh_quality of the input
  std::vector<std::string> input_warnings;  ///< mesh quality, preprocessing (status unchanged)
  std::string preprocessing_json;           ///< what remeshing/refinement did ("" when off)
  std::string remesh_decision_json;   ///< --remesh auto: whether and why it remeshed ("" otherwise)
  std::vector<std::string> warnings;  ///< degraded outputs: status "warning"
  std::vector<std::string> notes;     ///< listed in the summary, status unchanged
  std::vector<Iteration> iterations;
  /// The index in `iterations` of the state written (report.json final: that record, and
  /// final.iteration_written): the N-region flow's lowest E_total (of the chosen stage with a
  /// distortion target); -1: the last record
  int iteration_written = -1;
  std::string stop_reason = "none";  ///< converged | max_iterations | stalled | interrupted | ...
  /// Options::max_distortion: the α search (report.json "distortion_target"); "" without one
  std::string distortion_target_json;
  /// Options::symmetry: report.json final.symmetry (plane or axis, residual, cut_residual); ""
  std::string symmetry_json;
  double sqrt_area = 1;  ///< √(surface area)
  TriangleMesh surface;  ///< the surface the outputs are on (fields.ply)
  /// "input" (the loaded mesh) or "remeshed" (the flow's preprocessed surface); see
  /// Options::output_on
  std::string output_on = "input";
  /// output_on "input" after preprocessing: report.json "output_transfer" (the level set carried
  /// from the flow's surface: sizes, closest-point distances, time); "" otherwise
  std::string output_transfer_json;
  std::vector<std::pair<std::string, Eigen::VectorXd>>
      fields;                                   ///< per surface vertex: phi or region, u
  CutMesh cut;                                  ///< the split surface (input units), side = region
  std::vector<Eigen::MatrixX3d> cut_polylines;  ///< a closed loop repeats its first point
  std::optional<FlattenResult> flattening;      ///< charts with UVs and metrics (Options::flatten)
  std::optional<Atlas> atlas;                   ///< Options::uv "atlas": the packed charts
  std::optional<PatternSummary> pattern;        ///< what write_outputs() laid out
  /// Options::one_sided: per vertex of `cut` below cut.num_parent_vertices, its surface vertex
  /// (the cut holds only the patch); empty otherwise (the identity)
  std::vector<int> cut_parent_vertex;
  std::string patch_json;  ///< Options::one_sided: report.json "patch"
  double seconds = 0;      ///< wall time so far (write_outputs adds its own)
};

/// \brief Runs the pipeline on a triangle mesh (#V×3 positions, #F×3 indices), repaired as a
/// file would be. \throws ArgumentError (options), InvalidInputError (mesh), SolverError, ...
Result cut(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Options& options = {},
           const IterationCallback& on_iteration = {});
/// \brief Loads `path` with repairs (recorded in Result::input), then as cut().
Result cut_file(const std::string& path, const Options& options = {},
                const IterationCallback& on_iteration = {});
/// \brief cut_file() filling `result` as it goes: after an exception it holds what was done
/// (for report.json with the error, write_report()).
void cut_file(Result& result, const std::string& path, const Options& options,
              const IterationCallback& on_iteration = {});

/// \brief report.json's text.
std::string report_json(const Result& result);
/// \brief Writes report.json only (e.g. after a failure, with status "error").
void write_report(const Result& result, const std::string& dir);
/// \brief Creates `dir` and checks that it is writable. \throws OutputError.
void prepare_output_dir(const std::string& dir);
/// \brief Writes what `cutflow flow` writes: cut.obj, fields.ply, cut_mesh.obj and, flattened,
/// pattern.svg (pattern-N.svg), pattern.dxf, seams.json, preview.png; then report.json. Records
/// the pattern's summary and notes in `result`. \throws OutputError.
void write_outputs(Result& result, const std::string& dir);

/// \brief The cut mesh as a CGAL Surface_mesh (vertex/face i = those of Result::cut.tm) with
/// property maps "v:phi" (double; two regions) or "v:region" (int; N regions) at the parent's
/// vertices, "v:parent" (int, parent vertex, −1 on the cut), "v:is_cut", "f:region", "f:parent"
/// (parent face), "f:chart" (int, −1 unflattened) and "h:uv" (Eigen::Vector2d, the UV of the
/// halfedge's target in its face; flattened only).
Mesh to_surface_mesh(const Result& result);

}  // namespace cutflow
