#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <algorithm>
#include <cmath>

using namespace cutflow;

namespace {

// Regions by the largest of three directions 120° apart around the z axis (offset so that no
// vertex ties): three sectors meeting near both poles.
Eigen::MatrixXd three_sectors(const TriangleMesh& tm) {
  Eigen::MatrixXd phi(tm.num_vertices(), 3);
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * M_PI * k / 3.0 + 0.1;
    const Eigen::Vector3d d(std::cos(a), std::sin(a), 0.0), c(0.05, 0.03, 0.0);
    for (int v = 0; v < tm.num_vertices(); ++v)
      phi(v, k) = -d.dot(tm.V.row(v).transpose() - c);
  }
  return phi;
}

std::vector<char> cut_vertices_fixed(const TriangleMesh& tm, int n0) {
  std::vector<char> fixed(static_cast<size_t>(tm.num_vertices()), 0);
  for (int v = n0; v < tm.num_vertices(); ++v) fixed[v] = 1;
  return fixed;
}

// A deterministic, non-trivial right-hand side.
Eigen::MatrixXd wavy(int n, int k) {
  Eigen::MatrixXd f(n, k);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) f(i, c) = std::sin(0.37 * i + 1.3 * c) + 0.1 * c;
  return f;
}

}  // namespace

TEST_CASE("dirichlet solver: blocks of a cut mesh solve exactly like the assembled L_II") {
  const TriangleMesh sphere = test::icosphere(4);
  const int n0 = sphere.num_vertices();
  SUBCASE("two regions: a band {|z| < 0.4} and two caps, three blocks") {
    // φ < 0 on the band: the cut is two circles, the free vertices fall into three pieces.
    const Eigen::VectorXd phi = sphere.V.col(2).array().abs() - 0.4;
    const CutMesh cut = extract_cut_mesh(sphere, phi);
    const std::vector<char> fixed = cut_vertices_fixed(cut.tm, n0);
    DirichletSolver blocks, general;
    blocks.set_parent(sphere, "test");
    blocks.factor(cut.tm, face_operators(cut.tm), fixed, "test");
    general.factor(cotan_laplacian(cut.tm), fixed, "test");
    REQUIRE(blocks.used_parent_pattern());
    CHECK(blocks.num_blocks() == 3);
    CHECK(blocks.num_block_analyses() == 3);
    const int n = cut.tm.num_vertices();
    const Eigen::MatrixXd f = wavy(n, 3), g = wavy(n, 3).array() + 2.0;
    const Eigen::MatrixXd xb = blocks.solve(f, g), xg = general.solve(f, g);
    CHECK((xb - xg).cwiseAbs().maxCoeff() < 1e-10 * (1.0 + xg.cwiseAbs().maxCoeff()));

    // The same cut again: every block keeps its analysis.
    blocks.factor(cut.tm, face_operators(cut.tm), fixed, "test");
    CHECK(blocks.num_block_analyses() == 0);
    CHECK((blocks.solve(f, g) - xg).cwiseAbs().maxCoeff() <
          1e-10 * (1.0 + xg.cwiseAbs().maxCoeff()));

    // Moving the cut: a block whose free vertices stay among those it was analyzed on keeps
    // its analysis (vertices it lost become identity rows); one that grows is analyzed anew.
    auto refactor = [&](double shift) {
      const CutMesh moved = extract_cut_mesh(sphere, Eigen::VectorXd(phi.array() - shift));
      const std::vector<char> fixed2 = cut_vertices_fixed(moved.tm, n0);
      blocks.factor(moved.tm, face_operators(moved.tm), fixed2, "test");
      DirichletSolver general2;
      general2.factor(cotan_laplacian(moved.tm), fixed2, "test");
      const int n2 = moved.tm.num_vertices();
      const Eigen::MatrixXd f2 = wavy(n2, 2), g2 = wavy(n2, 2);
      const Eigen::MatrixXd x2 = general2.solve(f2, g2);
      CHECK(blocks.num_blocks() == 3);
      CHECK((blocks.solve(f2, g2) - x2).cwiseAbs().maxCoeff() <
            1e-10 * (1.0 + x2.cwiseAbs().maxCoeff()));
      return blocks.num_block_analyses();
    };
    CHECK(refactor(0.3) == 1);   // the band grows; the shrunken caps fit their old patterns
    CHECK(refactor(0.3) == 0);   // the same cut
    CHECK(refactor(0.0) == 0);   // back: every block fits the pattern it still holds
    CHECK(refactor(-0.2) == 2);  // the caps grow beyond their first patterns; the band shrinks
  }
  SUBCASE("three regions: one block per sector; a source in one sector stays there") {
    const MultiCutMesh cut = extract_multi_cut_mesh(sphere, three_sectors(sphere));
    const std::vector<char> fixed = cut_vertices_fixed(cut.tm, n0);
    DirichletSolver blocks, general;
    blocks.set_parent(sphere, "test");
    blocks.factor(cut.tm, face_operators(cut.tm), fixed, "test");
    general.factor(cotan_laplacian(cut.tm), fixed, "test");
    REQUIRE(blocks.used_parent_pattern());
    CHECK(blocks.num_blocks() == 3);
    const int n = cut.tm.num_vertices();
    // Column c is a unit source on the parent vertices of sector c only, zero Dirichlet data:
    // the solution must vanish outside that sector (the blocks that skip the column).
    Eigen::MatrixXd f = Eigen::MatrixXd::Zero(n, 3);
    for (int v = 0; v < n0; ++v) f(v, cut.vertex_region[v]) = 1.0;
    const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(n, 3);
    const Eigen::MatrixXd xb = blocks.solve(f, zero), xg = general.solve(f, zero);
    CHECK((xb - xg).cwiseAbs().maxCoeff() < 1e-10 * xg.cwiseAbs().maxCoeff());
    for (int v = 0; v < n0; ++v)
      for (int c = 0; c < 3; ++c) {
        if (c == cut.vertex_region[v]) CHECK(xb(v, c) > 0.0);  // L is PSD: a positive source
        else CHECK(xb(v, c) == 0.0);
      }

    // solve_entries: each vertex's own region's column, with data on every cut vertex in
    // every column (as the velocity extension), equals those entries of the full solve.
    const Eigen::MatrixXd f3 = wavy(n, 3), g3 = wavy(n, 3).array() + 1.0;
    std::vector<int> column(static_cast<size_t>(n), 2);
    for (int v = 0; v < n0; ++v) column[v] = cut.vertex_region[v];
    const Eigen::MatrixXd full = general.solve(f3, g3);
    const Eigen::VectorXd picked = blocks.solve_entries(f3, g3, column);
    const Eigen::VectorXd picked_general = general.solve_entries(f3, g3, column);
    double worst = 0, worst_general = 0;
    for (int v = 0; v < n; ++v) {
      worst = std::max(worst, std::abs(picked[v] - full(v, column[v])));
      worst_general = std::max(worst_general, std::abs(picked_general[v] - full(v, column[v])));
    }
    CHECK(worst < 1e-10 * (1.0 + full.cwiseAbs().maxCoeff()));
    CHECK(worst_general == 0.0);
  }
}

TEST_CASE("dirichlet solver: a free cut vertex falls back to the general path") {
  const TriangleMesh sphere = test::icosphere(3);
  const Eigen::VectorXd phi = sphere.V.col(2).array() - 0.2;
  const CutMesh cut = extract_cut_mesh(sphere, phi);
  std::vector<char> fixed = cut_vertices_fixed(cut.tm, sphere.num_vertices());
  fixed[sphere.num_vertices()] = 0;  // one crossing becomes an unknown
  DirichletSolver blocks, general;
  blocks.set_parent(sphere, "test");
  blocks.factor(cut.tm, face_operators(cut.tm), fixed, "test");
  general.factor(cotan_laplacian(cut.tm), fixed, "test");
  CHECK_FALSE(blocks.used_parent_pattern());
  const int n = cut.tm.num_vertices();
  const Eigen::MatrixXd f = wavy(n, 1), g = wavy(n, 1);
  const Eigen::MatrixXd xg = general.solve(f, g);
  CHECK((blocks.solve(f, g) - xg).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + xg.cwiseAbs().maxCoeff()));
}
