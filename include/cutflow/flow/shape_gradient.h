#pragma once
/// \file shape_gradient.h
/// \brief Sliver smoothing of the shape gradient on the cut (paper Sec. 6.2).

#include "cutflow/solve/yamabe.h"

#include <vector>

namespace cutflow {

/// \brief Per cut vertex (index v − num_parent_vertices, `count` of them): whether it is a corner
/// of a sub-triangle whose aspect ratio exceeds `max_aspect`.
std::vector<char> sliver_cut_vertices(const TriangleMesh& tm, int num_parent_vertices, int count,
                                      double max_aspect);

/// \brief 1D Laplacian smoothing along the cut (Sec. 6.2): at cut vertices of sub-triangles whose
/// aspect ratio exceeds `max_aspect`, σ is replaced by the mean of its neighbours on the cut.
Eigen::VectorXd smooth_sliver_values(const CutMesh& cut, const Eigen::VectorXd& sigma,
                                     double max_aspect);

}  // namespace cutflow
