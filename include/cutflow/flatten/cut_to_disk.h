#pragma once
/// \file cut_to_disk.h
/// \brief Cuts a patch that is not a topological disk into one along short extra edge paths:
/// shortest paths joining every extra boundary loop to the first, then tree–cotree generators
/// for the handles (Eppstein 2003; Erickson & Whittlesey 2005).

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of cut_to_disk().
struct DiskCutOptions {
  /// Closed genus-0 patch (a sphere): slit it along the shortest-path-tree path from the root
  /// vertex to the vertex farthest from it. If false such a patch throws TopologyError.
  bool slit_spheres = true;
};

/// \brief The disk and how it was obtained.
struct DiskCutResult {
  TriangleMesh disk;                 ///< the patch with its vertices duplicated along the cut
  std::vector<int> vertex_to_patch;  ///< #V_disk: disk vertex → patch vertex (faces keep index)
  std::vector<std::array<int, 2>> cut_edges;  ///< the extra cut edges, as patch vertex pairs
  double extra_cut_length = 0;                ///< total length of cut_edges
  int euler_characteristic_before = 0;        ///< χ of the patch
  int boundary_loops_before = 0;              ///< boundary loops of the patch
  int genus_before = 0;                       ///< g = (2 − χ − b)/2
  bool was_disk = false;                      ///< χ = 1 and one boundary loop: disk == patch
};

/// \brief Cuts a connected patch into a topological disk.
/// \param patch a connected, consistently oriented, edge-manifold triangle mesh.
/// \returns the disk (χ = 1, one boundary loop). A disk patch is returned unchanged.
/// \throws InvalidInputError if the patch is empty or has several components; TopologyError if
///         the result is not a disk (non-manifold input) or a sphere is given with slit_spheres
///         off.
DiskCutResult cut_to_disk(const TriangleMesh& patch, const DiskCutOptions& options = {});

}  // namespace cutflow
