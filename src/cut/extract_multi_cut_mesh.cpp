#include "cutflow/cut/extract_multi_cut_mesh.h"

#include "cut_geometry.h"

#include "cutflow/core/errors.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>
#include <unordered_map>
#include <utility>

namespace cutflow {

std::vector<int> region_labels(const Eigen::MatrixXd& phi) {
  const Eigen::Index nv = phi.rows();
  std::vector<int> labels(static_cast<size_t>(nv), 0);
  if (phi.cols() == 0) return labels;
  // Column by column (φ is column-major), keeping each row's smallest value so far: the same
  // comparisons as row by row, read in storage order.
  std::vector<double> best(phi.col(0).data(), phi.col(0).data() + nv);
  for (int k = 1; k < phi.cols(); ++k) {
    const double* x = phi.col(k).data();
    for (Eigen::Index v = 0; v < nv; ++v)
      if (x[v] < best[v]) best[v] = x[v], labels[v] = k;  // strict: ties stay with the lower index
  }
  return labels;
}
namespace {

using Epick = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point2 = Epick::Point_2;

using internal::edge_key;
using internal::min_angle;

bool is_ccw(const Point2& a, const Point2& b, const Point2& c) {
  return CGAL::orientation(a, b, c) == CGAL::COUNTERCLOCKWISE;  // exact predicate
}

}  // namespace

std::vector<int> MultiCutMesh::cut_vertex_regions(int c) const {
  if (c < num_crossings()) return {crossing_regions[c][0], crossing_regions[c][1]};
  const auto& r = triple_point_regions[c - num_crossings()];
  return {r[0], r[1], r[2]};
}

namespace {

// Rejects inputs the construction cannot handle, before anything is built.
void check_inputs(const TriangleMesh& parent, const Eigen::MatrixXd& phi,
                  const CutMeshOptions& options) {
  const int nv = parent.num_vertices(), nf = parent.num_faces();
  CUTFLOW_CHECK(phi.rows() == nv && phi.cols() >= 1,
                "extract_multi_cut_mesh: phi is " + std::to_string(phi.rows()) + "x" +
                    std::to_string(phi.cols()) + ", mesh has " + std::to_string(nv) + " vertices");
  CUTFLOW_CHECK(phi.allFinite(), "extract_multi_cut_mesh: phi has non-finite values");
  const double delta = options.min_edge_fraction;
  CUTFLOW_CHECK(delta > 0.0 && delta <= 0.5,
                "extract_multi_cut_mesh: min_edge_fraction must be in (0, 0.5], got " +
                    std::to_string(delta));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      CUTFLOW_CHECK(parent.F(f, k) >= 0 && parent.F(f, k) < nv,
                    "extract_multi_cut_mesh: face " + std::to_string(f) +
                        " has a vertex index outside [0, " + std::to_string(nv) + ")");
}

Error split_failed(int f) {
  return Error("extract_multi_cut_mesh: face " + std::to_string(f) +
               " admits no positively oriented split");
}

Point2 to_point(const Eigen::Vector2d& x) { return Point2(x.x(), x.y()); }

// A face's own 2D frame: c0, c1, c2 ↦ (0,0), (1,0), (0,1) (orientation preserving), where the
// exact orientation tests of its split are made.
struct FaceFrame {
  int c0, c1, c2;
  Eigen::Vector2d corner(int u) const {
    if (u == c0) return {0, 0};
    if (u == c1) return {1, 0};
    return {0, 1};
  }
};

// Grows the cut mesh face by face; vertex ids are parent vertices (< nv), crossings (nv + c) and,
// until assemble(), triple points t written −1 − t.
class MultiCutBuilder {
 public:
  MultiCutBuilder(const TriangleMesh& parent, const Eigen::MatrixXd& phi, double delta)
      : parent_(parent), phi_(phi), delta_(delta), nv_(parent.num_vertices()) {
    const int nf = parent.num_faces();
    cut_.num_parent_vertices = nv_;
    cut_.num_regions = static_cast<int>(phi.cols());
    cut_.vertex_region = region_labels(phi);
    crossing_of_edge_.reserve(static_cast<std::size_t>(nf) / 4 + 16);
    faces_.reserve(static_cast<std::size_t>(nf) + 16);
  }

  // Each parent face becomes one to six sub-faces, depending on how many labels meet in it.
  void split_face(int f) {
    const auto& label = cut_.vertex_region;
    const int v[3] = {parent_.F(f, 0), parent_.F(f, 1), parent_.F(f, 2)};
    const int l[3] = {label[v[0]], label[v[1]], label[v[2]]};
    if (l[0] == l[1] && l[1] == l[2]) {
      emit(v[0], v[1], v[2], f, l[0]);
      return;
    }
    const bool three = l[0] != l[1] && l[1] != l[2] && l[0] != l[2];
    // Rotate so that c0 is the lone corner (two labels) or corner 0 (three labels); a rotation
    // keeps the cyclic order, hence the orientation.
    int k = 0;
    if (!three)
      while (l[k] == l[(k + 1) % 3] || l[k] == l[(k + 2) % 3]) ++k;
    const FaceFrame frame{v[k], v[(k + 1) % 3], v[(k + 2) % 3]};
    if (three)
      split_three_label_face(f, frame);
    else
      split_two_label_face(f, frame);
  }

  // Parent vertices, crossings, triple points, in this order, and the faces and segments
  // renumbered to match.
  MultiCutMesh assemble() {
    const int nv = nv_, nc = cut_.num_crossings(), nt = cut_.num_triple_points();
    auto final_index = [&](int x) { return x < 0 ? nv + nc + (-1 - x) : x; };
    cut_.tm.V.resize(nv + nc + nt, 3);
    cut_.tm.V.topRows(nv) = parent_.V;
    for (int c = 0; c < nc; ++c) cut_.tm.V.row(nv + c) = crossing_pos_[c].transpose();
    for (int t = 0; t < nt; ++t) cut_.tm.V.row(nv + nc + t) = triple_pos_[t].transpose();
    cut_.tm.F.resize(static_cast<Eigen::Index>(faces_.size()), 3);
    for (std::size_t i = 0; i < faces_.size(); ++i)
      for (int j = 0; j < 3; ++j)
        cut_.tm.F(static_cast<Eigen::Index>(i), j) = final_index(faces_[i][j]);
    for (auto& s : cut_.segments) s = {final_index(s[0]), final_index(s[1])};
    return std::move(cut_);
  }

 private:
  // The crossing on edge (u, w), created once and shared by the edge's two faces.
  int crossing(int u, int w) {
    const auto& label = cut_.vertex_region;
    auto [it, is_new] = crossing_of_edge_.emplace(edge_key(u, w), cut_.num_crossings());
    if (is_new) {
      const int a = label[u] < label[w] ? u : w, b = a == u ? w : u;
      const int i = label[a], j = label[b];
      // Eq. 31: both differences are ≤ 0 because i is the argmin at a and j at b.
      const double num = phi_(a, i) - phi_(a, j);
      const double den = num + (phi_(b, j) - phi_(b, i));
      double t = den < 0 ? num / den : 0.5;  // den = 0 only for ties at both ends
      t = std::clamp(t, delta_, 1.0 - delta_);
      cut_.crossing_edges.push_back({a, b});
      cut_.crossing_t.push_back(t);
      cut_.crossing_regions.push_back({i, j});
      crossing_pos_.push_back((1.0 - t) * parent_.V.row(a).transpose() +
                              t * parent_.V.row(b).transpose());
    }
    return nv_ + it->second;
  }

  // Position in space of any vertex id, for the angle comparison and the triple point.
  Eigen::Vector3d pos(int v) const {
    if (v < 0) return triple_pos_[-1 - v];
    return v < nv_ ? Eigen::Vector3d(parent_.V.row(v).transpose()) : crossing_pos_[v - nv_];
  }

  // Crossing x in the frame of the face being split (its edge is one of the face's edges).
  Eigen::Vector2d crossing2d(const FaceFrame& frame, int x) const {
    const int idx = x - nv_;
    const double t = cut_.crossing_t[idx];
    return (1.0 - t) * frame.corner(cut_.crossing_edges[idx][0]) +
           t * frame.corner(cut_.crossing_edges[idx][1]);
  }

  void emit(int a, int b, int c, int f, int r) {
    faces_.push_back({a, b, c});
    cut_.face_parent.push_back(f);
    cut_.face_region.push_back(r);
  }

  void segment(int p, int q, int left, int right, int f) {
    cut_.segments.push_back({p, q});
    cut_.segment_regions.push_back({left, right});
    cut_.segment_face.push_back(f);
  }

  // Two labels: the lone corner c0 keeps a triangle, the other two a quad split in two.
  void split_two_label_face(int f, const FaceFrame& frame) {
    const auto& label = cut_.vertex_region;
    const int c0 = frame.c0, c1 = frame.c1, c2 = frame.c2;
    const int p = crossing(c0, c1), q = crossing(c0, c2);
    const Point2 P0 = to_point(frame.corner(c0)), P1 = to_point(frame.corner(c1)),
                 P2 = to_point(frame.corner(c2));
    const Point2 Pp = to_point(crossing2d(frame, p)), Pq = to_point(crossing2d(frame, q));
    if (!is_ccw(P0, Pp, Pq)) throw split_failed(f);
    emit(c0, p, q, f, label[c0]);
    // The quad (p, c1, c2, q) is convex; prefer the diagonal with the larger smallest angle
    // (as extract_cut_mesh()) among the ones whose two triangles are exactly positive.
    const bool ok_pc2 = is_ccw(Pp, P1, P2) && is_ccw(Pp, P2, Pq);
    const bool ok_c1q = is_ccw(Pp, P1, Pq) && is_ccw(P1, P2, Pq);
    const Eigen::Vector3d xp = pos(p), x1 = pos(c1), x2 = pos(c2), xq = pos(q);
    const double angle_pc2 = std::min(min_angle(xp, x1, x2), min_angle(xp, x2, xq));
    const double angle_c1q = std::min(min_angle(xp, x1, xq), min_angle(x1, x2, xq));
    if (ok_pc2 && (angle_pc2 >= angle_c1q || !ok_c1q)) {
      emit(p, c1, c2, f, label[c1]);
      emit(p, c2, q, f, label[c1]);
    } else if (ok_c1q) {
      emit(p, c1, q, f, label[c1]);
      emit(c1, c2, q, f, label[c1]);
    } else {
      throw split_failed(f);
    }
    // Triangle (c0, p, q) is counter-clockwise, so c0 is on the left of p → q.
    segment(p, q, label[c0], label[c1], f);
  }

  // Three labels: crossings on every edge and the triple point at their centroid; each corner
  // keeps a quad split in two.
  void split_three_label_face(int f, const FaceFrame& frame) {
    const auto& label = cut_.vertex_region;
    const int c0 = frame.c0, c1 = frame.c1, c2 = frame.c2;
    const int p01 = crossing(c0, c1), p12 = crossing(c1, c2), p20 = crossing(c2, c0);
    const int t = static_cast<int>(triple_pos_.size());
    const int T = -1 - t;
    triple_pos_.push_back((pos(p01) + pos(p12) + pos(p20)) / 3.0);
    cut_.triple_point_face.push_back(f);
    cut_.triple_point_regions.push_back({label[c0], label[c1], label[c2]});
    const Eigen::Vector2d q01 = crossing2d(frame, p01), q12 = crossing2d(frame, p12),
                          q20 = crossing2d(frame, p20);
    const Point2 PT = to_point((q01 + q12 + q20) / 3.0);
    // Corner c_i owns the quad (c_i, next crossing, T, previous crossing), counter-clockwise.
    const int corner[3] = {c0, c1, c2};
    const int next[3] = {p01, p12, p20}, prev[3] = {p20, p01, p12};
    const Eigen::Vector2d qnext[3] = {q01, q12, q20}, qprev[3] = {q20, q01, q12};
    for (int i = 0; i < 3; ++i) {
      const Point2 C = to_point(frame.corner(corner[i])), N = to_point(qnext[i]),
                   R = to_point(qprev[i]);
      const int r = label[corner[i]];
      if (is_ccw(C, N, PT) && is_ccw(C, PT, R)) {
        emit(corner[i], next[i], T, f, r);
        emit(corner[i], T, prev[i], f, r);
      } else if (is_ccw(C, N, R) && is_ccw(N, PT, R)) {
        emit(corner[i], next[i], prev[i], f, r);
        emit(next[i], T, prev[i], f, r);
      } else {
        throw split_failed(f);
      }
    }
    // Triangle (c0, p01, T) is counter-clockwise, so c0 is left of p01 → T; likewise around.
    segment(p01, T, label[c0], label[c1], f);
    segment(p12, T, label[c1], label[c2], f);
    segment(p20, T, label[c2], label[c0], f);
  }

  const TriangleMesh& parent_;
  const Eigen::MatrixXd& phi_;
  const double delta_;
  const int nv_;
  MultiCutMesh cut_;
  std::unordered_map<std::uint64_t, int> crossing_of_edge_;
  std::vector<Eigen::Vector3d> crossing_pos_, triple_pos_;
  std::vector<std::array<int, 3>> faces_;  // triple point t is written −1 − t until assemble()
};

}  // namespace

MultiCutMesh extract_multi_cut_mesh(const TriangleMesh& parent, const Eigen::MatrixXd& phi,
                                    const CutMeshOptions& options) {
  check_inputs(parent, phi, options);
  MultiCutBuilder builder(parent, phi, options.min_edge_fraction);
  for (int f = 0; f < parent.num_faces(); ++f) builder.split_face(f);
  return builder.assemble();
}

double cut_length(const MultiCutMesh& cut) {
  return internal::segments_length(cut.tm.V, cut.segments);
}

Eigen::MatrixXd cut_vertex_region_dual_lengths(const MultiCutMesh& cut) {
  Eigen::MatrixXd ell = Eigen::MatrixXd::Zero(cut.num_cut_vertices(), cut.num_regions);
  const int n0 = cut.num_parent_vertices;
  for (std::size_t s = 0; s < cut.segments.size(); ++s) {
    const auto& seg = cut.segments[s];
    const double half = 0.5 * (cut.tm.V.row(seg[1]) - cut.tm.V.row(seg[0])).norm();
    for (int end : seg)
      for (int r : cut.segment_regions[s]) ell(end - n0, r) += half;
  }
  return ell;
}

std::vector<int> region_patch_counts(const MultiCutMesh& cut, std::vector<int>* face_patch) {
  const int nf = cut.tm.num_faces();
  std::vector<int> root(nf);
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[x] != x) x = root[x] = root[root[x]];
    return x;
  };
  // Faces of one region sharing an edge belong to one patch (a cut segment always separates two
  // different regions, so it never joins anything). Without hashing edges: every face at a
  // parent vertex v lies in v's region, and v's faces form an edge-connected fan, so they are
  // joined through v; an edge with no parent-vertex end joins two crossings or a crossing and a
  // triple point, so it lies inside one parent face, whose sub-faces are consecutive.
  const int n0 = cut.num_parent_vertices;
  std::vector<int> anchor(n0, -1);  // first face seen at each parent vertex
  auto unite = [&](int a, int b) { root[find(a)] = find(b); };
  for (int f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = cut.tm.F(f, c);
      if (v >= n0) continue;
      if (anchor[v] < 0)
        anchor[v] = f;
      else
        unite(f, anchor[v]);
    }
  for (int begin = 0; begin < nf;) {
    int end = begin;
    while (end < nf && cut.face_parent[end] == cut.face_parent[begin]) ++end;
    for (int f = begin; f < end; ++f)
      for (int g = f + 1; g < end; ++g) {
        if (cut.face_region[f] != cut.face_region[g]) continue;
        int shared = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) shared += cut.tm.F(f, a) == cut.tm.F(g, b);
        if (shared >= 2) unite(f, g);
      }
    begin = end;
  }
  std::vector<int> counts(cut.num_regions, 0), id(nf, -1);
  if (face_patch) face_patch->assign(nf, -1);
  int next = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = find(f);
    if (id[r] < 0) id[r] = next++, ++counts[cut.face_region[f]];
    if (face_patch) (*face_patch)[f] = id[r];
  }
  return counts;
}

CutMesh as_cut_mesh(const MultiCutMesh& cut) {
  CutMesh out;
  out.tm = cut.tm;
  out.num_parent_vertices = cut.num_parent_vertices;
  out.face_parent = cut.face_parent;
  out.face_side = cut.face_region;
  out.vertex_side = cut.vertex_region;
  out.segments = cut.segments;
  out.segment_face = cut.segment_face;
  return out;
}

CutMesh two_region_cut_mesh(const MultiCutMesh& cut) {
  CUTFLOW_CHECK(cut.num_regions <= 2 && cut.num_triple_points() == 0,
                "two-region cut mesh: the cut has " + std::to_string(cut.num_regions) +
                    " regions and " + std::to_string(cut.num_triple_points()) + " triple points");
  CutMesh out = as_cut_mesh(cut);
  out.crossing_edges = cut.crossing_edges;  // (a, b) with a the lower label: side(a) = 0
  out.crossing_t = cut.crossing_t;
  for (size_t s = 0; s < out.segments.size(); ++s)
    if (cut.segment_regions[s][0] != 0) std::swap(out.segments[s][0], out.segments[s][1]);
  return out;
}

std::vector<std::vector<int>> cut_polylines(const MultiCutMesh& cut) {
  return chain_cut_segments(cut.segments);
}

}  // namespace cutflow
