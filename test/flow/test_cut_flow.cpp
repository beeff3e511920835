#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "support/mesh_generators.h"

#include "cutflow/flow/distortion_energy.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <cmath>

using namespace cutflow;

namespace {

Eigen::VectorXd pointwise_face_curvature(const TriangleMesh& tm) {
  const Eigen::VectorXd theta = face_gaussian_curvature(tm), area = face_areas(tm);
  return (theta.array() / area.array()).matrix();
}

double dirichlet_energy_of(const TriangleMesh& tm, const Eigen::VectorXd& phi) {
  DirichletSolver solver;
  return solve_yamabe(extract_cut_mesh(tm, phi), pointwise_face_curvature(tm), solver)
      .total_dirichlet_energy();
}

// Spread of the cut's vertices away from the plane z = 0.
double cut_height_range(const MultiCutMesh& cut) {
  const auto z = cut.tm.V.col(2).tail(cut.num_crossings());
  return z.maxCoeff() - z.minCoeff();
}

}  // namespace

TEST_CASE("shape derivative: predicted change of E_D matches the finite difference") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3;
  // A smooth perturbation of the level set, which moves the cut by −δ g / |∇φ| along ∇φ.
  const Eigen::VectorXd g =
      (tm.V.col(0).array() + 0.5 * tm.V.col(1).array() * tm.V.col(2).array() + 0.3).matrix();

  const CutMesh cut = extract_cut_mesh(tm, phi);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, pointwise_face_curvature(tm), solver);
  const Eigen::VectorXd sigma =
      distortion_shape_gradient(DistortionEnergy::Dirichlet, cut, y, solver, {});
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  double predicted = 0;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    const double gk = (1 - t) * g[a] + t * g[b];
    const Eigen::Vector3d p = cut.tm.V.row(cut.num_parent_vertices + k);
    const double grad_phi = std::sqrt(1 - std::pow(p.z() / p.norm(), 2));  // |∇z| on the sphere
    predicted += -ell[k] * sigma[k] * gk / grad_phi;
  }
  const double delta = 1e-3;
  const double measured =
      (dirichlet_energy_of(tm, phi + delta * g) - dirichlet_energy_of(tm, phi - delta * g)) /
      (2 * delta);
  CAPTURE(predicted);
  CAPTURE(measured);
  CHECK(std::abs(measured) > 0.1);  // the perturbation really changes the energy
  // A few percent: the Neumann data carries the O(h) discretization error of the rim derivative.
  CHECK(std::abs(predicted - measured) < 0.05 * std::abs(measured));
}

TEST_CASE("cut flow: one small step lowers E_total (sign of the flow)") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3;
  for (double alpha : {0.0, 1.0}) {
    CAPTURE(alpha);
    CutFlowOptions opt;
    opt.length_weight = alpha;
    opt.time_step = 5e-4;
    MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
    const double before = flow.evaluate().E_total;
    flow.step();
    const double after = flow.evaluate().E_total;
    CHECK(after < before);
  }
}

TEST_CASE("length step: implicit smoothing does not lengthen the cut") {
  const TriangleMesh tm = test::icosphere(4);
  Eigen::VectorXd phi(tm.num_vertices());
  for (int i = 0; i < tm.num_vertices(); ++i) {
    const double psi = std::atan2(tm.V(i, 1), tm.V(i, 0));
    phi[i] = tm.V(i, 2) - 0.15 * std::sin(5 * psi) * std::sqrt(1 - tm.V(i, 2) * tm.V(i, 2));
  }
  const double before = cut_length(extract_cut_mesh(tm, phi));
  const LengthSmoother smoother(tm, 1e-2);
  Eigen::VectorXd smoothed = phi;
  double previous = before;
  for (int i = 0; i < 5; ++i) {
    smoothed = smoother.apply(smoothed);
    const double now = cut_length(extract_cut_mesh(tm, smoothed));
    CHECK(now <= previous * (1 + 1e-9));  // monotone up to round-off
    previous = now;
  }
  CHECK(previous < 0.95 * before);  // and it does shorten a wiggly cut
}

TEST_CASE("cut flow: a perturbed equator leaves the plane and lowers its energy (Fig. 1)") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi =
      tm.V.col(2).array() - 0.05 * (tm.V.col(0).array().square() - tm.V.col(1).array().square());
  CutFlowOptions opt;
  opt.length_weight = 0.5;
  opt.max_iterations = 60;
  opt.stop_window = 0;  // run all iterations
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  flow.evaluate();
  const double height0 = cut_height_range(flow.cut());
  flow.run();
  const auto& h = flow.history();
  CAPTURE(h.front().E_total);
  CAPTURE(h.back().E_total);
  CHECK(h.back().E_total < h.front().E_total);
  CHECK(cut_height_range(flow.cut()) > 2 * height0);  // the tennis-ball seam grows out of the plane
  CHECK(h.back().cut_loops == 1);
}

TEST_CASE("cut flow: spot from a plane cut lowers E_total over 50 iterations, cut stays closed") {
  const LoadResult loaded = load_mesh(cutflow::test::bundled_spot());
  const TriangleMesh tm = to_triangle_mesh(loaded.mesh);
  CutFlowOptions opt;
  opt.max_iterations = 50;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                       two_region_descent(opt));
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 51);
  for (const auto& r : h) {
    CAPTURE(r.iter);
    CHECK(std::isfinite(r.E_total));
    CHECK(r.cut_open_chains == 0);  // a closed surface: every cut polyline is a loop
    CHECK(r.cut_loops >= 1);
  }
  CAPTURE(h.front().E_total);
  CAPTURE(h.back().E_total);
  CHECK(h.back().E_total < 0.9 * h.front().E_total);  // a visible decrease, not noise
  CHECK(flow.phi().allFinite());
}
