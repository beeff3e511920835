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

#include <Eigen/Geometry>
#include <cmath>

using namespace cutflow;

namespace {

TriangleMesh unit_area(TriangleMesh tm) {
  tm.V /= std::sqrt(face_areas(tm).sum());
  return tm;
}

TriangleMesh load_unit_area(const std::string& name) {
  const std::string path =
      name == "spot.obj" ? cutflow::test::bundled_spot() : cutflow::test::shared_mesh(name);
  return unit_area(to_triangle_mesh(load_mesh(path).mesh));
}

double distortion_of(const TriangleMesh& tm, const Eigen::VectorXd& phi, DistortionEnergy energy) {
  CutFlowOptions opt;
  opt.energy = energy;
  opt.length_weight = 0;
  opt.redistance = false;  // evaluate exactly this φ
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  return flow.evaluate().E_distortion;
}

// |∇φ| of the piecewise linear φ at each crossing, averaged over the faces whose segment ends
// there.
Eigen::VectorXd crossing_gradient_norms(const TriangleMesh& tm, const CutMesh& cut,
                                        const Eigen::VectorXd& phi) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(cut.num_crossings()), count = sum;
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const int f = cut.segment_face[s];
    const Eigen::Vector3d p0 = tm.V.row(tm.F(f, 0)), p1 = tm.V.row(tm.F(f, 1)),
                          p2 = tm.V.row(tm.F(f, 2));
    const Eigen::Vector3d N = (p1 - p0).cross(p2 - p0);
    const double twice_area = N.norm();
    const Eigen::Vector3d n = N / twice_area;
    // ∇φ = Σ φ_i (n × e_i) / (2A), e_i the edge opposite corner i, counter-clockwise.
    const Eigen::Vector3d grad =
        (phi[tm.F(f, 0)] * n.cross(p2 - p1) + phi[tm.F(f, 1)] * n.cross(p0 - p2) +
         phi[tm.F(f, 2)] * n.cross(p1 - p0)) /
        twice_area;
    for (int v : cut.segments[s]) {
      sum[v - cut.num_parent_vertices] += grad.norm();
      count[v - cut.num_parent_vertices] += 1;
    }
  }
  return sum.cwiseQuotient(count.cwiseMax(1.0));
}

// Compares the first-order change predicted by the shape gradient with a central difference.
void check_shape_derivative(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                            const Eigen::VectorXd& g, DistortionEnergy energy, double delta,
                            double tolerance) {
  const CutMesh cut = extract_cut_mesh(tm, phi);
  const Eigen::VectorXd theta = face_gaussian_curvature(tm), area = face_areas(tm);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, (theta.array() / area.array()).matrix(), solver);
  const Eigen::VectorXd a_cut = interpolate_to_cut(cut, feature_size_weights(tm));
  const Eigen::VectorXd sigma = distortion_shape_gradient(energy, cut, y, solver, a_cut);
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  const Eigen::VectorXd grad = crossing_gradient_norms(tm, cut, phi);
  // φ + δg moves the cut by −δ g/|∇φ| along ∇φ, so E changes by −δ Σ ℓ σ g / |∇φ|.
  double predicted = 0;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    predicted -= ell[k] * sigma[k] * ((1 - t) * g[a] + t * g[b]) / grad[k];
  }
  const double measured =
      (distortion_of(tm, phi + delta * g, energy) - distortion_of(tm, phi - delta * g, energy)) /
      (2 * delta);
  CAPTURE(to_string(energy));
  CAPTURE(predicted);
  CAPTURE(measured);
  CHECK(std::abs(measured) > 1e-3 * distortion_of(tm, phi, energy));  // not a null perturbation
  CHECK(std::abs(predicted - measured) < tolerance * std::abs(measured));
}

}  // namespace

TEST_CASE("distortion energies: shape derivatives match finite differences on a sphere") {
  const TriangleMesh tm = unit_area(test::icosphere(4));
  const double c = 0.3 / std::sqrt(4 * M_PI);  // height 0.3 of the unit sphere, in unit-area units
  const Eigen::VectorXd phi = tm.V.col(2).array() - c;
  const Eigen::VectorXd g =
      (tm.V.col(0).array() + 2.0 * tm.V.col(1).array() * tm.V.col(2).array() + 0.1).matrix();
  // A few percent: the Neumann data carries the O(h) error of linear elements at the rim.
  for (auto e :
       {DistortionEnergy::Dirichlet, DistortionEnergy::RescaledDirichlet, DistortionEnergy::Hencky})
    check_shape_derivative(tm, phi, g, e, 1e-4, 0.05);
}

TEST_CASE(
    "distortion energies: shape derivatives match on an ellipsoid of strongly varying curvature") {
  // Axes 1, 1, 2.5: K is 6.25 at the poles and 0.16 at the equator, a factor of 39.
  TriangleMesh tm = test::icosphere(5);
  tm.V.col(2) *= 2.5;
  tm = unit_area(tm);
  const double zmax = tm.V.col(2).maxCoeff();
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.6 * zmax;  // a cap around a tight pole
  const Eigen::VectorXd g = (tm.V.col(0).array() / zmax + 1.0).matrix();
  for (auto e :
       {DistortionEnergy::Dirichlet, DistortionEnergy::RescaledDirichlet, DistortionEnergy::Hencky})
    check_shape_derivative(tm, phi, g, e, 1e-4, 0.05);
}

TEST_CASE("distortion energies: shape derivatives on spot agree within the coarse mesh's bias") {
  const TriangleMesh tm = load_unit_area("spot.obj");
  const Eigen::VectorXd phi = initial_level_set(tm, "");
  const Eigen::VectorXd g = (tm.V.col(1).array() + 0.5).matrix();
  // Looser than on the smooth meshes: on spot's coarse, strongly curved regions the pointwise
  // Neumann data is noisy, and its square (the Dirichlet gradient) is biased upward by that noise
  // (measured: predicted/measured ≈ 1.12 for Dirichlet and rescaled, 1.0 for Hencky).
  for (auto e :
       {DistortionEnergy::Dirichlet, DistortionEnergy::RescaledDirichlet, DistortionEnergy::Hencky})
    check_shape_derivative(tm, phi, g, e, 1e-4, 0.15);
}

TEST_CASE("distortion energies: rescaling weights are positive, finite and of mean one") {
  const TriangleMesh tm = load_unit_area("spot.obj");
  const Eigen::VectorXd a = feature_size_weights(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  CHECK(a.allFinite());
  CHECK(a.minCoeff() > 0);
  CHECK(area.dot(a) / area.sum() == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(a.maxCoeff() > 2 * a.minCoeff());  // spot's curvature varies: so does the rescaling
}

TEST_CASE("distortion energies: each energy decreases over 40 iterations (spot, face_bff)" *
          doctest::test_suite("slow")) {
  for (const char* name : {"spot.obj", "face_bff.obj"}) {
    const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::shared_mesh(name)).mesh);
    for (auto e : {DistortionEnergy::Dirichlet, DistortionEnergy::RescaledDirichlet,
                   DistortionEnergy::Hencky}) {
      CAPTURE(name);
      CAPTURE(to_string(e));
      CutFlowOptions opt;
      opt.energy = e;
      opt.length_weight = default_length_weight(e);
      opt.max_iterations = 40;
      opt.stop_window = 0;
      MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                           two_region_descent(opt));
      flow.run();
      const auto& h = flow.history();
      CAPTURE(h.front().E_total);
      CAPTURE(h.back().E_total);
      CHECK(h.back().E_total < h.front().E_total);
      for (const auto& r : h) CHECK(std::isfinite(r.E_total));
    }
  }
}
