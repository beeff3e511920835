#include "cutflow/flow/distortion_energy.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/linear_solver.h"

#include <algorithm>
#include <cmath>

namespace cutflow {

// Derivation of the adjoint rows (Hadamard form). With u' the shape derivative of u,
// ∇·∇u' = 0 in Ω and u' = −(∂u/∂n) w on ∂Ω. For J = ∫a|∇u|²:
//   dJ = ∮ a(∂u/∂n)² w + ∫ 2a∇u·∇u'
//      = ∮ a(∂u/∂n)² w + ∫ u' (2Δ_a u) + ∮ 2a u' ∂u/∂n.
// With ∇·∇p = 2Δ_a u and p = 0 on ∂Ω, Green's identity gives ∫ u' ∇·∇p = ∮ u' ∂p/∂n, so
//   dJ = ∮ [−a(∂u/∂n)² − ∂u/∂n ∂p/∂n] w.
// For J = ∫b(u) likewise dJ = ∮ [b(0) − ∂u/∂n ∂p/∂n] w with ∇·∇p = b'(u).
// Discretely ∇·∇p = s reads L_II p_I = −(M s)_I, and its integrated Neumann data at a cut vertex is
// q = L^s p + (M^s s); for s = 2Δ_a u, (M s)_k = 2(L_a^s u)_k − 2a_k v_k (the boundary term of
// the weak form), and for s = 2u with lumped mass it vanishes at the cut, where u = 0.

std::string to_string(DistortionEnergy e) {
  switch (e) {
    case DistortionEnergy::Dirichlet:
      return "dirichlet";
    case DistortionEnergy::RescaledDirichlet:
      return "rescaled";
    case DistortionEnergy::Hencky:
      return "hencky";
  }
  return "unknown";
}

DistortionEnergy parse_distortion_energy(const std::string& name) {
  if (name == "dirichlet") return DistortionEnergy::Dirichlet;
  if (name == "rescaled") return DistortionEnergy::RescaledDirichlet;
  if (name == "hencky") return DistortionEnergy::Hencky;
  throw ArgumentError("unknown energy '" + name + "' (dirichlet, rescaled, hencky)");
}

double default_length_weight(DistortionEnergy e) {
  return e == DistortionEnergy::Hencky ? 0.05 : 1.0;
}

Eigen::VectorXd feature_size_weights(const TriangleMesh& tm, const FeatureSizeOptions& options) {
  CUTFLOW_CHECK(options.r_epsilon > 0 && options.smoothing >= 0, "feature size: bad options");
  // Pointwise curvature is noisy, so r⁰ is smoothed by one backward-Euler heat step.
  const Eigen::VectorXd K = vertex_gaussian_curvature(tm);
  const Eigen::VectorXd r0 = (K.array().abs() + 1.0 / options.r_epsilon).rsqrt().matrix();
  const SparseMatrix W = vertex_mass_matrix(tm);
  Eigen::VectorXd r = r0;
  if (options.smoothing > 0) {
    PositiveDefiniteSolver solver;
    solver.set_context("feature size smoothing");
    solver.compute(SparseMatrix(W + options.smoothing * cotan_laplacian(tm)));
    r = solver.solve(Eigen::VectorXd(W * r0));
  }
  Eigen::VectorXd a = r.array().cube().matrix();
  const Eigen::VectorXd area = W.diagonal();
  const double mean = area.dot(a) / area.sum();
  CUTFLOW_CHECK(mean > 0 && std::isfinite(mean), "feature size: degenerate rescaling");
  return a / mean;
}

Eigen::VectorXd interpolate_to_cut(const CutMesh& cut, const Eigen::VectorXd& parent_values) {
  const int n0 = cut.num_parent_vertices;
  Eigen::VectorXd out(cut.tm.num_vertices());
  out.head(n0) = parent_values.head(n0);
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    out[n0 + k] = (1 - t) * parent_values[a] + t * parent_values[b];
  }
  return out;
}

Eigen::VectorXd weighted_dirichlet_energy(const CutMesh& cut, const Eigen::VectorXd& u,
                                          const Eigen::VectorXd& a_cut) {
  return weighted_dirichlet_energy(cut, corner_cotans(cut.tm), u, a_cut);
}

Eigen::VectorXd weighted_dirichlet_energy(const CutMesh& cut, const Eigen::MatrixX3d& cot,
                                          const Eigen::VectorXd& u, const Eigen::VectorXd& a_cut) {
  CUTFLOW_CHECK(cot.rows() == cut.tm.num_faces(),
                "weighted energy: cotangents do not match the cut");
  int sides = 0;
  for (int s : cut.face_side) sides = std::max(sides, s + 1);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(sides);
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = cut.tm.F(f, (c + 1) % 3), j = cut.tm.F(f, (c + 2) % 3);
      const double d = u[i] - u[j];
      e[cut.face_side[f]] += 0.5 * cot(f, c) * 0.5 * (a_cut[i] + a_cut[j]) * d * d;
    }
  return e;
}

Eigen::VectorXd distortion_shape_gradient(DistortionEnergy energy, const CutMesh& cut,
                                          const YamabeResult& yamabe, const DirichletSolver& solver,
                                          const Eigen::VectorXd& a_cut,
                                          const std::array<double, 2>& side_weight) {
  const int m = cut.num_crossings(), n0 = cut.num_parent_vertices, n = cut.tm.num_vertices();
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  const Eigen::VectorXd& u = yamabe.u;
  const Eigen::MatrixX3d& cot = yamabe.faces.cotan;
  CUTFLOW_CHECK(cot.rows() == cut.tm.num_faces() && yamabe.faces.area.size() == cut.tm.num_faces(),
                "shape gradient: the Yamabe result does not belong to this cut");

  // Adjoint p and its Neumann data q per side (not needed for the self-adjoint Dirichlet case).
  std::array<Eigen::VectorXd, 2> q;
  if (energy == DistortionEnergy::RescaledDirichlet) {
    const Eigen::VectorXd La_u = weighted_laplacian_times(cut.tm, cot, a_cut, u);
    const Eigen::VectorXd p = solver.solve(-2.0 * La_u, Eigen::VectorXd::Zero(n)).col(0);
    q = side_stiffness_at_cut(cut, cot, p);
    const std::array<Eigen::VectorXd, 2> La_u_side = side_stiffness_at_cut(cut, cot, u, a_cut);
    for (int s = 0; s < 2; ++s)
      for (int k = 0; k < m; ++k)
        q[s][k] += 2.0 * La_u_side[s][k] - 2.0 * a_cut[n0 + k] * yamabe.v[s][k];
  } else if (energy == DistortionEnergy::Hencky) {
    const Eigen::VectorXd mass = vertex_dual_areas(cut.tm, yamabe.faces);
    const Eigen::VectorXd source = -2.0 * mass.cwiseProduct(u);
    const Eigen::VectorXd p = solver.solve(source, Eigen::VectorXd::Zero(n)).col(0);
    q = side_stiffness_at_cut(cut, cot, p);  // + 2 A_k u_k, which is 0 on the cut
  }

  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < m; ++k) {
    if (!(ell[k] > 0)) continue;  // an isolated crossing (the cut touching a boundary corner)
    double G[2] = {0, 0};
    for (int s = 0; s < 2; ++s) {
      const double du = yamabe.v[s][k] / ell[k];
      switch (energy) {
        case DistortionEnergy::Dirichlet:
          G[s] = du * du;
          break;
        case DistortionEnergy::RescaledDirichlet:
          G[s] = -a_cut[n0 + k] * du * du - du * q[s][k] / ell[k];
          break;
        case DistortionEnergy::Hencky:
          G[s] = -du * q[s][k] / ell[k];
          break;
      }
    }
    sigma[k] = side_weight[0] * G[0] - side_weight[1] * G[1];
  }
  if (!sigma.allFinite()) throw SolverError("shape gradient: non-finite values on the cut");
  return sigma;
}

}  // namespace cutflow
