#pragma once
/// \file adaptive_remesh.h
/// \brief Curvature-adaptive remeshing (issue 21): a target edge length that follows the
/// curvature through the chord-error formula h = sqrt(6 eps / kappa_max - 3 eps^2), clamped to
/// [size_min, size_max] x the bounding-box diagonal, with sharp edges (dihedral angle above the
/// feature angle, CGAL's detect_sharp_edges) and the boundary kept as constraints.
///
/// CGAL 5.5 (Debian 12) only remeshes to one uniform target, so two ways of building the sizing
/// from what it offers are implemented and compared (test/mesh/test_adaptive_remesh.cpp):
/// - SizingField: split / collapse / flip / tangential relaxation driven by the per-vertex
///   sizing field (Botsch & Kobbelt's loop with h(v) instead of one length), CGAL Euler
///   operations, vertices projected back onto the input through an AABB tree. The default.
/// - SizeClasses: the faces binned by target length in powers of two, and CGAL's uniform
///   isotropic_remeshing run per class with the class borders and the features constrained.

#include "cutflow/core/types.h"

#include <string>

namespace cutflow {

/// \brief Options of remesh_adaptive. Lengths are fractions of the bounding-box diagonal.
struct AdaptiveRemeshOptions {
  double tolerance = 1e-3;    ///< chord error eps as a fraction of the diagonal
  double size_min = 2e-3;     ///< smallest target edge length
  double size_max = 3e-2;     ///< largest target edge length
  double feature_angle = 60;  ///< degrees: an edge whose dihedral angle exceeds it is kept
  double gradation = 0.3;     ///< |grad h| bound, so the sizes change gradually
  int iterations = 6;         ///< split / collapse / flip / relax rounds
  double max_aspect = 10;     ///< repair rounds aim below this (longest edge / shortest altitude)
  /// Safety stop: splitting stops above this many faces (face_limit_hit); 0: 4 x the face budget
  /// max(2 x the input's faces, 50000)
  long max_faces = 0;
  enum class Method { SizingField, SizeClasses } method = Method::SizingField;
};

/// \brief What remesh_adaptive did.
struct AdaptiveRemeshResult {
  Mesh mesh;  ///< the remeshed surface (no garbage)
  long vertices_before = 0, faces_before = 0, vertices_after = 0, faces_after = 0;
  long slivers_before = 0, slivers_after = 0;  ///< aspect ratio > 20
  double max_aspect_before = 0, max_aspect_after = 0;
  double diagonal = 0;                    ///< bounding-box diagonal of the input
  double chord_error = 0;                 ///< eps in input units
  double size_min = 0, size_max = 0;      ///< the clamp, input units
  double sizing_min = 0, sizing_max = 0;  ///< the sizing field's range on the input, input units
  long feature_edges_before = 0;          ///< sharp (non-boundary) edges detected on the input
  long feature_edges_after = 0;           ///< constrained non-boundary edges of the output
  long boundary_edges_before = 0, boundary_edges_after = 0;
  double size_scale = 1;  ///< > 1: the sizes were scaled up to keep the face count under budget
  long faces_above_max_aspect = 0;  ///< output faces above options.max_aspect (narrow strips)
  bool face_limit_hit = false;      ///< splitting stopped at 4 x the face budget (a safety stop)
  /// The cleanup after the loop (faces above max_aspect): needle edges collapsed (with the caps'
  /// apexes moved onto their feet), long edges flipped, long edges split at a cap's foot
  long cleanup_collapses = 0, cleanup_flips = 0, cleanup_splits = 0;
  /// Needles (faces above max_aspect) whose short edge was collapsed before the first split
  long needle_collapses = 0;
  /// Wedge tips sharper than 1 / max_aspect removed (ears within the chord error, see
  /// SizingRemesher::trim_tip); the topology stays
  long tips_trimmed = 0;
  /// Tips of two-sided panels cut off (SizingRemesher::blunt_needles): two constrained lines
  /// meeting at an angle below asin(1 / max_aspect) on both sides, where no face can meet
  /// max_aspect; each tip cut at half the chord error from the corner into a constrained trim edge
  long needles_blunted = 0;
  /// Spikes of three faces too narrow for max_aspect cut off in the last resort (blunt_spike)
  long spikes_blunted = 0;
  /// Triangular holes with a perimeter under twice the chord error given a face (the loader's
  /// zero-area face removal leaves them): the number of boundary loops drops by as many
  long holes_filled = 0;
  /// Faces of components smaller than the chord error (bounding-box diagonal) with a face above
  /// max_aspect, removed: nothing within the chord error gives them good triangles
  long tiny_component_faces_removed = 0;
  double seconds = 0;
};

/// \brief `--remesh` / Options::preprocessing.remesh parsed: "auto", "none", "adaptive[:TOL]" or
/// a number (uniform: × the mean edge length).
struct RemeshSpec {
  enum class Kind { Auto, None, Adaptive, Uniform } kind = Kind::Auto;
  double value = 0;   ///< Adaptive: the tolerance; Uniform: the factor
  std::string error;  ///< why the text is invalid ("" when valid)
};
RemeshSpec parse_remesh_spec(const std::string& text);

/// \brief Remeshes `mesh` adaptively (see the file comment). The input must be a triangle mesh.
/// \throws ArgumentError for a tolerance, size or angle out of range.
AdaptiveRemeshResult remesh_adaptive(const Mesh& mesh, const AdaptiveRemeshOptions& options = {});

}  // namespace cutflow
