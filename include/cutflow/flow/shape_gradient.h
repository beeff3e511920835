#pragma once
/// \file shape_gradient.h
/// \brief Sliver smoothing of the shape gradient on the cut (paper Sec. 6.2).

#include "cutflow/solve/yamabe.h"

namespace cutflow {

/// \brief 1D Laplacian smoothing along the cut (Sec. 6.2): at cut vertices of sub-triangles whose
/// aspect ratio exceeds `max_aspect`, σ is replaced by the mean of its neighbours on the cut.
Eigen::VectorXd smooth_sliver_values(const CutMesh& cut, const Eigen::VectorXd& sigma,
                                     double max_aspect);

}  // namespace cutflow
