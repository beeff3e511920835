#pragma once
/// \file flatten_disk.h
/// \brief Conformal flattening of a topological disk at true scale, with the scale factor u = 0
/// on the boundary so that boundary lengths are kept (boundary first, Sawhney & Crane 2017).
///
/// Method: (1) Yamabe on the disk, Δu = −K with u|∂ = 0 (Δ PSD, K the interior face curvature);
/// (2) the integrated outward normal derivative v_i = (L u)_i + (W_F K)_i at boundary vertices;
/// (3) target exterior angles κ̃_i = (π − Θ_i) + v_i, since for the metric e^{2u} g the geodesic
/// curvature becomes k̃ ds̃ = (k + ∂u/∂n) ds and ds̃ = ds where u = 0; Σ κ̃_i = 2π by
/// Gauss–Bonnet; (4) the boundary polygon from the kept lengths and these turning angles, closed
/// by the smallest turn of the edge directions Σ ℓ δφ² that keeps every length (default), or by
/// the smallest length change Σ (ℓ̃ − ℓ)²/ℓ (BFF's closure; see BoundaryClosure); (5) the interior
/// as the cotan- harmonic extension of both coordinates, which with a fixed boundary is also the
/// LSCM minimiser (the signed area depends on the boundary only); (6) the interior moved towards
/// the target metric e^{2u} g by local–global iterations (per face the closest similarity of scale
/// e^{u_f}): on a coarse mesh the harmonic map's face areas scatter around e^{2u}, since every
/// interior vertex's angle defect has to be absorbed by the angles of its triangles.
///
/// No flipped triangle and no self-overlap may leave this function (issue 6). The harmonic map is
/// kept only if no face is flipped (face_is_flipped()) and the boundary polygon is simple: a
/// locally injective map of a disk whose boundary image is a simple closed curve is injective
/// (degree argument), so nothing else can overlap. Otherwise a convex-combination (Tutte) map is
/// used, injective by Tutte's/Floater's theorem whenever the boundary goes to a convex polygon:
///  (a) onto the conformal polygon itself if it is convex (keeps the boundary shape);
///  (b) else onto a circle: the cyclic polygon whose edges have exactly their 3D lengths (so the
///      seams still match their partner panels), or, if no such polygon exists (one edge longer
///      than the rest can span), the vertices placed by 3D arc length on a circle of the true
///      perimeter.
/// Each tries positive (clamped) cotan weights first — closer to conformal — then uniform weights.
/// Only if every candidate still has flips in floating point is the one with the fewest returned
/// (method TutteCircle, flipped_triangles > 0, a warning).

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace cutflow {

/// \brief How the boundary polygon of step (4) is closed.
enum class BoundaryClosure {
  /// Keep every edge length, turn the edge directions by the least Σ ℓ δφ² (Gauss–Newton).
  /// Seams then have the same length on both panels, edge for edge. Falls back to Lengths if it
  /// does not converge or needs turns above π/2 rad.
  Angles,
  /// BFF's closure: keep the angles, change lengths by the least Σ (ℓ̃ − ℓ)²/ℓ.
  Lengths,
};

/// \brief Parameters of flatten_disk().
struct FlattenDiskOptions {
  BoundaryClosure closure = BoundaryClosure::Angles;  ///< see BoundaryClosure
  /// Replace a flipped or self-overlapping harmonic map by a Tutte map (see the file comment).
  /// Off: the harmonic map is returned as is, flips and all (for diagnostics only).
  bool tutte_fallback = true;
  /// (6) Local–global iterations moving the interior towards the conformal metric e^{2u} g
  /// (ARAP with target scale e^{u}, boundary fixed), from the harmonic map; an iterate with
  /// more flips than the best so far is not taken. 0: the harmonic extension as it is.
  int metric_iterations = 30;
  /// (0) First try the discrete conformal map that realises the scale factors exactly
  /// (discrete_conformal.h: Newton from the linear u, laid out by its angles); it is kept when it
  /// converges with no flip and a simple boundary, else steps (4)–(6) run as described above.
  bool discrete_conformal = true;
  /// (0b) If that Newton does not converge (it stops at a triangle inequality, as a rule), solve
  /// again on an intrinsic Delaunay triangulation (intrinsic_conformal.h: edge flips, so it
  /// cannot stop there), kept under the same tests with the mesh's faces straight between the
  /// laid-out vertices, after untangle_map() moved the interior vertices of any of those faces
  /// that flip (untangle_map.h).
  bool intrinsic_flips = true;
  /// (0c) When an exact map of (0) or (0b) is kept, steps (4)–(6) run as well and the map with
  /// the lower mean |log area| is returned (both keep every boundary length): the exact map
  /// realises each vertex's angle defect, the harmonic one the flow's face-spread linear u,
  /// which on coarse charts is up to 1.8× lower. Off: the exact map whenever it is kept.
  bool compare_harmonic = true;
};

/// \brief How the interior was placed.
enum class FlattenMethod {
  Harmonic,     ///< cotan-harmonic extension of the conformal boundary polygon
  Tutte,        ///< convex-combination map onto the (convex) conformal polygon
  TutteCircle,  ///< convex-combination map onto a circle of the true perimeter
};
std::string to_string(FlattenMethod m);

/// \brief A flattened disk.
struct FlattenDiskResult {
  Eigen::MatrixX2d uv;            ///< #V×2 positions in the plane (input length units)
  Eigen::VectorXd u;              ///< #V Yamabe scale factor (0 on the boundary)
  std::vector<int> boundary;      ///< the boundary loop, counter-clockwise in the plane
  Eigen::VectorXd target_angles;  ///< per boundary vertex (loop order): κ̃_i (radians)
  double closure_error = 0;       ///< |Σ ℓ_i T_i| before closing, input units
  double max_length_change = 0;  ///< max |ℓ̃ − ℓ|/ℓ of the closed polygon (0 when closed by angles)
  double max_angle_change =
      0;  ///< max |δφ| of the edge directions (radians; 0 when closed by lengths)
  int flipped_triangles = 0;  ///< faces with face_is_flipped() in the returned map
  FlattenMethod method = FlattenMethod::Harmonic;
  int harmonic_flipped_triangles =
      0;                      ///< flips of the harmonic map (before step (6) and any fallback)
  int metric_iterations = 0;  ///< iterations of step (6) run
  bool discrete_conformal = false;  ///< the map is the exact discrete conformal one (step (0))
  int discrete_conformal_iterations =
      0;  ///< Newton iterations of steps (0) and (0b), whether kept or not
  int discrete_conformal_flips =
      0;  ///< edges flipped in the kept map of step (0b) (0 for step (0))
  /// Step (0b) kept: flipped faces of its straight-drawn mesh that untangle_map() removed, and
  /// the interior vertices it moved to do so (0 when none flipped).
  int untangled_triangles = 0;
  int untangled_vertices = 0;
  std::string
      discrete_conformal_note;  ///< why step (0) was not kept (empty if it was, or not tried)
  /// Area-weighted mean |log(Ã/A)| of the exact discrete conformal metric's triangles (what a
  /// conformal map with u = 0 on this boundary must give on this mesh), whether its layout was
  /// kept or not; NaN if step (0) did not converge or was not tried.
  double discrete_mean_abs_log_area = std::numeric_limits<double>::quiet_NaN();
  bool harmonic_boundary_simple = true;  ///< the conformal boundary polygon does not self-intersect
  bool boundary_simple = true;  ///< the returned map's boundary polygon does not self-intersect
  std::string weights;  ///< fallback weights used: "cotan+" (clamped cotan) or "uniform"; empty for
                        ///< Harmonic
  std::vector<std::string> warnings;
};

/// \brief Flattens a topological disk.
/// \param disk a connected mesh with χ = 1 and one boundary loop (see cut_to_disk()).
/// \throws TopologyError if it is not a disk; SolverError if a solve fails or gives non-finite
/// values.
FlattenDiskResult flatten_disk(const TriangleMesh& disk, const FlattenDiskOptions& options = {});

/// \brief True if the closed polygon (rows in order, last joined to first) does not touch
/// itself: no two non-adjacent edges meet, no two adjacent edges fold back onto each other, and
/// no two vertices lie within close_vertex_tolerance() of each other (a slit closed to rounding,
/// which a UV file would weld shut).
/// Sweep over edges sorted by x, O(n log n + k) with k the edge pairs whose x-ranges overlap;
/// exact predicates (CGAL's filtered orientation and segment intersection), so the answer is
/// that of the polygon as stored, not of its rounding. Fewer than 3 vertices: not simple.
bool polygon_is_simple(const Eigen::MatrixX2d& polygon);

/// \brief Up to `max_pairs` pairs (i, j), i ≤ j, of edges that touch though they should not
/// (edge i runs from row i to row i+1): a zero-length edge gives (i, i), two adjacent edges
/// folding back onto each other (i−1, i), any other two edges that meet (i, j). With
/// close_vertex_pairs() at close_vertex_tolerance(), both empty exactly when polygon_is_simple()
/// (for ≥ 3 vertices).
std::vector<std::array<int, 2>> polygon_self_intersections(const Eigen::MatrixX2d& polygon,
                                                           int max_pairs);

/// \brief Up to `max_pairs` pairs (i, j), i < j, of polygon vertices within `tol` of each other.
std::vector<std::array<int, 2>> close_vertex_pairs(const Eigen::MatrixX2d& polygon, double tol,
                                                   int max_pairs);

/// \brief The distance below which polygon_is_simple() calls two vertices of `polygon` one
/// point: 1e-9 · (1 + its bounding-box diagonal).
double close_vertex_tolerance(const Eigen::MatrixX2d& polygon);

/// \brief #F signed areas of the faces of `tm` mapped to `uv` (positive = counter-clockwise).
Eigen::VectorXd signed_uv_areas(const TriangleMesh& tm, const Eigen::MatrixX2d& uv);

}  // namespace cutflow
