#include "cutflow/flatten/layout_charts.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace cutflow {

LayoutResult layout_charts(const std::vector<Eigen::MatrixX2d>& charts,
                           const LayoutOptions& options) {
  const int n = static_cast<int>(charts.size());
  LayoutResult out;
  out.rotation.assign(n, Eigen::Matrix2d::Identity());
  out.translation.assign(n, Eigen::Vector2d::Zero());
  std::vector<Eigen::Vector2d> lo(n, Eigen::Vector2d::Zero()), size(n, Eigen::Vector2d::Zero());
  double total_area = 0;
  for (int c = 0; c < n; ++c) {
    const Eigen::MatrixX2d& p = charts[c];
    if (p.rows() == 0) continue;
    if (options.align_principal_axis && p.rows() >= 2) {
      // Principal axis of the points → x axis, by a proper rotation (orientation is kept).
      const Eigen::RowVector2d mean = p.colwise().mean();
      const Eigen::MatrixX2d q = p.rowwise() - mean;
      const Eigen::Matrix2d C = q.transpose() * q;
      const double angle = 0.5 * std::atan2(2 * C(0, 1), C(0, 0) - C(1, 1));
      out.rotation[c] << std::cos(angle), std::sin(angle), -std::sin(angle), std::cos(angle);
    }
    const Eigen::MatrixX2d q = p * out.rotation[c].transpose();
    lo[c] = q.colwise().minCoeff().transpose();
    size[c] = q.colwise().maxCoeff().transpose() - lo[c];
    total_area += size[c].prod();
  }
  const double s = std::sqrt(std::max(total_area, 0.0));
  const double width = options.sheet_width * s, gutter = options.gutter * s;
  // Shelf packing, tallest first: fill a row left to right, open a new row when it is full.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return size[a].y() > size[b].y(); });
  double x = 0, y = 0, shelf = 0, max_x = 0;
  for (int c : order) {
    if (charts[c].rows() == 0) continue;
    if (x > 0 && x + size[c].x() > width) {
      y += shelf + gutter;
      x = 0;
      shelf = 0;
    }
    out.translation[c] = Eigen::Vector2d(x, y) - lo[c];
    x += size[c].x() + gutter;
    max_x = std::max(max_x, x - gutter);
    shelf = std::max(shelf, size[c].y());
  }
  out.sheet_size = Eigen::Vector2d(max_x, y + shelf);
  return out;
}

Eigen::MatrixX2d apply_layout(const LayoutResult& layout, int chart, const Eigen::MatrixX2d& p) {
  Eigen::MatrixX2d q = p * layout.rotation[chart].transpose();
  q.rowwise() += layout.translation[chart].transpose();
  return q;
}

}  // namespace cutflow
