#include "cutflow/geometry/triangle_mesh.h"

#include "cutflow/core/disjoint_sets.h"
#include "cutflow/core/errors.h"

#include <algorithm>
#include <cstdint>
#include <string>

namespace cutflow {

void check_face_indices(const TriangleMesh& tm, const char* where) {
  const int nv = tm.num_vertices();
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = tm.F(f, k);
      CUTFLOW_CHECK(v >= 0 && v < nv, std::string(where) + ": face " + std::to_string(f) +
                                          " has vertex index " + std::to_string(v) +
                                          " out of range [0, " + std::to_string(nv) + ")");
    }
}

std::vector<char> boundary_vertex_flags(const TriangleMesh& tm) {
  check_face_indices(tm, "boundary_vertex_flags");
  // Undirected edge keys (min << 32 | max), one per face side; after sorting, an edge that occurs
  // exactly once has a single incident face and is a boundary edge. Sorting keeps it O(F log F)
  // with no hashing overhead and deterministic behaviour.
  std::vector<std::uint64_t> keys;
  keys.reserve(static_cast<size_t>(tm.num_faces()) * 3);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(tm.F(f, k));
      const auto b = static_cast<std::uint32_t>(tm.F(f, (k + 1) % 3));
      if (a == b) continue;  // a repeated vertex is not an edge
      keys.push_back((static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  std::vector<char> flags(static_cast<size_t>(tm.num_vertices()), 0);
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    if (j - i == 1) {
      flags[keys[i] >> 32] = 1;
      flags[keys[i] & 0xffffffffu] = 1;
    }
    i = j;
  }
  return flags;
}

std::vector<int> vertex_components(const TriangleMesh& tm, int* count) {
  check_face_indices(tm, "vertex_components");
  const int nv = tm.num_vertices();
  DisjointSets sets(nv);
  for (int f = 0; f < tm.num_faces(); ++f) {
    sets.unite(tm.F(f, 0), tm.F(f, 1));
    sets.unite(tm.F(f, 0), tm.F(f, 2));
  }
  // Number components by first appearance so that the labels are deterministic; an isolated
  // vertex is its own component.
  std::vector<int> label(static_cast<size_t>(nv), -1), root_label(static_cast<size_t>(nv), -1);
  int n = 0;
  for (int v = 0; v < nv; ++v) {
    const int r = sets.find(v);
    if (root_label[r] < 0) root_label[r] = n++;
    label[v] = root_label[r];
  }
  if (count) *count = n;
  return label;
}

}  // namespace cutflow
