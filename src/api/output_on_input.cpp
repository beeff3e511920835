// Options::output_on "input" (output_on_input.h): the final level set carried from the remeshed
// surface to the loaded input by closest point and barycentric interpolation (transfer_fields.h),
// and the cut extracted there.

#include "output_on_input.h"

#include "cutflow/core/json_writer.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/geometry/closest_point.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/transfer_fields.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

namespace cutflow::api {

namespace {

// --- The input refined where its edges cannot carry the transferred labels ---
//
// A vertex level set on the input can only cut an input edge once, at the crossing interpolated
// between its two end values. Where the input is much coarser than the flow's surface (a CAD
// mesh of long slivers), a region of the flow can lie inside input faces without holding an
// input vertex: the transfer then loses it, and the regions on either side merge into one chart
// that the flow never flattened. Measured on chair.off (--remesh auto, the defaults): a chair
// leg of 12 slivers per side was three charts on the remeshed surface (regions 0, 3, 0 along
// it) and one chart of mean |log area| 0.45 on the input, 0.032 of the input's 0.085 (remeshed
// 0.059); truck.obj's input charts merged up to six remeshed ones.
//
// So each input edge is sampled at half the flow surface's local edge length (the longest edge
// of the closest face; a sample farther from the surface than a quarter of that is skipped) and
// the region (N regions: the smallest phi column; two: the sign of phi) read at every sample
// through the closest point. Where the label changes more than once along an edge, the two
// samples bracketing each change become vertices on that edge, and every input face with such
// vertices is triangulated again, best ear first. The surface does not move: the new vertices
// lie on the input's own edges, after its vertices in the output.
//
// Islands are not judged by their input vertices: f982895 gave islands of at most 3 input
// vertices their neighbours' region, and on coarse input faces such a vertex's star is large
// (--remesh auto, defaults, mean |log area| on the input against --output-on remeshed 0.0587 on
// chair.off and 0.0309 on truck.obj): chair 0.0632 with it, 0.0553 without; truck.obj 0.0901
// with it, 0.0530 without. The patches too small to be panels are judged by the area they cut
// out (remove_small_patches() below).
struct RefinedInput {
  TriangleMesh mesh;             // input vertices first, in order, then the new ones
  std::vector<int> face_parent;  // per face of mesh: its input face
  long edges_split = 0;
};

// The region at a surface point s: phi interpolated there, then as region_labels() (N regions)
// or by its sign (two: region 0 is phi < 0).
int label_at(const TriangleMesh& surface, const Eigen::MatrixXd& phi, bool multi_region,
             const SurfacePoint& s) {
  Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(phi.cols());
  for (int c = 0; c < 3; ++c) row += s.bary[c] * phi.row(surface.F(s.face, c));
  if (!multi_region) return row[0] < 0 ? 0 : 1;
  int best = 0;
  for (int k = 1; k < row.size(); ++k)
    if (row[k] < row[best]) best = k;  // ties stay with the lower index, as region_labels()
  return best;
}

// Smallest angle of a triangle (radians; 0 when degenerate).
double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  auto angle = [](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
    const Eigen::Vector3d u = q - p, v = r - p;
    return std::atan2(u.cross(v).norm(), u.dot(v));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

RefinedInput refine_for_labels(const TriangleMesh& input, const TriangleMesh& surface,
                               const Eigen::MatrixXd& phi, bool multi_region) {
  RefinedInput out;
  out.mesh = input;
  const int nf = input.num_faces();
  out.face_parent.resize(static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f) out.face_parent[static_cast<size_t>(f)] = f;
  if (nf == 0 || surface.num_faces() == 0) return out;
  const ClosestPointTree tree(surface);
  std::vector<double> size(static_cast<size_t>(surface.num_faces()));
  for (int f = 0; f < surface.num_faces(); ++f) {
    double l = 0;
    for (int k = 0; k < 3; ++k)
      l = std::max(
          l, (surface.V.row(surface.F(f, k)) - surface.V.row(surface.F(f, (k + 1) % 3))).norm());
    size[static_cast<size_t>(f)] = l;
  }
  // Per undirected input edge (a < b): the new vertices on it, by t from a.
  constexpr int kMaxSamples = 4096;
  std::unordered_map<long long, std::vector<std::pair<double, int>>> on_edge;
  std::vector<Eigen::Vector3d> added;
  const long long n = input.num_vertices();
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      int a = input.F(f, k), b = input.F(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      const long long key = a * n + b;
      if (on_edge.count(key)) continue;
      auto& points = on_edge[key];
      const Eigen::Vector3d pa = input.V.row(a), pb = input.V.row(b);
      const double len = (pb - pa).norm();
      if (!(len > 0)) continue;
      std::vector<double> ts{0.0};
      std::vector<int> labels;
      SurfacePoint s = tree.closest(pa);
      labels.push_back(label_at(surface, phi, multi_region, s));
      double t = 0;
      while (static_cast<int>(ts.size()) < kMaxSamples) {
        const double step =
            std::max(0.5 * size[static_cast<size_t>(s.face)] / len, 1.0 / kMaxSamples);
        t = std::min(1.0, t + step);
        const SurfacePoint near = tree.closest((1 - t) * pa + t * pb);
        if (t >= 1) {
          s = near;
          ts.push_back(t);
          labels.push_back(label_at(surface, phi, multi_region, s));
          break;
        }
        // A sample farther from the flow's surface than a quarter of its local edge length
        // (across a thin part whose remesh moved by up to the chord error) is not read.
        if (near.distance > 0.25 * size[static_cast<size_t>(near.face)]) continue;
        s = near;
        ts.push_back(t);
        labels.push_back(label_at(surface, phi, multi_region, s));
      }
      const size_t last = ts.size() - 1;
      if (last < 2) continue;  // no interior sample
      long switches = 0;
      for (size_t i = 0; i < last; ++i) switches += labels[i] != labels[i + 1];
      if (switches < 2) continue;  // one change: the crossing between the ends carries it
      std::vector<size_t> at;
      for (size_t i = 0; i < last; ++i)
        if (labels[i] != labels[i + 1]) {
          if (i > 0 && (at.empty() || at.back() != i)) at.push_back(i);
          if (i + 1 < last) at.push_back(i + 1);
        }
      if (at.empty()) continue;
      ++out.edges_split;
      for (size_t i : at) {
        points.emplace_back(ts[i], static_cast<int>(n + added.size()));
        added.push_back((1 - ts[i]) * pa + ts[i] * pb);
      }
    }
  if (added.empty()) return out;
  out.mesh.V.conservativeResize(static_cast<Eigen::Index>(n + added.size()), 3);
  for (size_t i = 0; i < added.size(); ++i)
    out.mesh.V.row(static_cast<Eigen::Index>(n + i)) = added[i].transpose();
  const Eigen::MatrixX3d& V = out.mesh.V;
  std::vector<Eigen::Vector3i> faces;
  std::vector<int> parents;
  faces.reserve(static_cast<size_t>(nf) + 2 * added.size());
  for (int f = 0; f < nf; ++f) {
    // The face's boundary in its orientation, and for each point the corner edges it lies on
    // (bit k: edge k from corner k to corner k + 1).
    std::vector<int> poly;
    std::vector<int> edges;
    for (int k = 0; k < 3; ++k) {
      const int a = input.F(f, k), b = input.F(f, (k + 1) % 3);
      poly.push_back(a);
      edges.push_back((1 << k) | (1 << ((k + 2) % 3)));
      const auto it = on_edge.find(static_cast<long long>(std::min(a, b)) * n + std::max(a, b));
      if (it == on_edge.end() || it->second.empty()) continue;
      std::vector<std::pair<double, int>> pts = it->second;
      std::sort(pts.begin(), pts.end());
      if (a > b) std::reverse(pts.begin(), pts.end());
      for (const auto& [t, v] : pts) poly.push_back(v), edges.push_back(1 << k);
    }
    if (poly.size() == 3) {
      faces.emplace_back(poly[0], poly[1], poly[2]);
      parents.push_back(f);
      continue;
    }
    // Ear clipping on the (convex) face. An ear (p, i, q) whose p and q lie on one side of the
    // face is not taken: its diagonal would run along that side (flat, or leaving a flat rest).
    // Among the others the one with the largest smallest angle goes first.
    while (poly.size() > 3) {
      const size_t m = poly.size();
      size_t best = m;
      double best_angle = -1;
      for (size_t i = 0; i < m; ++i) {
        const size_t p = (i + m - 1) % m, q = (i + 1) % m;
        if (edges[p] & edges[q]) continue;
        const double angle = min_angle(V.row(poly[p]), V.row(poly[i]), V.row(poly[q]));
        if (angle > best_angle) best_angle = angle, best = i;
      }
      if (best == m) break;  // cannot happen on a triangle; keeps the loop finite
      const size_t p = (best + m - 1) % m, q = (best + 1) % m;
      faces.emplace_back(poly[p], poly[best], poly[q]);
      parents.push_back(f);
      poly.erase(poly.begin() + static_cast<long>(best));
      edges.erase(edges.begin() + static_cast<long>(best));
    }
    faces.emplace_back(poly[0], poly[1], poly[2]);
    parents.push_back(f);
  }
  out.mesh.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i)
    out.mesh.F.row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
  out.face_parent = std::move(parents);
  return out;
}

// --- Patches of the carried regions too small to be panels ---
//
// Measured on chair.off (--remesh auto, the defaults): the flow's surface has 38 patches
// (components of one region), the input's cut 147, and 152 of its 172 charts hold under 0.1%
// of the area (106 under 0.001%; many are fans of 1-4 near-empty triangles around one vertex).
// They sit where the flow's boundaries pass next to an input vertex, mostly where two or
// three regions meet: the vertex is in its region by a small margin of the carried phi, its
// input neighbours are not, so its crossings lie next to it. 23 of the charts hold only
// vertices added on the input's edges above (a region crosses an edge, reaching no vertex).
// None of them is a region the flow resolved: each patch of the input's cut under one mean
// vertex area of the flow's surface (the unit of the flow's own island_area, flow_options.h)
// that borders another region goes to the region it shares the longest boundary with,
// smallest first, and the cut is extracted again. chair.off: 172 -> 47 charts (remeshed 39),
// mean |log area| 0.0545 -> 0.0566 (remeshed 0.0581). The cost, on oak_chair: 343 -> 79
// charts (remeshed 68), but 0.112 -> 0.135 (remeshed 0.131), because the small patches along
// three dowels were slits that held them open; without them each dowel is one chart near the
// flow's own prediction for it (mean |log area| 7-8). Keeping the small patches that border
// one patch only (holes) kept oak_chair at 0.112 but also at 324 charts (chair.off 70).
//
// A small patch that holds a cone point (a vertex off the mesh boundary whose angles sum to
// less than pi, an angle defect above pi) stays: handed over, the cone would lie inside the
// neighbour's chart, and a conformal map scales the area at distance r from a cone of angle
// sum theta by r^(2(2pi/theta - 1)), whatever the chart's size. The flow keeps such a patch
// as a hole at the tip: on artdemo_nonmanifold with the flow's islands kept (cf0bbab, reverted
// in 72daab0) the remeshed surface had six tips of defect 5.3-5.6, each in a cap of
// 0.0004-0.003% of the area; handed over on the input, each lay inside a chart of 50-280 faces
// and mean |log area| 4-13, and the input's mean |log area| was 0.430 against 0.128 on the
// remeshed surface. At HEAD's flow (islands removed) such caps were larger, and the rule moved
// only truck.obj, spider and oak_chair on the input (417, 166 and 75 charts; mean |log area|
// 0.0443 -> 0.0445, 0.1112 -> 0.1063, 0.1346 -> 0.1330).

struct Patches {
  std::vector<int> of_face;                       // per cut-mesh face: its patch
  std::vector<double> area;                       // per patch
  std::vector<int> region;                        // per patch
  std::vector<std::unordered_map<int, double>> border;  // per patch: neighbour patch -> length
  std::vector<char> open;  // per patch: holds an edge of the mesh boundary
};

// Patches of a region-labelled cut mesh: faces of one region joined across shared edges.
Patches patches_of(const MultiCutMesh& mc) {
  const TriangleMesh& tm = mc.tm;
  const int nf = tm.num_faces();
  std::vector<int> root(static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f) root[static_cast<size_t>(f)] = f;
  auto find = [&root](int x) {
    while (root[static_cast<size_t>(x)] != x)
      x = root[static_cast<size_t>(x)] = root[static_cast<size_t>(root[static_cast<size_t>(x)])];
    return x;
  };
  const long long n = tm.num_vertices();
  std::unordered_map<long long, std::vector<int>> faces_at;  // undirected edge -> its faces
  faces_at.reserve(static_cast<size_t>(3 * nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const long long a = tm.F(f, k), b = tm.F(f, (k + 1) % 3);
      faces_at[std::min(a, b) * n + std::max(a, b)].push_back(f);
    }
  for (const auto& [edge, faces] : faces_at)
    for (size_t i = 1; i < faces.size(); ++i)
      if (mc.face_region[static_cast<size_t>(faces[i])] ==
          mc.face_region[static_cast<size_t>(faces[0])])
        root[static_cast<size_t>(find(faces[i]))] = find(faces[0]);
  Patches p;
  p.of_face.assign(static_cast<size_t>(nf), -1);
  std::unordered_map<int, int> id;
  const Eigen::VectorXd area = face_areas(tm);
  for (int f = 0; f < nf; ++f) {
    const auto [it, fresh] = id.emplace(find(f), static_cast<int>(p.area.size()));
    if (fresh) {
      p.area.push_back(0);
      p.region.push_back(mc.face_region[static_cast<size_t>(f)]);
    }
    p.of_face[static_cast<size_t>(f)] = it->second;
    p.area[static_cast<size_t>(it->second)] += area[f];
  }
  p.border.resize(p.area.size());
  p.open.assign(p.area.size(), 0);
  for (const auto& [edge, faces] : faces_at) {
    if (faces.size() == 1) p.open[static_cast<size_t>(p.of_face[static_cast<size_t>(faces[0])])] = 1;
    const double len = (tm.V.row(static_cast<Eigen::Index>(edge / n)) -
                        tm.V.row(static_cast<Eigen::Index>(edge % n)))
                           .norm();
    for (size_t i = 0; i < faces.size(); ++i)
      for (size_t j = 0; j < faces.size(); ++j) {
        const int a = p.of_face[static_cast<size_t>(faces[i])];
        const int b = p.of_face[static_cast<size_t>(faces[j])];
        if (p.region[static_cast<size_t>(a)] != p.region[static_cast<size_t>(b)])
          p.border[static_cast<size_t>(a)][b] += len;
      }
  }
  return p;
}

// Hands the patches of region_labels(phi) under min_area that border another region to their
// neighbours (see above) and returns how many went; `mc` is the cut of the final phi. With two
// regions phi is [phi0, -phi0] and stays so.
int remove_small_patches(const TriangleMesh& on, Eigen::MatrixXd& phi, bool multi_region,
                         double min_area, const CutMeshOptions& cut_options, MultiCutMesh& mc) {
  constexpr int kMaxRounds = 8;  // a hand-over can leave a new small patch next to it
  // A small patch holding a cone point stays (see above). Interior vertices only: a sharp
  // corner of the mesh boundary stays on a chart's boundary whichever region it goes to.
  constexpr double kConeDefect = M_PI;
  const Eigen::VectorXd defect = vertex_angle_defects(on);
  const std::vector<char> on_boundary = boundary_vertex_flags(on);
  int removed = 0;
  mc = extract_multi_cut_mesh(on, phi, cut_options);
  for (int round = 0; round < kMaxRounds; ++round) {
    const Patches p = patches_of(mc);
    // The parent vertices of each patch (every patch holds one: each sub-face belongs to the
    // region of one corner of its parent face and touches that corner).
    std::vector<std::vector<int>> vertices(p.area.size());
    for (int f = 0; f < mc.tm.num_faces(); ++f)
      for (int k = 0; k < 3; ++k)
        if (const int v = mc.tm.F(f, k); v < mc.num_parent_vertices)
          vertices[static_cast<size_t>(p.of_face[static_cast<size_t>(f)])].push_back(v);
    for (auto& vs : vertices) {
      std::sort(vs.begin(), vs.end());
      vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
    }
    std::vector<char> is_small(p.area.size(), 0);
    for (size_t i = 0; i < p.area.size(); ++i) {
      bool cone = false;  // a hand-over would move it into a neighbour's interior
      for (int v : vertices[i])
        cone = cone || (!on_boundary[static_cast<size_t>(v)] && defect[v] > kConeDefect);
      is_small[i] = p.area[i] < min_area && !p.border[i].empty() && !cone;
    }
    // A patch without mesh boundary whose every neighbour is small would be closed up by the
    // hand-overs, and a closed patch is flattened cut open along a shortest path: its small
    // neighbours stay, as the holes it opens at. Measured on chair.off: a closed part of 56
    // faces with three such neighbours flattened at mean |log area| 4.46 against the flow's
    // expected 3.44 without them (status warning), within the expectation with them.
    std::vector<char> keep(p.area.size(), 0);
    for (size_t i = 0; i < p.area.size(); ++i) {
      if (p.open[i] || is_small[i] || p.border[i].empty()) continue;
      bool closes = true;
      for (const auto& [q, len] : p.border[i]) closes = closes && is_small[static_cast<size_t>(q)];
      if (closes)
        for (const auto& [q, len] : p.border[i]) keep[static_cast<size_t>(q)] = 1;
    }
    std::vector<int> small;
    for (size_t i = 0; i < p.area.size(); ++i)
      if (is_small[i] && !keep[i]) small.push_back(static_cast<int>(i));
    if (small.empty()) break;
    std::stable_sort(small.begin(), small.end(), [&p](int a, int b) {
      return p.area[static_cast<size_t>(a)] < p.area[static_cast<size_t>(b)];
    });
    std::vector<char> changed(p.area.size(), 0);
    int this_round = 0;
    for (int i : small) {
      // A neighbour handed over in this round has other borders now: next round.
      bool next_to_changed = false;
      std::unordered_map<int, double> by_region;
      for (const auto& [q, len] : p.border[static_cast<size_t>(i)]) {
        next_to_changed = next_to_changed || changed[static_cast<size_t>(q)];
        by_region[p.region[static_cast<size_t>(q)]] += len;
      }
      if (next_to_changed) continue;
      int to = -1;
      double longest = 0;
      for (const auto& [r, len] : by_region)
        if (to < 0 || len > longest || (len == longest && r < to)) to = r, longest = len;
      const int from = p.region[static_cast<size_t>(i)];
      // Its vertices go on the boundary: `to` by the least margin, every other region at
      // least as far off as `from` was inside, so the crossings around each vertex move next
      // to it and its star is shared among the neighbours' regions rather than given whole to
      // `to` (chair.off: 43 charts, mean |log area| 0.0557; given whole, 52 and 0.0584).
      constexpr double kLeast = std::numeric_limits<double>::denorm_min();
      for (int v : vertices[static_cast<size_t>(i)]) {
        const double depth = std::max(-phi(v, from), kLeast);
        for (int r = 0; r < phi.cols(); ++r) phi(v, r) = std::max(phi(v, r), depth);
        phi(v, to) = -kLeast;
        if (!multi_region) phi(v, from) = kLeast;  // phi stays [phi0, -phi0]
      }
      changed[static_cast<size_t>(i)] = 1;
      ++this_round;
    }
    if (this_round == 0) break;
    removed += this_round;
    mc = extract_multi_cut_mesh(on, phi, cut_options);
  }
  return removed;
}

}  // namespace

InputSurfaceCut cut_on_input(const TriangleMesh& input, const TriangleMesh& surface,
                             const Eigen::MatrixXd& phi, bool multi_region,
                             const TriangleMesh& flow_cut, const Eigen::VectorXd& flow_u,
                             const CutMeshOptions& cut_options) {
  const auto t0 = std::chrono::steady_clock::now();
  InputSurfaceCut out;
  RefinedInput refined = refine_for_labels(input, surface, phi, multi_region);
  out.surface = std::move(refined.mesh);
  const TriangleMesh& on = out.surface;
  const int n = on.num_vertices();
  FieldTransferStats phi_stats, u_stats;
  Eigen::MatrixXd phi_in = transfer_vertex_fields(surface, phi, on.V, &phi_stats);
  if (!multi_region) phi_in.conservativeResize(Eigen::NoChange, 2), phi_in.col(1) = -phi_in.col(0);
  const double min_patch_area =
      surface.num_vertices() > 0 ? face_areas(on).sum() / surface.num_vertices() : 0;
  MultiCutMesh mc;
  const int patches_removed =
      remove_small_patches(on, phi_in, multi_region, min_patch_area, cut_options, mc);
  if (multi_region) {
    out.lines = cut_polylines(mc);
    out.cut = as_cut_mesh(mc);
    const std::vector<int> labels = region_labels(phi_in);
    out.fields.emplace_back("region",
                            Eigen::Map<const Eigen::VectorXi>(labels.data(), n).cast<double>());
  } else {
    out.cut = extract_cut_mesh(on, phi_in.col(0), cut_options);
    out.lines = cut_polylines(out.cut);
    out.fields.emplace_back("phi", phi_in.col(0));
  }
  for (int& f : out.cut.face_parent) f = refined.face_parent[static_cast<size_t>(f)];
  const bool with_u =
      flow_u.size() > 0 && flow_u.size() == flow_cut.num_vertices() && flow_cut.num_faces() > 0;
  if (with_u) {
    out.u = transfer_vertex_fields(flow_cut, flow_u, out.cut.tm.V, &u_stats).col(0);
    out.fields.emplace_back("u", out.u.head(n));
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long cut_vertices = out.cut.tm.num_vertices() - out.cut.num_parent_vertices;
  JsonWriter j;
  j.begin_object().field("from_vertices", static_cast<long>(surface.num_vertices()));
  j.field("from_faces", static_cast<long>(surface.num_faces()));
  j.field("vertices", static_cast<long>(input.num_vertices()))
      .field("faces", static_cast<long>(input.num_faces()));
  j.field("edges_refined", refined.edges_split)
      .field("vertices_added", static_cast<long>(n - input.num_vertices()));
  j.field("patches_removed", static_cast<long>(patches_removed))
      .field("patch_min_area", min_patch_area);
  j.field("cut_mesh_faces", static_cast<long>(out.cut.tm.num_faces()))
      .field("cut_vertices", cut_vertices);
  j.field("max_distance", phi_stats.max_distance).field("mean_distance", phi_stats.mean_distance);
  j.field("u_transferred", with_u).field("seconds", seconds).end_object();
  out.json = j.str();
  char buf[420];
  std::snprintf(buf, sizeof buf,
                "output on the input: the level set carried from %d to %d vertices "
                "(closest point up to %.3g away; %d of them added on %ld input edges where the "
                "regions change within an edge), %d patches under %.3g (the flow surface's "
                "mean vertex area) given to their neighbours, %ld cut vertices, %.2f s",
                surface.num_vertices(), n, phi_stats.max_distance, n - input.num_vertices(),
                refined.edges_split, patches_removed, min_patch_area, cut_vertices, seconds);
  out.summary = buf;
  return out;
}

std::string with_carried_uv(const std::string& json, int tried, int taken, size_t charts,
                            double flow_flatten_seconds) {
  JsonWriter j;
  j.begin_object().field("charts_carried_tried", static_cast<long>(tried));
  j.field("charts_carried", static_cast<long>(taken)).field("charts", static_cast<long>(charts));
  j.field("flow_flatten_seconds", flow_flatten_seconds).end_object();
  const std::string more = j.str();  // "{...}": spliced into json's object
  if (json.size() < 2 || json.back() != '}' || more.size() <= 2) return json;
  return json.substr(0, json.size() - 1) + "," + more.substr(1);
}

}  // namespace cutflow::api
