#pragma once
/// \file flatten_cut.h
/// \brief From a cut to flat patterns: split the cut mesh into patches, cut each into a disk,
/// flatten it conformally at true scale (splitting it further where that map would overlap
/// itself, see split_chart.h), pack the charts and measure the distortion.

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/glue_charts.h"
#include "cutflow/flatten/isometric_map.h"
#include "cutflow/flatten/layout_charts.h"
#include "cutflow/flatten/split_chart.h"

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace cutflow {

struct Chart;

/// \brief The map of each chart (Options::map, `--map`).
enum class FlattenMap {
  /// The true-scale conformal map (u = 0 on the boundary): every seam edge keeps its 3D length.
  Conformal,
  /// isometric_map() started from the conformal map: least symmetric Dirichlet energy,
  /// flip-free and overlap-free; seam lengths are traded for less distortion.
  Isometric,
};

/// \brief Parameters of flatten_cut(), one block per stage.
struct FlattenOptions {
  FlattenMap map = FlattenMap::Conformal;  ///< see FlattenMap
  IsometricMapOptions isometric;           ///< FlattenMap::Isometric: isometric_map()
  DiskCutOptions disk;                     ///< cut_to_disk()
  FlattenDiskOptions flatten;              ///< flatten_disk()
  LayoutOptions layout;                    ///< layout_charts()
  /// Patches with fewer faces than this are skipped (reported), e.g. slivers at the mesh boundary.
  int min_patch_faces = 1;
  /// Split a disk whose conformal map flips or overlaps itself (flatten_disk_split()); off: one
  /// chart per patch, flatten_disk()'s Tutte fallback directly.
  bool split_charts = true;
  int max_split_depth = SplitFlattenOptions{}.max_depth;  ///< SplitFlattenOptions::max_depth
  /// FlattenMap::Isometric only: glue_charts() after the charts are flattened (`--glue`).
  bool glue = false;
  GlueChartsOptions glue_options;  ///< its bound and parameters
  /// Another map to try for each chart after its own (and after the isometric map): given the
  /// chart with its own map, a #V_disk×2 candidate map of its disk, or an empty matrix for none.
  /// prefer_alternative_map() decides per chart. Used by output_on "input": the UVs of the flow
  /// surface's matching chart carried over to the input's coarser chart. A chart whose candidate
  /// is refused but flips or overlaps while far less distorted than its own map (own mean |log
  /// area| above 2x the candidate's + 0.05) is split where the candidate fails (split_path() of
  /// the candidate), at most 3 times, and its parts are flattened and offered a candidate again.
  std::function<Eigen::MatrixX2d(const Chart&)> alternative_map;
};

/// \brief One flattened chart (a patch, or a piece of it).
struct Chart {
  int side = 0;                    ///< side of the cut its faces are on (region id for N regions)
  int patch = -1;                  ///< the patch it belongs to (split_patches() order)
  TriangleMesh disk;               ///< the disk in 3D (input units)
  std::vector<int> vertex_to_cut;  ///< #V_disk: disk vertex → cut-mesh vertex
  std::vector<int> face_to_cut;    ///< #F_disk: disk face → cut-mesh face
  Eigen::MatrixX2d uv;             ///< #V_disk×2 laid-out positions (input units)
  std::vector<int> boundary;       ///< the boundary loop (disk vertices, counter-clockwise)
  DiskCutResult topology;          ///< what cut_to_disk() did (its disk is `disk`)
  FlattenMethod method = FlattenMethod::Harmonic;
  int flipped_triangles = 0;             ///< in the returned map (face_is_flipped())
  int harmonic_flipped_triangles = 0;    ///< of the harmonic map, before any fallback
  bool harmonic_boundary_simple = true;  ///< the conformal boundary polygon did not self-intersect
  double closure_error = 0;              ///< boundary polygon closure error before closing
  DistortionMetrics metrics;             ///< of this chart alone
  int split_depth = 0;          ///< splits of its patch above it (0: the patch's whole disk)
  bool boundary_simple = true;  ///< the returned map's boundary polygon does not cross itself
  double boundary_length = 0;   ///< 3D length of its boundary loop
  /// Largest relative change of a boundary edge's length in the plane (the closure of the
  /// boundary polygon may change lengths; seams then no longer match their partners).
  double boundary_length_error = 0;
  /// Its share of the extra cuts: half the 3D length of its boundary on cut_to_disk() or split
  /// paths (both sides of such a cut are boundary), so the charts' shares sum to
  /// FlattenResult::extra_cut_length.
  double extra_cut_length = 0;
  /// Area-weighted mean of |2u| over its faces, u the flow's scale factor (flatten_cut()'s
  /// flow_u, corner average weighted by A/3); NaN without flow_u.
  double predicted_mean_abs_log_area = std::numeric_limits<double>::quiet_NaN();
  /// log(area enclosed by its flat boundary polygon / its 3D area): the total area change the
  /// true-scale conformal map predicts from the boundary alone (edge lengths kept, turning angles
  /// from u's normal derivative), which no placement of the interior can change. The
  /// piecewise-linear quadrature ∫e^{2u} behind predicted_mean_abs_log_area underestimates it on
  /// small charts along a cut, whose vertices are nearly all boundary vertices (u = 0 there).
  double boundary_log_area = 0;
  double max_angle_change = 0;  ///< turn of the boundary closure (radians; FlattenDiskResult)
  bool discrete_conformal =
      false;  ///< the conformal map is the exact discrete one (FlattenDiskResult)
  /// The exact discrete conformal metric's mean |log area| (FlattenDiskResult's; NaN if it did
  /// not converge).
  double discrete_mean_abs_log_area = std::numeric_limits<double>::quiet_NaN();
  /// The exact map on an intrinsic Delaunay triangulation was kept: the edges it flipped, and the
  /// flipped straight-drawn faces untangle_map() removed by moving untangled_vertices interior
  /// vertices (FlattenDiskResult's; 0 otherwise).
  int discrete_conformal_flips = 0;
  int untangled_triangles = 0;
  int untangled_vertices = 0;
  /// FlattenMap::Isometric: isometric_map() replaced the conformal (or fallback) map; `metrics`
  /// and the flags are those of the isometric map, conformal_metrics those of its start.
  bool isometric = false;
  DistortionMetrics conformal_metrics;  ///< the map before isometric_map() (= metrics otherwise)
  int isometric_iterations = 0;         ///< Newton steps of isometric_map()
  std::string isometric_note;           ///< isometric_map()'s note ("" when it ran to convergence)
  /// glue_charts() (`--glue`): the ids of the charts (before gluing) this one was glued from,
  /// in increasing order; empty when it was not glued. A glued chart has no flow prediction
  /// (NaN): it is held to the glue bound on the pattern's symmetric Dirichlet energy instead.
  std::vector<int> glued_from;
  double glued_length = 0;  ///< 3D length of the seams closed inside it by glue_charts()
  /// Its map is FlattenOptions::alternative_map's, kept by prefer_alternative_map() (method
  /// "carried"); metrics and boundary flags are those of that map.
  bool carried = false;
  /// The distortion this chart is held to: the largest of predicted_mean_abs_log_area,
  /// discrete_mean_abs_log_area (when the exact discrete conformal metric converged: what any
  /// conformal map with u = 0 on this chart's boundary must give on this mesh; the flow's
  /// linear u, with its curvature spread over faces, leaks some curvature onto the cut and
  /// underestimates it near the cut, by up to 2× on charts of a few dozen faces) and
  /// |boundary_log_area| when the closure turned the boundary by at most 0.05 rad (so the
  /// polygon is the conformal one, not a closure artefact). NaN without a prediction.
  double expected_mean_abs_log_area() const;
  /// "conformal" (the patch's conformal map), "split" (a conformal part of a split patch),
  /// "tutte" (convex-combination map onto the convex conformal polygon) or "tutte_circle";
  /// with FlattenMap::Isometric "isometric" (started from conformal or split), or
  /// "isometric_from_tutte", "isometric_from_tutte_circle"; "isometric_glued" for a chart
  /// glue_charts() made; "carried" for FlattenOptions::alternative_map's map.
  std::string method_name() const;
  /// Not a fallback (tutte, tutte_circle, also as an isometric start), flip-free, overlap-free,
  /// boundary edge lengths kept within 2% (not asked of an isometric map, which trades them,
  /// nor of a carried one, held to 2% on average by prefer_alternative_map()),
  /// and, with a prediction, mean |log area| ≤ 1.1 × expected_mean_abs_log_area() + 0.005. A
  /// glued chart: flip-free and overlap-free (glue_charts() held it to its bound).
  bool as_predicted() const;
};

/// \brief The flat pattern of a cut.
struct FlattenResult {
  std::vector<Chart> charts;
  Eigen::MatrixXd corner_uv;    ///< #F_cut·3×2: row 3f+k the UV of corner k of cut face f
  std::vector<int> face_chart;  ///< #F_cut: chart of each face, −1 if skipped
  /// over all charts; seam_length = cut + extra cuts − the seams glue_charts() closed
  DistortionMetrics metrics;
  double cut_length = 0;        ///< Σ cut segment lengths (input cut)
  double extra_cut_length = 0;  ///< added by cut_to_disk() and by splitting
  double split_length = 0;      ///< of that, the split paths
  int split_patches = 0;        ///< patches flattened in more than one part
  int fallbacks = 0;            ///< charts flattened by a Tutte fallback (method ≠ Harmonic)
  /// Faces of the laid-out charts whose UV area rounding could turn ≤ 0, and of them those left
  /// so (lift_degenerate_faces(): the rest were lifted to a safe area).
  int unsafe_uv_faces = 0;
  int unsafe_uv_faces_left = 0;
  int harmonic_flipped_triangles = 0;   ///< Σ flips of the harmonic maps before the fallbacks
  int self_overlapping_boundaries = 0;  ///< charts whose conformal polygon self-intersected
  int skipped_patches = 0;
  /// FlattenOptions::alternative_map: charts it gave a candidate for, and those that took it.
  int alternative_maps_tried = 0;
  int alternative_maps_taken = 0;
  /// Seams: a seam is the shared boundary of a pair of charts (or of one chart with itself,
  /// along an extra cut), its two sides the flat boundary edges over the same cut-mesh edges.
  /// Per seam the relative length mismatch |L₁ − L₂| / L₃D of its sides (summed edge lengths);
  /// the max over seams and the mean weighted by L₃D (0 without seams). ≈ 1e-12 with the
  /// conformal map, which keeps every edge length.
  double seam_mismatch_max = 0;
  double seam_mismatch_mean = 0;
  double isometric_seconds = 0;      ///< of chart_seconds, isometric_map() over all charts
  /// FlattenOptions::glue: what glue_charts() did (steps empty when off). The seams it closed,
  /// glue.glued_length, are not in metrics.seam_length.
  GlueChartsResult glue;
  double glue_seconds = 0;  ///< of chart_seconds, glue_charts()
  Eigen::Vector2d sheet_size{0, 0};  ///< of the layout
  std::vector<std::string> report;   ///< one line per notable action (extra cuts, fallbacks)
  double seconds = 0;                ///< wall time of flatten_cut()
  double disk_seconds = 0;           ///< of that, cut_to_disk() over all patches
  double chart_seconds = 0;          ///< of that, flattening the disks (splits included)
};

/// \brief Flattens every patch of `cut`.
/// \param cut the cut mesh in the units the pattern should have (e.g.
/// MultiRegionFlow::cut_mesh_input_units()
///        positions with two_region_cut_mesh(MultiRegionFlow::cut()) topology).
/// \param flow_u optional, per cut-mesh vertex: the flow's scale factor u (e.g.
///        MultiRegionFlow::yamabe().u) for Chart::predicted_mean_abs_log_area; empty: none.
/// \throws TopologyError if a patch cannot be cut into a disk; SolverError on a failed solve.
FlattenResult flatten_cut(const CutMesh& cut, const FlattenOptions& options = {},
                          const Eigen::VectorXd& flow_u = Eigen::VectorXd());

/// \brief Whether `uv` (#V_disk×2, a map of chart.disk) replaces the chart's own map (chart.uv,
/// chart.metrics): it must be injective -- no face_is_flipped() (exact orientation) and the
/// boundary loop chart.boundary a simple polygon, which with every face counter-clockwise makes a
/// disk's map one-to-one --, its boundary edges off their 3D lengths by at most 2% on average
/// (Σ|l_uv − l_3D| / Σ l_3D) or no more than the own map's (seams keep matching their partners;
/// not asked of an isometric chart), and
/// either less area-distorted (mean |log area| over the disk) than the own map, or the own map
/// is not injective.
/// \param metrics when given, set to uv's metrics
bool prefer_alternative_map(const Chart& chart, const Eigen::MatrixX2d& uv,
                            DistortionMetrics* metrics = nullptr);

/// \brief One line naming the charts that are not Chart::as_predicted() and what was done with
/// them (methods, flips, overlap, distortion against prediction), and the faces
/// lift_degenerate_faces() left unsafe; empty if every chart is as predicted and none is left.
std::string flatten_warning(const FlattenResult& result);

/// \brief One line naming the patches that were skipped (their faces have no UVs) and why; empty
/// if none was.
std::string skipped_patches_warning(const FlattenResult& result);

}  // namespace cutflow
