// Soup-level repairs: they run before a halfedge mesh exists, because a halfedge structure
// cannot even represent most of the defects (repeated indices, duplicate faces, flipped
// neighbours). Each function returns how many elements it changed so load_mesh can report it.

#include "polygon_soup.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace cutflow::internal {

namespace {

using Poly = std::vector<std::size_t>;

double cross2(const std::array<double, 2>& a, const std::array<double, 2>& b,
              const std::array<double, 2>& c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/// Ear clipping of one polygon projected onto its dominant plane (Newell normal). Falls back to
/// a fan when no ear exists (self-intersecting or degenerate input) or the polygon is huge, so
/// it always terminates with n−2 triangles.
void triangulate_polygon(const std::vector<Point3>& pts, const Poly& poly, std::vector<Poly>& out) {
  const std::size_t n = poly.size();
  double nx = 0, ny = 0, nz = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Point3& p = pts[poly[i]];
    const Point3& q = pts[poly[(i + 1) % n]];
    nx += (p.y() - q.y()) * (p.z() + q.z());
    ny += (p.z() - q.z()) * (p.x() + q.x());
    nz += (p.x() - q.x()) * (p.y() + q.y());
  }
  const double ax = std::abs(nx), ay = std::abs(ny), az = std::abs(nz);
  const int drop = (ax >= ay && ax >= az) ? 0 : (ay >= az ? 1 : 2);
  const double sign = (drop == 0 ? nx : drop == 1 ? ny : nz) >= 0 ? 1.0 : -1.0;
  std::vector<std::array<double, 2>> xy(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Point3& p = pts[poly[i]];
    // Keep a right-handed projection so the polygon winds counter-clockwise in 2D.
    if (drop == 0)
      xy[i] = {{p.y(), p.z()}};
    else if (drop == 1)
      xy[i] = {{p.z(), p.x()}};
    else
      xy[i] = {{p.x(), p.y()}};
    xy[i][1] *= sign;
  }
  std::vector<std::size_t> ring(n);
  std::iota(ring.begin(), ring.end(), 0);
  const bool try_ears = n <= 256;  // O(n³) worst case: big polygons get the fan
  while (try_ears && ring.size() > 3) {
    const std::size_t m = ring.size();
    bool clipped = false;
    for (std::size_t i = 0; i < m && !clipped; ++i) {
      const std::size_t a = ring[(i + m - 1) % m], b = ring[i], c = ring[(i + 1) % m];
      if (cross2(xy[a], xy[b], xy[c]) <= 0) continue;  // reflex or flat corner
      bool inside = false;
      for (std::size_t j = 0; j < m && !inside; ++j) {
        const std::size_t d = ring[j];
        if (d == a || d == b || d == c) continue;
        inside = cross2(xy[a], xy[b], xy[d]) >= 0 && cross2(xy[b], xy[c], xy[d]) >= 0 &&
                 cross2(xy[c], xy[a], xy[d]) >= 0;
      }
      if (inside) continue;
      out.push_back({poly[a], poly[b], poly[c]});
      ring.erase(ring.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
    }
    if (!clipped) break;
  }
  for (std::size_t i = 1; i + 1 < ring.size(); ++i)
    out.push_back({poly[ring[0]], poly[ring[i]], poly[ring[i + 1]]});
}

}  // namespace

long triangulate_polygons(PolygonSoup& soup) {
  long count = 0;
  std::vector<Poly> out;
  out.reserve(soup.polygons.size());
  for (auto& poly : soup.polygons) {
    if (poly.size() <= 3) {
      out.push_back(std::move(poly));
      continue;
    }
    ++count;
    triangulate_polygon(soup.points, poly, out);
  }
  soup.polygons = std::move(out);
  return count;
}

long merge_duplicate_points(PolygonSoup& soup) {
  std::unordered_map<std::array<double, 3>, std::size_t, PointHash> first;
  first.reserve(soup.points.size());
  std::vector<std::size_t> remap(soup.points.size());
  std::vector<Point3> kept;
  kept.reserve(soup.points.size());
  for (std::size_t i = 0; i < soup.points.size(); ++i) {
    const Point3& p = soup.points[i];
    const std::array<double, 3> key = point_key(p.x(), p.y(), p.z());
    auto [it, inserted] = first.emplace(key, kept.size());
    if (inserted) kept.push_back(p);
    remap[i] = it->second;
  }
  const long merged = static_cast<long>(soup.points.size() - kept.size());
  if (merged == 0) return 0;
  for (auto& poly : soup.polygons)
    for (auto& v : poly) v = remap[v];
  soup.points = std::move(kept);
  return merged;
}

long remove_degenerate_faces(PolygonSoup& soup) {
  const std::size_t before = soup.polygons.size();
  auto bad = [](const Poly& p) {
    if (p.size() < 3) return true;
    Poly s = p;
    std::sort(s.begin(), s.end());
    return std::adjacent_find(s.begin(), s.end()) != s.end();
  };
  soup.polygons.erase(std::remove_if(soup.polygons.begin(), soup.polygons.end(), bad),
                      soup.polygons.end());
  return static_cast<long>(before - soup.polygons.size());
}

long remove_zero_area_faces(PolygonSoup& soup, double rel_threshold) {
  if (soup.points.empty()) return 0;
  double lo[3] = {soup.points[0].x(), soup.points[0].y(), soup.points[0].z()};
  double hi[3] = {lo[0], lo[1], lo[2]};
  for (const Point3& p : soup.points)
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], p[d]);
      hi[d] = std::max(hi[d], p[d]);
    }
  const double diag2 = (hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]);
  const double threshold = rel_threshold * diag2;
  const std::size_t before = soup.polygons.size();
  auto tiny = [&](const Poly& f) {
    if (f.size() != 3) return false;
    const Vector3 u = soup.points[f[1]] - soup.points[f[0]];
    const Vector3 v = soup.points[f[2]] - soup.points[f[0]];
    const Vector3 n = CGAL::cross_product(u, v);
    return 0.5 * std::sqrt(n.squared_length()) <= threshold;
  };
  soup.polygons.erase(std::remove_if(soup.polygons.begin(), soup.polygons.end(), tiny),
                      soup.polygons.end());
  return static_cast<long>(before - soup.polygons.size());
}

long remove_duplicate_faces(PolygonSoup& soup) {
  // Sort a key per face and keep the first face of each group, preserving input order.
  std::vector<std::pair<Poly, std::size_t>> keys(soup.polygons.size());
  for (std::size_t i = 0; i < soup.polygons.size(); ++i) {
    keys[i].first = soup.polygons[i];
    std::sort(keys[i].first.begin(), keys[i].first.end());
    keys[i].second = i;
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> drop(soup.polygons.size(), 0);
  long removed = 0;
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) {
      drop[keys[i].second] = 1;
      ++removed;
    }
  if (removed == 0) return 0;
  std::vector<Poly> kept;
  kept.reserve(soup.polygons.size() - static_cast<std::size_t>(removed));
  for (std::size_t i = 0; i < soup.polygons.size(); ++i)
    if (!drop[i]) kept.push_back(std::move(soup.polygons[i]));
  soup.polygons = std::move(kept);
  return removed;
}

long remove_unreferenced_points(PolygonSoup& soup) {
  const std::size_t none = static_cast<std::size_t>(-1);
  std::vector<std::size_t> remap(soup.points.size(), none);
  for (const auto& poly : soup.polygons)
    for (std::size_t v : poly) remap[v] = 0;
  std::vector<Point3> kept;
  for (std::size_t i = 0; i < soup.points.size(); ++i)
    if (remap[i] != none) {
      remap[i] = kept.size();
      kept.push_back(soup.points[i]);
    }
  const long removed = static_cast<long>(soup.points.size() - kept.size());
  if (removed == 0) return 0;
  for (auto& poly : soup.polygons)
    for (auto& v : poly) v = remap[v];
  soup.points = std::move(kept);
  return removed;
}

OrientationAnalysis analyse_orientation(const PolygonSoup& soup) {
  OrientationAnalysis result;
  // One record per directed polygon edge, grouped by undirected edge after sorting.
  struct EdgeRec {
    std::size_t lo, hi, face;
    bool forward;
    bool operator<(const EdgeRec& o) const {
      return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face;
    }
  };
  std::vector<EdgeRec> recs;
  for (std::size_t f = 0; f < soup.polygons.size(); ++f) {
    const Poly& p = soup.polygons[f];
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::size_t a = p[i], b = p[(i + 1) % p.size()];
      recs.push_back({std::min(a, b), std::max(a, b), f, a < b});
    }
  }
  std::sort(recs.begin(), recs.end());
  // Adjacency across manifold edges only: flip parity "same" when both faces run the edge the
  // same way (then exactly one of them must be flipped).
  std::vector<std::vector<std::pair<std::size_t, bool>>> adj(soup.polygons.size());
  for (std::size_t i = 0; i < recs.size();) {
    std::size_t j = i;
    while (j < recs.size() && recs[j].lo == recs[i].lo && recs[j].hi == recs[i].hi) ++j;
    if (j - i == 2) {
      const bool same = recs[i].forward == recs[i + 1].forward;
      adj[recs[i].face].push_back({recs[i + 1].face, same});
      adj[recs[i + 1].face].push_back({recs[i].face, same});
    } else if (j - i > 2) {
      ++result.nonmanifold_edges;
    }
    i = j;
  }
  std::vector<signed char> flip(soup.polygons.size(), -1);
  std::vector<std::size_t> stack;
  for (std::size_t seed = 0; seed < soup.polygons.size(); ++seed) {
    if (flip[seed] >= 0) continue;
    long ones = 0, total = 0;
    flip[seed] = 0;
    stack.push_back(seed);
    while (!stack.empty()) {
      const std::size_t f = stack.back();
      stack.pop_back();
      ++total;
      ones += flip[f];
      for (auto [g, same] : adj[f]) {
        const signed char want = static_cast<signed char>(flip[f] ^ (same ? 1 : 0));
        if (flip[g] < 0) {
          flip[g] = want;
          stack.push_back(g);
        } else if (flip[g] != want && result.is_orientable) {
          result.is_orientable = false;
          result.conflict_face = g;
        }
      }
    }
    result.faces_to_flip += std::min(ones, total - ones);
  }
  return result;
}

}  // namespace cutflow::internal
