#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/flow/distortion_energy.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/yamabe.h"

#include <cmath>

using namespace cutflow;

namespace {

Eigen::VectorXd pointwise_face_curvature(const TriangleMesh& tm) {
  const Eigen::VectorXd theta = face_gaussian_curvature(tm), area = face_areas(tm);
  return (theta.array() / area.array()).matrix();
}

// Analytic values on the unit sphere for the cap {z ≥ c}, cut at its rim (cos θ0 = c):
// E_D = 2π[2 ln(2/(1+c)) − (1−c)] and |∂u/∂n| = tan(θ0/2) (stereographic flattening).
double cap_energy(double c) { return 2 * M_PI * (2 * std::log(2 / (1 + c)) - (1 - c)); }
double cap_rim_derivative(double c) { return std::tan(std::acos(c) / 2); }

struct CapErrors {
  double energy_rel[2];      // per side: |E − E_exact| / E_exact
  double derivative_rel[2];  // per side: |Σ v − ℓ·exact| / (Σ ℓ·exact), the mean over the rim
  double derivative_rms[2];  // per side: length-weighted RMS of (v/ℓ − exact) / exact
};

CapErrors sphere_cap_errors(int level, double c) {
  const TriangleMesh tm = test::icosphere(level);
  const Eigen::VectorXd phi = tm.V.col(2).array() - c;  // side 1 is the cap z ≥ c
  const CutMesh cut = extract_cut_mesh(tm, phi);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, pointwise_face_curvature(tm), solver);
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  CapErrors e{};
  const double cs[2] = {-c, c};  // side 0 is the cap {−z ≥ −c}
  for (int s = 0; s < 2; ++s) {
    e.energy_rel[s] = std::abs(y.dirichlet_energy[s] - cap_energy(cs[s])) / cap_energy(cs[s]);
    const double exact = cap_rim_derivative(cs[s]);
    double sum_v = 0, sum_ell = 0, sq = 0;
    for (int k = 0; k < cut.num_crossings(); ++k) {
      sum_v += y.v[s][k];
      sum_ell += ell[k];
      sq += ell[k] * std::pow(y.v[s][k] / ell[k] / exact - 1, 2);
    }
    e.derivative_rel[s] = std::abs(sum_v / sum_ell / exact - 1);
    e.derivative_rms[s] = std::sqrt(sq / sum_ell);
  }
  return e;
}

}  // namespace

TEST_CASE("yamabe: sphere cap matches the analytic energy and rim derivative at 10k vertices") {
  const double c = 0.3;
  const CapErrors e = sphere_cap_errors(5, c);  // 10242 vertices
  MESSAGE("cap errors at 10242 vertices: energy "
          << e.energy_rel[0] << ", " << e.energy_rel[1] << "; mean rim derivative "
          << e.derivative_rel[0] << ", " << e.derivative_rel[1] << "; RMS " << e.derivative_rms[0]
          << ", " << e.derivative_rms[1]);
  for (int s = 0; s < 2; ++s) {
    CAPTURE(s);
    CHECK(e.energy_rel[s] < 0.005);  // the bound: 0.5% at about 10k vertices
    CAPTURE(e.derivative_rms[s]);
    CHECK(e.derivative_rel[s] < 0.02);  // the bound: 2% at the rim (its mean)
    // Pointwise the Neumann data of linear elements is O(h) noisy where the cut makes thin
    // sub-triangles; its RMS stays a few percent at this resolution.
    CHECK(e.derivative_rms[s] < 0.05);
  }
}

TEST_CASE("yamabe: sphere cap errors shrink under refinement") {
  const double c = -0.2;
  const CapErrors coarse = sphere_cap_errors(3, c), mid = sphere_cap_errors(4, c);
  for (int s = 0; s < 2; ++s) {
    CAPTURE(s);
    CHECK(mid.energy_rel[s] < coarse.energy_rel[s]);
    CHECK(mid.derivative_rel[s] < coarse.derivative_rel[s]);
  }
}

TEST_CASE("yamabe: signs — u is non-positive on a sphere and the rim derivative is positive") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.1;
  const CutMesh cut = extract_cut_mesh(tm, phi);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, pointwise_face_curvature(tm), solver);
  CHECK(y.u.maxCoeff() <= 1e-14);  // u ≤ 0: the flattening shrinks a positively curved cap
  CHECK(y.u.minCoeff() < -0.1);    // and the effect is not negligible
  CHECK(y.v[0].minCoeff() > 0);
  CHECK(y.v[1].minCoeff() > 0);
  // The larger cap (side 0, z < 0.1) is harder to flatten: σ = g0² − g1² > 0 pushes φ up,
  // shrinking side 0, so the cut moves toward the equator.
  const Eigen::VectorXd sigma =
      distortion_shape_gradient(DistortionEnergy::Dirichlet, cut, y, solver, {});
  CHECK(sigma.minCoeff() > 0);
}

TEST_CASE("yamabe: a flat disk needs no scaling (u = 0)") {
  const TriangleMesh tm = test::flat_disk(8);
  const Eigen::VectorXd phi = tm.V.col(0).array() - 0.25;
  const CutMesh cut = extract_cut_mesh(tm, phi);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, pointwise_face_curvature(tm), solver);
  CHECK(y.u.cwiseAbs().maxCoeff() < 1e-12);  // K = 0 exactly on a planar mesh: round-off only
  CHECK(y.total_dirichlet_energy() < 1e-20);
}
