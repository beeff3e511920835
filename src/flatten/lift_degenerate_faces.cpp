#include "cutflow/flatten/lift_degenerate_faces.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cutflow {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

double signed_area(const Eigen::Vector2d& u0, const Eigen::Vector2d& u1,
                   const Eigen::Vector2d& u2) {
  const Eigen::Vector2d a = u1 - u0, b = u2 - u0;
  return 0.5 * (a.x() * b.y() - a.y() * b.x());
}

double longest_edge2(const Eigen::Vector2d& u0, const Eigen::Vector2d& u1,
                     const Eigen::Vector2d& u2) {
  return std::max({(u1 - u0).squaredNorm(), (u2 - u1).squaredNorm(), (u0 - u2).squaredNorm()});
}

Kernel::Point_2 pt(const Eigen::MatrixX2d& uv, int v) { return {uv(v, 0), uv(v, 1)}; }

}  // namespace

bool uv_area_is_safe(const Eigen::Vector2d& u0, const Eigen::Vector2d& u1,
                     const Eigen::Vector2d& u2) {
  const double a = signed_area(u0, u1, u2);
  return a > 0 && a >= kSafeAreaRatio * longest_edge2(u0, u1, u2);
}

LiftResult lift_degenerate_faces(const TriangleMesh& disk, const std::vector<int>& boundary,
                                 Eigen::MatrixX2d& uv) {
  LiftResult r;
  const int n = disk.num_vertices(), nf = disk.num_faces();
  const auto corner = [&](int f, int k) -> Eigen::Vector2d {
    return uv.row(disk.F(f, k % 3)).transpose();
  };
  const auto safe = [&](int f) {
    return uv_area_is_safe(corner(f, 0), corner(f, 1), corner(f, 2));
  };
  std::vector<int> unsafe;
  for (int f = 0; f < nf; ++f)
    if (!safe(f)) unsafe.push_back(f);
  r.unsafe_before = r.left = static_cast<int>(unsafe.size());
  if (unsafe.empty()) return r;

  std::vector<std::vector<int>> faces_of(n);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) faces_of[disk.F(f, k)].push_back(f);
  std::vector<int> at_boundary(n, -1);  // position in the boundary loop
  for (size_t i = 0; i < boundary.size(); ++i) at_boundary[boundary[i]] = static_cast<int>(i);
  // The chart's area scale: a lifted face gets its 3D area in the chart's units.
  double area2 = 0, area3 = 0;
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d p0 = disk.V.row(disk.F(f, 0)), p1 = disk.V.row(disk.F(f, 1)),
                          p2 = disk.V.row(disk.F(f, 2));
    area3 += 0.5 * (p1 - p0).cross(p2 - p0).norm();
    area2 += std::abs(signed_area(corner(f, 0), corner(f, 1), corner(f, 2)));
  }
  const double scale = area3 > 0 && area2 > 0 ? area2 / area3 : 1.0;

  // A boundary corner's two edges may not cross another boundary edge (exact predicates).
  const auto boundary_stays_simple = [&](int v) {
    const int nb = static_cast<int>(boundary.size()), i = at_boundary[v];
    if (i < 0 || nb < 4) return true;
    for (const int a : {(i + nb - 1) % nb, i}) {
      const Kernel::Segment_2 s(pt(uv, boundary[a]), pt(uv, boundary[(a + 1) % nb]));
      for (int j = 0; j < nb; ++j) {
        if (j == a || j == (a + 1) % nb || (j + 1) % nb == a) continue;  // shares a vertex
        if (CGAL::do_intersect(
                s, Kernel::Segment_2(pt(uv, boundary[j]), pt(uv, boundary[(j + 1) % nb]))))
          return false;
      }
    }
    return true;
  };

  const auto area_of = [&](int g) { return signed_area(corner(g, 0), corner(g, 1), corner(g, 2)); };

  // Moves corner k of face f straight off its opposite edge, to give f the area `target`. Kept
  // only if f ends safe, every other face around the corner that was safe stays safe and none
  // that was not loses area, and the boundary stays simple.
  const auto try_lift = [&](int f, int k, double target) {
    const int v = disk.F(f, k);
    const Eigen::Vector2d p = corner(f, k + 1), q = corner(f, k + 2), x0 = corner(f, k);
    const double len = (q - p).norm();
    if (!(len > 0)) return false;
    const Eigen::Vector2d normal(-(q - p).y() / len, (q - p).x() / len);  // left of p → q
    // At least 2-4 units in the last place of the coordinates, or the move rounds away.
    const double reach =
        std::max({x0.cwiseAbs().maxCoeff(), p.cwiseAbs().maxCoeff(), q.cwiseAbs().maxCoeff()});
    const double height =
        std::max(2 * target / len, 2 * std::numeric_limits<double>::epsilon() * reach);
    std::vector<std::pair<char, double>> before;  // (safe, area) per face around v
    for (int g : faces_of[v]) before.push_back({safe(g), area_of(g)});
    uv.row(v) = (x0 + (height - (x0 - p).dot(normal)) * normal).transpose();
    bool ok = safe(f);
    for (size_t i = 0; i < faces_of[v].size() && ok; ++i) {
      const int g = faces_of[v][i];
      ok = g == f || (before[i].first ? safe(g) : area_of(g) >= before[i].second);
    }
    ok = ok && boundary_stays_simple(v);
    if (!ok) uv.row(v) = x0.transpose();
    return ok;
  };

  for (int pass = 0; pass < 3 && r.left > 0; ++pass) {
    std::vector<int> still;
    for (int f : unsafe) {
      if (safe(f)) continue;  // a neighbour's lift mended it
      const Eigen::Vector3d p0 = disk.V.row(disk.F(f, 0)), p1 = disk.V.row(disk.F(f, 1)),
                            p2 = disk.V.row(disk.F(f, 2));
      const double ell2 = longest_edge2(corner(f, 0), corner(f, 1), corner(f, 2));
      const double least = kLiftAreaRatio * ell2;
      const double wanted = std::max(scale * 0.5 * (p1 - p0).cross(p2 - p0).norm(), least);
      // The corner facing the longest edge first: it moves least (a needle's two near
      // corners, an ear's tip); then the one with fewer faces to spoil.
      const auto facing = [&](int k) { return (corner(f, k + 2) - corner(f, k + 1)).norm(); };
      int order[3] = {0, 1, 2};
      std::sort(order, order + 3, [&](int a, int b) {
        if (facing(a) != facing(b)) return facing(a) > facing(b);
        return faces_of[disk.F(f, a)].size() < faces_of[disk.F(f, b)].size();
      });
      bool done = false;
      for (double target = wanted; !done; target = std::max(target / 10, least)) {
        for (int k : order)
          if ((done = try_lift(f, k, target))) break;
        if (target == least) break;
      }
      if (!done) still.push_back(f);
    }
    unsafe = still;
    r.left = static_cast<int>(unsafe.size());
  }
  r.lifted = r.unsafe_before - r.left;
  return r;
}

}  // namespace cutflow
