#include "cutflow/flow/smooth_along_cut.h"

#include "cutflow/geometry/operators.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <array>

namespace cutflow {

std::vector<char> sliver_cut_vertices(const TriangleMesh& tm, int num_parent_vertices, int count,
                                      double max_aspect) {
  std::vector<char> sliver(count, 0);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const bool at_cut = tm.F(f, 0) >= num_parent_vertices || tm.F(f, 1) >= num_parent_vertices ||
                        tm.F(f, 2) >= num_parent_vertices;
    if (!at_cut || !(face_aspect_ratio(tm, f) > max_aspect)) continue;  // only faces at the cut
    for (int c = 0; c < 3; ++c)
      if (tm.F(f, c) >= num_parent_vertices) sliver[tm.F(f, c) - num_parent_vertices] = 1;
  }
  return sliver;
}

Eigen::MatrixXd smooth_sliver_values(const MultiCutMesh& cut, const Eigen::MatrixXd& sigma,
                                     double max_aspect) {
  // Neumann data next to a sliver sub-triangle is unreliable; its neighbours along the cut are not.
  const int m = cut.num_cut_vertices(), n0 = cut.num_parent_vertices;
  const std::vector<char> sliver = sliver_cut_vertices(cut.tm, n0, m, max_aspect);
  std::vector<std::vector<int>> nbr(m);
  for (const auto& s : cut.segments) {
    nbr[s[0] - n0].push_back(s[1] - n0);
    nbr[s[1] - n0].push_back(s[0] - n0);
  }
  Eigen::MatrixXd out = sigma;
  for (int c = 0; c < m; ++c) {
    if (!sliver[c]) continue;
    for (int k : cut.cut_vertex_regions(c)) {
      double sum = 0;
      int count = 0;
      for (int j : nbr[c]) {
        const auto R = cut.cut_vertex_regions(j);
        if (std::find(R.begin(), R.end(), k) != R.end()) sum += sigma(j, k), ++count;
      }
      if (count > 0) out(c, k) = sum / count;
    }
  }
  return out;
}

}  // namespace cutflow

namespace cutflow {

Eigen::MatrixXd sobolev_smooth_along_cut(
    const TriangleMesh& tm, int num_parent_vertices,
    const std::vector<std::array<int, 2>>& segments, const Eigen::MatrixXd& values,
    const Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic>& active, double s) {
  const int m = static_cast<int>(values.rows()), n0 = num_parent_vertices;
  if (!(s > 0) || m == 0) return values;
  Eigen::MatrixXd out = values;
  for (Eigen::Index k = 0; k < values.cols(); ++k) {
    std::vector<Eigen::Triplet<double>> t;
    Eigen::VectorXd mass = Eigen::VectorXd::Zero(m);
    for (const auto& seg : segments) {
      const int a = seg[0] - n0, b = seg[1] - n0;
      if (a < 0 || b < 0 || a >= m || b >= m || a == b || !active(a, k) || !active(b, k)) continue;
      const double len = (tm.V.row(seg[0]) - tm.V.row(seg[1])).norm();
      mass[a] += 0.5 * len, mass[b] += 0.5 * len;
      if (!(len > 0)) continue;
      const double w = s * s / len;
      t.emplace_back(a, a, w), t.emplace_back(b, b, w);
      t.emplace_back(a, b, -w), t.emplace_back(b, a, -w);
    }
    // A cut vertex without a segment (or with zero-length ones only) keeps its value: unit mass
    // and no coupling.
    for (int c = 0; c < m; ++c) {
      if (!(mass[c] > 0)) mass[c] = 0;
      t.emplace_back(c, c, mass[c] > 0 ? mass[c] : 1.0);
    }
    SparseMatrix A(m, m);
    A.setFromTriplets(t.begin(), t.end());
    Eigen::VectorXd rhs(m);
    for (int c = 0; c < m; ++c) rhs[c] = (mass[c] > 0 ? mass[c] : 1.0) * values(c, k);
    Eigen::SimplicialLDLT<SparseMatrix> ldlt(A);
    if (ldlt.info() != Eigen::Success) continue;  // keep the raw values (never observed)
    const Eigen::VectorXd x = ldlt.solve(rhs);
    if (!x.allFinite()) continue;
    for (int c = 0; c < m; ++c)
      if (active(c, k)) out(c, k) = x[c];
  }
  return out;
}

}  // namespace cutflow

namespace cutflow {

Eigen::MatrixXd cut_length_gradient_density(const MultiCutMesh& cut, const TriangleMesh& parent) {
  const int m = cut.num_cut_vertices(), N = cut.num_regions, n0 = cut.num_parent_vertices;
  std::vector<Eigen::Vector3d> normal(static_cast<size_t>(m) * N, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> grad(normal);
  for (size_t s = 0; s < cut.segments.size(); ++s) {
    const int p = cut.segments[s][0], q = cut.segments[s][1];
    const Eigen::Vector3d xp = cut.tm.V.row(p).transpose(), xq = cut.tm.V.row(q).transpose();
    const double len = (xq - xp).norm();
    const int f = cut.segment_face[s];
    const Eigen::Vector3d a = parent.V.row(parent.F(f, 0)).transpose();
    const Eigen::Vector3d b = parent.V.row(parent.F(f, 1)).transpose();
    const Eigen::Vector3d c = parent.V.row(parent.F(f, 2)).transpose();
    Eigen::Vector3d nf = (b - a).cross(c - a);
    if (!(len > 0) || !(nf.norm() > 0)) continue;
    nf.normalize();
    const Eigen::Vector3d left = nf.cross(xq - xp) / len;  // unit, towards the left region
    const int L = cut.segment_regions[s][0], R = cut.segment_regions[s][1];
    for (int e = 0; e < 2; ++e) {
      const int v = e == 0 ? p : q;
      const Eigen::Vector3d g = (e == 0 ? xp - xq : xq - xp) / len;  // ∂|s|/∂x_v
      const size_t iL = static_cast<size_t>(v - n0) * N + L,
                   iR = static_cast<size_t>(v - n0) * N + R;
      normal[iL] += left, normal[iR] -= left;
      grad[iL] += g, grad[iR] += g;
    }
  }
  const Eigen::MatrixXd ell = cut_vertex_region_dual_lengths(cut);
  Eigen::MatrixXd lambda = Eigen::MatrixXd::Zero(m, N);
  for (int c = 0; c < m; ++c)
    for (int k = 0; k < N; ++k) {
      const size_t i = static_cast<size_t>(c) * N + k;
      if (ell(c, k) > 0 && normal[i].norm() > 0)
        lambda(c, k) = grad[i].dot(normal[i].normalized()) / ell(c, k);
    }
  return lambda;
}

double cut_inner_product(const Eigen::MatrixXd& ell, const Eigen::MatrixXd& a,
                         const Eigen::MatrixXd& b) {
  return 0.5 * (ell.array() * a.array() * b.array()).sum();
}

}  // namespace cutflow
