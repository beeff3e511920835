#pragma once
/// \file eigen_types.h
/// \brief Eigen aliases used by the numerical stages (kept free of CGAL headers so that the
/// numerical code compiles quickly).

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace cutflow {

using Scalar = double;
using Vector = Eigen::VectorXd;
using SparseMatrix = Eigen::SparseMatrix<double>;  // column major
using Triplet = Eigen::Triplet<double>;

}  // namespace cutflow
