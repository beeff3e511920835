#pragma once
/// \file closest_point.h
/// \brief Queries against a triangle mesh on CGAL's AABB tree: the closest surface point (face
/// and barycentric coordinates, for interpolating vertex fields there) and segment/ray
/// occlusion (visibility). Built once, then every query is logarithmic in the face count.

#include "cutflow/geometry/triangle_mesh.h"

#include <array>
#include <memory>

namespace cutflow {

/// \brief A point on the surface: face, barycentric coordinates (summing to 1) and position.
struct SurfacePoint {
  int face = -1;
  Eigen::Vector3d bary{1, 0, 0};
  Eigen::Vector3d position{0, 0, 0};
  double distance = 0;  ///< from the query point
};

class ClosestPointTree {
 public:
  /// \param tm the mesh (copied: the tree does not keep a reference)
  explicit ClosestPointTree(const TriangleMesh& tm);
  ~ClosestPointTree();
  ClosestPointTree(const ClosestPointTree&) = delete;
  ClosestPointTree& operator=(const ClosestPointTree&) = delete;

  /// \brief The surface point closest to q.
  SurfacePoint closest(const Eigen::Vector3d& q) const;
  /// \brief The value of a vertex field at a surface point (barycentric interpolation).
  double interpolate(const SurfacePoint& s, const Eigen::VectorXd& f) const;
  /// \brief Whether the segment from a to b meets the surface (callers start a slightly off the
  /// surface, so that a ray leaving a surface point does not hit its own fan).
  bool segment_hits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const;
  /// \brief Number of surface crossings of the ray from q in direction d (parity: inside/outside
  /// of a closed surface).
  int ray_crossings(const Eigen::Vector3d& q, const Eigen::Vector3d& d) const;
  const TriangleMesh& mesh() const { return tm_; }

 private:
  TriangleMesh tm_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cutflow
