#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/discrete_conformal.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/intrinsic_conformal.h"
#include "cutflow/flatten/untangle_map.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"

#include <cmath>

using namespace cutflow;

namespace {

std::vector<char> boundary_flags(const TriangleMesh& tm) {
  std::vector<char> fixed(tm.num_vertices(), 0);
  for (const auto& loop : boundary_loops(tm))
    for (int v : loop) fixed[v] = 1;
  return fixed;
}

// The spherical cap z > 0.3 of an icosphere (level 3), as its own disk mesh.
TriangleMesh sphere_cap() {
  const TriangleMesh sphere = test::icosphere(3);
  const Eigen::VectorXd phi = sphere.V.col(2).array() - 0.3;
  const FlattenResult fr = flatten_cut(extract_cut_mesh(sphere, phi));
  REQUIRE(fr.charts.size() == 2);
  const Chart& a = fr.charts[0];
  const Chart& b = fr.charts[1];
  return a.metrics.area_3d < b.metrics.area_3d ? a.disk : b.disk;
}

}  // namespace

TEST_CASE("discrete conformal: a flat disk is its own layout, edge for edge") {
  const TriangleMesh d = test::flat_disk(6);
  const DiscreteConformalResult r =
      discrete_conformal_map(d, boundary_flags(d), Eigen::VectorXd::Zero(d.num_vertices()));
  REQUIRE(r.converged);
  CHECK(r.iterations <= 1);  // the angle sums are 2π up to rounding already
  CHECK(r.u.cwiseAbs().maxCoeff() < 1e-10);
  for (int f = 0; f < d.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = d.F(f, k), j = d.F(f, (k + 1) % 3);
      const double l3 = (d.V.row(i) - d.V.row(j)).norm(), l2 = (r.uv.row(i) - r.uv.row(j)).norm();
      CHECK(std::abs(l2 - l3) < 1e-12 * (1 + l3));
    }
  CHECK(count_flipped_faces(d, r.uv) == 0);
}

TEST_CASE(
    "discrete conformal: a spherical cap gets exactly the lengths l e^((ui+uj)/2), its rim exactly "
    "its own") {
  const TriangleMesh cap = sphere_cap();
  FlattenDiskOptions exact_only;
  exact_only.compare_harmonic = false;
  const FlattenDiskResult r = flatten_disk(cap, exact_only);
  REQUIRE(r.discrete_conformal);
  CAPTURE(r.discrete_conformal_iterations);
  CHECK(r.discrete_conformal_iterations >= 2);   // nonlinear: the linear u is only the start
  CHECK(r.discrete_conformal_iterations <= 10);  // Newton from a close start
  CHECK(r.flipped_triangles == 0);
  CHECK(r.boundary_simple);
  const std::vector<char> fixed = boundary_flags(cap);
  double worst = 0;
  for (int f = 0; f < cap.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = cap.F(f, k), j = cap.F(f, (k + 1) % 3);
      const double l3 = (cap.V.row(i) - cap.V.row(j)).norm();
      const double target = l3 * std::exp(0.5 * (r.u[i] + r.u[j]));
      worst = std::max(worst, std::abs((r.uv.row(i) - r.uv.row(j)).norm() - target) / target);
      if (fixed[i] && fixed[j])
        CHECK(std::abs((r.uv.row(i) - r.uv.row(j)).norm() - l3) < 1e-9 * l3);
    }
  CAPTURE(worst);
  CHECK(worst < 1e-9);
  // Its mean |log area| is what the map measures, and the linear u's harmonic map scatters around
  // it: the exact one is the reference the charts are held to.
  Eigen::MatrixXd corners(3 * cap.num_faces(), 2);
  for (int f = 0; f < cap.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) corners.row(3 * f + k) = r.uv.row(cap.F(f, k));
  const DistortionMetrics m = distortion_metrics(cap, corners);
  CHECK(std::abs(m.area_distortion_mean_abs_log - r.discrete_mean_abs_log_area) < 1e-9);
  CHECK(m.area_distortion_mean_abs_log > 0.05);  // a real curvature, not a flat test
  FlattenDiskOptions harmonic;
  harmonic.discrete_conformal = false;
  const FlattenDiskResult h = flatten_disk(cap, harmonic);
  CHECK_FALSE(h.discrete_conformal);
  CHECK(h.flipped_triangles == 0);
  // By default both are computed and the lower mean |log area| is returned, flip-free, with every
  // rim edge at its 3D length.
  const auto mean_abs = [&](const FlattenDiskResult& x) {
    for (int f = 0; f < cap.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) corners.row(3 * f + k) = x.uv.row(cap.F(f, k));
    return distortion_metrics(cap, corners).area_distortion_mean_abs_log;
  };
  const FlattenDiskResult best = flatten_disk(cap);
  CAPTURE(mean_abs(r));
  CAPTURE(mean_abs(h));
  CHECK(mean_abs(best) <= std::min(mean_abs(r), mean_abs(h)) + 1e-12);
  CHECK(best.discrete_conformal == (mean_abs(r) <= mean_abs(h)));
  CHECK(best.flipped_triangles == 0);
  CHECK(best.boundary_simple);
  for (size_t i = 0; i < best.boundary.size(); ++i) {
    const int a = best.boundary[i], b = best.boundary[(i + 1) % best.boundary.size()];
    const double l3 = (cap.V.row(a) - cap.V.row(b)).norm();
    CHECK(std::abs((best.uv.row(a) - best.uv.row(b)).norm() - l3) < 1e-9 * l3);
  }
}

TEST_CASE(
    "discrete conformal: a start that breaks a triangle inequality is refused, not laid out") {
  const TriangleMesh d = test::flat_disk(4);
  const std::vector<char> fixed = boundary_flags(d);
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(d.num_vertices());
  // Two neighbouring rim vertices scaled by e^10: their edge grows by e^10, the others by e^5.
  const std::vector<int> rim = boundary_loops(d)[0];
  u0[rim[0]] = u0[rim[1]] = 10;
  const DiscreteConformalResult r = discrete_conformal_map(d, fixed, u0);
  CHECK_FALSE(r.converged);
  CHECK(r.note.find("triangle inequality") != std::string::npos);
}

TEST_CASE(
    "intrinsic conformal: a spherical cap is made flat with flips, its rim exactly its 3D "
    "lengths") {
  const TriangleMesh cap = sphere_cap();
  const std::vector<char> fixed = boundary_flags(cap);
  const IntrinsicConformalResult r =
      intrinsic_conformal_map(cap, fixed, Eigen::VectorXd::Zero(cap.num_vertices()));
  REQUIRE(r.converged);
  CAPTURE(r.iterations);
  CAPTURE(r.flipped_edges);
  CHECK(r.max_angle_defect < 1e-11);
  CHECK(r.iterations <= 12);
  for (int f = 0; f < cap.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = cap.F(f, k), j = cap.F(f, (k + 1) % 3);
      if (!(fixed[i] && fixed[j])) continue;
      const double l3 = (cap.V.row(i) - cap.V.row(j)).norm();
      CHECK(std::abs((r.uv.row(i) - r.uv.row(j)).norm() - l3) < 1e-9 * l3);
    }
  CHECK(count_flipped_faces(cap, r.uv) == 0);
  CHECK(r.face_log_area.allFinite());
  // The cap's metric is close to Delaunay already: the flat metric with flips is the one
  // without flips, to the Newton tolerance, when no edge flipped.
  if (r.flipped_edges == 0) {
    const DiscreteConformalResult d =
        discrete_conformal_map(cap, fixed, Eigen::VectorXd::Zero(cap.num_vertices()));
    REQUIRE(d.converged);
    CHECK((d.u - r.u).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("intrinsic conformal: a flat disk needs no flip and is its own layout") {
  const TriangleMesh d = test::flat_disk(6);
  const IntrinsicConformalResult r =
      intrinsic_conformal_map(d, boundary_flags(d), Eigen::VectorXd::Zero(d.num_vertices()));
  REQUIRE(r.converged);
  CHECK(r.u.cwiseAbs().maxCoeff() < 1e-10);
  CHECK(count_flipped_faces(d, r.uv) == 0);
  for (int f = 0; f < d.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = d.F(f, k), j = d.F(f, (k + 1) % 3);
      const double l3 = (d.V.row(i) - d.V.row(j)).norm();
      CHECK(std::abs((r.uv.row(i) - r.uv.row(j)).norm() - l3) < 1e-9 * (1 + l3));
    }
}

namespace {

// untangle_map() of `uv` on a flat disk: the map before and after, and what it reported.
struct Untangled {
  Eigen::MatrixX2d before, after;
  int flips = 0;  // count_flipped_faces() before
  UntangleResult result;
  int changed = 0;  // vertices whose position changed
};

Untangled untangle(const TriangleMesh& d, const std::vector<char>& fixed, Eigen::MatrixX2d uv) {
  Untangled u;
  u.before = uv;
  u.flips = count_flipped_faces(d, uv);
  u.result = untangle_map(d, fixed, uv);
  u.after = uv;
  for (int i = 0; i < uv.rows(); ++i) u.changed += u.before.row(i) != u.after.row(i);
  return u;
}

}  // namespace

TEST_CASE("untangle: one interior vertex dragged across its neighbours goes back inside its ring") {
  const TriangleMesh d = test::flat_disk(6);
  Eigen::MatrixX2d uv = d.V.leftCols(2);
  uv.row(1) << 0.45, 0.05;  // vertex 1 (ring 1, at (1/6, 0)) beyond its ring-2 neighbours
  const Untangled u = untangle(d, boundary_flags(d), uv);
  REQUIRE(u.flips > 0);
  CHECK(u.result.flipped_before == u.flips);
  CHECK(u.result.flipped_after == 0);
  CHECK(count_flipped_faces(d, u.after) == 0);
  CHECK(u.result.moved_vertices == 1);  // its ring was not tangled: it alone moves
  CHECK(u.changed == 1);                // every other vertex exactly where it was
  CHECK((u.after.row(1) - u.before.row(1)).norm() > 0.1);
  CHECK(u.after.row(1).norm() < 2.0 / 6);  // inside its ring (radius 1/3 about the centre)
}

TEST_CASE("untangle: two swapped interior neighbours are untangled, the boundary kept") {
  const TriangleMesh d = test::flat_disk(6);
  const std::vector<char> fixed = boundary_flags(d);
  Eigen::MatrixX2d uv = d.V.leftCols(2);
  // The centre and vertex 1 swap places: each one's ring contains the other.
  uv.row(0) = d.V.row(1).leftCols(2);
  uv.row(1) << 0, 0;
  const Untangled u = untangle(d, fixed, uv);
  REQUIRE(u.flips > 0);
  CHECK(u.result.flipped_after == 0);
  CHECK(count_flipped_faces(d, u.after) == 0);
  for (int v = 0; v < d.num_vertices(); ++v)
    if (fixed[v]) CHECK(u.after.row(v) == u.before.row(v));
  CHECK(u.result.moved_vertices >= 1);
  CHECK(u.changed <= 20);  // local: the two and their rings at most (127 vertices)
}

TEST_CASE("untangle: a flipped face of fixed vertices stays flipped and is reported") {
  const TriangleMesh d = test::flat_disk(2);
  Eigen::MatrixX2d uv = d.V.leftCols(2);
  uv.row(0) << 0.9, 0.9;  // the centre, fixed, out beyond the rim
  const Untangled u = untangle(d, std::vector<char>(d.num_vertices(), 1), uv);
  REQUIRE(u.flips > 0);
  CHECK(u.result.flipped_after == u.flips);
  CHECK(u.result.moved_vertices == 0);
  CHECK(u.changed == 0);
}

TEST_CASE("untangle: a map without flips is returned unchanged") {
  const TriangleMesh d = test::flat_disk(4);
  const Untangled u = untangle(d, boundary_flags(d), d.V.leftCols(2));
  CHECK(u.flips == 0);
  CHECK(u.result.passes == 0);
  CHECK(u.changed == 0);
}
