#include "cutflow/flatten/split_patches.h"

#include "cutflow/core/disjoint_sets.h"
#include "cutflow/core/errors.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <unordered_map>

namespace cutflow {

std::vector<Patch> split_patches(const CutMesh& cut) {
  const TriangleMesh& tm = cut.tm;
  const int nf = tm.num_faces();
  CUTFLOW_CHECK(static_cast<int>(cut.face_side.size()) == nf,
                "split_patches: face_side has " + std::to_string(cut.face_side.size()) +
                    " entries for " + std::to_string(nf) + " faces");

  // Face adjacency through edges with both faces on the same side: union-find over faces.
  DisjointSets sets(nf);
  std::unordered_map<std::uint64_t, int> first_face;  // undirected edge → first face seen
  first_face.reserve(static_cast<size_t>(nf) * 2);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(tm.F(f, k));
      const auto b = static_cast<std::uint32_t>(tm.F(f, (k + 1) % 3));
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] = first_face.emplace(key, f);
      if (inserted || cut.face_side[it->second] != cut.face_side[f]) continue;
      sets.unite(it->second, f);
    }

  // Patches ordered by side, then by their lowest face (a set's root).
  std::vector<int> roots;
  for (int f = 0; f < nf; ++f)
    if (sets.find(f) == f) roots.push_back(f);
  std::stable_sort(roots.begin(), roots.end(),
                   [&](int a, int b) { return cut.face_side[a] < cut.face_side[b]; });
  std::unordered_map<int, int> patch_of_root;
  std::vector<Patch> patches(roots.size());
  for (size_t p = 0; p < roots.size(); ++p) {
    patch_of_root[roots[p]] = static_cast<int>(p);
    patches[p].side = cut.face_side[roots[p]];
  }
  std::vector<int> face_patch(nf);
  for (int f = 0; f < nf; ++f) {
    face_patch[f] = patch_of_root[sets.find(f)];
    patches[face_patch[f]].face_to_cut.push_back(f);
  }

  // Per patch: its own copy of every vertex it uses (so both sides get their own cut vertices).
  std::vector<int> local(static_cast<size_t>(tm.num_vertices()), -1);
  for (Patch& p : patches) {
    p.tm.F.resize(static_cast<Eigen::Index>(p.face_to_cut.size()), 3);
    for (size_t i = 0; i < p.face_to_cut.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const int v = tm.F(p.face_to_cut[i], k);
        if (local[v] < 0) {
          local[v] = static_cast<int>(p.vertex_to_cut.size());
          p.vertex_to_cut.push_back(v);
        }
        p.tm.F(static_cast<Eigen::Index>(i), k) = local[v];
      }
    p.tm.V.resize(static_cast<Eigen::Index>(p.vertex_to_cut.size()), 3);
    for (size_t i = 0; i < p.vertex_to_cut.size(); ++i) {
      p.tm.V.row(static_cast<Eigen::Index>(i)) = tm.V.row(p.vertex_to_cut[i]);
      local[p.vertex_to_cut[i]] = -1;  // reset for the next patch
    }
  }
  return patches;
}

}  // namespace cutflow
