#include "cutflow/geometry/transfer_fields.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/closest_point.h"

#include <algorithm>

namespace cutflow {

Eigen::MatrixXd transfer_vertex_fields(const TriangleMesh& source, const Eigen::MatrixXd& values,
                                       const Eigen::MatrixXd& points, FieldTransferStats* stats) {
  if (values.rows() != source.num_vertices())
    throw InvalidInputError("transfer_vertex_fields: " + std::to_string(values.rows()) +
                            " value rows for " + std::to_string(source.num_vertices()) +
                            " vertices");
  if (source.num_faces() == 0)
    throw InvalidInputError("transfer_vertex_fields: the source has no faces");
  const ClosestPointTree tree(source);
  Eigen::MatrixXd out(points.rows(), values.cols());
  double max_d = 0, sum_d = 0;
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const SurfacePoint s = tree.closest(points.row(i).transpose());
    out.row(i).setZero();
    for (int c = 0; c < 3; ++c) out.row(i) += s.bary[c] * values.row(source.F(s.face, c));
    max_d = std::max(max_d, s.distance);
    sum_d += s.distance;
  }
  if (stats) {
    stats->max_distance = max_d;
    stats->mean_distance = points.rows() > 0 ? sum_d / static_cast<double>(points.rows()) : 0.0;
  }
  return out;
}

}  // namespace cutflow
