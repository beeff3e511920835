#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/discrete_conformal.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/flatten_disk.h"
#include "cutflow/flatten/intrinsic_conformal.h"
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
  const FlattenDiskResult r = flatten_disk(cap);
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
