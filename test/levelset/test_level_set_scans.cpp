// The per-step scans of the N-region level set (projection, labels, island removal) are written
// column by column and stop island searches early (issue 15, cost per iteration). These tests
// hold them to the straightforward row-by-row versions they replaced, bit for bit, on inputs
// with exact ties, equal values and many small islands.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

using namespace cutflow;

namespace {

// Row by row: the smallest entry (lowest index on ties), the smallest of the others, both
// shifted to their mean.
void project_rows(Eigen::MatrixXd& phi) {
  for (Eigen::Index v = 0; v < phi.rows(); ++v) {
    int a = 0;
    for (int k = 1; k < phi.cols(); ++k)
      if (phi(v, k) < phi(v, a)) a = k;
    double second = std::numeric_limits<double>::infinity();
    for (int k = 0; k < phi.cols(); ++k)
      if (k != a) second = std::min(second, phi(v, k));
    const double shift = 0.5 * (phi(v, a) + second);
    phi.row(v).array() -= shift;
    if (!(phi(v, a) < 0)) phi(v, a) = -std::numeric_limits<double>::min();
  }
}

std::vector<int> labels_rows(const Eigen::MatrixXd& phi) {
  std::vector<int> out(static_cast<size_t>(phi.rows()), 0);
  for (Eigen::Index v = 0; v < phi.rows(); ++v)
    for (int k = 1; k < phi.cols(); ++k)
      if (phi(v, k) < phi(v, out[v])) out[v] = k;
  return out;
}

// Every component searched to the end.
int remove_islands_full(const TriangleMesh& tm, Eigen::MatrixXd& phi, double min_area) {
  const int nv = tm.num_vertices();
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  std::vector<std::vector<int>> nbr(static_cast<size_t>(nv));
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      nbr[tm.F(f, c)].push_back(tm.F(f, (c + 1) % 3));
      nbr[tm.F(f, c)].push_back(tm.F(f, (c + 2) % 3));
    }
  const std::vector<int> label = labels_rows(phi);
  std::vector<int> comp(static_cast<size_t>(nv), -1), queue;
  int removed = 0;
  for (int s = 0; s < nv; ++s) {
    if (comp[s] >= 0) continue;
    queue.assign(1, s);
    comp[s] = s;
    bool touches_other = false;
    double sum = 0;
    for (size_t h = 0; h < queue.size(); ++h) {
      const int v = queue[h];
      sum += area[v];
      for (int u : nbr[v]) {
        if (label[u] != label[s])
          touches_other = true;
        else if (comp[u] < 0)
          comp[u] = s, queue.push_back(u);
      }
    }
    if (!touches_other || sum >= min_area) continue;
    ++removed;
    for (int v : queue) {
      double second = std::numeric_limits<double>::infinity();
      for (int r = 0; r < phi.cols(); ++r)
        if (r != label[s]) second = std::min(second, phi(v, r));
      phi(v, label[s]) = second + std::abs(second) + 1e-12;
    }
  }
  if (removed > 0) project_rows(phi);
  return removed;
}

bool bitwise_equal(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0;
}

// Values on a coarse grid of steps, so that rows hold exact ties and repeated values.
Eigen::MatrixXd coarse_random(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  Eigen::MatrixXd phi(rows, cols);
  for (Eigen::Index i = 0; i < phi.size(); ++i)
    phi.data()[i] = 0.25 * static_cast<double>(static_cast<int>(rng() % 9) - 4);
  return phi;
}

}  // namespace

TEST_CASE("level set scans: projection and labels equal the row-by-row versions bit for bit") {
  for (const int cols : {2, 3, 10}) {
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const Eigen::MatrixXd phi = coarse_random(500, cols, seed);
      Eigen::MatrixXd a = phi, b = phi;
      project_level_set(a);
      project_rows(b);
      CHECK(bitwise_equal(a, b));
      CHECK(region_labels(phi) == labels_rows(phi));
      CHECK(region_labels(a) == labels_rows(b));
    }
  }
  // Signed zeros: the same zero is kept as the row minimum and as the second smallest.
  Eigen::MatrixXd z(2, 3);
  z << 0.0, -0.0, 1.0, -0.0, 0.0, 0.0;
  Eigen::MatrixXd a = z, b = z;
  project_level_set(a);
  project_rows(b);
  CHECK(bitwise_equal(a, b));
}

TEST_CASE("level set scans: island removal with early stops equals searching every component") {
  const TriangleMesh sphere = test::icosphere(4);  // 2562 vertices
  const int nv = sphere.num_vertices();
  const double mean_area = vertex_dual_areas(sphere).sum() / nv;
  for (const int cols : {2, 4}) {
    // Three sectors (or two halves) sprinkled with single vertices and small clusters of other
    // labels: many islands, some of one vertex, some larger than the bound.
    Eigen::MatrixXd phi = Eigen::MatrixXd::Constant(nv, cols, 1.0);
    std::mt19937 rng(7u + static_cast<unsigned>(cols));
    for (int v = 0; v < nv; ++v) {
      int k = sphere.V(v, 0) > 0.1 ? 0 : (sphere.V(v, 1) > 0 ? 1 % cols : (cols - 1));
      if (rng() % 9 == 0) k = static_cast<int>(rng() % static_cast<unsigned>(cols));
      phi(v, k) = -0.5 - 0.01 * static_cast<double>(rng() % 5);
    }
    for (const double bound : {0.5, 1.0, 2.5, 6.0}) {
      Eigen::MatrixXd a = phi, b = phi;
      const int removed = IslandRemover(sphere).remove(a, bound * mean_area);
      const int reference = remove_islands_full(sphere, b, bound * mean_area);
      CHECK(removed == reference);
      CHECK(bitwise_equal(a, b));
      if (bound >= 1.0) CHECK(removed > 0);
    }
  }
}
