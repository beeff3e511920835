#include "cutflow/solve/yamabe.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/operators.h"

#include <cmath>
#include <utility>

namespace cutflow {

// Derivation of the signs. With the PSD convention Δ = −∇·∇ the Yamabe equation Δu = −K reads
// ∇·∇u = K. Testing with a hat function w_i and integrating by parts over one side Ω_s:
//   ∫ ∇u·∇w_i = −∫ K w_i + ∮ (∂u/∂n) w_i ds,   n the outward normal of Ω_s.
// Discretely the left side is (L^s u)_i and ∫ K w_i = (W_F^s K)_i, hence
//   interior i:  (L u)_i = −(W_F K)_i            (the two sides decouple because u_B = 0)
//   cut vertex:  v_i^s := ∮ ∂u/∂n w_i = (L^s u)_i + (W_F^s K)_i.

std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut, const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a) {
  return side_stiffness_at_cut(cut, corner_cotans(cut.tm), x, a);
}

std::array<Eigen::VectorXd, 2> side_stiffness_at_cut(const CutMesh& cut,
                                                     const Eigen::MatrixX3d& cot,
                                                     const Eigen::VectorXd& x,
                                                     const Eigen::VectorXd& a) {
  const int n0 = cut.num_parent_vertices;
  std::array<Eigen::VectorXd, 2> out{Eigen::VectorXd::Zero(cut.num_crossings()),
                                     Eigen::VectorXd::Zero(cut.num_crossings())};
  CUTFLOW_CHECK(cot.rows() == cut.tm.num_faces(),
                "side stiffness: cotangents do not match the cut");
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

std::array<Eigen::VectorXd, 2> cut_normal_derivatives(const CutMesh& cut,
                                                      const Eigen::MatrixX3d& cot,
                                                      const Eigen::VectorXd& x,
                                                      const Eigen::VectorXd& face_source) {
  std::array<Eigen::VectorXd, 2> v = side_stiffness_at_cut(cut, cot, x);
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

YamabeParent::YamabeParent(const TriangleMesh& parent)
    : F(parent.F), faces(face_operators(parent)), boundary(boundary_vertex_flags(parent)) {
  component = vertex_components(parent, &num_components);  // num_components is declared last
}

std::vector<char> yamabe_dirichlet_set(const TriangleMesh& tm, int num_parent_vertices,
                                       const std::vector<int>& face_parent,
                                       const YamabeParent& parent, int* uncut_closed_components,
                                       bool fix_boundary) {
  const int n = tm.num_vertices(), n0 = num_parent_vertices;
  CUTFLOW_CHECK(static_cast<int>(parent.boundary.size()) == n0 && n >= n0 &&
                    static_cast<int>(face_parent.size()) == tm.num_faces(),
                "yamabe: the cut mesh does not refine the cached parent mesh");
  std::vector<char> fixed = fix_boundary ? parent.boundary : std::vector<char>(n0, 0);
  fixed.resize(n, 1);  // every cut vertex
  // The cut mesh has the parent's components; a component holds a Dirichlet vertex when one of
  // its parent vertices is on the boundary or one of its faces was split by the cut.
  std::vector<char> comp_has_fixed(parent.num_components, 0);
  for (int i = 0; i < n0; ++i)
    if (fixed[i]) comp_has_fixed[parent.component[i]] = 1;
  for (int f = 0; f < tm.num_faces(); ++f)
    if (tm.F(f, 0) >= n0 || tm.F(f, 1) >= n0 || tm.F(f, 2) >= n0)
      comp_has_fixed[parent.component[parent.F(face_parent[f], 0)]] = 1;
  int uncut = 0;
  for (int c = 0; c < parent.num_components; ++c) uncut += !comp_has_fixed[c];
  if (uncut > 0)
    for (int i = 0; i < n0; ++i)
      if (!comp_has_fixed[parent.component[i]]) fixed[i] = 1;
  if (uncut_closed_components) *uncut_closed_components = uncut;
  return fixed;
}

namespace {

// Both entry points: the Dirichlet set and the cut mesh's face operators are given.
YamabeResult solve_yamabe_with(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                               DirichletSolver& solver, YamabeResult result) {
  const TriangleMesh& tm = cut.tm;
  const int n = tm.num_vertices();
  const Eigen::MatrixX3d& cot = result.faces.cotan;
  const Eigen::VectorXd& areas = result.faces.area;

  Eigen::VectorXd face_k(tm.num_faces());  // integrated curvature per sub-face (Sec. 5.2)
  for (int f = 0; f < tm.num_faces(); ++f)
    face_k[f] = parent_face_curvature[cut.face_parent[f]] * areas[f];
  Eigen::VectorXd source = Eigen::VectorXd::Zero(n);  // (W_F K) per vertex
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) source[tm.F(f, c)] += face_k[f] / 3.0;

  solver.factor(tm, result.faces, result.fixed, "yamabe");
  result.u = solver.solve(-source, Eigen::VectorXd::Zero(n)).col(0);
  result.v = cut_normal_derivatives(cut, cot, result.u, face_k);

  // Energies per side, face by face: ∫|∇u|² = Σ_edges ½cot (u_i − u_j)², ∫u² lumped per corner.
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

}  // namespace

YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver) {
  YamabeResult result;
  result.fixed =
      yamabe_dirichlet_set(cut.tm, cut.num_parent_vertices, &result.uncut_closed_components);
  result.faces = face_operators(cut.tm);
  return solve_yamabe_with(cut, parent_face_curvature, solver, std::move(result));
}

YamabeResult solve_yamabe(const CutMesh& cut, const Eigen::VectorXd& parent_face_curvature,
                          DirichletSolver& solver, const YamabeParent& parent) {
  YamabeResult result;
  result.fixed = yamabe_dirichlet_set(cut.tm, cut.num_parent_vertices, cut.face_parent, parent,
                                      &result.uncut_closed_components);
  result.faces = refined_face_operators(cut.tm, cut.face_parent, parent.F, parent.faces);
  return solve_yamabe_with(cut, parent_face_curvature, solver, std::move(result));
}

}  // namespace cutflow
