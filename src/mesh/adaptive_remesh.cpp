// Curvature-adaptive remeshing (issue 21): the sizing field from a per-edge curvature estimate
// and the chord-error formula, then either our own split/collapse/flip/relax loop under that
// field, or CGAL's uniform isotropic remeshing per size class (see adaptive_remesh.h).

#include "cutflow/mesh/adaptive_remesh.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/parse_number.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iterator>
#include <memory>
#include <queue>
#include <utility>
#include <vector>

namespace cutflow {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Vec = Eigen::Vector3d;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Mesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

constexpr double kSliverAspect = 20;

Vec vec(const Point3& p) { return {p.x(), p.y(), p.z()}; }
Point3 point(const Vec& v) { return {v.x(), v.y(), v.z()}; }

// Whether a face with normal n_old would, with normal n_new, turn over by more than about 78
// degrees or lose its area: the fold test of every move the last resort tries.
bool turns_over(const Vec& n_old, const Vec& n_new) {
  return !(n_new.dot(n_old) > 0.2 * n_old.norm() * n_new.norm());
}

// Longest edge / shortest altitude, as face_aspect_ratio computes it (capped for degenerate).
double aspect(const Vec& a, const Vec& b, const Vec& c) {
  const double l2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  const double twice_area = (b - a).cross(c - a).norm();
  return twice_area > 0 ? std::min(l2 / twice_area, 1e8) : 1e8;
}

// Distance from x to the triangle t (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Vec& x, const std::array<Vec, 3>& t) {
  const Vec &a = t[0], &b = t[1], &c = t[2];
  const Vec ab = b - a, ac = c - a, ap = x - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (x - a).norm();
  const Vec bp = x - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (x - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (x - (a + d1 / (d1 - d3) * ab)).norm();
  const Vec cp = x - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (x - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (x - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (x - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1 / (va + vb + vc);
  return (x - (a + ab * vb * denom + ac * vc * denom)).norm();
}

struct Quality {
  long slivers = 0;
  double max_aspect = 0;
};

Quality quality_of(const Mesh& m) {
  Quality q;
  for (FaceIndex f : m.faces()) {
    const HalfedgeIndex h = m.halfedge(f);
    const double r = aspect(vec(m.point(m.source(h))), vec(m.point(m.target(h))),
                            vec(m.point(m.target(m.next(h)))));
    q.max_aspect = std::max(q.max_aspect, r);
    if (r > kSliverAspect) ++q.slivers;
  }
  return q;
}

double bbox_diagonal(const Mesh& m) {
  if (m.number_of_vertices() == 0) return 0;
  Vec lo = Vec::Constant(HUGE_VAL), hi = Vec::Constant(-HUGE_VAL);
  for (VertexIndex v : m.vertices()) {
    lo = lo.cwiseMin(vec(m.point(v)));
    hi = hi.cwiseMax(vec(m.point(v)));
  }
  return (hi - lo).norm();
}

// Sizing on the input's vertices: per non-feature edge, kappa_e = dihedral angle / distance
// between the two faces across it ((h1 + h2) / 3, h the altitudes onto the edge: the centroid
// distance of a regular triangulation); kappa at a vertex the largest of its edges'. Then the
// chord-error length, clamped, and limited to gradation x distance from smaller sizes (Dijkstra).
std::vector<double> sizing_field(const Mesh& m, const Mesh::Property_map<EdgeIndex, bool>& fixed,
                                 double eps, double hmin, double hmax, double gradation) {
  std::vector<double> kappa(m.num_vertices(), 0.0);
  for (EdgeIndex e : m.edges()) {
    if (fixed[e] || m.is_border(e)) continue;
    const HalfedgeIndex h = m.halfedge(e), o = m.opposite(h);
    const Vec a = vec(m.point(m.source(h))), b = vec(m.point(m.target(h)));
    const Vec c = vec(m.point(m.target(m.next(h)))), d = vec(m.point(m.target(m.next(o))));
    const Vec n1 = (b - a).cross(c - a), n2 = (a - b).cross(d - b);
    const double len = (b - a).norm();
    const double A1 = n1.norm(), A2 = n2.norm();
    if (!(len > 0) || !(A1 > 1e-14 * len * len) || !(A2 > 1e-14 * len * len)) continue;
    const double cosang = std::clamp(n1.dot(n2) / (A1 * A2), -1.0, 1.0);
    const double angle = std::acos(cosang);
    const double dist = (A1 / len + A2 / len) / 3;
    const double k = angle / dist;
    for (VertexIndex v : {m.source(h), m.target(h)}) kappa[v.idx()] = std::max(kappa[v.idx()], k);
  }
  std::vector<double> h(m.num_vertices(), hmax);
  for (VertexIndex v : m.vertices()) {
    const double k = kappa[v.idx()];
    double len = hmax;
    if (k > 0) {
      const double s = 6 * eps / k - 3 * eps * eps;
      len = s > 0 ? std::sqrt(s) : hmin;
    }
    h[v.idx()] = std::clamp(len, hmin, hmax);
  }
  // Gradation: h(v) <= h(u) + gradation |uv|, smallest first.
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (VertexIndex v : m.vertices()) queue.emplace(h[v.idx()], static_cast<int>(v.idx()));
  while (!queue.empty()) {
    const auto [hv, vi] = queue.top();
    queue.pop();
    if (hv > h[vi]) continue;
    const VertexIndex v(vi);
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(v, m)) {
      const VertexIndex u = m.source(hh);
      const double bound = hv + gradation * (vec(m.point(u)) - vec(m.point(v))).norm();
      if (bound < h[u.idx()]) {
        h[u.idx()] = bound;
        queue.emplace(bound, static_cast<int>(u.idx()));
      }
    }
  }
  return h;
}

// Components smaller than the chord error (bounding-box diagonal below eps) with a face above
// max_aspect: no remeshing within the chord error can give them good triangles, and all of them
// lies within eps of any of its points. peterbilt_truck's loader output has such lone triangles
// (0.13 long, aspect 34-35, each a face repeated in the input); fill_tiny_holes() made each into a
// closed two-face pillow, and one later collapsed to a face of zero area. Returns the faces removed.
long remove_tiny_components(Mesh& m, double eps, double max_aspect) {
  auto part = m.add_property_map<FaceIndex, std::size_t>("f:cutflow_tiny_part", 0).first;
  const std::size_t parts = PMP::connected_components(m, part);
  std::vector<Vec> lo(parts, Vec::Constant(HUGE_VAL)), hi(parts, Vec::Constant(-HUGE_VAL));
  std::vector<char> bad(parts, 0);
  for (FaceIndex f : m.faces()) {
    const std::size_t c = part[f];
    const HalfedgeIndex h = m.halfedge(f);
    const Vec a = vec(m.point(m.source(h))), b = vec(m.point(m.target(h))),
              d = vec(m.point(m.target(m.next(h))));
    for (const Vec& x : {a, b, d}) lo[c] = lo[c].cwiseMin(x), hi[c] = hi[c].cwiseMax(x);
    if (aspect(a, b, d) > max_aspect) bad[c] = 1;
  }
  std::vector<std::size_t> drop;
  for (std::size_t c = 0; c < parts; ++c)
    if (bad[c] && (hi[c] - lo[c]).norm() < eps) drop.push_back(c);
  long removed = 0;
  if (!drop.empty()) {
    for (FaceIndex f : m.faces())
      if (std::binary_search(drop.begin(), drop.end(), part[f])) ++removed;
    PMP::remove_connected_components(m, drop, part);
  }
  m.remove_property_map(part);
  m.collect_garbage();
  return removed;
}

// Sharp edges (CGAL) or'ed with the boundary: the edges the remeshing keeps.
long mark_constraints(const Mesh& m, double feature_angle,
                      Mesh::Property_map<EdgeIndex, bool>& fixed) {
  PMP::detect_sharp_edges(m, feature_angle, fixed);
  long features = 0;
  for (EdgeIndex e : m.edges()) {
    if (m.is_border(e))
      fixed[e] = true;
    else if (fixed[e])
      ++features;
  }
  return features;
}

// The split / collapse / flip / relax loop under a sizing field.
class SizingRemesher {
 public:
  // trees[c]: the input's component c; part: each vertex's component (its projection target).
  SizingRemesher(Mesh& m, const Mesh& reference, const std::vector<std::unique_ptr<Tree>>& trees,
                 Mesh::Property_map<VertexIndex, int> part, double eps, double hmin,
                 double gradation, long face_limit)
      : m_(m), reference_(reference), trees_(trees), part_(part), eps_(eps), hmin_(hmin),
        gradation_(gradation), face_limit_(face_limit) {
    m_.set_recycle_garbage(false);
    h_ = m_.property_map<VertexIndex, double>("v:cutflow_h").first;
    fixed_ = m_.property_map<EdgeIndex, bool>("e:cutflow_fixed").first;
    kind_ = m_.add_property_map<VertexIndex, int>("v:cutflow_kind", 0).first;
    tip_offset_ = m_.add_property_map<VertexIndex, double>("v:cutflow_tip_offset", 0.0).first;
    trim_ = m_.add_property_map<EdgeIndex, bool>("e:cutflow_trim", false).first;
    needle_side_ = m_.add_property_map<EdgeIndex, bool>("e:cutflow_needle_side", false).first;
    needle_vertex_ = m_.add_property_map<VertexIndex, bool>("v:cutflow_needle", false).first;
    for (VertexIndex v : m_.vertices()) kind_[v] = classify(v);
  }

  void run(int iterations, double max_aspect) {
    // Needles first: a CAD fan of long thin triangles bisected by the splits only gives more
    // needles (peterbilt_truck: 113k -> 907k faces in the first round, 658k above aspect 10).
    // Their short edges are collapsed before any split, new edges up to the longest one there,
    // if shorter than 0.8 x the target (the loop would collapse them anyway). Measured on
    // peterbilt: 9,906 collapses (113k -> 94k faces), the first split round still reaches the
    // limit, 929 faces above aspect 10 at the end (2,655 before). With caps mended here too it was
    // 1,329, and spider got 67 degenerate faces (0 without).
    fill_tiny_holes();
    needles_blunted_ = blunt_needles(max_aspect);
    before_splits_ = true;
    cleanup_rounds(max_aspect, /*caps=*/false);
    before_splits_ = false;
    // Each round refines by at most two halvings, and quality flips come before the collapses:
    // slivers refined to the sizing in one round are bisected into slivers (a fan of long needles
    // around a vertex, a thin CAD bar), which the collapses cannot undo until flips have made
    // them into fatter triangles. Measured on peterbilt_truck (113k faces; face limit 906k): with
    // every split pass in the first round and no flips, 94k -> 490k -> 894k faces (the limit) in
    // two rounds, 695k faces above aspect 10 after the loop, 95-125 s in all; so, 94k -> 101k ->
    // 161k -> 201k -> 188k -> 179k faces, 5,057 above 10 after the loop, no limit, 38 s.
    for (int it = 0; it < iterations; ++it) {
      split_long_edges(/*passes=*/2);
      flip_for_quality();
      collapse_short_edges();
      flip_for_valence();
      relax();
    }
    // Repair rounds: faces still above max_aspect whose corners are all constrained cannot be
    // fixed by moving vertices (a narrow face between two feature lines): the sizing there drops
    // to the face's width, and the loop runs again. Faces with a free corner are left to the
    // cleanup, as are lines closer than the chord error (zipped there): on peterbilt_truck the
    // shrinking on every bad face is what ran into the face limit (see run()'s measurements).
    for (int round = 0; round < 4; ++round) {
      flip_for_quality();
      long bad = 0;
      for (FaceIndex f : m_.faces()) {
        const HalfedgeIndex h = m_.halfedge(f);
        const VertexIndex a = m_.source(h), b = m_.target(h), c = m_.target(m_.next(h));
        const Vec pa = vec(m_.point(a)), pb = vec(m_.point(b)), pc = vec(m_.point(c));
        if (aspect(pa, pb, pc) <= max_aspect) continue;
        const double lmax = std::max({(pb - pa).norm(), (pc - pb).norm(), (pa - pc).norm()});
        const double width = (pb - pa).cross(pc - pa).norm() / lmax;
        // Only between lines: a free corner can move (relax, cleanup), and lines closer than
        // the chord error are zipped by the cleanup.
        if (kind_[a] == 0 || kind_[b] == 0 || kind_[c] == 0 || !(width >= eps_)) continue;
        ++bad;
        for (VertexIndex v : {a, b, c}) h_[v] = std::max(hmin_, std::min(h_[v], 2.5 * width));
      }

      if (bad == 0) break;
      split_long_edges();
      collapse_short_edges();
      flip_for_quality();
      relax();
      flip_for_quality();
    }
    cleanup(max_aspect);
    // Strips: faces still above max_aspect with all three corners on lines or the boundary span
    // a strip of surface narrower than the minimum size, mostly between two boundaries closer
    // than the chord error (truck.obj's and artdemo's thin rims, chair.off's 0.85 x 0.013
    // components), which cannot be zipped. Good triangles there need edges of a few widths along
    // the strip (a zigzag of base s across a width w has aspect s / w): the sizing drops to
    // 3 x the width, down to kStripFloor x the minimum size, graded outwards, and the loop and
    // the cleanup run again.
    for (int round = 0; round < 6; ++round) {
      if (narrow_strip_sizes(max_aspect) == 0) break;
      split_long_edges();
      collapse_short_edges();
      flip_for_quality();
      relax();
      flip_for_quality();
      cleanup_rounds(max_aspect);
    }
    last_resort(max_aspect);
  }

  // The faces above max_aspect, worst first: the mending passes take them in that order.
  std::vector<FaceIndex> faces_above(double max_aspect) const {
    std::vector<std::pair<double, FaceIndex>> bad;
    for (FaceIndex f : m_.faces()) {
      const double r = face_aspect(f);
      if (r > max_aspect) bad.emplace_back(r, f);
    }
    std::sort(bad.begin(), bad.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<FaceIndex> faces;
    for (const auto& item : bad) faces.push_back(item.second);
    return faces;
  }

  // The last resort on faces still above max_aspect: an edge of the face shorter than the chord
  // error collapses whatever its ends are (corners and lines merge, the lines within eps of the
  // vertex that goes), if the new faces are all at most max_aspect or the worst of them is better
  // than the worst before; else mend_cap() as in the cleanup, its join under the same rule.
  // A collapse refused by the link condition is tried once more after
  // open_separating_triangles(), which is undone if it still fails. Quality flips follow each
  // round. Measured on peterbilt_truck: 70 -> 52 faces above aspect 10 with the collapses, 38
  // with mend_cap() too, 25 (max 14.2) with the separating triangles opened, 21 (max 12.9) with
  // move_to_best() after them on free corners, 14 (max 13.2) on line corners too. Most refusals
  // were the link condition's, in zero-thickness two-sided panels (each face repeated reversed on
  // the same vertices in the input: a wedge of them near (+-53, -132, 275)). The faces left had
  // a corner of two feature lines 4-6 degrees apart (those tips are cut before the loop now,
  // blunt_needles()) or a fin's tip turned into a spike: blunt_spike() as the last try, 0 left.
  void last_resort(double max_aspect) {
    force_ = true;
    force_aspect_ = max_aspect;
    for (int round = 0; round < 8; ++round) {
      const std::vector<FaceIndex> bad = faces_above(max_aspect);
      if (bad.empty()) break;
      long mended = 0;
      for (const FaceIndex f : bad) {
        if (m_.is_removed(f) || face_aspect(f) <= max_aspect) continue;
        HalfedgeIndex hs[3];  // by increasing length
        hs[0] = m_.halfedge(f), hs[1] = m_.next(hs[0]), hs[2] = m_.next(hs[1]);
        std::sort(hs, hs + 3, [&](HalfedgeIndex a, HalfedgeIndex b) {
          return length(m_.edge(a)) < length(m_.edge(b));
        });
        bool f_done = false;
        for (HalfedgeIndex h : hs) {
          if (!(length(m_.edge(h)) < eps_)) break;
          const HalfedgeIndex first =
              kind_[m_.source(h)] <= kind_[m_.target(h)] ? h : m_.opposite(h);
          const HalfedgeIndex second = m_.opposite(first);
          const VertexIndex end1 = m_.target(first), end2 = m_.target(second);
          VertexIndex kept;
          link_refused_ = false;
          if (try_collapse(first, kNoLengthLimit))
            kept = end1;
          else if (try_collapse(second, kNoLengthLimit))
            kept = end2;
          else if (link_refused_ && open_separating_triangles(first) &&
                   try_collapse(first, kNoLengthLimit))
            kept = end1;
          else {
            close_opened();
            continue;
          }
          reclassify_around(kept);
          ++cleanup_collapses_, ++mended;
          f_done = true;
          break;
        }
        // Else a cap's long edge flipped, or split at the apex's foot and the two joined.
        if (!f_done && mend_cap(hs[2], kNoLengthLimit)) ++mended, f_done = true;
        // Else a free corner, or one on a line, moved to where the worst face around it is best.
        if (!f_done)
          for (HalfedgeIndex h : hs)
            if (!m_.is_removed(f) && kind_[m_.target(h)] <= 1 && move_to_best(m_.target(h))) {
              ++mended;
              f_done = true;
              break;
            }
        // Else a spike of three faces at a corner of f cut off (blunt_spike()).
        if (!f_done)
          for (HalfedgeIndex h : hs)
            if (!m_.is_removed(f) && blunt_spike(m_.target(h), max_aspect)) {
              ++mended;
              break;
            }
      }
      flip_for_quality();
      if (mended == 0) break;
    }
    force_ = false;
  }

  // The link condition refuses to collapse h's edge (v0, v1) when a third vertex w joins both
  // without being one of the edge's two face apexes: the triangle (v0, v1, w) separates the
  // surface. In peterbilt_truck's zero-thickness two-sided panels, w is a fold vertex joined to
  // v1 by a diagonal of the other side. Those edges (v1, w) are split at their midpoints
  // (constrained if they were), so the triangles are gone, unless a split would make a face worse
  // than max(its two faces before, max_aspect): then nothing is split (without that check
  // peterbilt_truck had 50 faces above 10 after the last resort, max 3,910, against 38 without
  // the splits). Returns whether anything was split.
  bool open_separating_triangles(HalfedgeIndex h) {
    const VertexIndex v0 = m_.source(h), v1 = m_.target(h);
    VertexIndex top, bottom;
    if (!m_.is_border(h)) top = m_.target(m_.next(h));
    if (!m_.is_border(m_.opposite(h))) bottom = m_.target(m_.next(m_.opposite(h)));
    std::vector<HalfedgeIndex> cut;
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(v1, m_)) {
      const VertexIndex w = m_.source(hh);
      if (w == v0 || w == top || w == bottom) continue;
      if (CGAL::halfedge(v0, w, m_).second) cut.push_back(hh);
    }
    // Only splits whose four faces are no worse than max(the two faces before, max_aspect).
    for (HalfedgeIndex hh : cut) {
      const VertexIndex w = m_.source(hh);
      const Vec mid = 0.5 * (p(w) + p(v1));
      double before = 0, after = 0;
      for (HalfedgeIndex g : {hh, m_.opposite(hh)}) {
        if (m_.is_border(g)) continue;
        const Vec x = p(m_.target(m_.next(g)));
        before = std::max(before, face_aspect(m_.face(g)));
        after = std::max({after, aspect(p(w), mid, x), aspect(mid, p(v1), x)});
      }
      if (after > std::max(before, force_aspect_)) return false;
    }
    opened_.clear();
    for (HalfedgeIndex hh : cut) {
      const VertexIndex w = m_.source(hh);
      const auto [g, found] = CGAL::halfedge(w, v1, m_);
      if (found) opened_.emplace_back(split(g), w);
    }
    return !cut.empty();
  }

  // Undoes open_separating_triangles(): each new vertex back into the end it came from.
  void close_opened() {
    for (const auto& [mv, w] : opened_) {
      if (m_.is_removed(mv)) continue;
      const auto [g, found] = CGAL::halfedge(mv, w, m_);
      if (found) try_collapse(g, kNoLengthLimit);
    }
    opened_.clear();
  }
  std::vector<std::pair<VertexIndex, VertexIndex>> opened_;

  // The worst aspect of v's faces with v at q (HUGE_VAL when a face would turn over by more than
  // about 78 degrees or lose its area).
  double ring_worst(VertexIndex v, const Vec& q) const {
    double worst = 0;
    for (FaceIndex f : CGAL::faces_around_target(m_.halfedge(v), m_)) {
      if (f == Mesh::null_face()) continue;
      Vec t[3];
      HalfedgeIndex x = m_.halfedge(f);
      for (int i = 0; i < 3; ++i, x = m_.next(x)) t[i] = m_.target(x) == v ? q : p(m_.target(x));
      const Vec n_old = normal(f), n_new = (t[1] - t[0]).cross(t[2] - t[0]);
      if (turns_over(n_old, n_new)) return HUGE_VAL;
      worst = std::max(worst, aspect(t[0], t[1], t[2]));
    }
    return worst;
  }

  // A free vertex moved, within the chord error, to the best of a few points towards the
  // centroid of its neighbours and towards each of them (projected onto its input part), if that
  // lowers the worst aspect of its faces; a line vertex likewise along its line, part of the way
  // to either line neighbour. Returns whether it moved.
  bool move_to_best(VertexIndex v) {
    if (part_[v] < 0) return false;
    const Vec pv = p(v);
    Vec c = Vec::Zero();
    std::vector<Vec> ring;
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(v, m_)) ring.push_back(p(m_.source(hh)));
    if (ring.size() < 3) return false;
    for (const Vec& x : ring) c += x / static_cast<double>(ring.size());
    std::vector<Vec> aims = ring;
    aims.push_back(c);
    if (kind_[v] == 1) {
      // A line vertex slides along its line, part of the way to either line neighbour.
      aims.clear();
      for (HalfedgeIndex hh : CGAL::halfedges_around_target(v, m_))
        if (fixed_[m_.edge(hh)]) aims.push_back(p(m_.source(hh)));
      double best = ring_worst(v, pv);
      Vec best_q = pv;
      for (const Vec& aim : aims)
        for (double t : {0.1, 0.2, 0.35}) {
          const Vec q = pv + t * (aim - pv);
          if (!((q - pv).norm() < eps_)) continue;  // the line moves by less than eps
          const double w = ring_worst(v, q);
          if (w < best) best = w, best_q = q;
        }
      if (best_q == pv) return false;
      m_.point(v) = point(best_q);
      return true;
    }
    double best = ring_worst(v, pv);
    Vec best_q = pv;
    for (const Vec& aim : aims)
      for (double t : {0.15, 0.35, 0.6, 1.0}) {
        if (&aim != &aims.back() && t > 0.35) continue;  // towards a neighbour: part of the way
        Vec q = pv + t * (aim - pv);
        q = vec(trees_[part_[v]]->closest_point(point(q)));
        if (!((q - pv).norm() < eps_)) continue;
        const double w = ring_worst(v, q);
        if (w < best) best = w, best_q = q;
      }
    if (best_q == pv) return false;
    m_.point(v) = point(best_q);
    return true;
  }

  // Needle corners: a corner T whose fan has a sector between two constrained edges (feature
  // lines or the boundary) e1 = (T, a) and e2 = (T, b) with an angle at T below
  // asin(1 / max_aspect). Every face there has an angle below that at T, so (aspect >= 1 / sin)
  // an aspect ratio above max_aspect in any triangulation while T stays on both lines:
  // peterbilt_truck's zero-thickness two-sided panels end in such tips (2.6 degrees, both sides
  // between the same two fold lines). The tip is cut off at distance d (kBluntFraction x the
  // chord error, at most half of either edge) from T: e1 and e2 split at A and B, T collapsed
  // into A, so the two lines end in a trim edge AB (constrained, never collapsed, its corners
  // about 90 degrees) of width 2 d sin(angle / 2). The surface moves by less than d; the sides of
  // a two-sided panel share T, e1 and e2 and are cut together. Only when every sector below the
  // angle is bounded by the same two edges and no face left around T turns over. Returns how
  // many tips were cut.
  static constexpr double kBluntFraction = 0.5;
  long blunt_needles(double max_aspect) {
    const double needle_angle = std::asin(1 / max_aspect);
    std::vector<VertexIndex> corners;
    for (VertexIndex v : m_.vertices())
      if (kind_[v] == 2) corners.push_back(v);
    long blunted = 0;
    for (VertexIndex t : corners) {
      if (m_.is_removed(t)) continue;
      std::vector<HalfedgeIndex> hs;  // x_i -> t; face(hs[i]) lies between edges i and i + 1
      for (HalfedgeIndex h : CGAL::halfedges_around_target(t, m_)) hs.push_back(h);
      const std::size_t k = hs.size();
      auto constrained = [&](std::size_t i) {
        return fixed_[m_.edge(hs[i % k])] || m_.is_border(m_.edge(hs[i % k]));
      };
      std::vector<std::size_t> ends;  // the bounding edges of the needle sectors
      bool wide = false;  // a sector at T that is not a needle
      for (std::size_t c = 0; c < k; ++c) {
        if (!constrained(c) || m_.is_border(hs[c])) continue;
        double angle = 0;
        std::size_t j = c;
        do {
          const Vec u = p(m_.source(hs[j % k])) - p(t), w = p(m_.source(hs[(j + 1) % k])) - p(t);
          angle += std::atan2(u.cross(w).norm(), u.dot(w));
          ++j;
        } while (!constrained(j));
        if (angle < needle_angle && j % k != c) {
          ends.push_back(c);
          ends.push_back(j % k);
        } else {
          wide = true;
        }
      }
      std::sort(ends.begin(), ends.end());
      ends.erase(std::unique(ends.begin(), ends.end()), ends.end());
      if (ends.size() != 2) continue;
      // Only the tips of two-sided panels: every sector a needle, T not on the boundary. A
      // one-sided tip is an ear for trim_tip(); a corner with a wide sector too is mended by the
      // cleanup's zips and corner merges. Measured on peterbilt_truck (without the sizes below):
      // all its 132 needle corners cut, 340,547 faces and 845 above aspect 10; the 55 without a
      // wide sector, 201,805 and 1; its 2 two-sided tips, 201,065 and 0.
      if (wide || on_border(t)) continue;
      const VertexIndex a = m_.source(hs[ends[0]]), b = m_.source(hs[ends[1]]);
      const Vec pt = p(t), pa = p(a), pb = p(b);
      const double d = std::min({kBluntFraction * eps_, 0.5 * (pa - pt).norm(), 0.5 * (pb - pt).norm()});
      const Vec qa = pt + d * (pa - pt).normalized(), qb = pt + d * (pb - pt).normalized();
      // The faces left around T (at A after the collapse), none turned over or degenerate: a face
      // on e1 loses its part at T; one on e2 keeps (T, B, x) as (A, B, x); the others get A.
      bool ok = m_.degree(t) >= 3;
      for (HalfedgeIndex h : hs) {
        if (!ok || m_.is_border(h)) continue;
        Vec q[3];
        HalfedgeIndex x = m_.halfedge(m_.face(h));
        bool on_e1 = false;
        for (int i = 0; i < 3; ++i, x = m_.next(x)) {
          const VertexIndex v = m_.target(x);
          on_e1 = on_e1 || v == a;
          q[i] = v == t ? qa : v == b ? qb : p(v);
        }
        if (on_e1) continue;
        const Vec n_old = normal(m_.face(h)), n_new = (q[1] - q[0]).cross(q[2] - q[0]);
        if (turns_over(n_old, n_new)) ok = false;
      }
      if (!ok) continue;
      const VertexIndex va = split(CGAL::halfedge(t, a, m_).first, d / (pa - pt).norm());
      const VertexIndex vb = split(CGAL::halfedge(t, b, m_).first, d / (pb - pt).norm());
      const HalfedgeIndex g = CGAL::halfedge(t, va, m_).first;
      if (!CGAL::Euler::does_satisfy_link_condition(m_.edge(g), m_)) continue;
      // The faces of (T, A) go; their edges (T, x) and (A, x) become one.
      std::vector<std::pair<VertexIndex, bool>> merged;
      for (HalfedgeIndex s : {g, m_.opposite(g)}) {
        if (m_.is_border(s)) continue;
        const VertexIndex x = m_.target(m_.next(s));
        merged.emplace_back(x, x == vb || fixed_[m_.edge(m_.next(s))] ||
                                   fixed_[m_.edge(m_.prev(s))]);
      }
      const double ha = h_[va];
      const int part = part_[va];
      const VertexIndex kept = CGAL::Euler::collapse_edge(m_.edge(g), m_);
      m_.point(kept) = point(qa);
      h_[kept] = ha;
      part_[kept] = part;
      for (const auto& [x, f] : merged) {
        const auto [e, found] = CGAL::halfedge(kept, x, m_);
        if (found) fixed_[m_.edge(e)] = f;
      }
      const auto [trim, found] = CGAL::halfedge(kept, vb, m_);
      if (found) fixed_[m_.edge(trim)] = true, trim_[m_.edge(trim)] = true;
      for (const auto& [from, to] : {std::pair{kept, a}, std::pair{vb, b}}) {
        const auto [side, on] = CGAL::halfedge(from, to, m_);
        if (on) needle_side_[m_.edge(side)] = true;
        needle_vertex_[from] = true;
      }
      reclassify_around(kept);
      reclassify_around(vb);
      // Sizes of 3 x the lines' distance at both ends of each line: split() interpolates them
      // along the lines, which part linearly, so the strip between them is refined to about its
      // width from the trim on. With the sizing field's sizes a 1-degree two-sided tip 100 long
      // ended with 38,190 faces, 600 above aspect 10 (2.6 degrees: 13,622 faces); with these at
      // the trim only, peterbilt_needles.obj (test/data) ended with 12 above 10.
      const double width = (qb - qa).norm();
      for (const auto& [v, length] : {std::pair{kept, d}, std::pair{vb, d},
                                      std::pair{a, (pa - pt).norm()}, std::pair{b, (pb - pt).norm()}})
        h_[v] = std::min(h_[v], std::max(3 * width * length / d, hmin_ / 64));
      ++blunted;
    }
    return blunted;
  }

  // A spike: an interior vertex T with three faces (T, n_i, n_i+1) so narrow that they cannot
  // all meet max_aspect (peterbilt_truck, after the loop: a fin's tip, 4.9 + 5.1 + 9.5 degrees at
  // T, its three neighbours 1.3 away; last_resort() found nothing else to do there). Its tip is cut off at distance d from T (at
  // most kBluntFraction x the chord error and 0.9 x the shortest of its edges): the three edges
  // split at s_i, T collapsed into s_1, so the cap is the face (s_1, s_2, s_3), shaped like the
  // spike's section. Done only if the seven faces left are all at most max_aspect, or their worst
  // is better than the worst of the three before, none turned over. Returns whether cut.
  bool blunt_spike(VertexIndex t, double max_aspect) {
    if (m_.degree(t) != 3 || on_border(t) || m_.number_of_faces() <= 8) return false;
    std::vector<VertexIndex> n;  // n[i] -> t, face(n[i] -> t) = (n[i], t, n[i + 1])
    std::vector<FaceIndex> fs;
    for (HalfedgeIndex h : CGAL::halfedges_around_target(t, m_)) {
      n.push_back(m_.source(h));
      fs.push_back(m_.face(h));
    }
    double before = 0, shortest = HUGE_VAL;
    for (int i = 0; i < 3; ++i) {
      before = std::max(before, face_aspect(fs[i]));
      shortest = std::min(shortest, (p(n[i]) - p(t)).norm());
    }
    if (!(before > max_aspect)) return false;
    const Vec pt = p(t);
    // The shortest cut that meets max_aspect (the surface moves least), else the best one.
    double best = before, best_d = 0;
    for (double fraction : {0.5, 0.625, 0.75, 0.875, 1.0}) {
      if (best <= max_aspect) break;
      const double d = fraction * std::min(kBluntFraction * eps_, 0.9 * shortest);
      Vec s[3];
      for (int i = 0; i < 3; ++i) s[i] = pt + d * (p(n[i]) - pt).normalized();
      // The faces after the cut, each as oriented as the face (n_i, t, n_i+1) it lies in, and the
      // cap (s_1, s_0, s_2).
      double worst = 0;
      bool folded = false;
      std::vector<std::array<Vec, 3>> after;
      for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3;
        const Vec n_old = normal(fs[i]);
        // split() joins each new vertex to the far corner: faces 0 and 1 get the diagonal
        // (s_i, n_i+1), face 2 (whose two edges are split first and last) (n_2, s_0).
        const std::array<std::array<Vec, 3>, 2> parts =
            i < 2 ? std::array<std::array<Vec, 3>, 2>{{{p(n[i]), s[i], p(n[j])}, {s[i], s[j], p(n[j])}}}
                  : std::array<std::array<Vec, 3>, 2>{{{p(n[i]), s[i], s[j]}, {p(n[i]), s[j], p(n[j])}}};
        for (const auto& tri : parts) {
          const Vec nn = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
          if (turns_over(n_old, nn)) folded = true;
          worst = std::max(worst, aspect(tri[0], tri[1], tri[2]));
          after.push_back(tri);
        }
      }
      const Vec cap_normal = (s[0] - s[1]).cross(s[2] - s[1]);
      const Vec spike_normal = normal(fs[0]) + normal(fs[1]) + normal(fs[2]);
      if (!(cap_normal.dot(spike_normal) > 0)) folded = true;
      worst = std::max(worst, aspect(s[0], s[1], s[2]));
      after.push_back({s[1], s[0], s[2]});
      if (!folded && worst < best && input_stays_close(t, after)) best = worst, best_d = d;
    }
    if (!(best_d > 0) || (best > max_aspect && !(best < before))) return false;
    VertexIndex cut[3];
    for (int i = 0; i < 3; ++i) {
      const auto [h, found] = CGAL::halfedge(t, n[i], m_);
      if (!found) return false;
      cut[i] = split(h, best_d / (p(n[i]) - pt).norm());
    }
    const auto [g, found] = CGAL::halfedge(t, cut[0], m_);
    if (!found || !CGAL::Euler::does_satisfy_link_condition(m_.edge(g), m_)) return false;
    const double h0 = h_[cut[0]];
    const int part = part_[cut[0]];
    const Vec q0 = p(cut[0]);
    const VertexIndex kept = CGAL::Euler::collapse_edge(m_.edge(g), m_);
    m_.point(kept) = point(q0);
    h_[kept] = h0;
    part_[kept] = part;
    // The cap's edges are free (the lines through T, if any, end at their s_i).
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(kept, m_)) {
      const VertexIndex x = m_.source(hh);
      if (x == cut[1] || x == cut[2]) fixed_[m_.edge(hh)] = false;
    }
    reclassify_around(kept);
    ++spikes_blunted_;
    return true;
  }

  // Whether the spike's cut keeps the input within the chord error where it was: every point of
  // the input near T (a grid of 28 on each input face within 2 eps) at most max(eps, its distance
  // before) from T's two rings, with T's three faces replaced by `after`. The loop's collapses
  // have used part of the chord error already at such spikes (peterbilt_needles.obj: the input
  // 1.73 from the surface next to the fin's tip before the cut, 2.24 after one of 0.81).
  bool input_stays_close(VertexIndex t, const std::vector<std::array<Vec, 3>>& after) const {
    if (part_[t] < 0) return false;
    std::vector<std::array<Vec, 3>> ring, before;  // the faces around T's neighbours; T's own
    for (HalfedgeIndex h : CGAL::halfedges_around_target(t, m_)) {
      const VertexIndex n = m_.source(h);
      for (FaceIndex f : CGAL::faces_around_target(m_.halfedge(n), m_)) {
        if (f == Mesh::null_face()) continue;
        std::array<Vec, 3> tri;
        bool at_t = false;
        HalfedgeIndex x = m_.halfedge(f);
        for (int i = 0; i < 3; ++i, x = m_.next(x)) {
          tri[i] = p(m_.target(x));
          at_t = at_t || m_.target(x) == t;
        }
        (at_t ? before : ring).push_back(tri);
      }
    }
    const Vec pt = p(t);
    const CGAL::Bbox_3 box(pt.x() - 2 * eps_, pt.y() - 2 * eps_, pt.z() - 2 * eps_,
                           pt.x() + 2 * eps_, pt.y() + 2 * eps_, pt.z() + 2 * eps_);
    std::vector<Primitive::Id> near;
    trees_[part_[t]]->all_intersected_primitives(box, std::back_inserter(near));
    auto distance = [](const Vec& x, const std::vector<std::array<Vec, 3>>& tris) {
      double best = HUGE_VAL;
      for (const auto& tri : tris) best = std::min(best, point_triangle_distance(x, tri));
      return best;
    };
    for (const Primitive::Id f : near) {
      Vec c[3];
      int i = 0;
      for (VertexIndex v : CGAL::vertices_around_face(reference_.halfedge(f), reference_))
        c[i++] = vec(reference_.point(v));
      for (int a = 0; a <= 6; ++a)
        for (int b = 0; a + b <= 6; ++b) {
          const Vec x = (a * c[0] + b * c[1] + (6 - a - b) * c[2]) / 6;
          if ((x - pt).norm() > 2 * eps_) continue;
          const double others = distance(x, ring);
          const double was = std::min(others, distance(x, before));
          const double now = std::min(others, distance(x, after));
          if (now > std::max(eps_, was)) return false;
        }
    }
    return true;
  }

  // After a collapse that merged lines: the kinds of a vertex and its neighbours again.
  void reclassify_around(VertexIndex v) {
    kind_[v] = classify(v);
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(v, m_))
      kind_[m_.source(hh)] = classify(m_.source(hh));
  }

  // Triangular holes with a perimeter under twice the chord error (optcuts_48_zero_area: left by
  // the loader's removal of zero-area faces) get their face back; the needles around them can
  // then be collapsed (a three-edge boundary loop cannot lose an edge).
  void fill_tiny_holes() {
    std::vector<HalfedgeIndex> holes;
    for (HalfedgeIndex h : m_.halfedges()) {
      if (!m_.is_border(h) || m_.next(m_.next(m_.next(h))) != h) continue;
      const VertexIndex a = m_.source(h), b = m_.target(h), c = m_.target(m_.next(h));
      if (!(a < b && a < c)) continue;  // each loop once
      const double perimeter = (p(b) - p(a)).norm() + (p(c) - p(b)).norm() + (p(a) - p(c)).norm();
      if (perimeter < 2 * eps_) holes.push_back(h);
    }
    for (HalfedgeIndex h : holes) {
      const HalfedgeIndex loop[3] = {h, m_.next(h), m_.next(m_.next(h))};
      CGAL::Euler::fill_hole(h, m_);
      for (HalfedgeIndex g : loop) fixed_[m_.edge(g)] = false;
      for (HalfedgeIndex g : loop) kind_[m_.target(g)] = classify(m_.target(g));
      ++holes_filled_;
    }
  }

  // Lowers the sizing on the corners of the strip faces (see run()); returns how many faces
  // got a smaller size.
  long narrow_strip_sizes(double max_aspect) {
    constexpr double kStripFloor = 1.0 / 64;
    long lowered = 0;
    for (FaceIndex f : m_.faces()) {
      if (face_aspect(f) <= max_aspect) continue;
      const HalfedgeIndex h = m_.halfedge(f);
      const VertexIndex a = m_.source(h), b = m_.target(h), c = m_.target(m_.next(h));
      const Vec pa = p(a), pb = p(b), pc = p(c);
      const double lmax = std::max({(pb - pa).norm(), (pc - pb).norm(), (pa - pc).norm()});
      double width = (pb - pa).cross(pc - pa).norm() / lmax;
      if (kind_[a] == 0 || kind_[b] == 0 || kind_[c] == 0) {
        // A needle whose short edge is a free edge between two constrained vertices bridges a
        // slit (two boundaries or lines closer than the chord error, truck.obj): the sizes drop
        // to a few bridge lengths around it.
        HalfedgeIndex s = h;
        for (HalfedgeIndex g : {m_.next(h), m_.prev(h)})
          if (length(m_.edge(g)) < length(m_.edge(s))) s = g;
        const EdgeIndex e = m_.edge(s);
        if (fixed_[e] || kind_[m_.source(s)] == 0 || kind_[m_.target(s)] == 0) continue;
        width = length(e);
      }
      const double size = std::max(kStripFloor * hmin_, 3 * width);
      bool any = false;
      for (VertexIndex v : {a, b, c})
        if (h_[v] > 1.01 * size) h_[v] = size, any = true;
      lowered += any ? 1 : 0;
    }
    if (lowered > 0) grade_sizes();
    return lowered;
  }

  // h(u) <= h(v) + gradation |uv| on the current mesh, smallest first (as sizing_field()).
  void grade_sizes() {
    using Item = std::pair<double, VertexIndex>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (VertexIndex v : m_.vertices()) queue.emplace(h_[v], v);
    while (!queue.empty()) {
      const auto [hv, v] = queue.top();
      queue.pop();
      if (hv > h_[v]) continue;
      for (HalfedgeIndex hh : CGAL::halfedges_around_target(v, m_)) {
        const VertexIndex u = m_.source(hh);
        const double bound = hv + gradation_ * (p(u) - p(v)).norm();
        if (bound < h_[u]) {
          h_[u] = bound;
          queue.emplace(bound, u);
        }
      }
    }
  }

  long cleanup_collapses() const { return cleanup_collapses_; }
  long cleanup_flips() const { return cleanup_flips_; }
  long cleanup_splits() const { return cleanup_splits_; }
  long needle_collapses() const { return needle_collapses_; }
  long tips_trimmed() const { return tips_trimmed_; }
  long needles_blunted() const { return needles_blunted_; }
  long spikes_blunted() const { return spikes_blunted_; }
  long holes_filled() const { return holes_filled_; }

  bool face_limit_hit() const { return face_limit_hit_; }

 private:
  Vec p(VertexIndex v) const { return vec(m_.point(v)); }
  double target(VertexIndex a, VertexIndex b) const { return 0.5 * (h_[a] + h_[b]); }
  double length(EdgeIndex e) const { return (p(m_.vertex(e, 0)) - p(m_.vertex(e, 1))).norm(); }
  Vec normal(FaceIndex f) const {
    const HalfedgeIndex h = m_.halfedge(f);
    const Vec a = p(m_.source(h)), b = p(m_.target(h)), c = p(m_.target(m_.next(h)));
    return (b - a).cross(c - a);
  }

  // 0 free, 1 on a feature line or the boundary (exactly two constrained edges, nearly straight),
  // 2 a corner (never moves).
  int classify(VertexIndex v) const {
    std::vector<VertexIndex> ends;
    for (HalfedgeIndex h : CGAL::halfedges_around_target(v, m_))
      if (fixed_[m_.edge(h)]) ends.push_back(m_.source(h));
    if (ends.empty()) return 0;
    if (ends.size() != 2) return 2;
    const Vec d1 = (p(ends[0]) - p(v)).normalized(), d2 = (p(ends[1]) - p(v)).normalized();
    return d1.dot(d2) < -std::cos(M_PI / 6) ? 1 : 2;
  }

  int valence(VertexIndex v) const { return static_cast<int>(m_.degree(v)); }
  bool on_border(VertexIndex v) const { return m_.is_border(v, /*check_all_incident=*/true); }

  // Splits h's edge at (1 - t) a + t b (a -> b the halfedge), both faces too; returns the new
  // vertex.
  VertexIndex split(HalfedgeIndex h, double t = 0.5) {
    const VertexIndex a = m_.source(h), b = m_.target(h);
    const bool was_fixed = fixed_[m_.edge(h)];
    const bool was_needle = needle_side_[m_.edge(h)];
    const Vec mid = (1 - t) * p(a) + t * p(b);
    const double hm = (1 - t) * h_[a] + t * h_[b];
    const HalfedgeIndex hnew = CGAL::Euler::split_edge(h, m_);  // hnew: a -> m, h: m -> b
    const VertexIndex mv = m_.target(hnew);
    m_.point(mv) = point(mid);
    h_[mv] = hm;
    kind_[mv] = was_fixed ? 1 : 0;
    part_[mv] = part_[a];
    fixed_[m_.edge(hnew)] = was_fixed;
    needle_side_[m_.edge(hnew)] = was_needle;
    needle_vertex_[mv] = was_needle;
    if (!m_.is_border(hnew)) {
      const HalfedgeIndex d = CGAL::Euler::split_face(hnew, m_.next(h), m_);
      fixed_[m_.edge(d)] = false;
    }
    const HalfedgeIndex oh = m_.opposite(h);
    if (!m_.is_border(oh)) {
      const HalfedgeIndex d = CGAL::Euler::split_face(oh, m_.next(m_.opposite(hnew)), m_);
      fixed_[m_.edge(d)] = false;
    }
    return mv;
  }

  // Longest edge first (Rivara's bisection): an edge is split only while it is the longest edge
  // of one of its faces, so a split connects the midpoint to the vertex opposite the longest edge.
  // Splitting stops at face_limit_ (4 x the face budget): on peterbilt_truck (113k faces, budget
  // 227k) the splits made 22M faces in the first round, and every later stage (the collapse's
  // sort, the relaxation's closest points) ran on them for minutes. The longest-edge rule alone
  // does not stop the growth there: the short edges it leaves between feature lines closer than
  // the size cannot be collapsed.
  bool longest_in_a_face(HalfedgeIndex h) const {
    const double l = length(m_.edge(h));
    for (HalfedgeIndex s : {h, m_.opposite(h)}) {
      if (m_.is_border(s)) continue;
      if (length(m_.edge(m_.next(s))) <= l && length(m_.edge(m_.prev(s))) <= l) return true;
    }
    return false;
  }

  //
  // Measured on peterbilt_truck (113k faces, 29k of them above aspect 10, CAD panels tessellated
  // as fans of long slivers): the first split round goes 113k -> 907k faces (the limit), 658k of
  // them above aspect 10 and only 6.5k with all three corners on feature lines or the boundary.
  // So the growth is slivers bisected into slivers (each one's longest edge propagating into its
  // sliver neighbours), not feature lines closer than the minimum size. Quality flips before
  // every pass did not stop it (still at the limit, 288 s against 84 s), so they are not done.
  void split_long_edges(int passes = 40) {
    for (int pass = 0; pass < passes; ++pass) {
      std::vector<std::pair<double, HalfedgeIndex>> todo;
      for (EdgeIndex e : m_.edges()) {
        const HalfedgeIndex h = m_.halfedge(e);
        const double l = length(e);
        if (l > 4.0 / 3.0 * target(m_.source(h), m_.target(h))) todo.emplace_back(l, h);
      }
      if (todo.empty()) return;
      std::sort(todo.begin(), todo.end(),
                [](const auto& a, const auto& b) { return a.first > b.first; });
      long done = 0;
      for (const auto& item : todo) {
        if (static_cast<long>(m_.number_of_faces()) > face_limit_) {
          face_limit_hit_ = true;
          return;
        }
        if (!longest_in_a_face(item.second)) continue;
        split(item.second);
        ++done;
      }
      if (done == 0) return;
    }
  }

  // Collapse v0 into v1 along halfedge h (v0 -> v1), if allowed; returns whether done.
  // `stretch`: the longest new edge allowed, x the target (4/3 in the loop; more in the cleanup,
  // where a needle's short edge goes whatever the sizes say).
  bool try_collapse(HalfedgeIndex h, double stretch = 4.0 / 3.0) {
    const VertexIndex v0 = m_.source(h), v1 = m_.target(h);
    const EdgeIndex e = m_.edge(h);
    const int k0 = kind_[v0];
    const Vec p0 = p(v0), p1 = p(v1);
    const bool close = (p1 - p0).norm() < eps_;
    // In the cleanup a corner closer than the chord error to its neighbour merges into it (a
    // chamfer or a notch narrower than the chord error: the surface moves by less than that).
    if (force_ && !close) return false;  // last_resort(): the surface moves by less than eps
    // A blunted needle (blunt_needles) keeps its trim edge, and its lines never join each other
    // (that would make a new tip where they part).
    if (trim_[e] || (needle_vertex_[v0] && !fixed_[e])) return false;
    if (k0 == 2 && !(merge_corners_ && close)) return false;
    // A line vertex slides along its line, or joins another line closer than the chord error
    // (two nearly coincident creases, as in doubled CAD surfaces).
    const bool across = (k0 == 1 && !fixed_[e] && close) || k0 == 2 || force_;
    if (fixed_[e] != (k0 == 1) && !across) return false;
    // The side edges (v0, top) and (v0, bottom) disappear: they must not be constrained, except
    // when two lines are joined (`across`): then the edge they merge into is constrained.
    VertexIndex top, bottom;
    bool has_top = !m_.is_border(h), has_bottom = !m_.is_border(m_.opposite(h));
    if (has_top) top = m_.target(m_.next(h));
    if (has_bottom) bottom = m_.target(m_.next(m_.opposite(h)));
    const bool top_side_fixed = has_top && fixed_[m_.edge(m_.prev(h))];
    const bool bottom_side_fixed = has_bottom && fixed_[m_.edge(m_.next(m_.opposite(h)))];
    if (top_side_fixed && !across) return false;
    if (bottom_side_fixed && !across) return false;
    if (m_.number_of_faces() <= 4) return false;
    // What the link condition lets through but collapse_edge cannot do: an interior end of
    // degree 2 (its two faces share both their other edges, and would become one face glued to
    // itself). It corrupts the halfedge structure, and a later collapse never ends: one 1,547-face
    // peterbilt_truck part, remeshed alone with the truck's diagonal, hung so in the loop's
    // collapses (collapse_edge -> join_face).
    auto flap = [&](VertexIndex v) { return m_.degree(v) <= 2 && !on_border(v); };
    if (flap(v0) || flap(v1)) return false;
    if (!CGAL::Euler::does_satisfy_link_condition(e, m_)) {
      link_refused_ = true;
      return false;
    }
    if (leaves_an_ear(h) || leaves_an_ear(m_.opposite(h))) return false;
    // A line vertex: its other line neighbour w; the new line segment v1-w must stay within the
    // chord error of v0.
    if (k0 >= 1) {
      for (HalfedgeIndex hh : CGAL::halfedges_around_target(v0, m_)) {
        const VertexIndex w = m_.source(hh);
        if (w == v1 || !fixed_[m_.edge(hh)]) continue;
        const Vec pw = p(w), s = pw - p1;
        const double t = std::clamp((p0 - p1).dot(s) / std::max(s.squaredNorm(), 1e-300), 0.0, 1.0);
        if ((p1 + t * s - p0).norm() > eps_) return false;
      }
    }
    // No new edge too long (before the splits: none longer than the longest one at v0), no face
    // turned over or made degenerate.
    double longest = 0;
    if (before_splits_)
      for (HalfedgeIndex hh : CGAL::halfedges_around_target(v0, m_))
        longest = std::max(longest, length(m_.edge(hh)));
    double worst_before = 0, worst_after = 0;
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(v0, m_)) {
      if (force_ && !m_.is_border(hh))
        worst_before = std::max(worst_before, face_aspect(m_.face(hh)));
      const VertexIndex n = m_.source(hh);
      if (n == v1) continue;
      if ((p(n) - p1).norm() > std::max(longest, stretch * target(n, v1))) return false;
      if (m_.is_border(hh)) continue;
      const FaceIndex f = m_.face(hh);
      const HalfedgeIndex g = m_.halfedge(f);
      Vec q[3];
      bool touches_v1 = false;
      HalfedgeIndex c = g;
      for (int i = 0; i < 3; ++i, c = m_.next(c)) {
        const VertexIndex t = m_.target(c);
        if (t == v1) touches_v1 = true;
        q[i] = t == v0 ? p1 : p(t);
      }
      if (touches_v1) continue;  // one of the two faces that disappear
      const Vec n_old = normal(f), n_new = (q[1] - q[0]).cross(q[2] - q[0]);
      if (!(n_new.norm() > 1e-12 * n_old.norm()) ||
          n_new.dot(n_old) < 0.5 * n_new.norm() * n_old.norm())
        return false;
      if (force_) worst_after = std::max(worst_after, aspect(q[0], q[1], q[2]));
    }
    // last_resort(): only if it helps.
    if (force_ && worst_after > force_aspect_ && !(worst_after < worst_before)) return false;
    const bool top_fixed = has_top && (fixed_[m_.edge(m_.next(h))] || top_side_fixed);
    const bool bottom_fixed =
        has_bottom && (fixed_[m_.edge(m_.prev(m_.opposite(h)))] || bottom_side_fixed);
    // A blunted needle's marks on the two side edges that become one (see blunt_needles()).
    auto marks = [&](HalfedgeIndex x, HalfedgeIndex y) {
      return std::pair{trim_[m_.edge(x)] || trim_[m_.edge(y)],
                       needle_side_[m_.edge(x)] || needle_side_[m_.edge(y)]};
    };
    const auto top_marks = has_top ? marks(m_.next(h), m_.prev(h)) : std::pair{false, false};
    const auto bottom_marks = has_bottom
                                  ? marks(m_.next(m_.opposite(h)), m_.prev(m_.opposite(h)))
                                  : std::pair{false, false};
    const double h1 = h_[v1];
    const int k1 = kind_[v1];
    const bool needle1 = needle_vertex_[v1];
    const VertexIndex kept = CGAL::Euler::collapse_edge(e, m_);
    m_.point(kept) = point(p1);
    h_[kept] = h1;
    kind_[kept] = k1;
    needle_vertex_[kept] = needle1;
    if (has_top) {
      const auto [th, found] = CGAL::halfedge(top, kept, m_);
      if (found) {
        fixed_[m_.edge(th)] = top_fixed;
        trim_[m_.edge(th)] = top_marks.first;
        needle_side_[m_.edge(th)] = top_marks.second;
      }
    }
    if (has_bottom) {
      const auto [bh, found] = CGAL::halfedge(bottom, kept, m_);
      if (found) {
        fixed_[m_.edge(bh)] = bottom_fixed;
        trim_[m_.edge(bh)] = bottom_marks.first;
        needle_side_[m_.edge(bh)] = bottom_marks.second;
      }
    }
    if (across) kind_[kept] = classify(kept);
    return true;
  }

  // Collapsing h's edge removes h's face; when exactly one of its two other edges is on the
  // boundary, the face across the other one gets a boundary edge there. If that face's two
  // remaining edges are on the boundary already, it would hang on by its corners only.
  bool leaves_an_ear(HalfedgeIndex h) const {
    if (m_.is_border(h)) return false;
    const HalfedgeIndex s0 = m_.opposite(m_.prev(h)), s1 = m_.opposite(m_.next(h));
    if (m_.is_border(s0) == m_.is_border(s1)) return false;
    const HalfedgeIndex s = m_.is_border(s0) ? s1 : s0;
    return m_.is_border(m_.opposite(m_.next(s))) && m_.is_border(m_.opposite(m_.prev(s)));
  }

  void collapse_short_edges() {
    std::vector<EdgeIndex> todo;
    for (EdgeIndex e : m_.edges()) {
      const HalfedgeIndex h = m_.halfedge(e);
      if (length(e) < 0.8 * target(m_.source(h), m_.target(h))) todo.push_back(e);
    }
    std::sort(todo.begin(), todo.end(),
              [&](EdgeIndex a, EdgeIndex b) { return length(a) < length(b); });
    for (EdgeIndex e : todo) {
      if (m_.is_removed(e)) continue;
      const HalfedgeIndex h = m_.halfedge(e);
      if (!(length(e) < 0.8 * target(m_.source(h), m_.target(h)))) continue;
      // Remove the less constrained end first.
      const HalfedgeIndex first = kind_[m_.source(h)] <= kind_[m_.target(h)] ? h : m_.opposite(h);
      if (!try_collapse(first)) try_collapse(m_.opposite(first));
    }
  }

  // Flip h's edge if allowed: interior, free, no existing c-d edge, the new faces not folded.
  bool flip_allowed(HalfedgeIndex h, const Vec& n1, const Vec& n2, Vec* m1, Vec* m2) const {
    const EdgeIndex e = m_.edge(h);
    if (fixed_[e] || m_.is_border(e)) return false;
    const VertexIndex a = m_.source(h), b = m_.target(h);
    const VertexIndex c = m_.target(m_.next(h)), d = m_.target(m_.next(m_.opposite(h)));
    if (c == d || valence(a) <= 3 || valence(b) <= 3) return false;
    if (CGAL::halfedge(c, d, m_).second) return false;
    const Vec pa = p(a), pb = p(b), pc = p(c), pd = p(d);
    *m1 = (pa - pc).cross(pd - pc);  // face (c, a, d)
    *m2 = (pb - pd).cross(pc - pd);  // face (d, b, c)
    const double l1 = m1->norm(), l2 = m2->norm();
    const double scale = (pc - pd).squaredNorm();
    if (!(l1 > 1e-10 * scale) || !(l2 > 1e-10 * scale)) return false;
    const double cos_old = n1.dot(n2) / (n1.norm() * n2.norm());
    const double cos_new = m1->dot(*m2) / (l1 * l2);
    const Vec navg = (n1.normalized() + n2.normalized()).normalized();
    if (m1->dot(navg) <= 0 || m2->dot(navg) <= 0) return false;
    return cos_new > 0.5 && cos_new > cos_old - 0.15;
  }

  void flip_for_valence() {
    for (EdgeIndex e : m_.edges()) {
      if (fixed_[e] || m_.is_border(e)) continue;
      const HalfedgeIndex h = m_.halfedge(e);
      const VertexIndex a = m_.source(h), b = m_.target(h);
      const VertexIndex c = m_.target(m_.next(h)), d = m_.target(m_.next(m_.opposite(h)));
      auto goal = [&](VertexIndex v) { return on_border(v) ? 4 : 6; };
      auto dev = [&](VertexIndex v, int delta) {
        const int x = valence(v) + delta - goal(v);
        return x * x;
      };
      const int before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0);
      const int after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1);
      if (after >= before) continue;
      Vec m1, m2;
      const Vec n1 = normal(m_.face(h)), n2 = normal(m_.face(m_.opposite(h)));
      if (!flip_allowed(h, n1, n2, &m1, &m2)) continue;
      // Not at the price of a much worse triangle.
      const Vec pa = p(a), pb = p(b), pc = p(c), pd = p(d);
      const double worst_before = std::max(aspect(pa, pb, pc), aspect(pb, pa, pd));
      const double worst_after = std::max(aspect(pc, pa, pd), aspect(pd, pb, pc));
      if (worst_after > std::max(2 * worst_before, 4.0)) continue;
      CGAL::Euler::flip_edge(h, m_);
    }
  }

  void flip_for_quality() {
    for (int pass = 0; pass < 5; ++pass) {
      long flips = 0;
      for (EdgeIndex e : m_.edges()) {
        if (fixed_[e] || m_.is_border(e)) continue;
        const HalfedgeIndex h = m_.halfedge(e);
        const VertexIndex a = m_.source(h), b = m_.target(h);
        const VertexIndex c = m_.target(m_.next(h)), d = m_.target(m_.next(m_.opposite(h)));
        const Vec pa = p(a), pb = p(b), pc = p(c), pd = p(d);
        const double worst_before = std::max(aspect(pa, pb, pc), aspect(pb, pa, pd));
        const double worst_after = std::max(aspect(pc, pa, pd), aspect(pd, pb, pc));
        if (!(worst_after < 0.9 * worst_before)) continue;
        Vec m1, m2;
        const Vec n1 = normal(m_.face(h)), n2 = normal(m_.face(m_.opposite(h)));
        if (!flip_allowed(h, n1, n2, &m1, &m2)) continue;
        CGAL::Euler::flip_edge(h, m_);
        ++flips;
      }
      if (flips == 0) return;
    }
  }

  // The cleanup after the loop (issue 21: aspect ratio <= max_aspect on every face): each face
  // still above it, worst first, gets the local operation its shape asks for.
  // - A needle (its shortest edge under half the middle one): that edge collapses, whatever the
  //   sizing (new edges up to 3 x the target). Here a corner merges into a neighbour closer than
  //   the chord error too (merge_corners_): chair.off's needles between two corners were the
  //   short edges of chamfers and notches narrower than that.
  // - A cap (an angle near 180 degrees), or a needle that would not collapse: the longest edge is
  //   flipped if it is free and the flip lowers the worse aspect of its two faces; else, with the
  //   opposite vertex free, the longest edge is split at that vertex's foot and the vertex
  //   collapsed onto the foot (the vertex leaves; a feature line or boundary stays straight).
  //   With the opposite vertex on a line or a corner and the long edge constrained, closer than
  //   the chord error: the foot is collapsed onto that vertex (the two lines zipped there).
  // Quality flips follow each round. Left as they are: needles between two corners farther apart
  // than the chord error, faces between lines farther apart than the chord error but closer than
  // their size, and slits: two boundaries closer than the chord error (joining them would pinch
  // the surface; splitting their edges was tried and, as the slits narrow to a point, made more
  // needles: chair.off 9 -> 38 faces above 10).
  // Measured (--remesh adaptive, faces above aspect 10 before -> after the cleanup): ogre 44 -> 12
  // (max 186 -> 85), chair.off 66 -> 43, with the corner merge 9; CAD cylinder and oak_chair had
  // none.
  void cleanup(double max_aspect) {
    merge_corners_ = true;
    cleanup_rounds(max_aspect);
  }

  void cleanup_rounds(double max_aspect, bool caps = true) {
    constexpr double kStretch = 3;
    for (int round = 0; round < 6; ++round) {
      const std::vector<FaceIndex> bad = faces_above(max_aspect);
      if (bad.empty()) return;
      long mended = 0;
      for (const FaceIndex f : bad) {
        if (m_.is_removed(f) || face_aspect(f) <= max_aspect) continue;
        if (merge_corners_ && trim_tip(f)) {
          ++mended;
          continue;
        }
        HalfedgeIndex hs[3];  // by increasing length
        hs[0] = m_.halfedge(f), hs[1] = m_.next(hs[0]), hs[2] = m_.next(hs[1]);
        std::sort(hs, hs + 3, [&](HalfedgeIndex a, HalfedgeIndex b) {
          return length(m_.edge(a)) < length(m_.edge(b));
        });
        // Before the splits only edges the loop would collapse anyway (shorter than 0.8 x the
        // target): on a coarse mesh (spider, edges longer than the target) collapsing every
        // needle there left folded, degenerate faces the loop could not mend.
        const HalfedgeIndex h = hs[0];
        const bool short_enough =
            !before_splits_ || length(m_.edge(h)) < 0.8 * target(m_.source(h), m_.target(h));
        if (short_enough && length(m_.edge(hs[0])) < 0.5 * length(m_.edge(hs[1]))) {
          const HalfedgeIndex first =
              kind_[m_.source(h)] <= kind_[m_.target(h)] ? h : m_.opposite(h);
          if (try_collapse(first, kStretch) || try_collapse(m_.opposite(first), kStretch)) {
            ++(before_splits_ ? needle_collapses_ : cleanup_collapses_), ++mended;
            continue;
          }
        }
        if (caps && mend_cap(hs[2], kStretch)) ++mended;
      }
      flip_for_quality();
      if (mended == 0) return;
    }
  }

  // A wedge tip: f is an ear (two boundary edges at a corner T of degree 2) sharper than
  // 1 / max_aspect; refining does not help there (the ear's aspect ratio is about 1 / angle at
  // any size). The ear is removed when T lies within the chord error of the edge across,
  // counting what earlier trims there removed (tip_offset_), so the surface never loses more
  // than that. The topology stays (one vertex, two edges and one face go).
  bool trim_tip(FaceIndex f) {
    HalfedgeIndex h = m_.halfedge(f);
    for (int i = 0; i < 3; ++i, h = m_.next(h)) {
      // h: a -> b, the edge across the apex T = target(next(h)).
      const HalfedgeIndex t_in = m_.next(h), t_out = m_.next(t_in);
      const VertexIndex a = m_.source(h), b = m_.target(h), t = m_.target(t_in);
      if (!m_.is_border(m_.opposite(t_in)) || !m_.is_border(m_.opposite(t_out))) continue;
      if (m_.is_border(m_.opposite(h)) || m_.degree(t) != 2) continue;
      if (m_.number_of_faces() <= 4) return false;
      const Vec pa = p(a), s = p(b) - pa;
      const double u = std::clamp((p(t) - pa).dot(s) / std::max(s.squaredNorm(), 1e-300), 0.0, 1.0);
      const double d = (pa + u * s - p(t)).norm() + tip_offset_[t];
      if (!(d < eps_)) return false;
      const EdgeIndex across = m_.edge(h);
      CGAL::Euler::remove_face(h, m_);
      fixed_[across] = true;
      for (VertexIndex v : {a, b}) {
        tip_offset_[v] = std::max(tip_offset_[v], d);
        kind_[v] = classify(v);
      }
      ++tips_trimmed_;
      return true;
    }
    return false;
  }

  double face_aspect(FaceIndex f) const {
    const HalfedgeIndex h = m_.halfedge(f);
    return aspect(p(m_.source(h)), p(m_.target(h)), p(m_.target(m_.next(h))));
  }

  // h: the longest edge of a bad face, seen from that face.
  bool mend_cap(HalfedgeIndex h, double stretch) {
    const EdgeIndex e = m_.edge(h);
    const VertexIndex a = m_.source(h), b = m_.target(h), apex = m_.target(m_.next(h));
    if (!fixed_[e] && !m_.is_border(e)) {
      const HalfedgeIndex o = m_.opposite(h);
      const VertexIndex d = m_.target(m_.next(o));
      const Vec pa = p(a), pb = p(b), pc = p(apex), pd = p(d);
      const double worst_before = std::max(aspect(pa, pb, pc), aspect(pb, pa, pd));
      const double worst_after = std::max(aspect(pc, pa, pd), aspect(pd, pb, pc));
      Vec m1, m2;
      if (worst_after < worst_before &&
          flip_allowed(h, normal(m_.face(h)), normal(m_.face(o)), &m1, &m2)) {
        CGAL::Euler::flip_edge(h, m_);
        ++cleanup_flips_;
        return true;
      }
    }
    const Vec pa = p(a), pb = p(b), pc = p(apex);
    const double t =
        std::clamp((pc - pa).dot(pb - pa) / std::max((pb - pa).squaredNorm(), 1e-300), 0.1, 0.9);
    const Vec foot = (1 - t) * pa + t * pb;
    if (kind_[apex] != 0) {
      // An apex on a feature line, boundary or corner, closer than the chord error to the long
      // edge: split at the foot, the new vertex collapsed onto the apex. A constrained long edge's
      // line joins the apex's there (a strip between two lines narrower than that is zipped into
      // one line, `across`); a free long edge is bent through the apex (hand_yaron_f10000's caps
      // with the apex on the boundary, truck.obj's between two corners).
      if (!((pc - foot).norm() < eps_)) return false;
      return split_and_join(h, t, apex, /*new_vertex_moves=*/true, stretch);
    }
    // The split and the collapse that follows must be possible: the apex not already joined to
    // the vertex across the edge, and the apex's other faces not turned over by the move.
    if (!m_.is_border(m_.opposite(h)) &&
        CGAL::halfedge(apex, m_.target(m_.next(m_.opposite(h))), m_).second)
      return false;
    for (HalfedgeIndex hh : CGAL::halfedges_around_target(apex, m_)) {
      if (m_.is_border(hh)) continue;
      const FaceIndex g = m_.face(hh);
      if (g == m_.face(h)) continue;
      Vec q[3];
      HalfedgeIndex x = m_.halfedge(g);
      for (int i = 0; i < 3; ++i, x = m_.next(x))
        q[i] = m_.target(x) == apex ? foot : p(m_.target(x));
      const Vec n_old = normal(g), n_new = (q[1] - q[0]).cross(q[2] - q[0]);
      if (!(n_new.norm() > 1e-12 * n_old.norm()) ||
          n_new.dot(n_old) < 0.5 * n_new.norm() * n_old.norm())
        return false;
    }
    return split_and_join(h, t, apex, /*new_vertex_moves=*/false, stretch);
  }

  // mend_cap()'s move: split h at t, then collapse the new vertex and the apex into one (the new
  // vertex onto the apex when new_vertex_moves, else the apex onto the foot). Undone when that
  // collapse fails: the new vertex goes back into an end of its edge (it lies on the segment).
  bool split_and_join(HalfedgeIndex h, double t, VertexIndex apex, bool new_vertex_moves,
                      double stretch) {
    const VertexIndex a = m_.source(h), b = m_.target(h);
    const VertexIndex mv = split(h, t);
    ++cleanup_splits_;
    const auto [join, found] =
        new_vertex_moves ? CGAL::halfedge(mv, apex, m_) : CGAL::halfedge(apex, mv, m_);
    if (found && try_collapse(join, stretch)) {
      ++cleanup_collapses_;
      return true;
    }
    for (VertexIndex end : {a, b}) {
      const auto [back, ok] = CGAL::halfedge(mv, end, m_);
      if (ok && try_collapse(back, stretch)) break;
    }
    return false;
  }

  // Tangential relaxation of the free vertices towards the area-weighted centroid of their faces,
  // projected back onto the input; a move that would turn a face over is skipped, and so is one
  // that leaves a face around the vertex above aspect kRelaxAspect and worse than the worst one
  // before. On a thin pipe (radius 1.9, edges of 4.3) the tangent plane is far from the surface,
  // and the projected centroid made caps that no flip could mend (their flips fold by more than
  // 60 degrees): a 310-face piece of peterbilt_truck's pipes (test_adaptive_remesh.cpp) had 50
  // faces above aspect 10 (max 1.8e7) without the check, 0 with it.
  static constexpr double kRelaxAspect = 5;
  void relax() {
    for (VertexIndex v : m_.vertices()) {
      if (kind_[v] != 0) continue;
      const Vec pv = p(v);
      Vec n = Vec::Zero(), c = Vec::Zero();
      double area = 0;
      for (FaceIndex f : CGAL::faces_around_target(m_.halfedge(v), m_)) {
        if (f == Mesh::null_face()) continue;
        const Vec nf = normal(f);
        const HalfedgeIndex g = m_.halfedge(f);
        const Vec centroid = (p(m_.source(g)) + p(m_.target(g)) + p(m_.target(m_.next(g)))) / 3;
        const double a = nf.norm();
        n += nf;
        c += a * centroid;
        area += a;
      }
      if (!(area > 0) || !(n.norm() > 0)) continue;
      c /= area;
      n.normalize();
      Vec q = pv + (c - pv) - n * n.dot(c - pv);
      if (part_[v] < 0) continue;
      q = vec(trees_[part_[v]]->closest_point(point(q)));
      const double worst_after = ring_worst(v, q);  // HUGE_VAL: a face would fold
      if (worst_after == HUGE_VAL) continue;
      double worst_before = 0;
      for (FaceIndex f : CGAL::faces_around_target(m_.halfedge(v), m_))
        if (f != Mesh::null_face()) worst_before = std::max(worst_before, face_aspect(f));
      if (worst_after <= std::max(worst_before, kRelaxAspect)) m_.point(v) = point(q);
    }
  }

  Mesh& m_;
  const Mesh& reference_;  // the input, the trees' faces
  const std::vector<std::unique_ptr<Tree>>& trees_;
  Mesh::Property_map<VertexIndex, int> part_;
  double eps_, hmin_, gradation_;
  long face_limit_;
  bool face_limit_hit_ = false;
  long holes_filled_ = 0;
  bool before_splits_ = false;  // run()'s needle collapses before the loop
  bool merge_corners_ = false;  // the cleanup: a corner may merge into a neighbour closer than eps
  bool force_ = false;  // last_resort(): any edge shorter than eps may collapse, if it helps
  double force_aspect_ = 10;
  static constexpr double kNoLengthLimit = 1e300;
  bool link_refused_ = false;  // the last try_collapse() was refused by the link condition
  long tips_trimmed_ = 0;
  long needles_blunted_ = 0, spikes_blunted_ = 0;
  Mesh::Property_map<EdgeIndex, bool> trim_;  // blunt_needles()' trim edges: never collapsed
  // blunt_needles()' lines (edges) and their vertices: they stay on them (no zip across)
  Mesh::Property_map<EdgeIndex, bool> needle_side_;
  Mesh::Property_map<VertexIndex, bool> needle_vertex_;
  Mesh::Property_map<VertexIndex, double> tip_offset_;
  long cleanup_collapses_ = 0, cleanup_flips_ = 0, cleanup_splits_ = 0, needle_collapses_ = 0;
  Mesh::Property_map<VertexIndex, double> h_;
  Mesh::Property_map<EdgeIndex, bool> fixed_;
  Mesh::Property_map<VertexIndex, int> kind_;
};

// The faces binned by target (powers of two from hmin), CGAL's isotropic remeshing per class,
// finest first, with the features and the class borders constrained.
void remesh_by_classes(Mesh& m, double hmin, int iterations) {
  auto h = m.property_map<VertexIndex, double>("v:cutflow_h").first;
  auto fixed = m.property_map<EdgeIndex, bool>("e:cutflow_fixed").first;
  auto cls = m.add_property_map<FaceIndex, int>("f:cutflow_class", 0).first;
  int classes = 1;
  for (FaceIndex f : m.faces()) {
    double hf = HUGE_VAL;
    for (VertexIndex v : CGAL::vertices_around_face(m.halfedge(f), m)) hf = std::min(hf, h[v]);
    cls[f] = std::max(0, static_cast<int>(std::floor(std::log2(hf / hmin) + 1e-9)));
    classes = std::max(classes, cls[f] + 1);
  }
  for (int k = 0; k < classes; ++k) {
    std::vector<FaceIndex> range;
    for (FaceIndex f : m.faces())
      if (cls[f] == k) range.push_back(f);
    if (range.empty()) continue;
    // Class borders: constrained (CGAL keeps the border of the face range as it is anyway).
    auto border = m.add_property_map<EdgeIndex, bool>("e:cutflow_class_border", false).first;
    for (EdgeIndex e : m.edges()) {
      border[e] = fixed[e];
      if (m.is_border(e)) continue;
      const int c0 = cls[m.face(m.halfedge(e, 0))], c1 = cls[m.face(m.halfedge(e, 1))];
      if (c0 != c1) border[e] = true;
    }
    const double target = hmin * std::pow(2.0, k) * 1.41421356;
    PMP::isotropic_remeshing(range, target, m,
                             PMP::parameters::number_of_iterations(iterations)
                                 .edge_is_constrained_map(border)
                                 .face_patch_map(cls)
                                 .protect_constraints(false));
    // New edges on constrained ones were marked by CGAL in `border`; carry features over.
    for (EdgeIndex e : m.edges())
      if (border[e] && !fixed[e]) {
        const bool between =
            !m.is_border(e) && cls[m.face(m.halfedge(e, 0))] != cls[m.face(m.halfedge(e, 1))];
        if (!between) fixed[e] = true;
      }
    m.remove_property_map(border);
  }
  m.remove_property_map(cls);
}

}  // namespace

RemeshSpec parse_remesh_spec(const std::string& text) {
  RemeshSpec spec;
  auto number = [](const std::string& s, double* x) {
    const auto v = parse_double(s);
    if (v) *x = *v;
    return v.has_value();
  };
  if (text == "auto") return spec;
  if (text == "none") {
    spec.kind = RemeshSpec::Kind::None;
    return spec;
  }
  if (text == "adaptive" || text.rfind("adaptive:", 0) == 0) {
    spec.kind = RemeshSpec::Kind::Adaptive;
    spec.value = AdaptiveRemeshOptions{}.tolerance;
    if (text.size() > 9 &&
        (!number(text.substr(9), &spec.value) || !(spec.value > 0) || !(spec.value < 1)))
      spec.error = "'" + text +
                   "': the chord tolerance TOL must be a number > 0 and < 1 (a "
                   "fraction of the bounding-box diagonal)";
    else if (text.size() == 9)
      spec.error = "'adaptive:' needs a tolerance after the colon";
    return spec;
  }
  spec.kind = RemeshSpec::Kind::Uniform;
  if (!number(text, &spec.value) || !(spec.value > 0) || !std::isfinite(spec.value))
    spec.error = "'" + text +
                 "' must be auto, none, adaptive[:TOL] or a number > 0 (uniform: x "
                 "the mean edge length)";
  return spec;
}

AdaptiveRemeshResult remesh_adaptive(const Mesh& input, const AdaptiveRemeshOptions& o) {
  if (!(o.tolerance > 0) || !(o.tolerance < 1))
    throw ArgumentError("adaptive remesh: the tolerance must be in (0, 1)");
  if (!(o.size_min > 0) || !(o.size_max >= o.size_min) || !(o.size_max <= 1))
    throw ArgumentError("adaptive remesh: the sizes must satisfy 0 < min <= max <= 1");
  if (!(o.feature_angle > 0) || !(o.feature_angle <= 180))
    throw ArgumentError("adaptive remesh: the feature angle must be in (0, 180] degrees");
  if (o.max_faces < 0) throw ArgumentError("adaptive remesh: max_faces must be >= 0");
  const auto t0 = std::chrono::steady_clock::now();
  AdaptiveRemeshResult out;
  out.mesh = input;
  out.mesh.collect_garbage();
  Mesh& m = out.mesh;
  out.vertices_before = m.number_of_vertices();
  out.faces_before = m.number_of_faces();
  {
    const Quality q = quality_of(m);
    out.slivers_before = q.slivers;
    out.max_aspect_before = q.max_aspect;
  }
  for (EdgeIndex e : m.edges()) out.boundary_edges_before += m.is_border(e) ? 1 : 0;
  if (out.faces_before == 0) return out;
  out.diagonal = bbox_diagonal(m);
  const double eps = o.tolerance * out.diagonal;
  const double hmin = o.size_min * out.diagonal, hmax = o.size_max * out.diagonal;
  out.chord_error = eps;
  out.size_min = hmin;
  out.size_max = hmax;

  out.tiny_component_faces_removed = remove_tiny_components(m, eps, o.max_aspect);
  if (m.number_of_faces() == 0) return out;
  auto fixed = m.add_property_map<EdgeIndex, bool>("e:cutflow_fixed", false).first;
  out.feature_edges_before = mark_constraints(m, o.feature_angle, fixed);
  std::vector<double> h = sizing_field(m, fixed, eps, hmin, hmax, o.gradation);
  // Face budget: the sizes scaled up so that the expected face count (area / (sqrt(3)/4 h^2))
  // stays under max(2 x the input's faces, 50000); reported as size_scale.
  double face_cap = 0;
  {
    double expected = 0;
    for (FaceIndex f : m.faces()) {
      const HalfedgeIndex g = m.halfedge(f);
      const VertexIndex a = m.source(g), b = m.target(g), c = m.target(m.next(g));
      const double area =
          0.5 * (vec(m.point(b)) - vec(m.point(a))).cross(vec(m.point(c)) - vec(m.point(a))).norm();
      const double hf = (h[a.idx()] + h[b.idx()] + h[c.idx()]) / 3;
      expected += area / (0.4330127 * hf * hf);
    }
    const double cap = std::max(2.0 * out.faces_before, 50000.0);
    face_cap = cap;
    if (expected > cap) {
      out.size_scale = std::sqrt(expected / cap);
      for (double& x : h) x *= out.size_scale;
    }
  }
  auto hv = m.add_property_map<VertexIndex, double>("v:cutflow_h", hmax).first;
  out.sizing_min = HUGE_VAL;
  out.sizing_max = 0;
  for (VertexIndex v : m.vertices()) {
    hv[v] = h[v.idx()];
    out.sizing_min = std::min(out.sizing_min, hv[v]);
    out.sizing_max = std::max(out.sizing_max, hv[v]);
  }

  if (o.method == AdaptiveRemeshOptions::Method::SizingField) {
    // Projection targets: one tree per connected component of the input, each vertex projected
    // onto its own part only, never onto another part passing close by (CAD parts overlap and
    // cross: peterbilt_truck's pipes run through each other and through its panels).
    const Mesh reference = m;
    auto face_part = m.add_property_map<FaceIndex, std::size_t>("f:cutflow_part", 0).first;
    const std::size_t parts = PMP::connected_components(m, face_part);
    auto part = m.add_property_map<VertexIndex, int>("v:cutflow_part", -1).first;
    std::vector<std::vector<FaceIndex>> part_faces(parts);
    for (FaceIndex f : m.faces()) {
      part_faces[face_part[f]].push_back(f);
      for (VertexIndex v : CGAL::vertices_around_face(m.halfedge(f), m))
        part[v] = static_cast<int>(face_part[f]);
    }
    m.remove_property_map(face_part);
    std::vector<std::unique_ptr<Tree>> trees;
    for (const auto& fs : part_faces) {
      trees.push_back(std::make_unique<Tree>(fs.begin(), fs.end(), reference));
      trees.back()->accelerate_distance_queries();
    }
    // A safety stop: splitting never goes past 4 x the face budget (a hang otherwise).
    const long limit = o.max_faces > 0 ? o.max_faces : static_cast<long>(4 * face_cap);
    SizingRemesher remesher(m, reference, trees, part, eps, hmin, o.gradation, limit);
    remesher.run(o.iterations, o.max_aspect);
    out.face_limit_hit = remesher.face_limit_hit();
    out.cleanup_collapses = remesher.cleanup_collapses();
    out.cleanup_flips = remesher.cleanup_flips();
    out.cleanup_splits = remesher.cleanup_splits();
    out.needle_collapses = remesher.needle_collapses();
    out.tips_trimmed = remesher.tips_trimmed();
    out.needles_blunted = remesher.needles_blunted();
    out.spikes_blunted = remesher.spikes_blunted();
    out.holes_filled = remesher.holes_filled();
    m.remove_property_map(part);
  } else {
    remesh_by_classes(m, hmin, std::max(1, o.iterations / 2));
  }
  for (EdgeIndex e : m.edges()) {
    if (m.is_border(e))
      ++out.boundary_edges_after;
    else if (fixed[e])
      ++out.feature_edges_after;
  }
  m.remove_property_map(fixed);
  m.remove_property_map(hv);
  if (auto kind = m.property_map<VertexIndex, int>("v:cutflow_kind"); kind.second)
    m.remove_property_map(kind.first);
  if (auto off = m.property_map<VertexIndex, double>("v:cutflow_tip_offset"); off.second)
    m.remove_property_map(off.first);
  if (auto trim = m.property_map<EdgeIndex, bool>("e:cutflow_trim"); trim.second)
    m.remove_property_map(trim.first);
  if (auto side = m.property_map<EdgeIndex, bool>("e:cutflow_needle_side"); side.second)
    m.remove_property_map(side.first);
  if (auto nv = m.property_map<VertexIndex, bool>("v:cutflow_needle"); nv.second)
    m.remove_property_map(nv.first);
  m.collect_garbage();
  m.set_recycle_garbage(true);
  out.vertices_after = m.number_of_vertices();
  out.faces_after = m.number_of_faces();
  const Quality q = quality_of(m);
  for (FaceIndex f : m.faces()) {
    const HalfedgeIndex h = m.halfedge(f);
    if (aspect(vec(m.point(m.source(h))), vec(m.point(m.target(h))),
               vec(m.point(m.target(m.next(h))))) > o.max_aspect)
      ++out.faces_above_max_aspect;
  }
  out.slivers_after = q.slivers;
  out.max_aspect_after = q.max_aspect;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace cutflow
