#include "cutflow/geometry/operators.h"

#include "cutflow/core/errors.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace cutflow {

namespace {

// A face is degenerate when twice its area is below this fraction of its longest edge squared,
// i.e. its smallest altitude is ~1e-14 of its longest edge: that is the rounding noise of the
// cross product of double coordinates, so no meaningful angle or cotangent exists.
constexpr double kDegenerateRelativeArea = 1e-14;

// Always-on validation at the boundary of the layer: indices in range and finite coordinates,
// so that no NaN can be produced below.
void check_mesh(const TriangleMesh& tm, const char* where) {
  CUTFLOW_CHECK(tm.V.allFinite(), std::string(where) + ": vertex positions contain NaN or inf");
  check_face_indices(tm, where);
}

// Everything the operators need about one face, computed once from the positions so that areas,
// angles and cotangents agree on which faces are degenerate.
struct FaceGeometry {
  std::array<double, 3> length{};  // opposite corner k
  std::array<double, 3> angle{};   // at corner k
  std::array<double, 3> cotan{};   // at corner k (zero on degenerate faces)
  double area = 0;
  bool is_degenerate = false;
};

// Kahan's stable Heron formula: sort a ≥ b ≥ c; the parenthesisation must not be changed.
double heron_area(double a, double b, double c) {
  if (a < b) std::swap(a, b);
  if (a < c) std::swap(a, c);
  if (b < c) std::swap(b, c);
  const double p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
  return p > 0 ? 0.25 * std::sqrt(p) : 0.0;
}

FaceGeometry face_geometry(const TriangleMesh& tm, int f, bool with_angles = true) {
  FaceGeometry g;
  const std::array<Eigen::Vector3d, 3> p = {tm.V.row(tm.F(f, 0)).transpose(),
                                            tm.V.row(tm.F(f, 1)).transpose(),
                                            tm.V.row(tm.F(f, 2)).transpose()};
  for (int k = 0; k < 3; ++k) g.length[k] = (p[(k + 2) % 3] - p[(k + 1) % 3]).norm();
  const double lmax = std::max({g.length[0], g.length[1], g.length[2]});
  const double cross = (p[1] - p[0]).cross(p[2] - p[0]).norm();  // = 2·area
  g.is_degenerate = !(lmax > 0) || cross <= kDegenerateRelativeArea * lmax * lmax;
  if (g.is_degenerate) {
    // The widest corner (opposite the longest edge) gets π, the others 0: the limit of a
    // flattening triangle, and it keeps every face's angle sum at π (Gauss–Bonnet).
    const int widest =
        static_cast<int>(std::max_element(g.length.begin(), g.length.end()) - g.length.begin());
    g.angle[widest] = M_PI;
    return g;  // area and cotangents stay 0: the face contributes nothing
  }
  g.area = heron_area(g.length[0], g.length[1], g.length[2]);
  double cmax = 0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
    const double s = e1.cross(e2).norm(), c = e1.dot(e2);
    // atan2(|e1×e2|, e1·e2) is accurate for angles near 0 and near π, where acos is not. It is
    // the expensive part, so the per-iteration operators (cotans, areas) skip it.
    if (with_angles) g.angle[k] = std::atan2(s, c);
    g.cotan[k] = c / s;  // s > 0: the face is not degenerate
    cmax = std::max(cmax, std::abs(g.cotan[k]));
  }
  if (!(g.area > 0)) g.area = 0.5 * cross;  // Heron can round to 0 for slivers; cross cannot
  // Clamp by scaling all three cotangents together: c0c1 + c1c2 + c2c0 ≥ 0 is what makes the
  // face's stiffness matrix PSD, and a common scale keeps it, where independent clamping of a
  // cap triangle's (−big, +big, +big) could break it.
  if (cmax > kMaxCotan) {
    const double s = kMaxCotan / cmax;
    for (double& c : g.cotan) c *= s;
  }
  return g;
}

// Shared assembly of L and L_a from per-face cotangents; `a` may be null (unit weights).
SparseMatrix assemble_laplacian(const TriangleMesh& tm, const Eigen::MatrixX3d& cot,
                                const Eigen::VectorXd* a) {
  const int nv = tm.num_vertices();
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<size_t>(tm.num_faces()) * 12);
  for (int f = 0; f < tm.num_faces(); ++f) {
    // A degenerate face has three zero cotangents (no real triangle has): it adds nothing, not
    // even structural zeros.
    if (cot(f, 0) == 0.0 && cot(f, 1) == 0.0 && cot(f, 2) == 0.0) continue;
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, (k + 1) % 3), j = tm.F(f, (k + 2) % 3);
      double w = 0.5 * cot(f, k);
      if (a) w *= 0.5 * ((*a)[i] + (*a)[j]);
      triplets.emplace_back(i, j, -w);
      triplets.emplace_back(j, i, -w);
      triplets.emplace_back(i, i, w);
      triplets.emplace_back(j, j, w);
    }
  }
  SparseMatrix L(nv, nv);
  L.setFromTriplets(triplets.begin(), triplets.end());
  return L;
}

void check_face_operators(const TriangleMesh& tm, const FaceOperators& faces, const char* where) {
  CUTFLOW_CHECK(faces.cotan.rows() == tm.num_faces() && faces.area.size() == tm.num_faces(),
                std::string(where) + ": face operators do not match the mesh (" +
                    std::to_string(faces.cotan.rows()) + " rows for " +
                    std::to_string(tm.num_faces()) + " faces)");
}

}  // namespace

// === per-face quantities ======================================================================

Eigen::MatrixX3d face_edge_lengths(const TriangleMesh& tm) {
  check_mesh(tm, "face_edge_lengths");
  Eigen::MatrixX3d out(tm.num_faces(), 3);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      out(f, k) = (tm.V.row(tm.F(f, (k + 2) % 3)) - tm.V.row(tm.F(f, (k + 1) % 3))).norm();
  return out;
}

Eigen::MatrixX3d corner_angles(const TriangleMesh& tm) {
  check_mesh(tm, "corner_angles");
  Eigen::MatrixX3d out(tm.num_faces(), 3);
  for (int f = 0; f < tm.num_faces(); ++f) {
    const FaceGeometry g = face_geometry(tm, f);
    for (int k = 0; k < 3; ++k) out(f, k) = g.angle[k];
  }
  return out;
}

Eigen::VectorXd face_areas(const TriangleMesh& tm) {
  check_mesh(tm, "face_areas");
  Eigen::VectorXd out(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) out[f] = face_geometry(tm, f, false).area;
  return out;
}

Eigen::MatrixX3d corner_cotans(const TriangleMesh& tm) { return face_operators(tm).cotan; }

FaceOperators face_operators(const TriangleMesh& tm) {
  check_mesh(tm, "face_operators");
  FaceOperators out;
  out.cotan.resize(tm.num_faces(), 3);
  out.area.resize(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    const FaceGeometry g = face_geometry(tm, f, /*with_angles=*/false);
    for (int k = 0; k < 3; ++k) out.cotan(f, k) = g.cotan[k];
    out.area[f] = g.area;
  }
  return out;
}

FaceOperators refined_face_operators(const TriangleMesh& refined,
                                     const std::vector<int>& face_parent,
                                     const Eigen::MatrixX3i& parent_F,
                                     const FaceOperators& parent_faces) {
  check_mesh(refined, "refined_face_operators");
  CUTFLOW_CHECK(
      parent_faces.cotan.rows() == parent_F.rows() && parent_faces.area.size() == parent_F.rows(),
      "refined_face_operators: parent face operators do not match the parent faces");
  CUTFLOW_CHECK(static_cast<int>(face_parent.size()) == refined.num_faces(),
                "refined_face_operators: face_parent has the wrong size");
  FaceOperators out;
  out.cotan.resize(refined.num_faces(), 3);
  out.area.resize(refined.num_faces());
  for (int f = 0; f < refined.num_faces(); ++f) {
    const int p = face_parent[f];
    CUTFLOW_CHECK(p >= 0 && p < parent_F.rows(),
                  "refined_face_operators: parent face index out of range");
    if (refined.F.row(f) == parent_F.row(p)) {  // a copied face: same corners, same positions
      out.cotan.row(f) = parent_faces.cotan.row(p);
      out.area[f] = parent_faces.area[p];
      continue;
    }
    const FaceGeometry g = face_geometry(refined, f, /*with_angles=*/false);
    for (int k = 0; k < 3; ++k) out.cotan(f, k) = g.cotan[k];
    out.area[f] = g.area;
  }
  return out;
}

double face_aspect_ratio(const TriangleMesh& tm, int f) {
  const FaceGeometry g = face_geometry(tm, f, /*with_angles=*/false);
  const double lmax = std::max({g.length[0], g.length[1], g.length[2]});
  // longest edge / shortest altitude = lmax / (2A / lmax)
  const double r = g.is_degenerate ? kMaxCotan : lmax * lmax / (2.0 * g.area);
  return std::min(r, kMaxCotan);
}

Eigen::VectorXd face_aspect_ratios(const TriangleMesh& tm) {
  check_mesh(tm, "face_aspect_ratios");
  Eigen::VectorXd out(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) out[f] = face_aspect_ratio(tm, f);
  return out;
}

// === per-vertex quantities and matrices =======================================================

Eigen::VectorXd vertex_dual_areas(const TriangleMesh& tm) {
  const Eigen::VectorXd A = face_areas(tm);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) out[tm.F(f, k)] += A[f] / 3.0;
  return out;
}

SparseMatrix cotan_laplacian(const TriangleMesh& tm) {
  check_mesh(tm, "cotan_laplacian");
  return assemble_laplacian(tm, corner_cotans(tm), nullptr);
}

SparseMatrix cotan_laplacian(const TriangleMesh& tm, const FaceOperators& faces) {
  check_mesh(tm, "cotan_laplacian");
  check_face_operators(tm, faces, "cotan_laplacian");
  return assemble_laplacian(tm, faces.cotan, nullptr);
}

SparseMatrix cotan_laplacian(const TriangleMesh& tm, const Eigen::VectorXd& a) {
  check_mesh(tm, "cotan_laplacian");
  CUTFLOW_CHECK(a.size() == tm.num_vertices(),
                "cotan_laplacian: weight vector has " + std::to_string(a.size()) +
                    " entries, mesh has " + std::to_string(tm.num_vertices()) + " vertices");
  CUTFLOW_CHECK(a.allFinite() && (a.size() == 0 || a.minCoeff() >= 0),
                "cotan_laplacian: weights must be finite and non-negative");
  return assemble_laplacian(tm, corner_cotans(tm), &a);
}

Eigen::VectorXd weighted_laplacian_times(const TriangleMesh& tm, const Eigen::MatrixX3d& cot,
                                         const Eigen::VectorXd& a, const Eigen::VectorXd& x) {
  CUTFLOW_CHECK(cot.rows() == tm.num_faces() && a.size() == tm.num_vertices() &&
                    x.size() == tm.num_vertices(),
                "weighted_laplacian_times: sizes do not match the mesh");
  Eigen::VectorXd out = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, (k + 1) % 3), j = tm.F(f, (k + 2) % 3);
      const double w = 0.5 * cot(f, k) * 0.5 * (a[i] + a[j]) * (x[i] - x[j]);
      out[i] += w;
      out[j] -= w;
    }
  return out;
}

Eigen::VectorXd vertex_dual_areas(const TriangleMesh& tm, const FaceOperators& faces) {
  check_face_operators(tm, faces, "vertex_dual_areas");
  Eigen::VectorXd out = Eigen::VectorXd::Zero(tm.num_vertices());
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) out[tm.F(f, k)] += faces.area[f] / 3.0;
  return out;
}

SparseMatrix vertex_mass_matrix(const TriangleMesh& tm) {
  const Eigen::VectorXd A = vertex_dual_areas(tm);
  SparseMatrix M(tm.num_vertices(), tm.num_vertices());
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<size_t>(A.size()));
  for (int i = 0; i < A.size(); ++i) triplets.emplace_back(i, i, A[i]);
  M.setFromTriplets(triplets.begin(), triplets.end());
  return M;
}

SparseMatrix face_mass_matrix(const TriangleMesh& tm) {
  const Eigen::VectorXd A = face_areas(tm);
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<size_t>(tm.num_faces()) * 3);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) triplets.emplace_back(tm.F(f, k), f, A[f] / 3.0);
  SparseMatrix W(tm.num_vertices(), tm.num_faces());
  W.setFromTriplets(triplets.begin(), triplets.end());  // sums a face listing a vertex twice
  return W;
}

double mean_edge_length(const TriangleMesh& tm) {
  check_mesh(tm, "mean_edge_length");
  // Each undirected edge once: sort (key, length) pairs and keep the first of each key.
  std::vector<std::pair<std::uint64_t, double>> edges;
  edges.reserve(static_cast<size_t>(tm.num_faces()) * 3);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(tm.F(f, (k + 1) % 3));
      const auto b = static_cast<std::uint32_t>(tm.F(f, (k + 2) % 3));
      if (a == b) continue;
      const double len = (tm.V.row(a) - tm.V.row(b)).norm();
      edges.emplace_back((static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b), len);
    }
  if (edges.empty()) return 0.0;
  std::sort(edges.begin(), edges.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  double sum = 0;
  long count = 0;
  for (size_t i = 0; i < edges.size(); ++i)
    if (i == 0 || edges[i].first != edges[i - 1].first) {
      sum += edges[i].second;
      ++count;
    }
  return sum / static_cast<double>(count);
}

}  // namespace cutflow
