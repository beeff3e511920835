#include <doctest/doctest.h>

#include "cutflow/core/errors.h"
#include "cutflow/redistance/redistance.h"
#include "support/mesh_generators.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

using namespace cutflow;

namespace {

/// Equilateral-lattice strip: `rows` horizontal rows of `cols` unit-spaced vertices, odd rows
/// shifted by 1/2 and closed by an extra vertex at x = 0 (and x = cols−1) so the left and right
/// sides are straight. Every triangle is acute except the 30-60-90 halves on the sides. The
/// whole mesh is then rotated by `angle` about z so coordinates are generic.
TriangleMesh lattice_strip(int rows, int cols, double angle) {
  const double h = std::sqrt(3.0) / 2.0;
  std::vector<std::vector<int>> row_ids(rows);
  std::vector<Eigen::Vector3d> pts;
  for (int j = 0; j < rows; ++j) {
    std::vector<double> xs;
    if (j % 2 == 0) {
      for (int i = 0; i < cols; ++i) xs.push_back(i);
    } else {
      xs.push_back(0.0);
      for (int i = 0; i + 1 < cols; ++i) xs.push_back(i + 0.5);
      xs.push_back(cols - 1.0);
    }
    for (double x : xs) {
      row_ids[j].push_back(static_cast<int>(pts.size()));
      pts.emplace_back(x, j * h, 0.0);
    }
  }
  // Zip consecutive rows: advance the row whose step creates the shorter diagonal (the
  // Delaunay choice here), which yields the equilateral triangles and no obtuse ones.
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j + 1 < rows; ++j) {
    const auto& lo = row_ids[j];
    const auto& hi = row_ids[j + 1];
    std::size_t a = 0, b = 0;
    while (a + 1 < lo.size() || b + 1 < hi.size()) {
      const bool advance_lo =
          b + 1 >= hi.size() || (a + 1 < lo.size() && (pts[lo[a + 1]] - pts[hi[b]]).norm() <=
                                                          (pts[lo[a]] - pts[hi[b + 1]]).norm());
      if (advance_lo) {
        faces.emplace_back(lo[a], lo[a + 1], hi[b]);
        ++a;
      } else {
        faces.emplace_back(lo[a], hi[b + 1], hi[b]);
        ++b;
      }
    }
  }
  TriangleMesh tm;
  tm.V.resize(static_cast<Eigen::Index>(pts.size()), 3);
  const double ca = std::cos(angle), sa = std::sin(angle);
  for (std::size_t i = 0; i < pts.size(); ++i)
    tm.V.row(static_cast<Eigen::Index>(i)) << ca * pts[i].x() - sa * pts[i].y(),
        sa * pts[i].x() + ca * pts[i].y(), 0.0;
  tm.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i)
    tm.F.row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
  return tm;
}

/// Mean edge length (the h of the convergence statements).
double mean_edge_length(const TriangleMesh& tm) {
  double sum = 0.0;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      sum += (tm.V.row(tm.F(f, k)) - tm.V.row(tm.F(f, (k + 1) % 3))).norm();
  return sum / (3.0 * tm.num_faces());
}

/// Index of the vertex with the largest z (the "north pole" of a sphere mesh).
int top_vertex(const TriangleMesh& tm) {
  Eigen::Index idx = 0;
  tm.V.col(2).maxCoeff(&idx);
  return static_cast<int>(idx);
}

/// Max error of fast marching from the top vertex of icosphere(level) vs great-circle distance.
double sphere_pole_error(int level) {
  const TriangleMesh tm = test::icosphere(level);
  const int pole = top_vertex(tm);
  const Eigen::Vector3d p = tm.V.row(pole).transpose().normalized();
  const Eigen::VectorXd d = fast_marching_distance(tm, {pole}, {0.0});
  double err = 0.0;
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const double exact = std::acos(std::clamp(p.dot(tm.V.row(v).normalized()), -1.0, 1.0));
    err = std::max(err, std::abs(d[v] - exact));
  }
  return err;
}

struct CircleErrors {
  double max_error = 0.0;
  bool has_signs_kept = true;
  double h = 0.0;
};

/// Redistances φ = z − c on icosphere(level) and compares with the exact signed geodesic
/// distance θ0 − θ to the circle z = c (θ the polar angle, positive where z > c).
CircleErrors sphere_circle_errors(int level, double c) {
  const TriangleMesh tm = test::icosphere(level);
  const Eigen::VectorXd phi = tm.V.col(2).array() - c;
  const Eigen::VectorXd out = redistance(tm, phi);
  const double theta0 = std::acos(c);
  CircleErrors e;
  e.h = mean_edge_length(tm);
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const double theta = std::acos(std::clamp(tm.V(v, 2) / tm.V.row(v).norm(), -1.0, 1.0));
    e.max_error = std::max(e.max_error, std::abs(out[v] - (theta0 - theta)));
    if ((out[v] < 0.0) != (phi[v] < 0.0)) e.has_signs_kept = false;
  }
  return e;
}

}  // namespace

// === Flat meshes: exactness for a straight line ==============================================

TEST_CASE("redistance: exact signed distance to a line is a fixed point on a flat lattice") {
  // The line is horizontal in the lattice frame (between rows 5 and 6), so characteristics run
  // across triangles, never along edges, and never leave the strip. The mesh is rotated so the
  // signed distance n·x − c has generic coordinates.
  const double angle = 0.3;
  const TriangleMesh tm = lattice_strip(16, 14, angle);
  const Eigen::Vector3d n(-std::sin(angle), std::cos(angle), 0.0);  // rotated +y
  const double c = 5.37 * std::sqrt(3.0) / 2.0;
  const Eigen::VectorXd phi = (tm.V * n).array() - c;
  const Eigen::VectorXd out = redistance(tm, phi);
  // The planar-wave update reproduces a linear field exactly, so only round-off (a few ulps per
  // marching step over ~16 rows of values ≤ 14) separates out from phi.
  const double max_abs = phi.cwiseAbs().maxCoeff();
  CHECK((out - phi).cwiseAbs().maxCoeff() <= 1e-12 * max_abs);
}

TEST_CASE("redistance: x − c is a fixed point on the flat disk") {
  // Line through the centre of the disk: the foot of every vertex on the line lies inside the
  // disk, so the geodesic distance to the zero set equals |x|. Rings of the generator are not all
  // acute, so fast marching is exact only where its upwind triangles are; check both the bound
  // and exactness at round-off on the disk.
  const TriangleMesh tm = test::flat_disk(12);
  const double c = 0.0;
  const Eigen::VectorXd phi = tm.V.col(0).array() - c;
  const Eigen::VectorXd out = redistance(tm, phi);
  // Relative round-off tolerance on values ≤ 1: same reasoning as the lattice test.
  CHECK((out - phi).cwiseAbs().maxCoeff() <= 1e-12);
}

TEST_CASE("fast_marching_distance: exact line seeds give the exact distance on a flat lattice") {
  // Same as the redistance fixed point but through the raw API, seeding only the two rows next
  // to the line with their exact distances.
  const TriangleMesh tm = lattice_strip(12, 10, -0.7);
  const Eigen::Vector3d n(std::sin(0.7), std::cos(0.7), 0.0);
  const double c = 3.5 * std::sqrt(3.0) / 2.0;
  const Eigen::VectorXd phi = (tm.V * n).array() - c;
  std::vector<int> seeds;
  std::vector<double> values;
  for (int v = 0; v < tm.num_vertices(); ++v) {
    if (std::abs(phi[v]) < 0.6) {  // rows 3 and 4 lie at ±h/2 ≈ ±0.433 from the line
      seeds.push_back(v);
      values.push_back(std::abs(phi[v]));
    }
  }
  REQUIRE(!seeds.empty());
  const Eigen::VectorXd d = fast_marching_distance(tm, seeds, values);
  // Round-off only (values ≤ 10, ~10 marching steps).
  CHECK((d - phi.cwiseAbs()).cwiseAbs().maxCoeff() <= 1e-12 * 10.0);
}

// === Sphere: convergence =====================================================================

TEST_CASE("fast_marching_distance: distance from a pole converges on the icosphere") {
  const double e3 = sphere_pole_error(3);
  const double e4 = sphere_pole_error(4);
  const double e5 = sphere_pole_error(5);
  MESSAGE("pole errors: L3 " << e3 << "  L4 " << e4 << "  L5 " << e5);
  // From a point source the planar-wave update is first order up to a log: the front's
  // curvature 1/r costs O(h²/r) per step, summing to O(h log(1/h)). Halving h at these levels
  // (h ≈ 0.15 → 0.075 → 0.038) should then shrink the error by ≈ 1.55 per level (≈ 2.3 over
  // two); require 1.4 and 2, which a non-convergent (Dijkstra-like, ratio ≈ 1) scheme fails.
  CHECK(e4 < e3);
  CHECK(e5 < e4 / 1.4);
  CHECK(e5 < e3 / 2.0);
  // Level 5 has h ≈ 0.038; a first-order method with a modest constant stays below h / 2.
  CHECK(e5 < 0.02);
}

TEST_CASE("redistance: z − c on the sphere becomes the geodesic distance to the circle") {
  const double c = 0.3;  // circle at θ0 = acos(0.3) ≈ 72.5°
  const CircleErrors e4 = sphere_circle_errors(4, c);
  const CircleErrors e5 = sphere_circle_errors(5, c);
  MESSAGE("circle errors: L4 " << e4.max_error << " (h " << e4.h << ")  L5 " << e5.max_error
                               << " (h " << e5.h << ")");
  CHECK(e4.has_signs_kept);
  CHECK(e5.has_signs_kept);
  // The kept cut-adjacent values z − c differ from the distance by (1 − sin θ0)·|θ − θ0| ≈ 0.05h
  // and the marching itself is first order; both are O(h), so the error must stay below h and
  // shrink under refinement.
  CHECK(e4.max_error < e4.h);
  CHECK(e5.max_error < e5.h);
  CHECK(e5.max_error < e4.max_error);
}

// === Robustness ==============================================================================

TEST_CASE("fast_marching_distance: obtuse strip never undercuts the Euclidean distance") {
  // Two rows: bottom vertices at x = k, top vertices at x = k + 1/2 raised by only 0.05, so every
  // triangle has a ~168° angle at its apex. Non-causal planar updates extrapolate here and would
  // undercut; the edge fallback keeps every value ≥ the Euclidean distance (a lower bound of the
  // geodesic distance on a flat mesh).
  const int n = 40;
  TriangleMesh tm;
  tm.V.resize(2 * n, 3);
  for (int k = 0; k < n; ++k) {
    tm.V.row(k) << k, 0.0, 0.0;
    tm.V.row(n + k) << k + 0.5, 0.05, 0.0;
  }
  tm.F.resize(2 * (n - 1), 3);
  for (int k = 0; k + 1 < n; ++k) {
    tm.F.row(2 * k) << k, k + 1, n + k;
    tm.F.row(2 * k + 1) << k + 1, n + k + 1, n + k;
  }
  // Seed a top vertex at one end and, separately, one in the middle of the bottom row.
  for (int seed : {n, n / 2}) {
    const Eigen::VectorXd d = fast_marching_distance(tm, {seed}, {0.0});
    double worst = std::numeric_limits<double>::infinity();
    for (int v = 0; v < tm.num_vertices(); ++v) {
      REQUIRE(std::isfinite(d[v]));
      worst = std::min(worst, d[v] - (tm.V.row(v) - tm.V.row(seed)).norm());
    }
    // Only round-off may go below the bound (values ≤ 40).
    CHECK(worst >= -1e-12 * n);
  }
}

TEST_CASE("redistance: a component without a crossing keeps its values") {
  // Two disks side by side; φ crosses zero only on the first one.
  const TriangleMesh a = test::flat_disk(6);
  TriangleMesh tm;
  const int na = a.num_vertices();
  tm.V.resize(2 * na, 3);
  tm.V.topRows(na) = a.V;
  tm.V.bottomRows(na) = a.V.rowwise() + Eigen::RowVector3d(5.0, 0.0, 0.0);
  tm.F.resize(2 * a.num_faces(), 3);
  tm.F.topRows(a.num_faces()) = a.F;
  tm.F.bottomRows(a.num_faces()) = a.F.array() + na;

  Eigen::VectorXd phi(2 * na);
  for (int v = 0; v < 2 * na; ++v) {
    const double x = tm.V(v, 0), y = tm.V(v, 1);
    // First disk: 3·(x − 0.2), a scaled distance (so redistancing must change it). Second disk:
    // strictly positive, not a distance.
    phi[v] = v < na ? 3.0 * (x - 0.2) : 1.0 + x * x + y;
  }
  const Eigen::VectorXd out = redistance(tm, phi);
  // Untouched means bitwise equal.
  CHECK(out.tail(na) == phi.tail(na));
  // The first disk did change: far from the line it is no longer 3×distance.
  CHECK((out.head(na) - phi.head(na)).cwiseAbs().maxCoeff() > 0.5);

  // The raw distance leaves the other component at +inf.
  const Eigen::VectorXd d = fast_marching_distance(tm, {0}, {0.0});
  CHECK(d.head(na).allFinite());
  CHECK(std::isinf(d[na]));
}

TEST_CASE("fast_marching_distance: zero-area faces and zero-length edges give no NaN") {
  TriangleMesh tm = test::flat_disk(4);
  const int nv = tm.num_vertices();
  const int nf = tm.num_faces();
  // Append a vertex coincident with vertex 1 (zero-length edge), a face that is a needle
  // (three collinear points), and a face with a repeated index.
  tm.V.conservativeResize(nv + 2, 3);
  tm.V.row(nv) = tm.V.row(1);
  tm.V.row(nv + 1) = 0.5 * (tm.V.row(0) + tm.V.row(1));
  tm.F.conservativeResize(nf + 3, 3);
  tm.F.row(nf) << 0, 1, nv;          // zero-length edge 1–nv, zero area
  tm.F.row(nf + 1) << 0, nv + 1, 1;  // collinear
  tm.F.row(nf + 2) << 2, 2, nv;      // repeated index
  const Eigen::VectorXd d = fast_marching_distance(tm, {0}, {0.0});
  CHECK(d.allFinite());
  CHECK(d[nv] == doctest::Approx(d[1]));  // coincident vertices are at the same distance

  const Eigen::VectorXd phi = tm.V.col(0).array() - 0.1;
  const Eigen::VectorXd out = redistance(tm, phi);
  CHECK(out.allFinite());
}

TEST_CASE("fast_marching_distance: disconnected vertex stays +inf, max_distance stops marching") {
  TriangleMesh tm = test::flat_disk(8);
  const int nv = tm.num_vertices();
  tm.V.conservativeResize(nv + 1, 3);
  tm.V.row(nv) << 3.0, 0.0, 0.0;  // in no face
  const Eigen::VectorXd full = fast_marching_distance(tm, {0}, {0.0});
  CHECK(std::isinf(full[nv]));

  FastMarchingOptions opts;
  opts.max_distance = 0.5;
  const Eigen::VectorXd band = fast_marching_distance(tm, {0}, {0.0}, opts);
  int reached = 0;
  for (int v = 0; v < nv; ++v) {
    if (full[v] <= 0.5) {
      // Accepted values do not depend on when marching stops.
      CHECK(band[v] == full[v]);
      ++reached;
    } else {
      CHECK(std::isinf(band[v]));
    }
  }
  CHECK(reached > 1);
  CHECK(reached < nv);

  // redistance clamps a cut component's far vertices to ±max_distance.
  const Eigen::VectorXd phi = tm.V.col(0).array() - 0.05;
  const Eigen::VectorXd out = redistance(tm, phi, opts);
  CHECK(out.head(nv).cwiseAbs().maxCoeff() == doctest::Approx(0.5));
  CHECK(out[nv] == phi[nv]);  // the isolated vertex has no crossing: kept
}

TEST_CASE("fast_marching_distance: bad input throws InvalidInputError") {
  const TriangleMesh tm = test::flat_disk(2);
  CHECK_THROWS_AS(fast_marching_distance(tm, {0, 1}, {0.0}), InvalidInputError);
  CHECK_THROWS_AS(fast_marching_distance(tm, {-1}, {0.0}), InvalidInputError);
  CHECK_THROWS_AS(fast_marching_distance(tm, {0}, {-1.0}), InvalidInputError);
  CHECK_THROWS_AS(redistance(tm, Eigen::VectorXd::Zero(3)), InvalidInputError);
  Eigen::VectorXd phi = Eigen::VectorXd::Zero(tm.num_vertices());
  phi[0] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(redistance(tm, phi), InvalidInputError);
}

TEST_CASE("redistance: output is deterministic") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = tm.V.col(0).array() + 0.5 * tm.V.col(1).array() - 0.1;
  CHECK(redistance(tm, phi) == redistance(tm, phi));
}
