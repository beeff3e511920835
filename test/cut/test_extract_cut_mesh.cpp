// Tests for cut mesh extraction (paper Sec. 5.4): geometry of the cut, conformity and orientation
// of the split faces, robustness to exact and tiny φ values, determinism, bad input.

#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/boost/graph/helpers.h>
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "cutflow/core/errors.h"
#include "cutflow/cut/cut_surface_mesh.h"
#include "support/mesh_generators.h"

using namespace cutflow;

namespace {

const double kPi = 3.14159265358979323846;

Eigen::Vector3d vtx(const TriangleMesh& tm, int v) { return tm.V.row(v).transpose(); }

// Unnormalised face normal (twice the area vector), following the face orientation.
Eigen::Vector3d area_vector(const TriangleMesh& tm, int f) {
  const Eigen::Vector3d a = vtx(tm, tm.F(f, 0)), b = vtx(tm, tm.F(f, 1)), c = vtx(tm, tm.F(f, 2));
  return (b - a).cross(c - a);
}
double area(const TriangleMesh& tm, int f) { return 0.5 * area_vector(tm, f).norm(); }

double angle_at(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  return std::atan2((u - o).cross(v - o).norm(), (u - o).dot(v - o));
}
double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return std::min({angle_at(a, b, c), angle_at(b, c, a), angle_at(c, a, b)});
}

// Number of faces on each undirected parent edge (1 on the boundary, 2 inside).
std::map<std::pair<int, int>, int> edge_face_counts(const TriangleMesh& tm) {
  std::map<std::pair<int, int>, int> count;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = tm.F(f, k), b = tm.F(f, (k + 1) % 3);
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  return count;
}

Eigen::VectorXd height_minus(const TriangleMesh& tm, int axis, double c) {
  return tm.V.col(axis).array() - c;
}

// Invariants every cut mesh must satisfy, whatever φ is. `check_t` asks that unclamped crossings
// sit exactly at t = φ_a/(φ_a − φ_b).
void check_invariants(const TriangleMesh& parent, const Eigen::VectorXd& phi, const CutMesh& cut,
                      double delta = CutMeshOptions{}.min_edge_fraction) {
  const int nv = parent.num_vertices();
  REQUIRE(cut.num_parent_vertices == nv);
  REQUIRE(cut.tm.num_vertices() == nv + cut.num_crossings());
  REQUIRE(cut.crossing_edges.size() == cut.crossing_t.size());
  REQUIRE(cut.face_parent.size() == static_cast<std::size_t>(cut.tm.num_faces()));
  REQUIRE(cut.face_side.size() == static_cast<std::size_t>(cut.tm.num_faces()));
  REQUIRE(cut.segments.size() == cut.segment_face.size());
  // Parent vertices are copied bitwise.
  CHECK((cut.tm.V.topRows(nv).array() == parent.V.array()).all());

  // Crossings: one per edge with a sign change, on a real parent edge, side(a) = 0 first.
  const auto edges = edge_face_counts(parent);
  int num_crossed_edges = 0;
  for (const auto& [e, n] : edges)
    num_crossed_edges += cut.vertex_side[e.first] != cut.vertex_side[e.second];
  CHECK(cut.num_crossings() == num_crossed_edges);
  std::set<std::pair<int, int>> seen;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    CHECK(edges.count({std::min(a, b), std::max(a, b)}) == 1);
    CHECK(seen.insert({std::min(a, b), std::max(a, b)}).second);  // one crossing per edge
    CHECK(phi[a] < 0.0);
    CHECK(phi[b] >= 0.0);
    CHECK(cut.vertex_side[a] == 0);
    CHECK(cut.vertex_side[b] == 1);
    const double t = cut.crossing_t[k];
    CHECK(t >= delta);
    CHECK(t <= 1.0 - delta);
    const double t_exact = phi[a] / (phi[a] - phi[b]);
    if (t_exact > delta && t_exact < 1.0 - delta) CHECK(t == t_exact);  // same formula, bitwise
    const Eigen::Vector3d x = (1.0 - t) * vtx(parent, a) + t * vtx(parent, b);
    // 1e-15 relative: the stored position is this very expression, up to Eigen's evaluation.
    CHECK((vtx(cut.tm, nv + k) - x).norm() <= 1e-15 * (1.0 + x.norm()));
  }

  // Faces: sides agree with the corners, orientation and area are inherited from the parent.
  std::vector<double> sub_area(parent.num_faces(), 0.0);
  std::vector<int> sub_count(parent.num_faces(), 0);
  int num_crossed_faces = 0;
  for (int f = 0; f < cut.tm.num_faces(); ++f) {
    const int pf = cut.face_parent[f];
    REQUIRE(pf >= 0);
    REQUIRE(pf < parent.num_faces());
    CHECK((cut.face_side[f] == 0 || cut.face_side[f] == 1));
    for (int k = 0; k < 3; ++k) {
      const int v = cut.tm.F(f, k);
      if (!cut.is_cut_vertex(v)) CHECK(cut.vertex_side[v] == cut.face_side[f]);
    }
    const double af = area(cut.tm, f);
    CHECK(af > 0.0);
    CHECK(area_vector(cut.tm, f).dot(area_vector(parent, pf)) > 0.0);
    const Eigen::Vector3d a = vtx(cut.tm, cut.tm.F(f, 0)), b = vtx(cut.tm, cut.tm.F(f, 1)),
                          c = vtx(cut.tm, cut.tm.F(f, 2));
    const double th = min_angle(a, b, c);
    CHECK(std::isfinite(th));
    CHECK(th > 0.0);
    sub_area[pf] += af;
    ++sub_count[pf];
    if (f > 0) CHECK(cut.face_parent[f - 1] <= pf);  // sub-faces of a parent are consecutive
  }
  for (int pf = 0; pf < parent.num_faces(); ++pf) {
    const bool crossed = cut.vertex_side[parent.F(pf, 0)] != cut.vertex_side[parent.F(pf, 1)] ||
                         cut.vertex_side[parent.F(pf, 1)] != cut.vertex_side[parent.F(pf, 2)];
    num_crossed_faces += crossed;
    CHECK(sub_count[pf] == (crossed ? 3 : 1));
    // 1e-12 relative: a sum of three positive areas of the same plane, rounding only.
    CHECK(std::abs(sub_area[pf] - area(parent, pf)) <= 1e-12 * area(parent, pf));
  }

  // Quad diagonals: for each crossed face the chosen split is at least as good (in min angle)
  // as the other diagonal. Sub-faces 2 and 3 of a crossed parent are the quad halves.
  for (int f = 0; f + 2 < cut.tm.num_faces(); ++f) {
    if (f > 0 && cut.face_parent[f - 1] == cut.face_parent[f]) continue;
    if (cut.face_parent[f + 2] != cut.face_parent[f]) continue;
    std::vector<int> t1{cut.tm.F(f + 1, 0), cut.tm.F(f + 1, 1), cut.tm.F(f + 1, 2)};
    std::vector<int> t2{cut.tm.F(f + 2, 0), cut.tm.F(f + 2, 1), cut.tm.F(f + 2, 2)};
    std::vector<int> shared, only;
    for (int v : t1) (std::count(t2.begin(), t2.end(), v) ? shared : only).push_back(v);
    for (int v : t2)
      if (!std::count(t1.begin(), t1.end(), v)) only.push_back(v);
    REQUIRE(shared.size() == 2);
    REQUIRE(only.size() == 2);
    const auto X = [&](int v) { return vtx(cut.tm, v); };
    const double chosen =
        std::min(min_angle(X(t1[0]), X(t1[1]), X(t1[2])), min_angle(X(t2[0]), X(t2[1]), X(t2[2])));
    const double other = std::min(min_angle(X(only[0]), X(only[1]), X(shared[0])),
                                  min_angle(X(only[0]), X(only[1]), X(shared[1])));
    // 1e-12 rad: both sides are computed from the same points; only rounding can differ.
    CHECK(chosen >= other - 1e-12);
  }

  // Segments: one per crossed face, between cut vertices, side 0 on the left (normal up).
  CHECK(static_cast<int>(cut.segments.size()) == num_crossed_faces);
  for (std::size_t i = 0; i < cut.segments.size(); ++i) {
    const auto [p, q] = cut.segments[i];
    CHECK(cut.is_cut_vertex(p));
    CHECK(cut.is_cut_vertex(q));
    CHECK(p != q);
    const int pf = cut.segment_face[i];
    const Eigen::Vector3d n = area_vector(parent, pf);
    for (int k = 0; k < 3; ++k) {
      const int v = parent.F(pf, k);
      const double s =
          (vtx(cut.tm, q) - vtx(cut.tm, p)).cross(vtx(parent, v) - vtx(cut.tm, p)).dot(n);
      if (cut.vertex_side[v] == 0) CHECK(s > 0.0);
      if (cut.vertex_side[v] == 1) CHECK(s < 0.0);
    }
  }

  // Dual lengths split the total length.
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  REQUIRE(ell.size() == cut.num_crossings());
  // 1e-12 relative: the same lengths summed in a different order.
  CHECK(std::abs(ell.sum() - cut_length(cut)) <= 1e-12 * (1.0 + cut_length(cut)));
  if (cut.num_crossings() > 0) CHECK(ell.minCoeff() > 0.0);

  // Polylines cover each segment once and follow the segment orientation.
  std::set<std::pair<int, int>> seg_set;
  for (const auto& s : cut.segments) seg_set.insert({s[0], s[1]});
  std::size_t covered = 0;
  for (const auto& line : cut_polylines(cut)) {
    REQUIRE(line.size() >= 2);
    for (std::size_t j = 0; j + 1 < line.size(); ++j)
      CHECK(seg_set.count({line[j], line[j + 1]}) == 1);
    covered += line.size() - 1;
  }
  CHECK(covered == cut.segments.size());
}

bool is_closed(const std::vector<int>& line) {
  return line.size() > 2 && line.front() == line.back();
}

void check_identical(const CutMesh& a, const CutMesh& b) {
  REQUIRE(a.tm.V.rows() == b.tm.V.rows());
  REQUIRE(a.tm.F.rows() == b.tm.F.rows());
  CHECK((a.tm.V.array() == b.tm.V.array()).all());  // bitwise: no tolerance
  CHECK((a.tm.F.array() == b.tm.F.array()).all());
  CHECK(a.crossing_edges == b.crossing_edges);
  CHECK(a.crossing_t == b.crossing_t);
  CHECK(a.face_parent == b.face_parent);
  CHECK(a.face_side == b.face_side);
  CHECK(a.vertex_side == b.vertex_side);
  CHECK(a.segments == b.segments);
  CHECK(a.segment_face == b.segment_face);
  CHECK(cut_polylines(a) == cut_polylines(b));
  CHECK(cut_length(a) == cut_length(b));
}

// Area of triangle (a, b, c) ∩ {x < c0} in the z = 0 plane, by clipping the triangle (exact up to
// rounding; independent of the cut code).
double clipped_area_2d(const std::vector<Eigen::Vector2d>& tri, double c0) {
  std::vector<Eigen::Vector2d> poly;
  for (std::size_t i = 0; i < tri.size(); ++i) {
    const Eigen::Vector2d& u = tri[i];
    const Eigen::Vector2d& w = tri[(i + 1) % tri.size()];
    const bool u_in = u.x() < c0, w_in = w.x() < c0;
    if (u_in) poly.push_back(u);
    if (u_in != w_in) poly.push_back(u + (c0 - u.x()) / (w.x() - u.x()) * (w - u));
  }
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& u = poly[i];
    const Eigen::Vector2d& w = poly[(i + 1) % poly.size()];
    a += 0.5 * (u.x() * w.y() - w.x() * u.y());
  }
  return a;
}

}  // namespace

TEST_CASE("extract_cut_mesh: hand-built triangle, lone corner and orientation") {
  TriangleMesh tm;
  tm.V.resize(3, 3);
  tm.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  tm.F.resize(1, 3);
  tm.F << 0, 1, 2;
  Eigen::VectorXd phi(3);
  phi << 1.0, -1.0, 3.0;  // vertex 1 alone on side 0
  const CutMesh cut = extract_cut_mesh(tm, phi);
  check_invariants(tm, phi, cut);
  REQUIRE(cut.num_crossings() == 2);
  REQUIRE(cut.tm.num_faces() == 3);
  // Lone-corner triangle first, on side 0, starting at the lone corner.
  CHECK(cut.tm.F(0, 0) == 1);
  CHECK(cut.face_side == std::vector<int>{0, 1, 1});
  // Crossings: edge 1→2 at t = 1/4 (created first, corner order c0=1, c1=2), edge 1→0 at t = 1/2.
  CHECK(cut.crossing_edges[0] == std::array<int, 2>{1, 2});
  CHECK(cut.crossing_t[0] == 0.25);  // exact in binary
  CHECK(cut.crossing_edges[1] == std::array<int, 2>{1, 0});
  CHECK(cut.crossing_t[1] == 0.5);
  // 0 is exact: the cut point on the x axis is (0.5, 0, 0) from (1,0,0) and (0,0,0).
  CHECK((vtx(cut.tm, 4) - Eigen::Vector3d(0.5, 0, 0)).norm() == 0.0);
  // Side 0 (vertex 1 at (1,0,0)) on the left of the segment with +z up: the segment runs from
  // the crossing on 1–2 to the one on 1–0.
  CHECK(cut.segments[0] == std::array<int, 2>{3, 4});
  const auto lines = cut_polylines(cut);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0] == std::vector<int>{3, 4});  // open: ends on the boundary
  // |(0.5,0) − (0.75,0.25)| = √0.125; 1e-15: a single square root.
  CHECK(std::abs(cut_length(cut) - std::sqrt(0.125)) <= 1e-15);
}

TEST_CASE("extract_cut_mesh: planar level set x = 0.3 on the flat disk") {
  const double c = 0.3;
  const TriangleMesh disk = test::flat_disk(12);
  const Eigen::VectorXd phi = height_minus(disk, 0, c);
  // Tiny δ so that the crossing positions are (almost) exactly on the line x = c: a clamped
  // crossing moves by at most δ·h ≈ 1e-11, far below the tolerances used below.
  CutMeshOptions opts;
  opts.min_edge_fraction = 1e-10;
  const CutMesh cut = extract_cut_mesh(disk, phi, opts);
  check_invariants(disk, phi, cut, opts.min_edge_fraction);

  const auto lines = cut_polylines(cut);
  REQUIRE(lines.size() == 1);
  CHECK_FALSE(is_closed(lines[0]));
  CHECK(lines[0].size() == static_cast<std::size_t>(cut.num_crossings()));
  // Both ends lie on boundary edges of the disk.
  const auto edges = edge_face_counts(disk);
  for (int end : {lines[0].front(), lines[0].back()}) {
    const auto [a, b] = cut.crossing_edges[end - cut.num_parent_vertices];
    CHECK(edges.at({std::min(a, b), std::max(a, b)}) == 1);
  }
  // Every crossing is on the line; 1e-10: δ·h clamping (≤ 1e-11) plus rounding.
  for (int k = 0; k < cut.num_crossings(); ++k)
    CHECK(std::abs(cut.tm.V(cut.num_parent_vertices + k, 0) - c) <= 1e-10);

  // The cut is the chord of the disk polygon along x = c: its length is the y-extent of the ends.
  const double y0 = cut.tm.V(lines[0].front(), 1), y1 = cut.tm.V(lines[0].back(), 1);
  // 1e-9: the chord is straight up to the clamping above; rounding of ~20 segment lengths.
  CHECK(std::abs(cut_length(cut) - std::abs(y1 - y0)) <= 1e-9);
  // The inscribed polygon's chord is shorter than the circle's by O(h²); 1e-2 absolute is several
  // times the sagitta 1 − cos(π/n) of the boundary polygon at this resolution (measured 2.0e-3).
  const double chord = 2.0 * std::sqrt(1.0 - c * c);
  // The polygon lies inside the circle, so its chord is shorter; 1e-12 absorbs rounding only.
  CHECK(cut_length(cut) <= chord + 1e-12);
  CHECK(std::abs(cut_length(cut) - chord) <= 1e-2);

  // Areas: side 0 equals the exact clip of the parent to {x < c}; the two sides sum to the total.
  double total = 0.0, side0 = 0.0, side1 = 0.0, clipped = 0.0;
  for (int f = 0; f < disk.num_faces(); ++f) {
    total += area(disk, f);
    std::vector<Eigen::Vector2d> tri;
    for (int k = 0; k < 3; ++k) tri.push_back(disk.V.row(disk.F(f, k)).head<2>().transpose());
    clipped += std::abs(clipped_area_2d(tri, c));
  }
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    (cut.face_side[f] == 0 ? side0 : side1) += area(cut.tm, f);
  // 1e-12 relative: the same triangles re-partitioned, rounding only.
  CHECK(std::abs(side0 + side1 - total) <= 1e-12 * total);
  // 1e-9: the clip is exact, the cut differs only by the δ-clamping (area ≤ δ·h² per face).
  CHECK(std::abs(side0 - clipped) <= 1e-9);
  // Circular segment {x < c} of the unit disk: π − (acos c − c√(1−c²)). The polygon misses
  // O(h²) slivers along the circle (72 boundary edges at 12 rings: measured 2.4e-3); 1e-2
  // is about 4× that (the exact-clip check above is the sharp one).
  const double segment = kPi - (std::acos(c) - c * std::sqrt(1.0 - c * c));
  CHECK(side0 < segment);
  CHECK(std::abs(side0 - segment) <= 1e-2);
}

TEST_CASE("extract_cut_mesh: latitude z = c on icospheres converges to the circle") {
  const double c = 0.37;  // chosen so that no vertex lies on the cut
  const double exact = 2.0 * kPi * std::sqrt(1.0 - c * c);
  double previous_error = std::numeric_limits<double>::infinity();
  for (int level = 2; level <= 4; ++level) {
    CAPTURE(level);
    const TriangleMesh sphere = test::icosphere(level);
    const Eigen::VectorXd phi = height_minus(sphere, 2, c);
    const CutMesh cut = extract_cut_mesh(sphere, phi);
    check_invariants(sphere, phi, cut);

    const auto lines = cut_polylines(cut);
    REQUIRE(lines.size() == 1);
    CHECK(is_closed(lines[0]));
    CHECK(lines[0].size() == static_cast<std::size_t>(cut.num_crossings()) + 1);
    // z is linear along every edge, so each unclamped crossing has z = c; 1e-12: rounding.
    for (int k = 0; k < cut.num_crossings(); ++k) {
      const double t = cut.crossing_t[k];
      if (t > 1e-3 && t < 1.0 - 1e-3)
        CHECK(std::abs(cut.tm.V(cut.num_parent_vertices + k, 2) - c) <= 1e-12);
    }
    // Side 0 is the cap z < c, to the left of the cut: with outward normals the loop runs
    // counter-clockwise around −z, i.e. clockwise seen from +z (reversed for inward normals).
    double winding = 0.0;
    for (std::size_t j = 0; j + 1 < lines[0].size(); ++j) {
      const Eigen::Vector3d a = vtx(cut.tm, lines[0][j]), b = vtx(cut.tm, lines[0][j + 1]);
      winding += a.x() * b.y() - b.x() * a.y();
    }
    // Relative to the parent's orientation: +1 when its normals point outward.
    double outward = 0.0;
    for (int f = 0; f < sphere.num_faces(); ++f)
      outward += area_vector(sphere, f).dot(vtx(sphere, sphere.F(f, 0)));
    CHECK(winding * outward < 0.0);

    const double error = std::abs(cut_length(cut) - exact);
    CHECK(cut_length(cut) < exact);  // a polygon inscribed in the sphere is shorter
    // Second order in h: each level halves h, so the error should drop by about 4 (measured 5.1
    // and 3.5 for levels 2→3→4); 2.5 leaves room for pre-asymptotic behaviour, 1 would not be
    // convergence.
    CHECK(error * 2.5 < previous_error);
    previous_error = error;
  }
  // Measured 7.1e-4 relative at level 4; 2e-3 allows generator changes of the same resolution
  // while still failing for a first-order (or wrongly placed) cut.
  CHECK(previous_error <= 2e-3 * exact);
}

TEST_CASE("extract_cut_mesh: exact zeros and tiny values at vertices stay non-degenerate") {
  const TriangleMesh sphere = test::icosphere(3);
  SUBCASE("phi = z (equator through vertices if the icosphere has any)") {
    const Eigen::VectorXd phi = sphere.V.col(2);
    // The icosahedron's golden rectangle puts vertices on z = 0 (32 at level 3); the point of
    // this subcase is φ = 0 exactly at vertices.
    CHECK((phi.array() == 0.0).count() > 0);
    const CutMesh cut = extract_cut_mesh(sphere, phi);
    check_invariants(sphere, phi, cut);
    for (const auto& line : cut_polylines(cut)) CHECK(is_closed(line));  // closed surface
    check_identical(cut, extract_cut_mesh(sphere, phi));
  }
  SUBCASE("snapped band: zeros, ±1e-300, ±1e-14 near the cut") {
    Eigen::VectorXd phi = height_minus(sphere, 2, 0.2);
    int count = 0;
    for (int i = 0; i < phi.size(); ++i) {
      if (std::abs(phi[i]) > 0.15) continue;  // about one edge length around the cut
      const double s = phi[i] < 0 ? -1.0 : 1.0;
      switch (count++ % 4) {
        case 0:
          phi[i] = 0.0;
          break;
        case 1:
          phi[i] = s * 1e-300;
          break;
        case 2:
          phi[i] = s * 1e-14;
          break;
        default:
          break;
      }
    }
    REQUIRE(count > 8);
    const CutMesh cut = extract_cut_mesh(sphere, phi);
    check_invariants(sphere, phi, cut);
    // Every crossing next to a (near-)zero vertex is clamped to exactly δ or 1 − δ.
    int clamped = 0;
    for (double t : cut.crossing_t) clamped += (t == 1e-3 || t == 1.0 - 1e-3);
    CHECK(clamped > 0);
    for (const auto& line : cut_polylines(cut)) CHECK(is_closed(line));
    check_identical(cut, extract_cut_mesh(sphere, phi));
  }
  SUBCASE("phi = 0 everywhere: one side, nothing cut") {
    const Eigen::VectorXd phi = Eigen::VectorXd::Zero(sphere.num_vertices());
    const CutMesh cut = extract_cut_mesh(sphere, phi);
    CHECK(cut.num_crossings() == 0);
    CHECK(cut.segments.empty());
    CHECK(cut_polylines(cut).empty());
    CHECK(cut_length(cut) == 0.0);
    CHECK((cut.tm.F.array() == sphere.F.array()).all());
    CHECK(std::all_of(cut.face_side.begin(), cut.face_side.end(), [](int s) { return s == 1; }));
  }
}

TEST_CASE("extract_cut_mesh: open cylinder gives two open chains from boundary to boundary") {
  const double h = 1.5;
  const TriangleMesh cyl = test::open_cylinder(h, 24, 6);
  const Eigen::VectorXd phi = height_minus(cyl, 0, 0.1);
  const CutMesh cut = extract_cut_mesh(cyl, phi);
  check_invariants(cyl, phi, cut);
  const auto lines = cut_polylines(cut);
  REQUIRE(lines.size() == 2);
  const auto edges = edge_face_counts(cyl);
  for (const auto& line : lines) {
    CHECK_FALSE(is_closed(line));
    for (int end : {line.front(), line.back()}) {
      const auto [a, b] = cut.crossing_edges[end - cut.num_parent_vertices];
      CHECK(edges.at({std::min(a, b), std::max(a, b)}) == 1);
    }
  }
  // Each side strip of the cylinder is planar and x is linear on it, so each chain is a straight
  // segment along the axis of length h: total 2h. 1e-9: rounding over a few dozen segments.
  CHECK(std::abs(cut_length(cut) - 2.0 * h) <= 1e-9);
}

TEST_CASE("extract_cut_mesh: deterministic output") {
  const TriangleMesh sphere = test::icosphere(3);
  Eigen::VectorXd phi(sphere.num_vertices());
  for (int i = 0; i < phi.size(); ++i)
    phi[i] = std::sin(3.0 * sphere.V(i, 0)) + sphere.V(i, 1) * sphere.V(i, 2) - 0.1;
  const CutMesh a = extract_cut_mesh(sphere, phi);
  const CutMesh b = extract_cut_mesh(sphere, phi);
  check_invariants(sphere, phi, a);
  check_identical(a, b);
  CHECK(a.num_crossings() > 0);
}

TEST_CASE("extract_cut_mesh: invalid phi and options throw InvalidInputError") {
  const TriangleMesh sphere = test::icosphere(1);
  const Eigen::VectorXd good = sphere.V.col(2);
  CHECK_THROWS_AS(extract_cut_mesh(sphere, Eigen::VectorXd::Zero(sphere.num_vertices() - 1)),
                  InvalidInputError);
  CHECK_THROWS_AS(extract_cut_mesh(sphere, Eigen::VectorXd()), InvalidInputError);
  Eigen::VectorXd bad = good;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(extract_cut_mesh(sphere, bad), InvalidInputError);
  bad[3] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_AS(extract_cut_mesh(sphere, bad), InvalidInputError);
  for (double delta : {0.0, -1e-3, 0.6, std::numeric_limits<double>::quiet_NaN()}) {
    CutMeshOptions opts;
    opts.min_edge_fraction = delta;
    CHECK_THROWS_AS(extract_cut_mesh(sphere, good, opts), InvalidInputError);
  }
  TriangleMesh broken = sphere;
  broken.F(0, 1) = sphere.num_vertices();
  CHECK_THROWS_AS(extract_cut_mesh(broken, good), InvalidInputError);
  CHECK_NOTHROW(extract_cut_mesh(sphere, good));
}

TEST_CASE("cut_surface_mesh: conforming, closed, with side and parent maps") {
  const TriangleMesh sphere = test::icosphere(3);
  const Eigen::VectorXd phi = height_minus(sphere, 2, 0.37);
  const CutMesh cut = extract_cut_mesh(sphere, phi);
  const Mesh mesh = cut_surface_mesh(cut);
  CHECK(mesh.number_of_vertices() == static_cast<Mesh::size_type>(cut.tm.num_vertices()));
  CHECK(mesh.number_of_faces() == static_cast<Mesh::size_type>(cut.tm.num_faces()));
  CHECK(CGAL::is_valid_polygon_mesh(mesh));
  // Closed means no T-junction: every crossing is shared by both faces of its edge.
  CHECK(CGAL::is_closed(mesh));
  // Same orientation as the parent (rebuilt through the same function from an uncut copy).
  const Mesh uncut =
      cut_surface_mesh(extract_cut_mesh(sphere, Eigen::VectorXd::Ones(sphere.num_vertices())));
  CHECK(CGAL::Polygon_mesh_processing::is_outward_oriented(mesh) ==
        CGAL::Polygon_mesh_processing::is_outward_oriented(uncut));
  const auto [side, has_side] = mesh.property_map<FaceIndex, int>("f:region");
  const auto [parent, has_parent] = mesh.property_map<FaceIndex, int>("f:parent");
  const auto [is_cut, has_is_cut] = mesh.property_map<VertexIndex, bool>("v:is_cut");
  REQUIRE(has_side);
  REQUIRE(has_parent);
  REQUIRE(has_is_cut);
  int mismatches = 0;
  for (FaceIndex f : mesh.faces()) {
    const int i = static_cast<int>(f);
    mismatches += side[f] != cut.face_side[i] || parent[f] != cut.face_parent[i];
  }
  CHECK(mismatches == 0);
  int cut_vertices = 0;
  for (VertexIndex v : mesh.vertices()) cut_vertices += is_cut[v];
  CHECK(cut_vertices == cut.num_crossings());
}
