#pragma once
/// \file mesh_quality.h
/// \brief Triangulation quality of an input mesh (slivers, valence, edge-length spread), so that
/// poor triangulations are reported with a warning before the flow runs on them.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Thresholds above which assess_mesh_quality warns.
struct MeshQualityOptions {
  double sliver_aspect = 20.0;        ///< a face is a sliver if its aspect ratio exceeds this
  double sliver_fraction_warn = 0.0;  ///< warn when the sliver fraction exceeds this (0: any)
  int valence_warn = 16;              ///< warn when a vertex has more neighbours than this
  double edge_ratio_warn = 10.0;      ///< warn when the 99th/1st percentile edge ratio exceeds this
};

/// \brief Triangulation quality measures and the warnings they trigger.
struct MeshQualityReport {
  long faces = 0;
  long edges = 0;
  long slivers = 0;             ///< faces with aspect ratio > options.sliver_aspect
  double sliver_aspect = 20.0;  ///< the threshold used
  double max_aspect_ratio = 0;  ///< largest face aspect ratio (longest edge / shortest altitude)
  double median_aspect_ratio = 0;
  int max_valence = 0;  ///< largest number of edges at one vertex
  double min_edge_length = 0;
  double max_edge_length = 0;
  double edge_length_ratio = 0;         ///< max / min (infinite-free: 0 if min = 0)
  double edge_length_ratio_p99_p1 = 0;  ///< 99th / 1st percentile, robust to a few outliers
  double edge_length_cv = 0;            ///< standard deviation / mean of the edge lengths
  std::vector<std::string> warnings;    ///< one line each, empty for a good triangulation

  /// \brief One JSON object (no trailing newline), warnings excluded.
  std::string to_json() const;
};

/// \brief Measures the triangulation of `tm` (each undirected edge counted once).
MeshQualityReport assess_mesh_quality(const TriangleMesh& tm,
                                      const MeshQualityOptions& options = {});

}  // namespace cutflow
