#include "cutflow/flow/shape_gradient.h"

#include "cutflow/geometry/operators.h"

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

Eigen::VectorXd smooth_sliver_values(const CutMesh& cut, const Eigen::VectorXd& sigma,
                                     double max_aspect) {
  // Neumann data next to a sliver sub-triangle is unreliable; its neighbours along the cut are not.
  const int m = cut.num_crossings(), n0 = cut.num_parent_vertices;
  const std::vector<char> sliver = sliver_cut_vertices(cut.tm, n0, m, max_aspect);
  std::vector<std::array<int, 2>> nbr(m, {-1, -1});
  for (const auto& seg : cut.segments) {
    const int a = seg[0] - n0, b = seg[1] - n0;
    (nbr[a][0] < 0 ? nbr[a][0] : nbr[a][1]) = b;
    (nbr[b][0] < 0 ? nbr[b][0] : nbr[b][1]) = a;
  }
  Eigen::VectorXd out = sigma;
  for (int k = 0; k < m; ++k) {
    if (!sliver[k]) continue;
    double sum = 0;
    int count = 0;
    for (int j : nbr[k])
      if (j >= 0) sum += sigma[j], ++count;
    if (count > 0) out[k] = sum / count;
  }
  return out;
}

}  // namespace cutflow
