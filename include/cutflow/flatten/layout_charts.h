#pragma once
/// \file layout_charts.h
/// \brief Places flattened charts side by side without overlap: each chart is turned so that its
/// principal axis is horizontal, then the bounding boxes are shelf-packed (tallest first) with a
/// gutter between them.

#include "cutflow/core/eigen_types.h"

#include <Eigen/Dense>
#include <vector>

namespace cutflow {

/// \brief Parameters of layout_charts().
struct LayoutOptions {
  /// Gap between bounding boxes, relative to the square root of the total bounding-box area.
  double gutter = 0.05;
  /// Target width of a shelf, relative to the square root of the total bounding-box area
  /// (≈ 1.2 gives a roughly square sheet); a wider chart gets a shelf of its own.
  double sheet_width = 1.2;
  bool align_principal_axis = true;  ///< rotate each chart by its principal axis first
};

/// \brief A rigid motion x ↦ R x + t per chart and the sheet size.
struct LayoutResult {
  std::vector<Eigen::Matrix2d> rotation;     ///< per chart
  std::vector<Eigen::Vector2d> translation;  ///< per chart
  Eigen::Vector2d sheet_size{0, 0};          ///< width, height of the union of the boxes
};

/// \brief Packs charts given by their point sets (all vertices of a chart, any units).
/// \param charts per chart a #V×2 matrix of points; empty charts are allowed (identity).
LayoutResult layout_charts(const std::vector<Eigen::MatrixX2d>& charts,
                           const LayoutOptions& options = {});

/// \brief Applies chart i's motion to the points `p` (#V×2).
Eigen::MatrixX2d apply_layout(const LayoutResult& layout, int chart, const Eigen::MatrixX2d& p);

}  // namespace cutflow
