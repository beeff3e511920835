#include <string>

#include "cutflow/core/errors.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "support/mesh_generators.h"

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include <Eigen/Dense>  // eigenvalues, cross products
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace cutflow;
using cutflow::test::flat_disk;
using cutflow::test::icosphere;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Signed volume enclosed by a closed mesh (positive when faces are oriented outward).
double signed_volume(const TriangleMesh& tm) {
  double vol = 0;
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::Vector3d a = tm.V.row(tm.F(f, 0)), b = tm.V.row(tm.F(f, 1)),
                          c = tm.V.row(tm.F(f, 2));
    vol += a.dot(b.cross(c)) / 6.0;
  }
  return vol;
}

// Boundary geodesic curvature Σ_boundary (π − Θ_i).
double boundary_turning(const TriangleMesh& tm) {
  const Eigen::VectorXd defects = vertex_angle_defects(tm);
  const std::vector<char> boundary = boundary_vertex_flags(tm);
  double sum = 0;
  for (int i = 0; i < tm.num_vertices(); ++i)
    if (boundary[i]) sum += defects[i];
  return sum;
}

// Checks discrete Gauss–Bonnet for face curvatures: Σ Θ_f = 2πχ − Σ_boundary (π − Θ_i).
void check_gauss_bonnet(const TriangleMesh& tm, const std::string& name) {
  CAPTURE(name);
  const Eigen::VectorXd Kf = face_gaussian_curvature(tm);
  REQUIRE(Kf.allFinite());
  const double lhs = Kf.sum();
  const double rhs = 2.0 * kPi * euler_characteristic(tm) - boundary_turning(tm);
  // The identity is exact in real arithmetic (it is a rearrangement of angle sums), so only
  // rounding remains: ~1e-16 per angle over #F faces. 1e-8 relative to the total absolute face
  // curvature (or 2π, whichever is larger, as χ may be 0) leaves a wide margin.
  const double scale = std::max(2.0 * kPi, Kf.cwiseAbs().sum());
  CHECK(std::abs(lhs - rhs) <= 1e-8 * scale);
  // Vertex angle defects satisfy the same theorem with the boundary term included.
  CHECK(std::abs(vertex_angle_defects(tm).sum() - 2.0 * kPi * euler_characteristic(tm)) <=
        1e-8 * scale);
}

// A small mesh with a zero-area face (three collinear vertices), a face with a repeated
// vertex, and a needle (a 1e-9 wide sliver), glued to a regular triangle fan.
TriangleMesh degenerate_mesh() {
  TriangleMesh tm;
  tm.V.resize(7, 3);
  tm.V << 0, 0, 0,   //
      1, 0, 0,       //
      0.5, 1, 0,     //
      2, 0, 0,       // collinear with 0 and 1: face (0,1,3) has zero area
      1.5, 1e-9, 0,  // needle apex: face (1,3,4) is a sliver
      0.5, 0.5, 1,   //
      3, 3, 3;
  tm.F.resize(6, 3);
  tm.F << 0, 1, 2,  //
      0, 1, 3,      // zero area (collinear)
      1, 3, 4,      // needle
      0, 2, 5,      //
      2, 2, 6,      // repeated vertex
      1, 4, 2;
  return tm;
}

// Minimum eigenvalue of a (small) symmetric sparse matrix, by dense eigen-decomposition.
double min_eigenvalue(const SparseMatrix& A) {
  const Eigen::MatrixXd D(A);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D);
  return es.eigenvalues().minCoeff();
}

}  // namespace

// === mesh generators ==========================================================================

TEST_CASE("mesh_generators: sizes, orientation and topology") {
  for (int level = 0; level <= 3; ++level) {
    const TriangleMesh s = icosphere(level);
    const int f = 20 * (1 << (2 * level));
    CHECK(s.num_faces() == f);
    CHECK(s.num_vertices() == f / 2 + 2);
    CHECK(euler_characteristic(s) == 2);
    CHECK(signed_volume(s) > 0);  // outward orientation
    // Vertices are on the unit sphere up to rounding of a normalisation (1e-15 ≪ 1e-12).
    CHECK((s.V.rowwise().norm().array() - 1.0).abs().maxCoeff() < 1e-12);
  }
  CHECK(icosphere(5).num_vertices() == 10242);

  for (int rings : {1, 2, 5}) {
    const TriangleMesh d = flat_disk(rings);
    CHECK(d.num_vertices() == 1 + 3 * rings * (rings + 1));
    CHECK(euler_characteristic(d) == 1);
    const std::vector<char> b = boundary_vertex_flags(d);
    int nb = 0;
    for (int i = 0; i < d.num_vertices(); ++i)
      if (b[i]) {
        ++nb;
        // "Exactly" on the unit circle: only the rounding of cos/sin (≤ a few ulp) remains.
        CHECK(std::abs(d.V.row(i).norm() - 1.0) < 1e-15);
      }
    CHECK(nb == 6 * rings);
    // Counter-clockwise in the z = 0 plane: every face normal points to +z.
    for (int f = 0; f < d.num_faces(); ++f) {
      const Eigen::Vector3d a = d.V.row(d.F(f, 0)), bb = d.V.row(d.F(f, 1)), c = d.V.row(d.F(f, 2));
      CHECK((bb - a).cross(c - a).z() > 0);
    }
  }
  // Nice triangles: aspect ratio stays bounded under refinement (equilateral is 1.155; the
  // ring construction stays below 2 — a bound that fails for slivers).
  CHECK(face_aspect_ratios(flat_disk(16)).maxCoeff() < 2.0);

  CHECK(euler_characteristic(test::tetrahedron()) == 2);
  CHECK(signed_volume(test::tetrahedron()) > 0);
  CHECK(signed_volume(test::octahedron()) > 0);
  CHECK(euler_characteristic(test::torus(2, 0.5, 12, 8)) == 0);
  CHECK(signed_volume(test::torus(2, 0.5, 12, 8)) > 0);
  CHECK(euler_characteristic(test::open_cylinder(1, 10, 3)) == 0);
}

// === topology helpers =========================================================================

TEST_CASE("boundary_vertex_flags / vertex_components: open and disjoint meshes") {
  const std::vector<char> closed = boundary_vertex_flags(icosphere(2));
  CHECK(std::count(closed.begin(), closed.end(), 1) == 0);
  const TriangleMesh cyl = test::open_cylinder(2.0, 10, 4);
  const std::vector<char> b = boundary_vertex_flags(cyl);
  CHECK(std::count(b.begin(), b.end(), 1) == 20);  // two rings of 10
  for (int i = 0; i < cyl.num_vertices(); ++i) {
    const bool on_rim = std::abs(cyl.V(i, 2)) < 1e-12 || std::abs(cyl.V(i, 2) - 2.0) < 1e-12;
    CHECK(static_cast<bool>(b[i]) == on_rim);
  }

  // Two disjoint copies plus one isolated vertex: three components.
  const TriangleMesh a = test::tetrahedron();
  TriangleMesh two;
  two.V.resize(9, 3);
  two.V << a.V, a.V.array() + 5.0, Eigen::RowVector3d(9, 9, 9);
  two.F.resize(8, 3);
  two.F << a.F, a.F.array() + 4;
  int count = 0;
  const std::vector<int> comp = vertex_components(two, &count);
  CHECK(count == 3);
  CHECK(comp[0] == comp[3]);
  CHECK(comp[4] == comp[7]);
  CHECK(comp[0] != comp[4]);
  CHECK(comp[8] != comp[0]);
  CHECK(comp[8] != comp[4]);
}

// === lengths, angles, areas ===================================================================

TEST_CASE("face quantities: regular tetrahedron") {
  const TriangleMesh t = test::tetrahedron();
  const double edge = 2.0 * std::sqrt(2.0);
  // Exact values up to rounding of a few operations (1e-12 ≫ 1e-16 ulp-level error).
  CHECK((face_edge_lengths(t).array() - edge).abs().maxCoeff() < 1e-12);
  CHECK((corner_angles(t).array() - kPi / 3).abs().maxCoeff() < 1e-12);
  CHECK((face_areas(t).array() - std::sqrt(3.0) / 4 * edge * edge).abs().maxCoeff() < 1e-12);
  CHECK((corner_cotans(t).array() - 1.0 / std::sqrt(3.0)).abs().maxCoeff() < 1e-12);
  CHECK((face_aspect_ratios(t).array() - 2.0 / std::sqrt(3.0)).abs().maxCoeff() < 1e-12);
  CHECK(std::abs(mean_edge_length(t) - edge) < 1e-12);
  CHECK((vertex_dual_areas(t).array() - face_areas(t).sum() / 4).abs().maxCoeff() < 1e-12);
}

TEST_CASE("mean_edge_length: each edge counted once") {
  // Open square split into two triangles: edges 1,1,1,1 and a diagonal √2 (shared, counted once).
  TriangleMesh sq;
  sq.V.resize(4, 3);
  sq.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  sq.F.resize(2, 3);
  sq.F << 0, 1, 2, 0, 2, 3;
  CHECK(mean_edge_length(sq) == doctest::Approx((4.0 + std::sqrt(2.0)) / 5.0).epsilon(1e-14));
}

TEST_CASE("face_areas: unit icosphere area converges to 4π at second order") {
  double previous_error = 0;
  for (int level = 1; level <= 5; ++level) {
    const double error = std::abs(face_areas(icosphere(level)).sum() - 4.0 * kPi);
    CAPTURE(level);
    if (level > 1) {
      // Halving h divides the error of an inscribed polyhedron by ~4; [3.5, 4.5] rejects first
      // order (2) and catches a wrong area formula, which would not converge at all.
      const double ratio = previous_error / error;
      CHECK(ratio > 3.5);
      CHECK(ratio < 4.5);
    }
    previous_error = error;
  }
  CHECK(previous_error < 5e-3);  // level 5: 4π·(relative 1e-4) — the inscribed-polyhedron error
}

TEST_CASE("mass matrices: W_V diagonal, W_F rows/columns sum to dual/face areas") {
  const TriangleMesh s = icosphere(2);
  const SparseMatrix WV = vertex_mass_matrix(s), WF = face_mass_matrix(s);
  const Eigen::VectorXd A = face_areas(s), Ad = vertex_dual_areas(s);
  CHECK(WV.rows() == s.num_vertices());
  CHECK(WF.rows() == s.num_vertices());
  CHECK(WF.cols() == s.num_faces());
  // Sums of a few hundred positive terms: rounding ~1e-15 relative.
  CHECK((Eigen::VectorXd(WV.diagonal()) - Ad).cwiseAbs().maxCoeff() < 1e-14);
  CHECK((WF * Eigen::VectorXd::Ones(s.num_faces()) - Ad).cwiseAbs().maxCoeff() < 1e-14);
  CHECK((Eigen::VectorXd(WF.transpose() * Eigen::VectorXd::Ones(s.num_vertices())) - A)
            .cwiseAbs()
            .maxCoeff() < 1e-14);
  CHECK(std::abs(Ad.sum() - A.sum()) < 1e-12);
}

// === cotan Laplacian ==========================================================================

TEST_CASE("cotan_laplacian: L·1 = 0, symmetric, PSD") {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  const std::vector<std::pair<std::string, TriangleMesh>> meshes = {
      {"icosphere(3)", icosphere(3)},
      {"flat_disk(6)", flat_disk(6)},
      {"torus", test::torus(2.0, 0.3, 24, 10)},  // contains obtuse-ish thin triangles
      {"cylinder", test::open_cylinder(0.2, 30, 2)},
      {"degenerate", degenerate_mesh()}};
  for (const auto& [name, tm] : meshes) {
    CAPTURE(name);
    const SparseMatrix L = cotan_laplacian(tm);
    REQUIRE(L.rows() == tm.num_vertices());
    const double scale = Eigen::VectorXd(L.diagonal()).cwiseAbs().maxCoeff();
    // Row sums cancel exactly per face up to rounding: 1e-12 of the largest diagonal entry.
    CHECK((L * Eigen::VectorXd::Ones(tm.num_vertices())).cwiseAbs().maxCoeff() <= 1e-12 * scale);
    // Symmetric by construction (the same w is written to (i,j) and (j,i)): exact.
    CHECK(SparseMatrix(L - SparseMatrix(L.transpose())).norm() == 0.0);
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::VectorXd x(tm.num_vertices());
      for (int i = 0; i < x.size(); ++i) x[i] = normal(rng);
      // xᵀLx ≥ 0 up to rounding, relative to the size of the terms (|L| |x|²).
      CHECK(x.dot(L * x) >= -1e-10 * scale * x.squaredNorm());
    }
  }
  // Dense eigenvalue check on small meshes: λ_min ≥ −1e-10·λ_max (rounding of an O(n³) solve).
  for (const TriangleMesh& tm :
       {icosphere(1), flat_disk(3), test::torus(2.0, 0.3, 12, 6), degenerate_mesh()}) {
    const SparseMatrix L = cotan_laplacian(tm);
    const double lmax =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(L)).eigenvalues().maxCoeff();
    CHECK(min_eigenvalue(L) >= -1e-10 * lmax);
  }
}

TEST_CASE("cotan_laplacian: uᵀLu = ∫|∇u|² for a linear function on the flat disk") {
  const Eigen::Vector3d g(0.7, -1.3, 0.0);
  for (int rings : {2, 5, 9}) {
    const TriangleMesh d = flat_disk(rings);
    const Eigen::VectorXd u = d.V * g;
    const double dirichlet = u.dot(cotan_laplacian(d) * u);
    // Exact for piecewise linear u: the only error is rounding (1e-12 relative).
    CHECK(dirichlet == doctest::Approx(face_areas(d).sum() * g.squaredNorm()).epsilon(1e-12));
    // A linear function is discretely harmonic at interior vertices: (L u)_i = 0.
    const Eigen::VectorXd Lu = cotan_laplacian(d) * u;
    const std::vector<char> b = boundary_vertex_flags(d);
    for (int i = 0; i < d.num_vertices(); ++i)
      if (!b[i]) CHECK(std::abs(Lu[i]) < 1e-12);  // O(1) terms cancelling: rounding only
  }
}

TEST_CASE("cotan_laplacian(a): weights (a_i + a_j)/2") {
  const TriangleMesh s = icosphere(2);
  const SparseMatrix L = cotan_laplacian(s);
  // Constant a = c scales L by c exactly (up to one rounding per entry).
  CHECK(SparseMatrix(cotan_laplacian(s, Eigen::VectorXd::Constant(s.num_vertices(), 2.5)) - 2.5 * L)
            .norm() < 1e-12 * L.norm());
  // Non-constant a: entry (i,j) equals L_ij (a_i + a_j)/2; still L_a·1 = 0 and symmetric.
  Eigen::VectorXd a(s.num_vertices());
  for (int i = 0; i < a.size(); ++i) a[i] = 1.0 + 0.5 * std::sin(3.0 * i);
  const SparseMatrix La = cotan_laplacian(s, a);
  for (int k = 0; k < L.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(L, k); it; ++it)
      if (it.row() != it.col())
        CHECK(La.coeff(it.row(), it.col()) ==
              doctest::Approx(it.value() * 0.5 * (a[it.row()] + a[it.col()])).epsilon(1e-12));
  CHECK((La * Eigen::VectorXd::Ones(a.size())).cwiseAbs().maxCoeff() < 1e-12 * L.norm());
  CHECK_THROWS_AS(cotan_laplacian(s, Eigen::VectorXd::Ones(3)), InvalidInputError);
}

TEST_CASE("poisson: −Δu = f on the flat disk converges at second order") {
  // u = cos(πr/2) vanishes on the unit circle; f = −Δu = (π/2)² cos(πr/2) + (π/2) sin(πr/2)/r,
  // with the limit f(0) = 2 (π/2)².
  const double c = kPi / 2;
  auto exact = [&](double r) { return std::cos(c * r); };
  auto rhs = [&](double r) {
    return r < 1e-12 ? 2 * c * c : c * c * std::cos(c * r) + c * std::sin(c * r) / r;
  };
  std::vector<double> h, err;
  for (int rings : {4, 8, 16, 32}) {
    const TriangleMesh d = flat_disk(rings);
    const std::vector<char> b = boundary_vertex_flags(d);
    std::vector<int> interior, position(d.num_vertices(), -1);
    for (int i = 0; i < d.num_vertices(); ++i)
      if (!b[i]) {
        position[i] = static_cast<int>(interior.size());
        interior.push_back(i);
      }
    const SparseMatrix L = cotan_laplacian(d);
    const Eigen::VectorXd area = vertex_dual_areas(d);
    std::vector<Triplet> t;
    for (int k = 0; k < L.outerSize(); ++k)
      for (SparseMatrix::InnerIterator it(L, k); it; ++it)
        if (position[it.row()] >= 0 && position[it.col()] >= 0)
          t.emplace_back(position[it.row()], position[it.col()], it.value());
    const auto ni = static_cast<int>(interior.size());
    SparseMatrix LII(ni, ni);
    LII.setFromTriplets(t.begin(), t.end());
    Eigen::VectorXd f(ni);
    for (int k = 0; k < ni; ++k) f[k] = area[interior[k]] * rhs(d.V.row(interior[k]).norm());
    Eigen::SimplicialLDLT<SparseMatrix> solver(LII);
    REQUIRE(solver.info() == Eigen::Success);
    const Eigen::VectorXd u = solver.solve(f);
    double e = 0;
    for (int k = 0; k < ni; ++k)
      e = std::max(e, std::abs(u[k] - exact(d.V.row(interior[k]).norm())));
    h.push_back(1.0 / rings);
    err.push_back(e);
  }
  for (size_t k = 1; k < h.size(); ++k) {
    const double order = std::log(err[k - 1] / err[k]) / std::log(h[k - 1] / h[k]);
    CAPTURE(k);
    CAPTURE(err[k]);
    // P1 finite elements are second order at the vertices for smooth u; 1.8 allows the
    // pre-asymptotic regime, and fails for a first-order (e.g. wrongly weighted) operator.
    CHECK(order > 1.8);
  }
}

// === curvature ================================================================================

TEST_CASE("curvature: Gauss–Bonnet on generated meshes") {
  check_gauss_bonnet(icosphere(0), "icosahedron");
  check_gauss_bonnet(icosphere(4), "icosphere(4)");
  check_gauss_bonnet(test::tetrahedron(), "tetrahedron");
  check_gauss_bonnet(test::octahedron(), "octahedron");
  check_gauss_bonnet(test::torus(2.0, 0.5, 30, 12), "torus");
  check_gauss_bonnet(test::open_cylinder(1.5, 20, 5), "open cylinder");
  check_gauss_bonnet(flat_disk(7), "flat disk");
  // On a closed surface the face curvatures carry all of 2πχ.
  CHECK(face_gaussian_curvature(icosphere(3)).sum() == doctest::Approx(4 * kPi).epsilon(1e-12));
  CHECK(std::abs(face_gaussian_curvature(test::torus(2.0, 0.5, 30, 12)).sum()) < 1e-10);
  // A flat disk has no interior curvature: every face gets θ̃ sum − π = 0 (rounding only).
  CHECK(face_gaussian_curvature(flat_disk(5)).cwiseAbs().maxCoeff() < 1e-12);
}

TEST_CASE("curvature: Gauss–Bonnet on the clean shared meshes" * doctest::test_suite("slow")) {
  // χ as listed in ../shared/meshes/MANIFEST.md (independent checker), so a loader that
  // changed the topology would fail here too.
  const std::vector<std::pair<std::string, int>> meshes = {{"spot.obj", 2},
                                                           {"bob_torus.ply", 0},
                                                           {"fertility.off", -6},
                                                           {"hand.off", 2},
                                                           {"sphere966.off", 2},
                                                           {"decimated_knight.off", 2},
                                                           {"trefoil.obj", 0},
                                                           {"feline_half.obj", -2},
                                                           {"face_bff.obj", 1},
                                                           {"hemisphere.obj", 1},
                                                           {"male_body_f10000.obj", 1},
                                                           {"hand_yaron_f10000.obj", 1},
                                                           {"punctured_torus.obj", -1}};
  for (const auto& [file, chi] : meshes) {
    CAPTURE(file);
    const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::shared_mesh(file)).mesh);
    CHECK(euler_characteristic(tm) == chi);
    check_gauss_bonnet(tm, file);
    const SparseMatrix L = cotan_laplacian(tm);
    CHECK(Eigen::Map<const Eigen::VectorXd>(L.valuePtr(), L.nonZeros()).allFinite());
    const double scale = Eigen::VectorXd(L.diagonal()).cwiseAbs().maxCoeff();
    // Per-face cancellation up to rounding, relative to the largest diagonal entry.
    CHECK((L * Eigen::VectorXd::Ones(tm.num_vertices())).cwiseAbs().maxCoeff() <= 1e-12 * scale);
  }
}

TEST_CASE("curvature: pointwise K → 1 on the unit sphere, signs and boundary") {
  const TriangleMesh s = icosphere(4);
  const Eigen::VectorXd K = vertex_gaussian_curvature(s);
  // Angle defect over barycentric area does not converge pointwise on irregular meshes (the
  // 12 valence-5 vertices of the icosphere keep an O(1) relative error of ~15%); 0.25 still
  // rejects a wrong area (a factor 3) or a wrong sign. The integral is exact: Σ K_i 𝒜_i = 4π.
  CHECK((K.array() - 1.0).abs().maxCoeff() < 0.25);
  CHECK(K.dot(vertex_dual_areas(s)) == doctest::Approx(4 * kPi).epsilon(1e-12));
  CHECK(face_gaussian_curvature(s).minCoeff() > 0);  // the sign convention: sphere positive
  // The boundary vertices of a flat disk have angle sums π·(1 − 2/n) … their defect is the
  // turning angle of the polygon, which sums to 2π.
  const TriangleMesh d = flat_disk(4);
  CHECK(boundary_turning(d) == doctest::Approx(2 * kPi).epsilon(1e-12));
  const Eigen::VectorXd Kd = vertex_gaussian_curvature(d);
  CHECK(Kd.cwiseAbs().maxCoeff() < 1e-10);  // interior defects are rounding; boundary set to 0
}

// === robustness ===============================================================================

TEST_CASE("operators: zero-area faces, repeated vertices and needles give finite output") {
  const TriangleMesh tm = degenerate_mesh();
  const Eigen::MatrixX3d theta = corner_angles(tm);
  CHECK(theta.allFinite());
  // Every face's angles sum to π, degenerate or not (rounding of three atan2: 1e-14).
  CHECK((theta.rowwise().sum().array() - kPi).abs().maxCoeff() < 1e-14);
  // The collinear face: π at the middle vertex (corner 1, vertex 1 between 0 and 3).
  CHECK(theta(1, 1) == doctest::Approx(kPi));
  const Eigen::VectorXd A = face_areas(tm);
  CHECK(A.allFinite());
  CHECK(A[1] == 0.0);
  CHECK(A[4] == 0.0);
  CHECK(A[2] > 0.0);  // the needle is thin but real
  const Eigen::MatrixX3d cot = corner_cotans(tm);
  CHECK(cot.allFinite());
  CHECK(cot.cwiseAbs().maxCoeff() <= kMaxCotan);
  CHECK(cot.row(1).cwiseAbs().maxCoeff() == 0.0);  // zero-area face: zero weight
  CHECK(face_aspect_ratios(tm).allFinite());
  CHECK(face_aspect_ratios(tm).maxCoeff() <= kMaxCotan);
  const SparseMatrix L = cotan_laplacian(tm);
  CHECK(Eigen::MatrixXd(L).allFinite());
  CHECK(Eigen::MatrixXd(face_mass_matrix(tm)).allFinite());
  CHECK(vertex_angle_sums(tm).allFinite());
  CHECK(vertex_angle_defects(tm).allFinite());
  CHECK(vertex_gaussian_curvature(tm).allFinite());
  CHECK(face_gaussian_curvature(tm).allFinite());
  CHECK(std::isfinite(mean_edge_length(tm)));

  // A whole mesh of coincident vertices: every quantity is zero, nothing is NaN.
  TriangleMesh point;
  point.V = Eigen::MatrixX3d::Zero(3, 3);
  point.F.resize(1, 3);
  point.F << 0, 1, 2;
  CHECK(corner_angles(point).allFinite());
  CHECK(face_aspect_ratios(point).allFinite());
  CHECK(Eigen::MatrixXd(cotan_laplacian(point)).cwiseAbs().maxCoeff() == 0.0);
  CHECK(vertex_gaussian_curvature(point).allFinite());
  CHECK(face_gaussian_curvature(point).allFinite());
}

TEST_CASE("operators: needle at and beyond kMaxCotan keeps L PSD") {
  // Cap triangles (one angle near π, two near 0) are the case where independent clamping of
  // the cotangents would make the face stiffness indefinite.
  for (double eps : {1e-3, 1e-7, 1e-10, 1e-13}) {
    CAPTURE(eps);
    TriangleMesh cap;
    cap.V.resize(3, 3);
    cap.V << 0, 0, 0, 1, 0, 0, 0.5, eps, 0;
    cap.F.resize(1, 3);
    cap.F << 0, 1, 2;
    const SparseMatrix L = cotan_laplacian(cap);
    CHECK(Eigen::MatrixXd(L).allFinite());
    const double lmax =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Eigen::MatrixXd(L)).eigenvalues().maxCoeff();
    CHECK(min_eigenvalue(L) >= -1e-10 * std::max(lmax, 1.0));  // rounding of the 3×3 solve
    CHECK(corner_cotans(cap).cwiseAbs().maxCoeff() <= kMaxCotan);
  }
}

TEST_CASE("operators: invalid input throws InvalidInputError") {
  TriangleMesh bad = test::tetrahedron();
  bad.F(0, 0) = 17;
  CHECK_THROWS_AS(cotan_laplacian(bad), InvalidInputError);
  CHECK_THROWS_AS(face_areas(bad), InvalidInputError);
  CHECK_THROWS_AS(boundary_vertex_flags(bad), InvalidInputError);
  TriangleMesh nan = test::tetrahedron();
  nan.V(1, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(corner_angles(nan), InvalidInputError);
  CHECK_THROWS_AS(face_gaussian_curvature(nan), InvalidInputError);
}
