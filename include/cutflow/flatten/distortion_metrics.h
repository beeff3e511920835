#pragma once
/// \file distortion_metrics.h
/// \brief Distortion of a piecewise linear map from a 3D triangle mesh to the plane.
///
/// Per face, J is the 2×2 Jacobian of the map from the triangle's own 2D frame to its UV image,
/// with singular values σ1 ≥ σ2 (σ2 < 0 is not used: a flipped face is counted and its σ are
/// those of |det|). Area distortion is log(A2/A3) = log(σ1σ2).
///
/// Flipped: a face is flipped unless its UV corners are strictly counter-clockwise, decided
/// exactly (CGAL's orientation predicate) AND by its signed area in doubles, as UV readers
/// compute it (collapsed counts: it has lost its orientation), except a face that is already
/// degenerate in 3D (A3 ≤ 1e-12·ℓ_max²) and whose UV image is degenerate too (|A2| ≤
/// 1e-12·ℓ_max,uv²): such a face had no orientation to lose, and no map can give it one honestly. A
/// degenerate 3D face with A2 < 0 still counts.

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow {

/// \brief Summary of a map's distortion (area weighted means over faces with A3 > 0).
struct DistortionMetrics {
  int faces = 0;                            ///< faces measured
  int flipped_triangles = 0;                ///< faces with face_is_flipped()
  double area_distortion_mean_abs_log = 0;  ///< Σ A3 |log(A2/A3)| / Σ A3
  double area_distortion_max_abs_log = 0;   ///< max |log(A2/A3)|
  double quasi_conformal_mean = 1;          ///< area-weighted σ1/σ2 (1 = conformal)
  double quasi_conformal_max = 1;           ///< max σ1/σ2
  double symmetric_dirichlet_mean = 4;  ///< area-weighted σ1²+σ1⁻²+σ2²+σ2⁻² (4 = isometry)
  double seam_length = 0;               ///< total seam length (filled by the caller, 3D units)
  double area_3d = 0;                   ///< Σ A3
  double area_2d = 0;                   ///< Σ |A2|
};

/// \brief The flip rule of this file (see above) for one triangle, 3D corners p and UV corners u.
bool face_is_flipped(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                     const Eigen::Vector3d& p2, const Eigen::Vector2d& u0,
                     const Eigen::Vector2d& u1, const Eigen::Vector2d& u2);

/// \brief The number of faces of `tm` that face_is_flipped() with per-vertex UVs `uv` (#V×2).
int count_flipped_faces(const TriangleMesh& tm, const Eigen::MatrixX2d& uv);

/// \brief Per face singular values.
/// \param tm the 3D mesh (#F faces)
/// \param corner_uv #F·3×2, row 3f+k the UV of corner k of face f
/// \returns #F×2 (σ1, σ2), σ1 ≥ σ2 ≥ 0; a degenerate 3D face gets (1, 1).
Eigen::MatrixX2d face_singular_values(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv);

/// \brief #F log(A2/A3) (0 for degenerate faces; large negative value clamped at −50).
Eigen::VectorXd face_log_area_ratios(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv);

/// \brief The metrics of the map; seam_length is left 0.
DistortionMetrics distortion_metrics(const TriangleMesh& tm, const Eigen::MatrixXd& corner_uv);

}  // namespace cutflow
