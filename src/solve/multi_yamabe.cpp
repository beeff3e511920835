#include "cutflow/solve/multi_yamabe.h"

#include "cutflow/core/errors.h"

#include <string>

namespace cutflow {

MultiYamabeResult solve_multi_yamabe(const MultiCutMesh& cut,
                                     const Eigen::VectorXd& parent_face_curvature,
                                     DirichletSolver& solver, const YamabeParent& parent) {
  const TriangleMesh& tm = cut.tm;
  const int n = tm.num_vertices(), n0 = cut.num_parent_vertices, N = cut.num_regions;
  MultiYamabeResult result;

  // Dirichlet set: every cut vertex and the mesh boundary; the patches decouple because u_B = 0,
  // so one factorization of L_II solves them all. A component reaching neither is pinned.
  result.fixed =
      yamabe_dirichlet_set(tm, n0, cut.face_parent, parent, &result.uncut_closed_components);
  result.faces = refined_face_operators(tm, cut.face_parent, parent.F, parent.faces);

  const Eigen::VectorXd& areas = result.faces.area;
  Eigen::VectorXd face_k(tm.num_faces());  // integrated curvature per sub-face (Sec. 5.2)
  for (int f = 0; f < tm.num_faces(); ++f)
    face_k[f] = parent_face_curvature[cut.face_parent[f]] * areas[f];
  Eigen::VectorXd source = Eigen::VectorXd::Zero(n);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) source[tm.F(f, c)] += face_k[f] / 3.0;

  solver.factor(tm, result.faces, result.fixed, "multi-region yamabe", &cut.face_parent);
  result.u = solver.solve(-source, Eigen::VectorXd::Zero(n)).col(0);

  // v_{c,k} = (L^k u)_c + (W_F^k K)_c and the energies, face by face.
  result.v = Eigen::MatrixXd::Zero(cut.num_cut_vertices(), N);
  result.dirichlet_energy = Eigen::VectorXd::Zero(N);
  result.hencky_energy = Eigen::VectorXd::Zero(N);
  const Eigen::MatrixX3d& cot = result.faces.cotan;
  const auto& u = result.u;
  for (int f = 0; f < tm.num_faces(); ++f) {
    const int r = cut.face_region[f];
    double e = 0, h = 0;
    for (int c = 0; c < 3; ++c) {
      const int i = tm.F(f, c), j = tm.F(f, (c + 1) % 3), k = tm.F(f, (c + 2) % 3);
      if (i >= n0) {
        const double wij = 0.5 * cot(f, (c + 2) % 3), wik = 0.5 * cot(f, (c + 1) % 3);
        result.v(i - n0, r) += wij * (u[i] - u[j]) + wik * (u[i] - u[k]) + face_k[f] / 3.0;
      }
      const double d = u[j] - u[k];  // edge opposite corner c
      e += 0.5 * cot(f, c) * d * d;
      h += areas[f] / 3.0 * u[i] * u[i];
    }
    result.dirichlet_energy[r] += e;
    result.hencky_energy[r] += h;
  }
  if (!result.dirichlet_energy.allFinite() || !result.v.allFinite())
    throw SolverError("multi-region yamabe: non-finite scale factor or normal derivative (" +
                      std::to_string(n) + " vertices)");
  return result;
}

}  // namespace cutflow
