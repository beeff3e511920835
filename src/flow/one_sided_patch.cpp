#include "cutflow/flow/one_sided_patch.h"

#include "cutflow/core/errors.h"

#include <algorithm>
#include <numeric>
#include <unordered_set>

namespace cutflow {

double side_area(const CutMesh& cut, const Eigen::VectorXd& face_area, int side) {
  CUTFLOW_CHECK(face_area.size() == cut.tm.num_faces(),
                "side area: face areas do not match the cut");
  double a = 0;
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    if (cut.face_side[f] == side) a += face_area[f];
  return a;
}

double area_energy(const OneSidedOptions& o, double A) {
  if (!(o.target_area > 0)) return 0;
  const double r = A / o.target_area - 1;
  return o.area_weight * r * r;
}

double area_gradient(const OneSidedOptions& o, double A) {
  if (!(o.target_area > 0)) return 0;
  return 2 * o.area_weight * (A / o.target_area - 1) / o.target_area;
}

PatchTopology side_topology(const CutMesh& cut, int side) {
  PatchTopology t;
  const auto& F = cut.tm.F;
  const int n = cut.tm.num_vertices();
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<char> used(n, 0);
  std::unordered_set<long long> edges;
  for (int f = 0; f < cut.tm.num_faces(); ++f) {
    if (cut.face_side[f] != side) continue;
    ++t.faces;
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      used[a] = 1;
      edges.insert(static_cast<long long>(std::min(a, b)) * n + std::max(a, b));
      parent[find(a)] = find(b);  // faces sharing a vertex join (a bow-tie is not a disk either)
    }
  }
  int vertices = 0;
  for (int v = 0; v < n; ++v)
    if (used[v]) {
      ++vertices;
      if (find(v) == v) ++t.components;
    }
  t.euler_characteristic = vertices - static_cast<int>(edges.size()) + t.faces;
  return t;
}

CutMesh restrict_to_side(const CutMesh& cut, int side, std::vector<int>* old_vertex) {
  const int n0 = cut.num_parent_vertices, n = cut.tm.num_vertices();
  std::vector<char> used(n, 0);
  for (int f = 0; f < cut.tm.num_faces(); ++f)
    if (cut.face_side[f] == side)
      for (int c = 0; c < 3; ++c) used[cut.tm.F(f, c)] = 1;
  for (int v = n0; v < n; ++v) used[v] = 1;  // every crossing (on the rim of both sides)
  std::vector<int> new_of(n, -1), old_of;
  for (int v = 0; v < n; ++v)
    if (used[v]) new_of[v] = static_cast<int>(old_of.size()), old_of.push_back(v);
  CutMesh out;
  int kept_parents = 0;
  for (int v = 0; v < n0; ++v) kept_parents += used[v];
  out.num_parent_vertices = kept_parents;
  out.tm.V.resize(static_cast<Eigen::Index>(old_of.size()), 3);
  for (size_t i = 0; i < old_of.size(); ++i)
    out.tm.V.row(static_cast<Eigen::Index>(i)) = cut.tm.V.row(old_of[i]);
  int faces = 0;
  for (int f = 0; f < cut.tm.num_faces(); ++f) faces += cut.face_side[f] == side;
  out.tm.F.resize(faces, 3);
  for (int f = 0, g = 0; f < cut.tm.num_faces(); ++f) {
    if (cut.face_side[f] != side) continue;
    for (int c = 0; c < 3; ++c) out.tm.F(g, c) = new_of[cut.tm.F(f, c)];
    out.face_parent.push_back(cut.face_parent[f]);
    out.face_side.push_back(0);
    ++g;
  }
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    out.crossing_edges.push_back({new_of[a], new_of[b]});
  }
  out.crossing_t = cut.crossing_t;
  for (int v = 0; v < n0; ++v)
    if (used[v]) out.vertex_side.push_back(0);
  for (const auto& s : cut.segments) out.segments.push_back({new_of[s[0]], new_of[s[1]]});
  out.segment_face = cut.segment_face;
  if (old_vertex) *old_vertex = std::move(old_of);
  return out;
}

}  // namespace cutflow
