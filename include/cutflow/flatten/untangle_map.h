#pragma once
/// \file untangle_map.h
/// \brief Removes a few flipped triangles from a planar map of a disk by moving interior vertices
/// into the kernel of their 1-ring, the fixed vertices (the boundary) untouched.
///
/// A vertex v with faces (v, a_k, b_k) (counter-clockwise) makes all of them positive exactly
/// when it lies strictly left of every link edge a_k → b_k: the kernel of its 1-ring, a convex
/// polygon (the intersection of those half-planes, clipped here from a box). A vertex next to a
/// flipped face is moved from its position x₀ towards the kernel's centroid c, to the point of
/// the segment c → x₀ nearest x₀ where every one of its faces keeps at least `margin` of the
/// signed area it has at c. Moving one vertex changes only its own faces, which all end positive,
/// so no move adds a flip anywhere. Vertices whose kernel is empty (their link is itself tangled)
/// are retried after their neighbours moved; when a pass removes no flip, the set of movable
/// vertices grows by one ring (those vertices are moved to their kernel's centroid, a local
/// smoothing step), up to `max_rings`. The map elsewhere is left exactly as it was.
///
/// Used on the exact discrete conformal map on an intrinsic Delaunay triangulation
/// (intrinsic_conformal.h), whose mesh faces drawn straight between the laid-out vertices can
/// flip a few triangles: moving a handful of interior vertices keeps the exact metric everywhere
/// else and every boundary edge's length.

#include "cutflow/geometry/triangle_mesh.h"

#include <vector>

namespace cutflow {

/// \brief Parameters of untangle_map().
struct UntangleOptions {
  int max_passes = 30;  ///< Gauss–Seidel passes over the movable vertices at most
  int max_rings = 3;    ///< rings added around the flipped faces' vertices when a pass is stuck
  /// Fraction of its signed area at the kernel centroid that each face of a moved vertex keeps.
  double margin = 0.25;
};

/// \brief What untangle_map() did.
struct UntangleResult {
  int flipped_before = 0;  ///< faces with face_is_flipped() in the given map
  int flipped_after = 0;   ///< in the returned map (0: untangled)
  int moved_vertices = 0;  ///< distinct vertices moved
  int passes = 0;          ///< passes run
  int rings = 0;           ///< rings the movable set grew by
};

/// \brief Moves interior vertices of `uv` (#V×2) until no face of `disk` is flipped, or no move
/// helps (see the file comment). Vertices with fixed[i] != 0 never move.
/// \param disk the 3D mesh (for face_is_flipped()'s degenerate-face rule), faces consistently
///        oriented
UntangleResult untangle_map(const TriangleMesh& disk, const std::vector<char>& fixed,
                            Eigen::MatrixX2d& uv, const UntangleOptions& options = {});

}  // namespace cutflow
