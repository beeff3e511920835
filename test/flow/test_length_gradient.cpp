// The cut length's first variation per cut vertex (cut_length_gradient_density, issue 15): on a
// latitude circle of the unit sphere it is the geodesic curvature ∓z/r, with the sign of the
// side the cut moves into; and it predicts the length change of a real cut moved along it.
// Also: CutFlowOptions::min_patch_area reaches MultiRegionFlow (the small-patch hand-over).

#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/smooth_along_cut.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <Eigen/Geometry>

#include <cmath>

using namespace cutflow;

TEST_CASE("cut length gradient: a latitude circle's geodesic curvature, signed by side") {
  const TriangleMesh tm = cutflow::test::icosphere(5);
  const double z0 = 0.5, r0 = std::sqrt(1 - z0 * z0);
  Eigen::MatrixXd phi(tm.num_vertices(), 2);
  phi.col(0) = tm.V.col(2).array() - z0;  // region 0: z < z0; region 1: the cap
  phi.col(1) = -phi.col(0);
  const MultiCutMesh cut = extract_multi_cut_mesh(tm, phi);
  REQUIRE(cut.num_crossings() > 100);
  const Eigen::MatrixXd lambda = cut_length_gradient_density(cut, tm);
  const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
  // Moving into the cap (towards the pole) shrinks the circle: dL/ds / L = −z0/r0.
  double into_cap = 0, into_rest = 0, len = 0;
  for (int c = 0; c < cut.num_cut_vertices(); ++c) {
    into_cap += ell(c, 1) * lambda(c, 1), into_rest += ell(c, 0) * lambda(c, 0);
    len += ell(c, 1);
    CHECK(lambda(c, 0) == doctest::Approx(-lambda(c, 1)));  // one curve, opposite sides
  }
  CHECK(into_cap / len == doctest::Approx(-z0 / r0).epsilon(0.03));
  CHECK(into_rest / len == doctest::Approx(z0 / r0).epsilon(0.03));
}

TEST_CASE("cut length gradient: predicts the length change of spot's normals:8 cut") {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::shared_mesh("spot.obj")).mesh);
  const Eigen::MatrixXd phi = initial_multi_level_set(tm, "normals:8");
  const MultiCutMesh cut = extract_multi_cut_mesh(tm, phi);
  const Eigen::MatrixXd lambda = cut_length_gradient_density(cut, tm);
  const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
  // Move every cut vertex by ε w_c along the normal λ was taken with, w = a smooth field, and
  // measure the polyline's length by central differences. The normals are rebuilt here from the
  // segments as in the definition: the mean of the segment normals towards the region.
  const int n0 = cut.num_parent_vertices, m = cut.num_cut_vertices(), N = cut.num_regions;
  std::vector<Eigen::Vector3d> normal(static_cast<size_t>(m) * N, Eigen::Vector3d::Zero());
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const int p = cut.segments[s][0], q = cut.segments[s][1], f = cut.segment_face[s];
    const Eigen::Vector3d a = tm.V.row(tm.F(f, 0)), b = tm.V.row(tm.F(f, 1)),
                          c = tm.V.row(tm.F(f, 2));
    const Eigen::Vector3d d = cut.tm.V.row(q) - cut.tm.V.row(p);
    if (!(d.norm() > 0)) continue;
    const Eigen::Vector3d left = (b - a).cross(c - a).normalized().cross(d) / d.norm();
    for (int v : {p, q}) {
      normal[static_cast<size_t>(v - n0) * N + cut.segment_regions[s][0]] += left;
      normal[static_cast<size_t>(v - n0) * N + cut.segment_regions[s][1]] -= left;
    }
  }
  // Crossings only (a triple point's three regions have no common normal); region = the lower
  // label of the crossing, w = a smooth function of position.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(m, N);
  std::vector<Eigen::Vector3d> move(static_cast<size_t>(m), Eigen::Vector3d::Zero());
  for (int c = 0; c < cut.num_crossings(); ++c) {
    const auto [i, j] = cut.crossing_regions[c];
    const Eigen::Vector3d x = cut.tm.V.row(n0 + c);
    const double speed = 1.0 + 0.5 * std::sin(3 * x[0]) * std::cos(2 * x[1]);
    const Eigen::Vector3d n = normal[static_cast<size_t>(c) * N + i];
    if (!(n.norm() > 0)) continue;
    w(c, i) = speed, w(c, j) = -speed;  // into i at `speed` is into j at −speed
    move[c] = speed * n.normalized();
  }
  const double predicted = cut_inner_product(ell, lambda, w);
  auto length_at = [&](double eps) {
    double L = 0;
    for (const auto& s : cut.segments) {
      const int p = s[0] - n0, q = s[1] - n0;
      const Eigen::Vector3d xp = cut.tm.V.row(s[0]).transpose() + eps * move[p];
      const Eigen::Vector3d xq = cut.tm.V.row(s[1]).transpose() + eps * move[q];
      L += (xq - xp).norm();
    }
    return L;
  };
  const double eps = 1e-6 * std::sqrt(face_areas(tm).sum());
  const double measured = (length_at(eps) - length_at(-eps)) / (2 * eps);
  REQUIRE(std::abs(measured) > 0);
  CHECK(predicted == doctest::Approx(measured).epsilon(0.02));
}

TEST_CASE("CutFlowOptions::min_patch_area reaches the flow's hand-over, and is checked") {
  const TriangleMesh tm = cutflow::test::icosphere(2);
  Eigen::MatrixXd phi(tm.num_vertices(), 3);
  phi.col(0) = tm.V.col(0);
  phi.col(1) = tm.V.col(1);
  phi.col(2) = -tm.V.col(0) - tm.V.col(1);
  CutFlowOptions o;
  CHECK(MultiRegionFlow(tm, phi, o).min_patch_area() == 0);  // off by default
  o.min_patch_area = 0.005, o.min_patch_rise = 0.1;
  const MultiRegionFlow flow(tm, phi, o);
  CHECK(flow.min_patch_area() == 0.005);
  CHECK(flow.min_patch_rise() == 0.1);
  o.min_patch_area = -0.1;
  CHECK_THROWS(MultiRegionFlow(tm, phi, o));
  o.min_patch_area = 0.005, o.min_patch_rise = -1;
  CHECK_THROWS(MultiRegionFlow(tm, phi, o));
}
