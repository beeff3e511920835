#include "cutflow/flatten/flatten_disk.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <Eigen/Dense>
#include <cmath>

namespace cutflow {

std::string to_string(FlattenMethod m) { return m == FlattenMethod::Tutte ? "tutte" : "harmonic"; }

Eigen::VectorXd signed_uv_areas(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::VectorXd a(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::RowVector2d e1 = uv.row(tm.F(f, 1)) - uv.row(tm.F(f, 0));
    const Eigen::RowVector2d e2 = uv.row(tm.F(f, 2)) - uv.row(tm.F(f, 0));
    a[f] = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
  }
  return a;
}

namespace {

int count_flips(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  const Eigen::VectorXd a = signed_uv_areas(tm, uv);
  return static_cast<int>((a.array() <= 0).count());
}

// Graph Laplacian with unit weights (PSD): the Tutte embedding's operator.
SparseMatrix uniform_laplacian(const TriangleMesh& tm) {
  std::vector<Triplet> t;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, k), j = tm.F(f, (k + 1) % 3);
      // Each interior edge is seen from two faces, so 0.5 per face side gives weight 1.
      t.emplace_back(i, j, -0.5);
      t.emplace_back(j, i, -0.5);
      t.emplace_back(i, i, 0.5);
      t.emplace_back(j, j, 0.5);
    }
  SparseMatrix L(tm.num_vertices(), tm.num_vertices());
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

}  // namespace

FlattenDiskResult flatten_disk(const TriangleMesh& disk, const FlattenDiskOptions& options) {
  const int n = disk.num_vertices();
  const std::vector<std::vector<int>> loops = boundary_loops(disk);
  const int chi = euler_characteristic(disk);
  if (loops.size() != 1 || chi != 1)
    throw TopologyError("flatten_disk: not a disk (χ = " + std::to_string(chi) + ", " +
                        std::to_string(loops.size()) + " boundary loops, " +
                        std::to_string(disk.num_faces()) + " faces)");
  FlattenDiskResult r;
  r.boundary = loops[0];
  const std::vector<int>& b = r.boundary;
  const int nb = static_cast<int>(b.size());
  std::vector<char> fixed(n, 0);
  for (int v : b) fixed[v] = 1;

  // (1) Yamabe on the disk: L_II u_I = −(W_F K)_I, u_B = 0 (L PSD, K integrated per face).
  const SparseMatrix L = cotan_laplacian(disk);
  const Eigen::VectorXd face_k = face_gaussian_curvature(disk);
  Eigen::VectorXd source = Eigen::VectorXd::Zero(n);
  for (int f = 0; f < disk.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) source[disk.F(f, k)] += face_k[f] / 3.0;
  DirichletSolver solver;
  solver.factor(L, fixed, "flatten_disk");
  r.u = solver.solve(-source, Eigen::VectorXd::Zero(n)).col(0);

  // (2)–(3) Integrated outward normal derivative v = L u + W_F K on the boundary (yamabe.cpp's
  // integration by parts) and the target exterior angles κ̃ = (π − Θ) + v.
  const Eigen::VectorXd Lu = L * r.u;
  const Eigen::VectorXd theta = vertex_angle_sums(disk);
  r.target_angles.resize(nb);
  for (int i = 0; i < nb; ++i) r.target_angles[i] = M_PI - theta[b[i]] + Lu[b[i]] + source[b[i]];

  // (4) Boundary polygon: edge i runs b[i] → b[i+1]; the tangent turns by κ̃_i at b[i].
  Eigen::VectorXd ell(nb);
  Eigen::MatrixX2d T(nb, 2);
  double phi = 0;
  for (int i = 0; i < nb; ++i) {
    if (i > 0) phi += r.target_angles[i];
    T.row(i) << std::cos(phi), std::sin(phi);
    ell[i] = (disk.V.row(b[(i + 1) % nb]) - disk.V.row(b[i])).norm();
  }
  // Closure with the least change Σ (ℓ̃ − ℓ)²/ℓ subject to Σ ℓ̃ T = 0 (BFF): ℓ̃_i = ℓ_i(1 − T_i·λ)
  // with (Σ ℓ T Tᵀ) λ = Σ ℓ T.
  const Eigen::Vector2d gap = T.transpose() * ell;
  r.closure_error = gap.norm();
  Eigen::Matrix2d M = T.transpose() * ell.asDiagonal() * T;
  const Eigen::Vector2d lambda = M.fullPivLu().solve(gap);
  Eigen::VectorXd ell_new = ell;
  if (lambda.allFinite())
    for (int i = 0; i < nb; ++i) ell_new[i] = ell[i] * (1.0 - T.row(i).dot(lambda));
  else
    r.warnings.push_back("boundary closure system is singular; polygon left open");
  for (int i = 0; i < nb; ++i) {
    if (ell[i] > 0) r.max_length_change = std::max(r.max_length_change, std::abs(ell_new[i] / ell[i] - 1));
    if (ell_new[i] <= 0) {
      r.warnings.push_back("closing the boundary made an edge length non-positive");
      break;
    }
  }
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 2);
  Eigen::RowVector2d p(0, 0);
  for (int i = 0; i < nb; ++i) {
    g.row(b[i]) = p;
    p += ell_new[i] * T.row(i);
  }

  // (5) Interior: cotan-harmonic extension of both coordinates (reuses the Yamabe factorization).
  r.uv = solver.solve(Eigen::MatrixXd::Zero(n, 2), g);
  r.flipped_triangles = count_flips(disk, r.uv);
  if (r.flipped_triangles > 0 && options.tutte_fallback) {
    bool convex = true;  // every turn counter-clockwise (collinear allowed)
    for (int i = 0; i < nb && convex; ++i) {
      const Eigen::RowVector2d e0 = g.row(b[i]) - g.row(b[(i + nb - 1) % nb]);
      const Eigen::RowVector2d e1 = g.row(b[(i + 1) % nb]) - g.row(b[i]);
      convex = e0.x() * e1.y() - e0.y() * e1.x() >= -1e-12 * e0.norm() * e1.norm();
    }
    if (convex) {
      DirichletSolver tutte;
      tutte.factor(uniform_laplacian(disk), fixed, "flatten_disk (Tutte fallback)");
      const Eigen::MatrixX2d uv_t = tutte.solve(Eigen::MatrixXd::Zero(n, 2), g);
      const int flips_t = count_flips(disk, uv_t);
      r.warnings.push_back("harmonic map flipped " + std::to_string(r.flipped_triangles) +
                           " triangles; Tutte fallback flips " + std::to_string(flips_t));
      if (flips_t < r.flipped_triangles) {
        r.uv = uv_t;
        r.flipped_triangles = flips_t;
        r.method = FlattenMethod::Tutte;
      }
    } else {
      r.warnings.push_back("harmonic map flipped " + std::to_string(r.flipped_triangles) +
                           " triangles; boundary not convex, no Tutte fallback");
    }
  }
  if (!r.uv.allFinite() || !r.u.allFinite())
    throw SolverError("flatten_disk: non-finite UV (" + std::to_string(n) + " vertices)");
  return r;
}

}  // namespace cutflow
