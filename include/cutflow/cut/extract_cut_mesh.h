#pragma once
/// \file extract_cut_mesh.h
/// \brief Cut mesh extraction for a two-region level set (paper Sec. 5.4): the parent mesh with
/// every face crossed by the zero set of φ split along it.
///
/// Sides: a vertex is on side 0 when φ < 0 and on side 1 when φ ≥ 0 (so φ = 0 is decided
/// deterministically). An edge is crossed exactly when its ends are on different sides; the
/// crossing sits at t = φ_a/(φ_a − φ_b) along a→b, clamped to [δ, 1 − δ] so that no
/// sub-triangle is degenerate. Every crossing is shared by the (up to two) faces of the edge and by
/// both sides, so the cut mesh is a conforming refinement of the parent.

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <vector>

namespace cutflow {

struct CutMeshOptions {
  /// δ: crossings closer than this fraction of the edge to an end are moved to it.
  double min_edge_fraction = 1e-3;
};

/// \brief The split mesh and its maps back to the parent.
struct CutMesh {
  /// Vertices [0, num_parent_vertices) are the parent's vertices with the same index; vertex
  /// num_parent_vertices + k is the k-th crossing. Faces keep the parent's orientation.
  TriangleMesh tm;
  int num_parent_vertices = 0;
  std::vector<std::array<int, 2>> crossing_edges;  ///< per crossing: parent edge (a, b), side(a)=0
  std::vector<double> crossing_t;                  ///< per crossing: position (1−t)·a + t·b
  std::vector<int> face_parent;                    ///< per cut-mesh face: its parent face
  std::vector<int> face_side;                      ///< per cut-mesh face: 0 or 1
  std::vector<int> vertex_side;                    ///< per parent vertex: 0 (φ<0) or 1 (φ≥0)
  /// Cut segments, one per crossed parent face, as pairs of cut-mesh vertex indices, oriented so
  /// that side 0 lies to the left when walking along the segment with the face normal up.
  std::vector<std::array<int, 2>> segments;
  std::vector<int> segment_face;  ///< parent face of each segment

  int num_crossings() const { return static_cast<int>(crossing_t.size()); }
  bool is_cut_vertex(int v) const { return v >= num_parent_vertices; }
};

/// \brief Splits `parent` along the zero set of `phi`.
/// \param phi #V level-set values of the parent mesh (finite).
/// \throws InvalidInputError if phi has the wrong size or non-finite values.
CutMesh extract_cut_mesh(const TriangleMesh& parent, const Eigen::VectorXd& phi,
                         const CutMeshOptions& options = {});

/// \brief Total length of the cut segments.
double cut_length(const CutMesh& cut);

/// \brief Per cut vertex (index k = v − num_parent_vertices): its dual length ℓ_k, half the
/// length of the cut segments incident to it.
Eigen::VectorXd cut_vertex_dual_lengths(const CutMesh& cut);

/// \brief The cut as polylines of cut-mesh vertex indices. A closed loop repeats its first
/// vertex at the end; an open chain (ending on the mesh boundary) does not.
std::vector<std::vector<int>> cut_polylines(const CutMesh& cut);

}  // namespace cutflow
