#pragma once
/// \file flatten_cut.h
/// \brief From a cut to flat patterns: split the cut mesh into patches, cut each into a disk,
/// flatten it conformally at true scale, pack the charts and measure the distortion.

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/layout_charts.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of flatten_cut(), one block per stage.
struct FlattenOptions {
  DiskCutOptions disk;        ///< cut_to_disk()
  FlattenDiskOptions flatten; ///< flatten_disk()
  LayoutOptions layout;       ///< layout_charts()
  /// Patches with fewer faces than this are skipped (reported), e.g. slivers at the mesh boundary.
  int min_patch_faces = 1;
};

/// \brief One flattened chart (a patch, or a piece of it).
struct Chart {
  int side = 0;                      ///< side of the cut its faces are on
  TriangleMesh disk;                 ///< the disk in 3D (input units)
  std::vector<int> vertex_to_cut;    ///< #V_disk: disk vertex → cut-mesh vertex
  std::vector<int> face_to_cut;      ///< #F_disk: disk face → cut-mesh face
  Eigen::MatrixX2d uv;               ///< #V_disk×2 laid-out positions (input units)
  std::vector<int> boundary;         ///< the boundary loop (disk vertices, counter-clockwise)
  DiskCutResult topology;            ///< what cut_to_disk() did (its disk is `disk`)
  FlattenMethod method = FlattenMethod::Harmonic;
  int flipped_triangles = 0;         ///< in the returned map (face_is_flipped())
  int harmonic_flipped_triangles = 0;  ///< of the harmonic map, before any fallback
  bool harmonic_boundary_simple = true;  ///< the conformal boundary polygon did not self-intersect
  double closure_error = 0;          ///< boundary polygon closure error before closing
  DistortionMetrics metrics;         ///< of this chart alone
};

/// \brief The flat pattern of a cut.
struct FlattenResult {
  std::vector<Chart> charts;
  Eigen::MatrixXd corner_uv;         ///< #F_cut·3×2: row 3f+k the UV of corner k of cut face f
  std::vector<int> face_chart;       ///< #F_cut: chart of each face, −1 if skipped
  DistortionMetrics metrics;         ///< over all charts; seam_length = cut + extra cuts
  double cut_length = 0;             ///< Σ cut segment lengths (input cut)
  double extra_cut_length = 0;       ///< added by cut_to_disk()
  int fallbacks = 0;                 ///< charts flattened by a Tutte fallback (method ≠ Harmonic)
  int harmonic_flipped_triangles = 0;  ///< Σ flips of the harmonic maps before the fallbacks
  int self_overlapping_boundaries = 0; ///< charts whose conformal polygon self-intersected
  int skipped_patches = 0;
  Eigen::Vector2d sheet_size{0, 0};  ///< of the layout
  std::vector<std::string> report;   ///< one line per notable action (extra cuts, fallbacks)
};

/// \brief Flattens every patch of `cut`.
/// \param cut the cut mesh in the units the pattern should have (e.g. CutFlow::cut_mesh_input_units()
///        positions with CutFlow::cut() topology).
/// \throws TopologyError if a patch cannot be cut into a disk; SolverError on a failed solve.
FlattenResult flatten_cut(const CutMesh& cut, const FlattenOptions& options = {});

}  // namespace cutflow
