#include "cutflow/geometry/closest_point.h"

#include "cutflow/core/types.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>

#include <vector>

namespace cutflow {

namespace {
using Triangles = std::vector<Kernel::Triangle_3>;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, Triangles::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point3 to_point(const Eigen::Vector3d& p) { return Point3(p.x(), p.y(), p.z()); }
}  // namespace

struct ClosestPointTree::Impl {
  Triangles triangles;
  Tree tree;
};

ClosestPointTree::ClosestPointTree(const TriangleMesh& tm)
    : tm_(tm), impl_(std::make_unique<Impl>()) {
  impl_->triangles.reserve(static_cast<size_t>(tm.num_faces()));
  for (int f = 0; f < tm.num_faces(); ++f) {
    auto p = [&](int c) { return to_point(tm.V.row(tm.F(f, c)).transpose()); };
    impl_->triangles.emplace_back(p(0), p(1), p(2));
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

ClosestPointTree::~ClosestPointTree() = default;

SurfacePoint ClosestPointTree::closest(const Eigen::Vector3d& q) const {
  const auto [point, it] = impl_->tree.closest_point_and_primitive(to_point(q));
  SurfacePoint s;
  s.face = static_cast<int>(it - impl_->triangles.cbegin());
  s.position = Eigen::Vector3d(point.x(), point.y(), point.z());
  s.distance = (s.position - q).norm();
  const Eigen::Vector3d a = tm_.V.row(tm_.F(s.face, 0)), b = tm_.V.row(tm_.F(s.face, 1)),
                        c = tm_.V.row(tm_.F(s.face, 2));
  const Eigen::Vector3d e0 = b - a, e1 = c - a, d = s.position - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1);
  const double d20 = d.dot(e0), d21 = d.dot(e1), den = d00 * d11 - d01 * d01;
  if (den > 0) {
    const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    s.bary = Eigen::Vector3d(1 - v - w, v, w).cwiseMax(0.0);
    s.bary /= s.bary.sum();
  } else {
    s.bary = Eigen::Vector3d::Constant(1.0 / 3);
  }
  return s;
}

double ClosestPointTree::interpolate(const SurfacePoint& s, const Eigen::VectorXd& f) const {
  return s.bary[0] * f[tm_.F(s.face, 0)] + s.bary[1] * f[tm_.F(s.face, 1)] +
         s.bary[2] * f[tm_.F(s.face, 2)];
}

bool ClosestPointTree::segment_hits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  return impl_->tree.do_intersect(Kernel::Segment_3(to_point(a), to_point(b)));
}

int ClosestPointTree::ray_crossings(const Eigen::Vector3d& q, const Eigen::Vector3d& d) const {
  return static_cast<int>(
      impl_->tree.number_of_intersected_primitives(Kernel::Ray_3(to_point(q), to_point(q + d))));
}

}  // namespace cutflow
