#include "cutflow/flatten/untangle_map.h"

#include "cutflow/flatten/distortion_metrics.h"

#include <algorithm>
#include <utility>

namespace cutflow {

namespace {

using Point = Eigen::Vector2d;

// Twice the signed area of the triangle (a, b, x): positive when x is left of a → b.
double orient(const Point& a, const Point& b, const Point& x) {
  return (b.x() - a.x()) * (x.y() - a.y()) - (b.y() - a.y()) * (x.x() - a.x());
}

// The convex polygon `poly` cut to the closed half-plane left of a → b (Sutherland–Hodgman).
std::vector<Point> clip(const std::vector<Point>& poly, const Point& a, const Point& b) {
  std::vector<Point> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Point& p = poly[i];
    const Point& q = poly[(i + 1) % n];
    const double sp = orient(a, b, p), sq = orient(a, b, q);
    if (sp >= 0) out.push_back(p);
    if ((sp >= 0) != (sq >= 0)) out.push_back(p + (sp / (sp - sq)) * (q - p));
  }
  return out;
}

// The centroid of the kernel of the link edges a_k → b_k (the points left of all of them),
// false if the kernel is empty or has no area.
bool kernel_centroid(const std::vector<std::pair<Point, Point>>& link, Point& centroid) {
  Point lo = link[0].first, hi = lo;
  for (const auto& [a, b] : link) {
    lo = lo.cwiseMin(a).cwiseMin(b);
    hi = hi.cwiseMax(a).cwiseMax(b);
  }
  const Point pad = (hi - lo).cwiseMax(1e-300 * Point::Ones());
  lo -= pad;
  hi += pad;
  std::vector<Point> poly = {lo, Point(hi.x(), lo.y()), hi, Point(lo.x(), hi.y())};
  for (const auto& [a, b] : link) {
    poly = clip(poly, a, b);
    if (poly.size() < 3) return false;
  }
  double area = 0;
  Point c(0, 0);
  for (size_t i = 0; i < poly.size(); ++i) {
    const Point& p = poly[i];
    const Point& q = poly[(i + 1) % poly.size()];
    const double w = p.x() * q.y() - p.y() * q.x();
    area += w;
    c += w * (p + q);
  }
  if (!(area > 1e-14 * (hi - lo).squaredNorm())) return false;
  centroid = c / (3 * area);
  return centroid.allFinite();
}

}  // namespace

UntangleResult untangle_map(const TriangleMesh& disk, const std::vector<char>& fixed,
                            Eigen::MatrixX2d& uv, const UntangleOptions& options) {
  UntangleResult r;
  const int n = disk.num_vertices(), nf = disk.num_faces();
  const auto flipped = [&](int f) {
    return face_is_flipped(disk.V.row(disk.F(f, 0)).transpose(),
                           disk.V.row(disk.F(f, 1)).transpose(),
                           disk.V.row(disk.F(f, 2)).transpose(), uv.row(disk.F(f, 0)).transpose(),
                           uv.row(disk.F(f, 1)).transpose(), uv.row(disk.F(f, 2)).transpose());
  };
  std::vector<char> bad(nf, 0);
  for (int f = 0; f < nf; ++f) r.flipped_before += (bad[f] = flipped(f));
  r.flipped_after = r.flipped_before;
  if (r.flipped_before == 0) return r;

  std::vector<std::vector<std::pair<int, int>>> around(n);  // (face, corner) per vertex
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) around[disk.F(f, k)].push_back({f, k});
  std::vector<char> in_set(n, 0), moved(n, 0);
  std::vector<int> set;
  const auto add = [&](int v) {
    if (!fixed[v] && !in_set[v]) in_set[v] = 1, set.push_back(v);
  };
  for (int f = 0; f < nf; ++f)
    if (bad[f])
      for (int k = 0; k < 3; ++k) add(disk.F(f, k));

  // Moves v into its kernel: towards its position (touches_flip) or onto the centroid (a
  // smoothing step). False if its kernel is empty or rounding would still flip a face.
  const auto relocate = [&](int v, bool to_centroid) {
    std::vector<std::pair<Point, Point>> link;
    for (const auto& [f, k] : around[v])
      link.push_back(
          {uv.row(disk.F(f, (k + 1) % 3)).transpose(), uv.row(disk.F(f, (k + 2) % 3)).transpose()});
    if (link.empty()) return false;
    Point c;
    if (!kernel_centroid(link, c)) return false;
    const Point x0 = uv.row(v).transpose();
    double t = to_centroid ? 0.0 : 1.0;
    for (const auto& [a, b] : link) {
      const double ac = orient(a, b, c), a0 = orient(a, b, x0);
      if (!(ac > 0)) return false;
      if (a0 < options.margin * ac) t = std::min(t, (1 - options.margin) * ac / (ac - a0));
    }
    const Point old = x0;
    for (const Point& x : {Point(c + std::max(t, 0.0) * (x0 - c)), c}) {
      uv.row(v) = x.transpose();
      bool ok = true;
      for (const auto& [f, k] : around[v]) ok = ok && !flipped(f);
      if (ok) {
        for (const auto& [f, k] : around[v]) {
          r.flipped_after -= bad[f];
          bad[f] = 0;
        }
        if (!moved[v]) moved[v] = 1, ++r.moved_vertices;
        return true;
      }
    }
    uv.row(v) = old.transpose();
    return false;
  };

  while (r.flipped_after > 0 && r.passes < options.max_passes) {
    ++r.passes;
    const int before = r.flipped_after;
    // The vertices on the most flipped faces first: a vertex dragged across its ring is on all
    // of them, and moving it alone leaves its neighbours where the exact map put them.
    std::vector<std::pair<int, int>> order;  // (−flipped faces, vertex)
    for (int v : set) {
      int count = 0;
      for (const auto& [f, k] : around[v]) count += bad[f];
      if (count > 0) order.push_back({-count, v});
    }
    std::sort(order.begin(), order.end());
    for (const auto& [count, v] : order) {
      if (r.flipped_after == 0) break;
      bool touches_flip = false;
      for (const auto& [f, k] : around[v]) touches_flip = touches_flip || bad[f];
      if (touches_flip) relocate(v, false);
    }
    if (r.flipped_after == 0 || r.flipped_after < before) continue;
    if (r.rings >= options.max_rings) break;
    // Stuck: the links of the flipped faces' vertices are tangled themselves. Grow the set by
    // one ring and smooth the vertices around the flips (each into its kernel's centroid), which
    // opens up their neighbours' kernels.
    ++r.rings;
    const std::vector<int> current = set;
    for (int v : current)
      for (const auto& [f, k] : around[v])
        for (int j = 0; j < 3; ++j) add(disk.F(f, j));
    for (int v : set) {
      bool touches_flip = false;
      for (const auto& [f, k] : around[v]) touches_flip = touches_flip || bad[f];
      if (!touches_flip) relocate(v, true);
    }
  }
  return r;
}

}  // namespace cutflow
