#include "cutflow/flatten/distortion_metrics.h"

#include "cutflow/core/errors.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

namespace cutflow {

namespace {

// Per face: 3D area, signed UV area, and J (UV image of the face's orthonormal 2D frame).
struct FaceMap {
  double area3 = 0, area2 = 0;
  Eigen::Matrix2d J = Eigen::Matrix2d::Identity();
};

FaceMap face_map(const TriangleMesh& tm, const Eigen::MatrixXd& uv, int f) {
  FaceMap m;
  const Eigen::Vector3d p0 = tm.V.row(tm.F(f, 0)), p1 = tm.V.row(tm.F(f, 1)),
                        p2 = tm.V.row(tm.F(f, 2));
  const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
  m.area3 = 0.5 * e1.cross(e2).norm();
  const Eigen::Vector2d u0 = uv.row(3 * f).transpose(), u1 = uv.row(3 * f + 1).transpose(),
                        u2 = uv.row(3 * f + 2).transpose();
  Eigen::Matrix2d U;
  U.col(0) = u1 - u0;
  U.col(1) = u2 - u0;
  m.area2 = 0.5 * U.determinant();
  const double l1 = e1.norm();
  if (m.area3 <= 1e-300 || l1 <= 0) return m;
  // The triangle in its own frame: x along e1, y in the plane of the face.
  const Eigen::Vector3d x = e1 / l1;
  const Eigen::Vector3d y = (e2 - e2.dot(x) * x).normalized();
  Eigen::Matrix2d P;
  P << l1, e2.dot(x), 0, e2.dot(y);
  m.J = U * P.inverse();
  return m;
}

}  // namespace

bool face_is_flipped(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                     const Eigen::Vector3d& p2, const Eigen::Vector2d& u0,
                     const Eigen::Vector2d& u1, const Eigen::Vector2d& u2) {
  // Kept only if the corners are counter-clockwise exactly (CGAL's filtered predicate) AND the
  // signed area computed in doubles is positive too, as any UV reader computes it: a face that
  // passes only one of the two tests is flipped for someone.
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  const Eigen::Vector2d a = u1 - u0, b = u2 - u0;
  const double area2 = 0.5 * (a.x() * b.y() - a.y() * b.x());
  if (area2 > 0 && CGAL::orientation(K::Point_2(u0.x(), u0.y()), K::Point_2(u1.x(), u1.y()),
                                     K::Point_2(u2.x(), u2.y())) == CGAL::COUNTERCLOCKWISE)
    return false;
  // Relative thresholds: 1e-12 of the squared longest edge is far below any real triangle's
  // area-to-edge² ratio (≈ 0.43 equilateral) but far above rounding of a degenerate one.
  const double l3 =
      std::max({(p1 - p0).squaredNorm(), (p2 - p1).squaredNorm(), (p0 - p2).squaredNorm()});
  const double l2 = std::max({a.squaredNorm(), b.squaredNorm(), (u2 - u1).squaredNorm()});
  const bool degenerate_3d = 0.5 * (p1 - p0).cross(p2 - p0).norm() <= 1e-12 * l3;
  const bool degenerate_uv = std::abs(area2) <= 1e-12 * l2;
  return !(degenerate_3d && degenerate_uv);
}

int count_flipped_faces(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  int n = 0;
  for (int f = 0; f < tm.num_faces(); ++f)
    n += face_is_flipped(tm.V.row(tm.F(f, 0)).transpose(), tm.V.row(tm.F(f, 1)).transpose(),
                         tm.V.row(tm.F(f, 2)).transpose(), uv.row(tm.F(f, 0)).transpose(),
                         uv.row(tm.F(f, 1)).transpose(), uv.row(tm.F(f, 2)).transpose());
  return n;
}

Eigen::MatrixX2d face_singular_values(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv) {
  CUTFLOW_CHECK(corner_uv.rows() == 3 * tm.num_faces() && corner_uv.cols() == 2,
                "face_singular_values: corner_uv must be #F·3×2");
  Eigen::MatrixX2d s(tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const FaceMap m = face_map(tm, corner_uv, f);
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(m.J);
    s.row(f) = svd.singularValues().transpose();  // sorted decreasing
  }
  return s;
}

Eigen::VectorXd face_log_area_ratios(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv) {
  CUTFLOW_CHECK(corner_uv.rows() == 3 * tm.num_faces() && corner_uv.cols() == 2,
                "face_log_area_ratios: corner_uv must be #F·3×2");
  Eigen::VectorXd r = Eigen::VectorXd::Zero(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    const FaceMap m = face_map(tm, corner_uv, f);
    if (m.area3 <= 1e-300) continue;
    // |A2| so that a flipped face still gets a finite ratio; collapsed faces are clamped.
    r[f] = std::max(std::log(std::abs(m.area2) / m.area3), -50.0);
  }
  return r;
}

DistortionMetrics distortion_metrics(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv) {
  CUTFLOW_CHECK(corner_uv.rows() == 3 * tm.num_faces() && corner_uv.cols() == 2,
                "distortion_metrics: corner_uv must be #F·3×2");
  DistortionMetrics d;
  d.faces = tm.num_faces();
  double w = 0, area_log = 0, qc = 0, sd = 0;
  d.quasi_conformal_max = 1;
  // Large but finite stand-ins for the infinite distortion of a collapsed face.
  constexpr double kHuge = 1e12;
  for (int f = 0; f < tm.num_faces(); ++f) {
    const FaceMap m = face_map(tm, corner_uv, f);
    if (face_is_flipped(tm.V.row(tm.F(f, 0)).transpose(), tm.V.row(tm.F(f, 1)).transpose(),
                        tm.V.row(tm.F(f, 2)).transpose(), corner_uv.row(3 * f).transpose(),
                        corner_uv.row(3 * f + 1).transpose(), corner_uv.row(3 * f + 2).transpose()))
      ++d.flipped_triangles;
    d.area_2d += std::abs(m.area2);
    if (m.area3 <= 1e-300) continue;
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(m.J).singularValues();
    const double la = std::abs(std::max(std::log(std::abs(m.area2) / m.area3), -50.0));
    const double q = s[1] > 0 ? std::min(s[0] / s[1], kHuge) : kHuge;
    const double e =
        s[1] > 0
            ? std::min(s[0] * s[0] + 1 / (s[0] * s[0]) + s[1] * s[1] + 1 / (s[1] * s[1]), kHuge)
            : kHuge;
    w += m.area3;
    area_log += m.area3 * la;
    qc += m.area3 * q;
    sd += m.area3 * e;
    d.area_distortion_max_abs_log = std::max(d.area_distortion_max_abs_log, la);
    d.quasi_conformal_max = std::max(d.quasi_conformal_max, q);
  }
  d.area_3d = w;
  if (w > 0) {
    d.area_distortion_mean_abs_log = area_log / w;
    d.quasi_conformal_mean = qc / w;
    d.symmetric_dirichlet_mean = sd / w;
  }
  return d;
}

}  // namespace cutflow
