#pragma once
/// \file penalized_start.h
/// \brief The N-region start under a seam penalty (issue 19): the initial labelling's region
/// boundaries that lie mostly where the penalty is high are removed by merging the two regions.
///
/// The flow only moves the cuts it has, and a length penalty η only shortens them: a boundary
/// of the init (normals:K) inside a painted or visible area stays there, shorter, while the
/// regions around it hold their place. Merging across such boundaries starts the flow with its
/// seams where the penalty is low; where the distortion needs more, the flow grows them back.

#include "cutflow/geometry/triangle_mesh.h"

#include <Eigen/Core>

namespace cutflow {

struct PenalizedStart {
  Eigen::MatrixXd phi;  ///< the merged regions' level sets (num_regions columns)
  int merged = 0;       ///< pairs of regions merged
};

/// \brief For every pair of adjacent regions of `phi` (its region_labels()), the boundary's
/// mean penalty (η averaged over the pair's edges' ends, weighted by edge length) relative to
/// max η; pairs above `threshold` are merged, most penalized first, while more than two regions
/// remain. Returns `phi` unchanged (merged 0) when no pair qualifies or η is empty or zero.
PenalizedStart merge_penalized_boundaries(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                                          const Eigen::VectorXd& eta, double threshold = 0.5);

}  // namespace cutflow
