#pragma once
/// \file glue_charts.h
/// \brief `--glue SD` (isometric map only): shorter seams at a bounded symmetric Dirichlet energy,
/// by gluing charts back together along their shared seams.
///
/// The flow's cuts are region boundaries, closed loops meeting at triple points. A chart pattern
/// whose seams are trees of open seams (OptCuts') flattens better per unit of seam length: a seam
/// only needs to reach the points that carry the curvature. Starting from a low-distortion cut
/// with many charts, this stage closes seams greedily as long as the whole pattern's
/// area-weighted mean symmetric Dirichlet energy (σ1² + σ1⁻² + σ2² + σ2⁻², 4 for an isometry)
/// stays at most the bound:
///  - a **glue** identifies a run of consecutive boundary edges of chart A with their partner
///    edges of chart B (the two sides of the same cut edges): the whole run of seam A and B
///    share, or a part of it at either end. The union of two disks along one boundary arc is a
///    disk; where only part of a run is glued, the rest becomes a slit of the union that ends
///    inside it.
///  - a **zip** closes a chart's own slit from its tip (the boundary vertex where the slit's two
///    sides meet), pairing the slit's two sides edge by edge from there: the chart stays a disk.
/// Each candidate's union is flattened again (flatten_disk()'s injective start, then
/// isometric_map(): flip-free, overlap-free), and its energy replaces its parts'. Every round
/// takes, among the candidates whose pattern energy stays within the bound, the one that saves
/// the most seam length per unit of energy it adds (GlueScore::Ratio) or the most length
/// (GlueScore::Length); candidates are tried longest first (the run, then the fractions of it)
/// and cached until one of their charts changes. Stops when no candidate fits.

#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/isometric_map.h"

#include <functional>
#include <string>
#include <vector>

namespace cutflow {

struct Chart;

/// \brief Which candidate a round of glue_charts() takes.
enum class GlueScore {
  Ratio,   ///< most seam length saved per unit of pattern energy added
  Length,  ///< most seam length saved
};

/// \brief Parameters of glue_charts().
struct GlueChartsOptions {
  /// The bound on the pattern's area-weighted mean symmetric Dirichlet energy (> 4; OptCuts'
  /// default 4.1).
  double max_symmetric_dirichlet = 4.1;
  /// Parts of a run tried after the whole run, as fractions of its edges, each from both ends
  /// (and for a zip, from the tip), largest first.
  std::vector<double> fractions = {0.75, 0.5, 0.25};
  GlueScore score = GlueScore::Ratio;
  int max_rounds = 10000;         ///< glues and zips at most
  IsometricMapOptions isometric;  ///< the union's map
  FlattenDiskOptions start;       ///< the union's start map (flatten_disk(), injective)
};

/// \brief One glue or zip that glue_charts() made.
struct GlueStep {
  std::vector<int> charts_a, charts_b;  ///< input chart ids on each side (b empty for a zip)
  int edges = 0;                        ///< boundary edge pairs identified
  double length = 0;                    ///< 3D length of seam closed
  double symmetric_dirichlet = 4;       ///< the pattern's after the step
  double mean_abs_log_area = 0;         ///< the pattern's after the step (area-weighted)
};

/// \brief What glue_charts() did.
struct GlueChartsResult {
  int glues = 0;            ///< two charts made one
  int zips = 0;             ///< a chart's slit closed (partly) from its tip
  double glued_length = 0;  ///< 3D seam length closed, Σ GlueStep::length
  /// Of glued_length, on the edges `is_extra_edge` names (cut_to_disk() or split paths).
  double glued_extra_length = 0;
  int trials = 0;                         ///< unions flattened
  double symmetric_dirichlet_before = 4;  ///< the pattern's, area-weighted
  double symmetric_dirichlet_after = 4;
  std::vector<GlueStep> steps;
};

/// \brief Glues `charts` (isometric maps of disks, Chart::isometric) as the file comment says.
/// Every chart left is a disk with an injective map; a glued chart has Chart::glued_from set (the
/// input ids, i.e. positions in `charts` on entry), no flow prediction (NaN) and method
/// "isometric_glued". Charts keep their input order (a glued one at its lowest input id).
/// \param is_extra_edge true for a cut-mesh edge (vertex pair) on an extra cut, for
///        Chart::extra_cut_length; may be empty.
GlueChartsResult glue_charts(std::vector<Chart>& charts, const GlueChartsOptions& options = {},
                             const std::function<bool(int, int)>& is_extra_edge = {});

}  // namespace cutflow
