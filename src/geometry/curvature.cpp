#include "cutflow/geometry/curvature.h"

#include "cutflow/geometry/operators.h"

#include <cmath>

namespace cutflow {

Eigen::VectorXd vertex_angle_sums(const TriangleMesh& tm) {
  const Eigen::MatrixX3d theta = corner_angles(tm);  // validates the mesh
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) sums[tm.F(f, k)] += theta(f, k);
  return sums;
}

Eigen::VectorXd vertex_angle_defects(const TriangleMesh& tm) {
  const Eigen::VectorXd sums = vertex_angle_sums(tm);
  const std::vector<char> boundary = boundary_vertex_flags(tm);
  Eigen::VectorXd defects(tm.num_vertices());
  for (int i = 0; i < tm.num_vertices(); ++i)
    defects[i] = (boundary[i] ? M_PI : 2.0 * M_PI) - sums[i];
  return defects;
}

Eigen::VectorXd vertex_gaussian_curvature(const TriangleMesh& tm) {
  const Eigen::VectorXd defects = vertex_angle_defects(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  const std::vector<char> boundary = boundary_vertex_flags(tm);
  Eigen::VectorXd K = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int i = 0; i < tm.num_vertices(); ++i)
    if (!boundary[i] && area[i] > 0) K[i] = defects[i] / area[i];
  return K;
}

Eigen::VectorXd face_gaussian_curvature(const TriangleMesh& tm) {
  const Eigen::MatrixX3d theta = corner_angles(tm);
  const std::vector<char> boundary = boundary_vertex_flags(tm);
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) sums[tm.F(f, k)] += theta(f, k);
  // Scaling the angles at an interior vertex to sum to 2π moves its whole defect 2π − Θ_i onto
  // its faces in proportion to their angles; boundary angles stay as they are, so their
  // geodesic curvature π − Θ_i is left out of the face curvatures. A vertex whose angles all
  // vanish (only degenerate faces) has nothing to distribute.
  Eigen::VectorXd curvature(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    double total = -M_PI;
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, k);
      const bool scale = !boundary[i] && sums[i] > 0;
      total += scale ? 2.0 * M_PI * theta(f, k) / sums[i] : theta(f, k);
    }
    curvature[f] = total;
  }
  return curvature;
}

}  // namespace cutflow
