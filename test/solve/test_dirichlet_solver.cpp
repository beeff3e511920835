#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <algorithm>
#include <cmath>

using namespace cutflow;

namespace {

std::vector<char> cut_vertices_fixed(const TriangleMesh& tm, int n0) {
  std::vector<char> fixed(static_cast<size_t>(tm.num_vertices()), 0);
  for (int v = n0; v < tm.num_vertices(); ++v) fixed[v] = 1;
  return fixed;
}

// The same Dirichlet problem on `tm` both ways: by blocks from the faces (parent-pattern mode,
// set_parent() called on `blocks`) and as one assembled L_II (general path).
void factor_both(DirichletSolver& blocks, DirichletSolver& general, const TriangleMesh& tm,
                 const std::vector<char>& fixed) {
  blocks.factor(tm, face_operators(tm), fixed, "test");
  general.factor(cotan_laplacian(tm), fixed, "test");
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
    factor_both(blocks, general, cut.tm, fixed);
    REQUIRE(blocks.used_parent_pattern());
    CHECK(blocks.num_blocks() == 3);
    CHECK(blocks.num_block_analyses() == 3);
    const int n = cut.tm.num_vertices();
    const Eigen::MatrixXd f = test::wavy_columns(n, 3);
    const Eigen::MatrixXd g = test::wavy_columns(n, 3).array() + 2.0;
    const Eigen::MatrixXd xb = blocks.solve(f, g), xg = general.solve(f, g);
    CHECK((xb - xg).cwiseAbs().maxCoeff() < 1e-10 * (1.0 + xg.cwiseAbs().maxCoeff()));

    // A second solver on the same parent, taken from the first, solves the same.
    DirichletSolver twin;
    twin.set_parent(blocks);
    twin.factor(cut.tm, face_operators(cut.tm), fixed, "test");
    REQUIRE(twin.used_parent_pattern());
    CHECK(twin.num_blocks() == 3);
    CHECK((twin.solve(f, g) - xb).cwiseAbs().maxCoeff() == 0.0);
    CHECK_THROWS_AS(DirichletSolver().set_parent(general), InvalidInputError);

    // The same cut again: every block keeps its analysis.
    blocks.factor(cut.tm, face_operators(cut.tm), fixed, "test");
    CHECK(blocks.num_block_analyses() == 0);
    CHECK((blocks.solve(f, g) - xg).cwiseAbs().maxCoeff() <
          1e-10 * (1.0 + xg.cwiseAbs().maxCoeff()));

    // Moving the cut: a block whose free vertices stay among those it was analyzed on keeps
    // its analysis (vertices it lost become identity rows); one that grows is analyzed anew.
    auto refactor = [&](double shift) {
      const CutMesh moved = extract_cut_mesh(sphere, Eigen::VectorXd(phi.array() - shift));
      DirichletSolver general2;
      factor_both(blocks, general2, moved.tm, cut_vertices_fixed(moved.tm, n0));
      const int n2 = moved.tm.num_vertices();
      const Eigen::MatrixXd f2 = test::wavy_columns(n2, 2), g2 = test::wavy_columns(n2, 2);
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
    const MultiCutMesh cut = extract_multi_cut_mesh(sphere, test::three_sectors(sphere));
    const std::vector<char> fixed = cut_vertices_fixed(cut.tm, n0);
    DirichletSolver blocks, general;
    blocks.set_parent(sphere, "test");
    factor_both(blocks, general, cut.tm, fixed);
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
        if (c == cut.vertex_region[v])
          CHECK(xb(v, c) > 0.0);  // L is PSD: a positive source
        else
          CHECK(xb(v, c) == 0.0);
      }

    // solve_entries: each vertex's own region's column, with data on every cut vertex in
    // every column (as the velocity extension), equals those entries of the full solve.
    const Eigen::MatrixXd f3 = test::wavy_columns(n, 3);
    const Eigen::MatrixXd g3 = test::wavy_columns(n, 3).array() + 1.0;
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

    // With the cut's face_parent, the faces that are their parent faces find their entries in
    // set_parent()'s table instead of searching the pattern: the same matrix, the same bits.
    DirichletSolver tabled;
    tabled.set_parent(sphere, "test");
    tabled.factor(cut.tm, face_operators(cut.tm), fixed, "test", &cut.face_parent);
    REQUIRE(tabled.used_parent_pattern());
    CHECK(tabled.num_blocks() == 3);
    CHECK((tabled.solve(f3, g3) - blocks.solve(f3, g3)).cwiseAbs().maxCoeff() == 0.0);
    CHECK((tabled.solve_entries(f3, g3, column) - picked).cwiseAbs().maxCoeff() == 0.0);
    // A face_parent of the wrong size is ignored (the search is used).
    const std::vector<int> short_parent(cut.face_parent.begin(), cut.face_parent.end() - 1);
    tabled.factor(cut.tm, face_operators(cut.tm), fixed, "test", &short_parent);
    CHECK((tabled.solve(f3, g3) - blocks.solve(f3, g3)).cwiseAbs().maxCoeff() == 0.0);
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
  factor_both(blocks, general, cut.tm, fixed);
  CHECK_FALSE(blocks.used_parent_pattern());
  const int n = cut.tm.num_vertices();
  const Eigen::MatrixXd f = test::wavy_columns(n, 1), g = test::wavy_columns(n, 1);
  const Eigen::MatrixXd xg = general.solve(f, g);
  CHECK((blocks.solve(f, g) - xg).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + xg.cwiseAbs().maxCoeff()));
}
