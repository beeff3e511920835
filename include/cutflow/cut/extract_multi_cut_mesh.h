#pragma once
/// \file extract_multi_cut_mesh.h
/// \brief Cut mesh extraction for N regions (paper App. A.2): the parent mesh with every face
/// whose corners carry different region labels split along the region boundaries.
///
/// Labels: region_labels(φ), the argmin of each row. An edge (a, b) with labels i ≠ j is crossed
/// once, at t = (φ_a^i − φ_a^j)/(φ_a^i − φ_a^j + φ_b^j − φ_b^i) (Eq. 31, a the end with the lower
/// label, so both faces of the edge compute it bitwise alike), clamped to [δ, 1 − δ]. A face with
/// three labels holds one triple point at the centroid of its three crossings.
///
/// Splitting, every sub-triangle with the parent's orientation:
///  - one label: the face is copied;
///  - two labels: the lone corner's triangle plus a quad, split along the diagonal maximizing the
///    smallest angle (exactly as extract_cut_mesh(), so two regions reproduce the two-region cut);
///  - three labels: each corner's quad (corner, crossing, triple point, crossing) is split along
///    the corner–triple point diagonal, or along the crossing–crossing one if that fails.
/// Every choice is checked with CGAL's exact orientation_2 on the face's own 2D frame (the
/// parent corners mapped to (0,0), (1,0), (0,1)), so no emitted sub-triangle is degenerate or
/// inverted in that frame; a face admitting no valid split throws.
///
/// With φ = [φ₀, −φ₀] the output equals extract_cut_mesh(φ₀) up to segment orientation
/// (vertex numbering, positions and faces agree).

#include "cutflow/cut/extract_cut_mesh.h"

#include <array>
#include <vector>

namespace cutflow {

/// \brief Per vertex: argmin_k φ(v, k), ties broken towards the lowest k.
/// \param phi #V×N level sets (N ≥ 1)
std::vector<int> region_labels(const Eigen::MatrixXd& phi);

/// \brief The split mesh of an N-region level set and its maps back to the parent.
struct MultiCutMesh {
  /// Vertices: [0, n₀) the parent's, then the crossings, then the triple points. Faces of one
  /// parent face are consecutive and in parent order.
  TriangleMesh tm;
  int num_parent_vertices = 0;
  int num_regions = 0;                               ///< N, columns of φ
  std::vector<std::array<int, 2>> crossing_edges;    ///< per crossing: parent edge (a, b)
  std::vector<double> crossing_t;                    ///< per crossing: at (1−t)·a + t·b
  std::vector<std::array<int, 2>> crossing_regions;  ///< per crossing: (label a, label b), a < b
  std::vector<int> triple_point_face;                ///< per triple point: its parent face
  std::vector<std::array<int, 3>> triple_point_regions;  ///< per triple point: corner labels
  std::vector<int> face_parent;                          ///< per cut-mesh face: parent face
  std::vector<int> face_region;                          ///< per cut-mesh face: region in [0, N)
  std::vector<int> vertex_region;                        ///< per parent vertex: its label
  /// Cut segments (p, q) of cut-mesh vertices, one per region boundary piece inside a face;
  /// segment_regions gives (left, right): walking p → q with the face normal up, `left` lies
  /// on the left.
  std::vector<std::array<int, 2>> segments;
  std::vector<std::array<int, 2>> segment_regions;
  std::vector<int> segment_face;  ///< parent face of each segment (non-decreasing)

  int num_crossings() const { return static_cast<int>(crossing_t.size()); }
  int num_triple_points() const { return static_cast<int>(triple_point_face.size()); }
  int num_cut_vertices() const { return num_crossings() + num_triple_points(); }
  bool is_cut_vertex(int v) const { return v >= num_parent_vertices; }
  /// Cut-mesh vertex index of triple point t.
  int triple_point_vertex(int t) const { return num_parent_vertices + num_crossings() + t; }
  /// The regions meeting at cut vertex c (index c = v − n₀): 2 for a crossing, 3 for a triple
  /// point.
  std::vector<int> cut_vertex_regions(int c) const;
};

/// \brief The region-labelled split mesh as a CutMesh (face_side = region id) for the stages
/// that only read faces, regions and segments (flattening, OBJ output). Crossing data is not
/// carried over.
CutMesh as_cut_mesh(const MultiCutMesh& cut);

/// \brief A two-region cut (regions 0 and 1, no triple points) as the two-region CutMesh,
/// crossings included and every segment with region 0 on its left: from φ = [φ₀, −φ₀] this is
/// extract_cut_mesh(φ₀).
/// \throws InvalidInputError if `cut` has more than two regions or a triple point.
CutMesh two_region_cut_mesh(const MultiCutMesh& cut);

/// \brief Splits `parent` along the region boundaries of `phi`.
/// \param phi #V×N level sets (N ≥ 1, finite); the region of a vertex is its argmin.
/// \param options δ = options.min_edge_fraction as in extract_cut_mesh().
/// \throws InvalidInputError for a wrong size, non-finite φ, bad face indices or δ ∉ (0, 0.5].
/// \throws Error if a face cannot be split into positively oriented triangles (not expected:
///         with δ > 0 every candidate triangle has a strictly positive exact orientation).
MultiCutMesh extract_multi_cut_mesh(const TriangleMesh& parent, const Eigen::MatrixXd& phi,
                                    const CutMeshOptions& options = {});

/// \brief Total length of the cut segments.
double cut_length(const MultiCutMesh& cut);

/// \brief #cut-vertices × N dual lengths: entry (c, k) is half the length of the segments at
/// cut vertex c that have region k on one side (0 if k does not meet c). For a crossing both of
/// its regions get the same value; a triple point sees two of its three segments per region.
Eigen::MatrixXd cut_vertex_region_dual_lengths(const MultiCutMesh& cut);

/// \brief Per region: the number of patches, the connected components of its cut-mesh faces
/// (faces joined across shared edges). Optionally the patch index of every cut-mesh face
/// (patches numbered 0.. over all regions).
std::vector<int> region_patch_counts(const MultiCutMesh& cut,
                                     std::vector<int>* face_patch = nullptr);

/// \brief The cut network as polylines of cut-mesh vertex indices (chain_cut_segments() of
/// cut.segments): chains between triple points / boundary ends, and closed loops.
std::vector<std::vector<int>> cut_polylines(const MultiCutMesh& cut);

}  // namespace cutflow
