#include "cutflow/flatten/split_chart.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "edge_paths.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

namespace cutflow {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The edge graph (3D lengths) and which vertices are on the boundary.
struct Graph {
  EdgeGraph edges;
  std::vector<char> on_boundary;  // per vertex
};

Graph build_graph(const TriangleMesh& tm, const std::vector<int>& boundary) {
  Graph g{build_edge_graph(tm), std::vector<char>(tm.num_vertices(), 0)};
  for (int v : boundary) g.on_boundary[v] = 1;
  return g;
}

// Dijkstra from `sources` on 3D edge lengths (shortest_edge_paths), with parent vertices.
// interior_only: boundary vertices that are not sources are reached but never expanded,
// boundary edges are never used and `blocked` vertices are never entered, so every path found
// runs through the interior.
void dijkstra(const Graph& g, const std::vector<int>& sources, bool interior_only,
              const std::vector<char>& blocked, std::vector<double>& dist,
              std::vector<int>& parent) {
  std::vector<int> parent_edge;
  if (interior_only)
    shortest_edge_paths(
        g.edges, sources, [&](int v) { return !g.on_boundary[v]; },
        [&](int, int w, int e) {
          return !(!blocked.empty() && blocked[w]) && !g.edges.boundary_edge(e);
        },
        dist, parent_edge);
  else
    shortest_edge_paths(g.edges, sources, {}, {}, dist, parent_edge);
  parent.assign(parent_edge.size(), -1);
  for (size_t v = 0; v < parent_edge.size(); ++v)
    if (parent_edge[v] >= 0) parent[v] = g.edges.other_end(parent_edge[v], static_cast<int>(v));
}

std::vector<int> trace(const std::vector<int>& parent, int v) {
  std::vector<int> p{v};
  while (parent[p.back()] >= 0) p.push_back(parent[p.back()]);
  return p;
}

// The shortest interior path from the first `candidates` vertices of arc 1 to those of arc 2
// (positions from1..to1 and from2..to2 along the loop), candidates taken by the smallest
// |d_A − d_B|, d the edge-graph distances to the source sets A and B: the path then runs about
// half-way between A and B. Vertices whose edges are all boundary edges (the tip of a single
// triangle) cannot start an interior path and are not candidates.
std::vector<int> bisector_path(const Graph& g, const std::vector<int>& b,
                               const std::vector<int>& sources_a,
                               const std::vector<int>& sources_b, int from1, int to1, int from2,
                               int to2, size_t candidates) {
  const int nb = static_cast<int>(b.size());
  std::vector<double> di, dj;
  std::vector<int> parent;
  dijkstra(g, sources_a, false, {}, di, parent);
  dijkstra(g, sources_b, false, {}, dj, parent);
  auto crossings = [&](int from, int to) {
    std::vector<std::pair<double, int>> c;  // (|s|, vertex)
    for (int k = from;; k = (k + 1) % nb) {
      const int v = b[k];
      bool interior_edge = false;
      for (const auto& [w, e] : g.edges.adj[v])
        interior_edge = interior_edge || !g.edges.boundary_edge(e);
      if (interior_edge) c.push_back({std::abs(di[v] - dj[v]), v});
      if (k == to) break;
    }
    std::sort(c.begin(), c.end());
    if (c.size() > candidates) c.resize(candidates);
    return c;
  };
  const auto c1 = crossings(from1, to1), c2 = crossings(from2, to2);
  // One Dijkstra from all of arc 1's candidates at once (each vertex is reached from its
  // nearest source).
  std::vector<int> sources;
  for (const auto& [s1, a] : c1) sources.push_back(a);
  std::vector<double> dist;
  dijkstra(g, sources, true, {}, dist, parent);
  std::vector<int> best;
  double best_len = kInf;
  for (const auto& [s2, e] : c2)
    if (dist[e] > 0 && dist[e] < best_len) {
      best_len = dist[e];
      best = trace(parent, e);
    }
  return best;
}

// Split path for a boundary crossing between boundary edges i and j (positions in the loop).
// Arc 1 runs from b[i+1] to b[j], arc 2 from b[j+1] to b[i]; the path joins them half-way
// between edge i and edge j.
std::vector<int> bisector_path(const Graph& g, const std::vector<int>& b, int i, int j,
                               size_t candidates = 6) {
  const int nb = static_cast<int>(b.size());
  return bisector_path(g, b, {b[i], b[(i + 1) % nb]}, {b[j], b[(j + 1) % nb]}, (i + 1) % nb, j,
                       (j + 1) % nb, i, candidates);
}

// Split path through vertex v (a vertex of a flipped face): two legs to the boundary.
std::vector<int> two_leg_path(const Graph& g, const std::vector<int>& b,
                              const std::vector<double>& arc, int v) {
  const int n = static_cast<int>(g.on_boundary.size()), nb = static_cast<int>(b.size());
  std::vector<int> pos(n, -1);
  for (int k = 0; k < nb; ++k) pos[b[k]] = k;
  const double perimeter = arc[nb];
  auto arc_distance = [&](int p, int q) {
    const double d = std::abs(arc[pos[p]] - arc[pos[q]]);
    return std::min(d, perimeter - d);
  };
  std::vector<double> d1, d2;
  std::vector<int> p1, p2;
  std::vector<int> leg1;
  if (g.on_boundary[v]) {
    leg1 = {v};
  } else {
    dijkstra(g, {v}, true, {}, d1, p1);
    int a = -1;
    for (int w : b)
      if (d1[w] < kInf && (a < 0 || d1[w] < d1[a])) a = w;
    if (a < 0) return {};
    leg1 = trace(p1, a);  // a … v
  }
  const int a = leg1.front();
  const double len1 = g.on_boundary[v] ? 0.0 : d1[a];
  std::vector<char> blocked(n, 0);
  for (int w : leg1)
    if (w != v) blocked[w] = 1;
  dijkstra(g, {v}, true, blocked, d2, p2);
  int best = -1, fallback = -1;
  for (int w : b) {
    if (w == a || w == v || d2[w] == kInf) continue;
    if (arc_distance(a, w) >= len1 + d2[w] && (best < 0 || d2[w] < d2[best])) best = w;
    if (fallback < 0 || arc_distance(a, w) > arc_distance(a, fallback)) fallback = w;
  }
  if (best < 0) best = fallback;
  if (best < 0) return {};
  std::vector<int> leg2 = trace(p2, best);  // best … v
  std::reverse(leg2.begin(), leg2.end());   // v … best
  std::vector<int> path = leg1;             // a … v
  path.insert(path.end(), leg2.begin() + 1, leg2.end());
  return path;
}

// Faces on either side of `path`: flood fill across edges that are not on the path.
std::vector<int> face_sides(const TriangleMesh& tm, const Graph& g, const std::vector<int>& path,
                            int& parts) {
  std::vector<char> on_path(g.edges.ends.size(), 0);
  for (size_t k = 0; k + 1 < path.size(); ++k)
    for (const auto& [w, e] : g.edges.adj[path[k]])
      if (w == path[k + 1]) on_path[e] = 1;
  std::vector<int> side(tm.num_faces(), -1);
  parts = 0;
  for (int f0 = 0; f0 < tm.num_faces(); ++f0) {
    if (side[f0] >= 0) continue;
    std::vector<int> stack{f0};
    side[f0] = parts;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int e = g.edges.face_edge[3 * f + k];
        if (on_path[e]) continue;
        for (const auto& [h, kh] : g.edges.sides[e])
          if (side[h] < 0) {
            side[h] = parts;
            stack.push_back(h);
          }
      }
    }
    ++parts;
  }
  return side;
}

// The faces of `tm` with side[f] == s as a mesh of their own.
TriangleMesh sub_mesh(const TriangleMesh& tm, const std::vector<int>& side, int s,
                      std::vector<int>& vmap, std::vector<int>& fmap) {
  std::vector<int> local(tm.num_vertices(), -1);
  vmap.clear();
  fmap.clear();
  for (int f = 0; f < tm.num_faces(); ++f)
    if (side[f] == s) fmap.push_back(f);
  TriangleMesh out;
  out.F.resize(static_cast<Eigen::Index>(fmap.size()), 3);
  for (size_t i = 0; i < fmap.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const int v = tm.F(fmap[i], k);
      if (local[v] < 0) {
        local[v] = static_cast<int>(vmap.size());
        vmap.push_back(v);
      }
      out.F(static_cast<Eigen::Index>(i), k) = local[v];
    }
  out.V.resize(static_cast<Eigen::Index>(vmap.size()), 3);
  for (size_t i = 0; i < vmap.size(); ++i)
    out.V.row(static_cast<Eigen::Index>(i)) = tm.V.row(vmap[i]);
  return out;
}

bool is_disk(const TriangleMesh& tm) {
  try {
    const EdgeGraph g = build_edge_graph(tm);
    return euler_characteristic(tm, g) == 1 && boundary_loops(tm, g).size() == 1;
  } catch (const TopologyError&) {
    return false;  // pinched boundary
  }
}

// `m` cut along `path` into its two sides, each with its vertex and face maps into `m`.
struct TwoParts {
  TriangleMesh sub[2];
  std::vector<int> vm[2], fm[2];
};

// The two sides of `path`, when it cuts `m` into exactly two disks.
std::optional<TwoParts> cut_in_two(const TriangleMesh& m, const Graph& g,
                                   const std::vector<int>& path) {
  if (path.size() < 2) return std::nullopt;
  int parts = 0;
  const std::vector<int> side = face_sides(m, g, path, parts);
  if (parts != 2) return std::nullopt;
  TwoParts two;
  for (int s = 0; s < 2; ++s) two.sub[s] = sub_mesh(m, side, s, two.vm[s], two.fm[s]);
  if (!is_disk(two.sub[0]) || !is_disk(two.sub[1])) return std::nullopt;
  return two;
}

// Appends the path's edges (as input vertices) to out.split_edges; returns its 3D length.
double record_split(const TriangleMesh& m, const std::vector<int>& v2in,
                    const std::vector<int>& path, SplitFlattenResult& out) {
  double len = 0;
  for (size_t k = 0; k + 1 < path.size(); ++k) {
    out.split_edges.push_back({v2in[path[k]], v2in[path[k + 1]]});
    len += (m.V.row(path[k]) - m.V.row(path[k + 1])).norm();
  }
  out.split_length += len;
  return len;
}

}  // namespace

std::vector<int> split_path(const TriangleMesh& disk, const FlattenDiskResult& failed,
                            const Graph& g);

namespace {

struct Splitter {
  const SplitFlattenOptions& options;
  SplitFlattenResult& out;

  // depth: splits above this part; counted: those of them that count toward max_depth.
  void run(const TriangleMesh& m, const std::vector<int>& v2in, const std::vector<int>& f2in,
           int depth, int counted) {
    FlattenDiskOptions plain = options.flatten;
    plain.tutte_fallback = false;
    FlattenDiskResult r = flatten_disk(m, plain);
    const bool ok = r.flipped_triangles == 0 && r.boundary_simple;
    const int pieces_if_split = static_cast<int>(out.pieces.size()) + 2;
    if (!ok && pieces_if_split <= options.max_pieces) {
      const Graph g = build_graph(m, r.boundary);
      const std::vector<int> path = split_path(m, r, g);
      if (std::optional<TwoParts> two = cut_in_two(m, g, path)) {
        // A split that only shaves off a sliver (under 2% of the faces: a boundary crossing at
        // a corner or a thin tongue of the cut) does not count toward max_depth, so the part's
        // real failure still gets its splits. artdemo_nonmanifold --remesh auto: a 2,057-face
        // patch spent its 8 splits on pieces of 1-16 faces and ended as a 1,490-face Tutte
        // circle of mean |log area| 1.68, 0.147 of the input's 0.340. Every split makes both
        // parts smaller and max_pieces still bounds them.
        const bool shaved =
            50 * std::min(two->sub[0].num_faces(), two->sub[1].num_faces()) < m.num_faces();
        if (shaved || counted < options.max_depth) {
          const double len = record_split(m, v2in, path, out);
          std::ostringstream os;
          os << "split (" << (r.boundary_simple ? "" : "boundary crosses itself")
             << (r.boundary_simple || r.flipped_triangles == 0 ? "" : ", ")
             << (r.flipped_triangles > 0
                     ? std::to_string(r.flipped_triangles) + " flipped triangles"
                     : "")
             << ") along " << path.size() - 1 << " edges, length " << len << ", into "
             << two->sub[0].num_faces() << " + " << two->sub[1].num_faces() << " faces";
          out.notes.push_back(os.str());
          for (int s = 0; s < 2; ++s) {
            std::vector<int> v2(two->vm[s].size()), f2(two->fm[s].size());
            for (size_t i = 0; i < two->vm[s].size(); ++i) v2[i] = v2in[two->vm[s][i]];
            for (size_t i = 0; i < two->fm[s].size(); ++i) f2[i] = f2in[two->fm[s][i]];
            run(two->sub[s], v2, f2, depth + 1, counted + (shaved ? 0 : 1));
          }
          return;
        }
      }
    }
    if (!ok && options.flatten.tutte_fallback) {
      r = flatten_disk(m, options.flatten);
      for (const std::string& w : r.warnings) out.notes.push_back(w);
    }
    FlatPiece p;
    p.disk = m;
    p.vertex_to_input = v2in;
    p.face_to_input = f2in;
    p.flat = std::move(r);
    p.depth = depth;
    out.pieces.push_back(std::move(p));
  }
};

}  // namespace

std::vector<int> split_path(const TriangleMesh& disk, const FlattenDiskResult& failed) {
  return split_path(disk, failed, build_graph(disk, failed.boundary));
}

std::vector<int> split_path(const TriangleMesh& disk, const FlattenDiskResult& failed,
                            const Graph& g) {
  const std::vector<int>& b = failed.boundary;
  const int nb = static_cast<int>(b.size());
  if (nb < 3) return {};
  std::vector<double> arc(nb + 1, 0.0);  // 3D arc length along the loop up to position k
  for (int k = 0; k < nb; ++k)
    arc[k + 1] = arc[k] + (disk.V.row(b[k]) - disk.V.row(b[(k + 1) % nb])).norm();
  Eigen::MatrixX2d P(nb, 2);
  for (int k = 0; k < nb; ++k) P.row(k) = failed.uv.row(b[k]);
  // Crossing pairs farthest apart along the boundary first: the split then falls between two
  // large overlapping parts rather than next to a local kink. The next pair is tried when no
  // interior path separates one.
  std::vector<std::pair<double, std::array<int, 2>>> pairs;
  if (!failed.boundary_simple) {
    for (const auto& [i, j] : polygon_self_intersections(P, 256)) {
      if (j - i < 2 || (i == 0 && j == nb - 1)) continue;  // zero-length or folding adjacent edges
      const double d = std::abs(arc[j] - arc[i + 1]);
      pairs.push_back({std::min(d, arc[nb] - d), {i, j}});
    }
    std::sort(pairs.begin(), pairs.end(),
              [](const auto& x, const auto& y) { return x.first > y.first; });
    for (const auto& [sep, ij] : pairs) {
      std::vector<int> path = bisector_path(g, b, ij[0], ij[1]);
      if (!path.empty()) return path;
    }
  }
  // Flips (or only local folds of the boundary): through the flipped face with the largest
  // area, from its vertex farthest from the boundary polygon's graph (interior preferred).
  const Eigen::VectorXd area = signed_uv_areas(disk, failed.uv);
  int worst = -1;
  for (int f = 0; f < disk.num_faces(); ++f)
    if (area[f] <= 0 && (worst < 0 || area[f] < area[worst])) worst = f;
  std::vector<int> path;
  if (worst >= 0) {
    int v = -1;
    for (int k = 0; k < 3; ++k)
      if (!g.on_boundary[disk.F(worst, k)]) v = disk.F(worst, k);
    if (v < 0) v = disk.F(worst, 0);
    path = two_leg_path(g, b, arc, v);
  } else {
    // A fold of adjacent boundary edges without flips: split from the fold vertex.
    const auto folds = polygon_self_intersections(P, 1);
    if (!folds.empty()) path = two_leg_path(g, b, arc, b[folds[0][1]]);
  }
  if (!path.empty()) return path;
  // None of those exists. Measured on artdemo_nonmanifold's input (--remesh auto), where 4
  // charts fell back to Tutte circles for this reason alone: parts of 7-435 faces with two
  // boundary vertices at one 3D point (copies of one point of the non-manifold input), so the
  // map closes the slit between them, or a crossing right next to such a point, where the six
  // most balanced candidates have no interior path between them. Two wider searches:
  // (a) two boundary vertices at one flat point: a path separating them, half-way between;
  for (const auto& [i, j] : close_vertex_pairs(P, close_vertex_tolerance(P), 256)) {
    if (j - i < 2 || nb - (j - i) < 2) continue;  // neighbours: no vertex between them
    for (size_t candidates : {size_t{6}, static_cast<size_t>(nb)}) {
      path = bisector_path(g, b, {b[i]}, {b[j]}, i + 1, j - 1, (j + 1) % nb, (i + nb - 1) % nb,
                           candidates);
      if (!path.empty()) return path;
    }
  }
  // (b) each crossing, every vertex of both arcs a candidate.
  for (const auto& [sep, ij] : pairs) {
    path = bisector_path(g, b, ij[0], ij[1], static_cast<size_t>(nb));
    if (!path.empty()) return path;
  }
  return {};
}

SplitFlattenResult flatten_disk_split_along(const TriangleMesh& disk, const std::vector<int>& path,
                                            const SplitFlattenOptions& options) {
  SplitFlattenResult out;
  const std::optional<TwoParts> two = cut_in_two(disk, Graph{build_edge_graph(disk), {}}, path);
  if (!two) return out;
  std::vector<int> identity(disk.num_vertices());
  for (int i = 0; i < disk.num_vertices(); ++i) identity[i] = i;
  record_split(disk, identity, path, out);
  for (int s = 0; s < 2; ++s) Splitter{options, out}.run(two->sub[s], two->vm[s], two->fm[s], 1, 1);
  return out;
}

SplitFlattenResult flatten_disk_split(const TriangleMesh& disk,
                                      const SplitFlattenOptions& options) {
  SplitFlattenResult out;
  std::vector<int> v2in(disk.num_vertices()), f2in(disk.num_faces());
  for (int i = 0; i < disk.num_vertices(); ++i) v2in[i] = i;
  for (int f = 0; f < disk.num_faces(); ++f) f2in[f] = f;
  Splitter{options, out}.run(disk, v2in, f2in, 0, 0);
  return out;
}

}  // namespace cutflow
