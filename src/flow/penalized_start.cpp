#include "cutflow/flow/penalized_start.h"

#include "cutflow/core/disjoint_sets.h"
#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/levelset/multi_level_set.h"

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

namespace cutflow {

PenalizedStart merge_penalized_boundaries(const TriangleMesh& tm, const Eigen::MatrixXd& phi,
                                          const Eigen::VectorXd& eta, double threshold) {
  PenalizedStart out;
  out.phi = phi;
  const int nv = tm.num_vertices(), N = static_cast<int>(phi.cols());
  if (eta.size() == 0 || N <= 2) return out;
  CUTFLOW_CHECK(eta.size() == nv && phi.rows() == nv,
                "penalized start: the penalty or the level sets do not match the mesh");
  const double top = eta.maxCoeff();
  if (!(top > 0)) return out;
  const std::vector<int> labels = region_labels(phi);
  // Per pair of regions (a < b): boundary length and its η-weighted length (each edge once:
  // the face's edge (i, j) with i < j, or a boundary edge's only face).
  std::map<std::pair<int, int>, std::pair<double, double>> pairs;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = tm.F(f, c), j = tm.F(f, (c + 1) % 3);
      if (i > j || labels[i] == labels[j]) continue;
      const double len = (tm.V.row(i) - tm.V.row(j)).norm();
      auto& p = pairs[std::minmax(labels[i], labels[j])];
      p.first += len;
      p.second += len * 0.5 * (eta[i] + eta[j]) / top;
    }
  std::vector<std::pair<double, std::pair<int, int>>> order;
  for (const auto& [ab, p] : pairs)
    if (p.first > 0 && p.second / p.first > threshold) order.push_back({p.second / p.first, ab});
  std::sort(order.begin(), order.end(), [](const auto& x, const auto& y) {
    return x.first != y.first ? x.first > y.first : x.second < y.second;
  });
  DisjointSets sets(N);
  int regions = 0;
  std::vector<char> used(static_cast<size_t>(N), 0);
  for (int l : labels) used[l] = 1;
  for (char u : used) regions += u;
  for (const auto& [ratio, ab] : order) {
    if (regions <= 2) break;
    if (sets.find(ab.first) == sets.find(ab.second)) continue;
    sets.unite(ab.first, ab.second);
    --regions;
    ++out.merged;
  }
  if (out.merged == 0) return out;
  std::vector<int> index(static_cast<size_t>(N), -1);
  int next = 0;
  std::vector<int> merged(labels.size());
  for (size_t v = 0; v < labels.size(); ++v) {
    const int root = sets.find(labels[v]);
    if (index[root] < 0) index[root] = next++;
    merged[v] = index[root];
  }
  out.phi = level_set_from_labels(tm, merged, next);
  return out;
}

}  // namespace cutflow
