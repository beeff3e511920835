#include "cutflow/flatten/cut_to_disk.h"

#include "cutflow/core/errors.h"
#include "cutflow/geometry/topology.h"
#include "edge_paths.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <unordered_map>

namespace cutflow {

namespace {

struct Dsu {
  std::vector<int> p;
  explicit Dsu(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int find(int x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  bool unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    p[b] = a;
    return true;
  }
};

// The extra cut grown by the steps below: cut edges and the vertices on the boundary or a cut.
struct CutMarks {
  CutMarks(int ne, int nv) : is_cut(ne, 0), on_cut(nv, 0) {}
  std::vector<char> is_cut;  // extra cut edges
  std::vector<char> on_cut;  // vertex on the boundary or an extra cut
  // Marks the tree path from v back to a source as cut.
  void cut_path_to_source(const EdgeGraph& t, int v, const std::vector<int>& parent_edge) {
    on_cut[v] = 1;
    while (parent_edge[v] >= 0) {
      const int e = parent_edge[v];
      is_cut[e] = 1;
      v = t.other_end(e, v);
      on_cut[v] = 1;
    }
  }
};

// (1) Join boundary loops greedily (Prim-like): from everything joined so far, the shortest
// path to the nearest loop not yet joined. Unjoined loops are terminals, so a path never runs
// through a third loop (that would join it twice and cut a piece off).
void join_boundary_loops(const EdgeGraph& t, const std::vector<std::vector<int>>& loops, int nv,
                         CutMarks& marks) {
  std::vector<char>& on_cut = marks.on_cut;
  if (loops.size() == 1) {
    for (int v : loops[0]) on_cut[v] = 1;
    return;
  }
  if (loops.empty()) return;
  std::vector<double> dist;
  std::vector<int> parent_edge;
  std::vector<int> loop_of(nv, -1);
  for (size_t l = 0; l < loops.size(); ++l)
    for (int v : loops[l]) loop_of[v] = static_cast<int>(l);
  std::vector<char> joined(loops.size(), 0);
  joined[0] = 1;
  for (int v : loops[0]) on_cut[v] = 1;
  for (size_t round = 1; round < loops.size(); ++round) {
    std::vector<int> sources;
    std::vector<char> terminal(nv, 0);
    for (int v = 0; v < nv; ++v) {
      if (on_cut[v])
        sources.push_back(v);
      else if (loop_of[v] >= 0 && !joined[loop_of[v]])
        terminal[v] = 1;
    }
    shortest_edge_paths(
        t, sources, [&](int v) { return !terminal[v]; }, {}, dist, parent_edge);
    int best = -1;
    for (int v = 0; v < nv; ++v)
      if (terminal[v] && dist[v] < std::numeric_limits<double>::infinity() &&
          (best < 0 || dist[v] < dist[best]))
        best = v;
    if (best < 0) throw TopologyError("cut_to_disk: a boundary loop cannot be reached");
    marks.cut_path_to_source(t, best, parent_edge);
    joined[loop_of[best]] = 1;
    for (int v : loops[loop_of[best]]) on_cut[v] = 1;
  }
}

// (2) Tree–cotree for the handles. The primal tree T is the shortest-path forest from the
// boundary-plus-cuts (contracted to one root), or from vertex 0 on a closed patch.
void cut_handles(const TriangleMesh& patch, const EdgeGraph& t, const DiskCutOptions& options,
                 CutMarks& marks) {
  const int nv = patch.num_vertices(), nf = patch.num_faces();
  const int ne = static_cast<int>(t.ends.size());
  const std::vector<double>& len = t.length;
  std::vector<double> dist;
  std::vector<int> parent_edge;
  std::vector<int> sources;
  for (int v = 0; v < nv; ++v)
    if (marks.on_cut[v]) sources.push_back(v);
  const bool closed = sources.empty();
  if (closed) sources.push_back(patch.F(0, 0));
  shortest_edge_paths(t, sources, {}, {}, dist, parent_edge);
  std::vector<char> in_tree(ne, 0);
  for (int v = 0; v < nv; ++v)
    if (parent_edge[v] >= 0) in_tree[parent_edge[v]] = 1;
  // The cotree: a maximal spanning tree of the dual graph over interior edges not in T and not
  // cut, weighted by the length of the loop each edge closes (d(a) + ℓ + d(b)), so that the
  // leftover generators close the shortest loops (Erickson & Whittlesey's greedy system).
  std::vector<int> dual_edges;
  for (int e = 0; e < ne; ++e)
    if (t.sides[e].size() == 2 && !in_tree[e] && !marks.is_cut[e]) dual_edges.push_back(e);
  auto loop_length = [&](int e) { return dist[t.ends[e][0]] + len[e] + dist[t.ends[e][1]]; };
  std::sort(dual_edges.begin(), dual_edges.end(),
            [&](int a, int b) { return loop_length(a) > loop_length(b); });
  Dsu faces(nf);
  std::vector<int> generators;
  for (int e : dual_edges)
    if (!faces.unite(t.sides[e][0][0], t.sides[e][1][0])) generators.push_back(e);
  // Cut graph = T ∪ generators with dangling branches pruned, i.e. each generator plus the tree
  // paths from its two ends down to the root set.
  for (int e : generators) {
    marks.is_cut[e] = 1;
    marks.cut_path_to_source(t, t.ends[e][0], parent_edge);
    marks.cut_path_to_source(t, t.ends[e][1], parent_edge);
  }
  if (closed && generators.empty()) {
    if (!options.slit_spheres)
      throw TopologyError("cut_to_disk: closed genus-0 patch (slit_spheres is off)");
    // Slit along the tree path to the farthest vertex. A slit of one edge would leave a disk
    // whose two boundary edges join the same two vertices, which the edge graph (keyed by the
    // ends) reads as one interior edge: still a sphere. So when the farthest vertex neighbours
    // the root, the next farthest adds a second leg. peterbilt_truck's input: two closed 62-face
    // panels fanned from one vertex, left without UVs.
    const auto farthest = [&](int skip) {
      int far = sources[0];
      for (int v = 0; v < nv; ++v)
        if (v != skip && dist[v] < std::numeric_limits<double>::infinity() && dist[v] > dist[far])
          far = v;
      return far;
    };
    const int far = farthest(-1);
    marks.cut_path_to_source(t, far, parent_edge);
    if (parent_edge[far] >= 0 && t.other_end(parent_edge[far], far) == sources[0])
      marks.cut_path_to_source(t, farthest(far), parent_edge);
  }
}

// (3) Cut: corners around a vertex stay one vertex when they are joined through uncut interior
// edges (union-find on corners 3f+k); each class becomes one disk vertex.
void split_along_cut(const TriangleMesh& patch, const EdgeGraph& t, const std::vector<char>& is_cut,
                     DiskCutResult& result) {
  const int nf = patch.num_faces();
  const int ne = static_cast<int>(t.ends.size());
  Dsu corners(3 * nf);
  for (int e = 0; e < ne; ++e) {
    if (is_cut[e] || t.sides[e].size() != 2) continue;
    const auto [f1, k1] = t.sides[e][0];
    const auto [f2, k2] = t.sides[e][1];
    for (int c1 : {k1, (k1 + 1) % 3})
      for (int c2 : {k2, (k2 + 1) % 3})
        if (patch.F(f1, c1) == patch.F(f2, c2)) corners.unite(3 * f1 + c1, 3 * f2 + c2);
  }
  std::vector<int> class_vertex(3 * nf, -1);
  result.disk.F.resize(nf, 3);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int r = corners.find(3 * f + k);
      if (class_vertex[r] < 0) {
        class_vertex[r] = static_cast<int>(result.vertex_to_patch.size());
        result.vertex_to_patch.push_back(patch.F(f, k));
      }
      result.disk.F(f, k) = class_vertex[r];
    }
  result.disk.V.resize(static_cast<Eigen::Index>(result.vertex_to_patch.size()), 3);
  for (size_t i = 0; i < result.vertex_to_patch.size(); ++i)
    result.disk.V.row(static_cast<Eigen::Index>(i)) = patch.V.row(result.vertex_to_patch[i]);
  for (int e = 0; e < ne; ++e)
    if (is_cut[e]) {
      result.cut_edges.push_back(t.ends[e]);
      result.extra_cut_length += t.length[e];
    }
}

}  // namespace

DiskCutResult cut_to_disk(const TriangleMesh& patch, const DiskCutOptions& options) {
  const int nv = patch.num_vertices(), nf = patch.num_faces();
  CUTFLOW_CHECK(nf > 0, "cut_to_disk: empty patch");
  int components = 0;
  vertex_components(patch, &components);
  CUTFLOW_CHECK(components == 1, "cut_to_disk: the patch has " + std::to_string(components) +
                                     " connected components (expected 1)");
  DiskCutResult result;
  const std::vector<std::vector<int>> loops = boundary_loops(patch);
  result.euler_characteristic_before = euler_characteristic(patch);
  result.boundary_loops_before = static_cast<int>(loops.size());
  result.genus_before = (2 - result.euler_characteristic_before - result.boundary_loops_before) / 2;
  result.was_disk = result.euler_characteristic_before == 1 && loops.size() == 1;
  if (result.was_disk) {
    result.disk = patch;
    result.vertex_to_patch.resize(nv);
    std::iota(result.vertex_to_patch.begin(), result.vertex_to_patch.end(), 0);
    return result;
  }

  const EdgeGraph t = build_edge_graph(patch);
  CutMarks marks(static_cast<int>(t.ends.size()), nv);
  join_boundary_loops(t, loops, nv, marks);
  cut_handles(patch, t, options, marks);
  split_along_cut(patch, t, marks.is_cut, result);

  const int chi = euler_characteristic(result.disk);
  const size_t disk_loops = boundary_loops(result.disk).size();
  if (chi != 1 || disk_loops != 1)
    throw TopologyError("cut_to_disk: result has χ = " + std::to_string(chi) + " and " +
                        std::to_string(disk_loops) + " boundary loops (patch: χ = " +
                        std::to_string(result.euler_characteristic_before) + ", " +
                        std::to_string(loops.size()) + " loops, " + std::to_string(nf) + " faces)");
  return result;
}

}  // namespace cutflow
