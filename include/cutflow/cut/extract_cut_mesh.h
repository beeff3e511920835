#pragma once
/// \file extract_cut_mesh.h
/// \brief Cut mesh extraction for a two-region level set (paper Sec. 5.4, App. A.2): the parent
/// mesh with every face crossed by the zero set of φ split along it.
///
/// Sides: a vertex is on side 0 when φ < 0 and on side 1 when φ ≥ 0 (so φ = 0 is decided
/// deterministically). An edge is crossed exactly when its ends are on different sides; the
/// crossing sits at t = φ_a/(φ_a − φ_b) along a→b (a the side-0 end), clamped to [δ, 1 − δ] so
/// that no sub-triangle is degenerate. Every crossing is shared by the (up to two) faces of the
/// edge and by both sides, so the cut mesh is a conforming refinement of the parent.
///
/// Splitting: a face with all corners on one side is copied. A crossed face has exactly two
/// crossed edges; it becomes the triangle at its lone corner plus a quad on the other side, and
/// the quad is split along the diagonal that maximises the smallest angle. Every sub-triangle
/// keeps the parent's orientation. Runs in time linear in the mesh size (expected; edges are
/// keyed by a hash of their vertex pair).

#include <array>
#include <vector>

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief Parameters of extract_cut_mesh().
struct CutMeshOptions {
  /// δ, fraction of the edge length in (0, 0.5]: a crossing closer than δ·|ab| to an end of its
  /// edge is moved to distance δ·|ab| from that end (keeps sub-triangles non-degenerate).
  double min_edge_fraction = 1e-3;
};

/// \brief The split mesh and its maps back to the parent.
struct CutMesh {
  /// Vertices [0, num_parent_vertices) are the parent's vertices with the same index; vertex
  /// num_parent_vertices + k is the k-th crossing. Faces keep the parent's orientation. The faces
  /// of a parent face are consecutive and come in parent order (copied face, or lone-corner
  /// triangle followed by the two quad triangles).
  TriangleMesh tm;
  int num_parent_vertices = 0;
  std::vector<std::array<int, 2>> crossing_edges;  ///< per crossing: parent edge (a, b), side(a)=0
  std::vector<double> crossing_t;                  ///< per crossing: position (1−t)·a + t·b
  std::vector<int> face_parent;                    ///< per cut-mesh face: its parent face
  std::vector<int> face_side;                      ///< per cut-mesh face: 0 or 1
  std::vector<int> vertex_side;                    ///< per parent vertex: 0 (φ<0) or 1 (φ≥0)
  /// Cut segments, one per crossed parent face, as pairs (p, q) of cut-mesh vertex indices,
  /// oriented so that side 0 lies to the LEFT when walking from p to q with the face normal n
  /// (from its orientation) pointing up: (q − p) × (x₀ − p) · n > 0 for a side-0 point x₀ of the
  /// face. On a consistently oriented manifold, consecutive segments therefore chain head to tail
  /// and closed cuts run counter-clockwise around side 0.
  std::vector<std::array<int, 2>> segments;
  std::vector<int> segment_face;  ///< parent face of each segment (increasing)

  int num_crossings() const { return static_cast<int>(crossing_t.size()); }
  bool is_cut_vertex(int v) const { return v >= num_parent_vertices; }
};

/// \brief Splits `parent` along the zero set of `phi`.
/// \param parent the mesh to cut (consistently oriented triangles).
/// \param phi #V level-set values of the parent mesh (finite); side 0 is φ < 0.
/// \param options see CutMeshOptions.
/// \returns the cut mesh; crossings are numbered in order of first appearance when visiting the
///          parent faces in order, and their edges (a, b) within a face in corner order.
/// \throws InvalidInputError if phi has the wrong size or non-finite values, a face index is out
///         of range, or options.min_edge_fraction is not in (0, 0.5].
CutMesh extract_cut_mesh(const TriangleMesh& parent, const Eigen::VectorXd& phi,
                         const CutMeshOptions& options = {});

/// \brief Total length of the cut segments, Σ |q − p|.
double cut_length(const CutMesh& cut);

/// \brief Per cut vertex (index k = v − num_parent_vertices): its dual length ℓ_k, half the
/// length of the cut segments incident to it.
/// \returns #crossings vector; sums to cut_length(cut).
Eigen::VectorXd cut_vertex_dual_lengths(const CutMesh& cut);

/// \brief Chains cut segments (pairs of vertex indices) into maximal polylines: an open chain
/// runs between two nodes, vertices whose segment count is not 2 (triple points, ends on the
/// mesh boundary); every other vertex is interior to exactly one chain. Components without a
/// node become closed loops, which repeat their first vertex at the end.
/// \param follow_orientation start open chains at a node that is their first segment's tail
///        where one exists (a consistently oriented cut then chains head to tail)
/// \note Deterministic: chains from the nodes in increasing vertex order (each node's segments
///       in input order; tails first when following the orientation), then loops, each from the
///       tail of its lowest-numbered segment.
std::vector<std::vector<int>> chain_cut_segments(const std::vector<std::array<int, 2>>& segments,
                                                 bool follow_orientation = false);

/// \brief The cut as polylines of cut-mesh vertex indices, chained through shared crossings and
/// following the segment orientation. A closed loop repeats its first vertex at the end; an open
/// chain (ending on the mesh boundary) does not.
/// \note Deterministic order: open chains first, by their first vertex; then closed loops, each
/// starting at the tail of its lowest-numbered segment.
std::vector<std::vector<int>> cut_polylines(const CutMesh& cut);

}  // namespace cutflow
