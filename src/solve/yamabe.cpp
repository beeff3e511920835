#include "cutflow/solve/yamabe.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"

#include <cmath>

namespace cutflow {

// Derivation of the signs. With the PSD convention Δ = −∇·∇ the Yamabe equation Δu = −K reads
// ∇·∇u = K. Testing with a hat function w_i and integrating by parts over one side Ω_s:
//   ∫ ∇u·∇w_i = −∫ K w_i + ∮ (∂u/∂n) w_i ds,   n the outward normal of Ω_s.
// Discretely the left side is (L^s u)_i and ∫ K w_i = (W_F^s K)_i, hence
//   interior i:  (L u)_i = −(W_F K)_i            (the two sides decouple because u_B = 0)
//   cut vertex:  v_i^s := ∮ ∂u/∂n w_i = (L^s u)_i + (W_F^s K)_i.

Eigen::VectorXd cut_face_curvature(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature) {
  const Eigen::VectorXd areas = face_areas(cut.tm);
  Eigen::VectorXd k(cut.tm.num_faces());
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    k[f] = parent_face_curvature[cut.face_parent[f]] * areas[f];
  return k;
}

std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut, const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a) {
  const int n0 = cut.num_parent_vertices;
  std::array<Eigen::VectorXd, 2> out{Eigen::VectorXd::Zero(cut.num_crossings()),
                                     Eigen::VectorXd::Zero(cut.num_crossings())};
  const Eigen::MatrixX3d cot = corner_cotans(cut.tm);
  const auto& F = cut.tm.F;
  const bool weighted = a.size() > 0;
  for (int f = 0; f < cut.tm.num_faces(); ++f) {
    Eigen::VectorXd& row = out[cut.face_side[f]];
    for (int c = 0; c < 3; ++c) {
      const int i = F(f, c);
      if (i < n0) continue;
      // Row i of this face's stiffness matrix: Σ_j ½ cot θ_opp(ij) a_ij (x_i − x_j).
      const int j = F(f, (c + 1) % 3), k = F(f, (c + 2) % 3);
      double wij = 0.5 * cot(f, (c + 2) % 3), wik = 0.5 * cot(f, (c + 1) % 3);
      if (weighted) {
        wij *= 0.5 * (a[i] + a[j]);
        wik *= 0.5 * (a[i] + a[k]);
      }
      row[i - n0] += wij * (x[i] - x[j]) + wik * (x[i] - x[k]);
    }
  }
  return out;
}

std::array<Eigen::VectorXd, 2> cut_normal_derivatives(const CutMesh& cut, const Eigen::VectorXd& x,
                                                      const Eigen::VectorXd& face_source) {
  std::array<Eigen::VectorXd, 2> v = side_stiffness_at_cut(cut, x);
  const int n0 = cut.num_parent_vertices;
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c)
      if (cut.tm.F(f, c) >= n0) v[cut.face_side[f]][cut.tm.F(f, c) - n0] += face_source[f] / 3.0;
  return v;
}

std::vector<char> yamabe_dirichlet_set(const TriangleMesh& tm, int num_parent_vertices,
                                       int* uncut_closed_components) {
  const int n = tm.num_vertices();
  std::vector<char> fixed = boundary_vertex_flags(tm);
  for (int i = num_parent_vertices; i < n; ++i) fixed[i] = 1;
  int num_components = 0;
  const std::vector<int> comp = vertex_components(tm, &num_components);
  std::vector<char> comp_has_fixed(num_components, 0);
  for (int i = 0; i < n; ++i)
    if (fixed[i]) comp_has_fixed[comp[i]] = 1;
  int uncut = 0;
  for (int c = 0; c < num_components; ++c) uncut += !comp_has_fixed[c];
  if (uncut > 0)
    for (int i = 0; i < n; ++i)
      if (!comp_has_fixed[comp[i]]) fixed[i] = 1;
  if (uncut_closed_components) *uncut_closed_components = uncut;
  return fixed;
}

YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver) {
  const TriangleMesh& tm = cut.tm;
  const int n = tm.num_vertices();
  YamabeResult result;

  result.fixed = yamabe_dirichlet_set(tm, cut.num_parent_vertices, &result.uncut_closed_components);

  const Eigen::VectorXd face_k = cut_face_curvature(cut, parent_face_curvature);
  Eigen::VectorXd source = Eigen::VectorXd::Zero(n);  // (W_F K) per vertex
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) source[tm.F(f, c)] += face_k[f] / 3.0;

  solver.factor(cotan_laplacian(tm), result.fixed, "yamabe");
  result.u = solver.solve(-source, Eigen::VectorXd::Zero(n)).col(0);
  result.v = cut_normal_derivatives(cut, result.u, face_k);

  // Energies per side, face by face: ∫|∇u|² = Σ_edges ½cot (u_i − u_j)², ∫u² lumped per corner.
  const Eigen::MatrixX3d cot = corner_cotans(tm);
  const Eigen::VectorXd areas = face_areas(tm);
  for (int f = 0; f < tm.num_faces(); ++f) {
    double e = 0, h = 0;
    for (int c = 0; c < 3; ++c) {
      const int i = tm.F(f, (c + 1) % 3), j = tm.F(f, (c + 2) % 3);
      const double d = result.u[i] - result.u[j];
      e += 0.5 * cot(f, c) * d * d;
      h += areas[f] / 3.0 * result.u[tm.F(f, c)] * result.u[tm.F(f, c)];
    }
    result.dirichlet_energy[cut.face_side[f]] += e;
    result.hencky_energy[cut.face_side[f]] += h;
  }
  for (int s = 0; s < 2; ++s)
    if (!std::isfinite(result.dirichlet_energy[s]) || !result.v[s].allFinite())
      throw SolverError("yamabe: non-finite scale factor or normal derivative (" +
                        std::to_string(n) + " vertices)");
  return result;
}

}  // namespace cutflow
