#include "cutflow/cut/extract_cut_mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "cut_geometry.h"
#include "cutflow/core/errors.h"

namespace cutflow {
namespace {

using internal::edge_key;
using internal::min_angle;

}  // namespace

// === extraction ==================================================================================

CutMesh extract_cut_mesh(const TriangleMesh& parent, const Eigen::VectorXd& phi,
                         const CutMeshOptions& options) {
  const int nv = parent.num_vertices();
  const int nf = parent.num_faces();
  CUTFLOW_CHECK(phi.size() == nv, "extract_cut_mesh: phi has " + std::to_string(phi.size()) +
                                      " entries, mesh has " + std::to_string(nv) + " vertices");
  for (int i = 0; i < nv; ++i)
    CUTFLOW_CHECK(std::isfinite(phi[i]), "extract_cut_mesh: phi[" + std::to_string(i) +
                                             "] is not finite (" + std::to_string(phi[i]) + ")");
  const double delta = options.min_edge_fraction;
  CUTFLOW_CHECK(
      delta > 0.0 && delta <= 0.5,
      "extract_cut_mesh: min_edge_fraction must be in (0, 0.5], got " + std::to_string(delta));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      CUTFLOW_CHECK(parent.F(f, k) >= 0 && parent.F(f, k) < nv,
                    "extract_cut_mesh: face " + std::to_string(f) + " has vertex index " +
                        std::to_string(parent.F(f, k)) + " outside [0, " + std::to_string(nv) +
                        ")");

  CutMesh cut;
  cut.num_parent_vertices = nv;
  cut.vertex_side.resize(nv);
  for (int i = 0; i < nv; ++i) cut.vertex_side[i] = phi[i] < 0.0 ? 0 : 1;
  const auto& side = cut.vertex_side;

  std::unordered_map<std::uint64_t, int> crossing_of_edge;
  crossing_of_edge.reserve(static_cast<std::size_t>(nf) / 4 + 16);
  std::vector<Eigen::Vector3d> crossing_pos;
  std::vector<std::array<int, 3>> faces;
  faces.reserve(static_cast<std::size_t>(nf) + 16);

  // Cut vertex index of the crossing on edge {u, w}, created on first use. t is computed from the
  // side-0 end so both faces of the edge (which see it in opposite directions) agree bitwise.
  auto crossing = [&](int u, int w) {
    auto [it, is_new] = crossing_of_edge.emplace(edge_key(u, w), cut.num_crossings());
    if (is_new) {
      const int a = side[u] == 0 ? u : w;
      const int b = side[u] == 0 ? w : u;
      double t = phi[a] / (phi[a] - phi[b]);  // φ_a < 0 ≤ φ_b, so the denominator is < 0
      t = std::clamp(t, delta, 1.0 - delta);
      cut.crossing_edges.push_back({a, b});
      cut.crossing_t.push_back(t);
      crossing_pos.push_back((1.0 - t) * parent.V.row(a).transpose() +
                             t * parent.V.row(b).transpose());
    }
    return nv + it->second;
  };
  auto pos = [&](int v) -> Eigen::Vector3d {
    return v < nv ? Eigen::Vector3d(parent.V.row(v).transpose()) : crossing_pos[v - nv];
  };
  auto emit = [&](int a, int b, int c, int f, int s) {
    faces.push_back({a, b, c});
    cut.face_parent.push_back(f);
    cut.face_side.push_back(s);
  };

  for (int f = 0; f < nf; ++f) {
    const int v[3] = {parent.F(f, 0), parent.F(f, 1), parent.F(f, 2)};
    if (side[v[0]] == side[v[1]] && side[v[1]] == side[v[2]]) {
      emit(v[0], v[1], v[2], f, side[v[0]]);
      continue;
    }
    // With two sides exactly one corner differs from the other two; rotating it to c0 keeps the
    // cyclic order, hence the orientation.
    int k = 0;
    while (side[v[k]] == side[v[(k + 1) % 3]] || side[v[k]] == side[v[(k + 2) % 3]]) ++k;
    const int c0 = v[k], c1 = v[(k + 1) % 3], c2 = v[(k + 2) % 3];
    const int p = crossing(c0, c1);  // on c0–c1
    const int q = crossing(c0, c2);  // on c0–c2
    // The boundary runs c0 → p → c1 → c2 → q → c0, so (c0, p, q) and the quad (p, c1, c2, q) are
    // counter-clockwise like the parent. The quad is convex (a triangle with a corner cut off), so
    // either diagonal gives two positively oriented triangles.
    emit(c0, p, q, f, side[c0]);
    const Eigen::Vector3d xp = pos(p), x1 = pos(c1), x2 = pos(c2), xq = pos(q);
    const double angle_pc2 = std::min(min_angle(xp, x1, x2), min_angle(xp, x2, xq));
    const double angle_c1q = std::min(min_angle(xp, x1, xq), min_angle(x1, x2, xq));
    if (angle_pc2 >= angle_c1q) {
      emit(p, c1, c2, f, side[c1]);
      emit(p, c2, q, f, side[c1]);
    } else {
      emit(p, c1, q, f, side[c1]);
      emit(c1, c2, q, f, side[c1]);
    }
    // (q − p) × (c0 − p) is along the normal (triangle (p, q, c0) is a rotation of (c0, p, q)),
    // so walking p → q keeps c0 on the left; reverse when c0 is the side-1 corner.
    cut.segments.push_back(side[c0] == 0 ? std::array<int, 2>{p, q} : std::array<int, 2>{q, p});
    cut.segment_face.push_back(f);
  }

  // Assemble the arrays: parent vertices first, then the crossings in creation order.
  const int nc = cut.num_crossings();
  cut.tm.V.resize(nv + nc, 3);
  cut.tm.V.topRows(nv) = parent.V;
  for (int c = 0; c < nc; ++c) cut.tm.V.row(nv + c) = crossing_pos[c].transpose();
  cut.tm.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (int j = 0; j < 3; ++j) cut.tm.F(static_cast<Eigen::Index>(i), j) = faces[i][j];
  return cut;
}

// === cut curve queries ===========================================================================

double cut_length(const CutMesh& cut) { return internal::segments_length(cut.tm.V, cut.segments); }

Eigen::VectorXd cut_vertex_dual_lengths(const CutMesh& cut) {
  Eigen::VectorXd ell = Eigen::VectorXd::Zero(cut.num_crossings());
  for (const auto& s : cut.segments) {
    const double half = 0.5 * (cut.tm.V.row(s[1]) - cut.tm.V.row(s[0])).norm();
    ell[s[0] - cut.num_parent_vertices] += half;
    ell[s[1] - cut.num_parent_vertices] += half;
  }
  return ell;
}

std::vector<std::vector<int>> chain_cut_segments(const std::vector<std::array<int, 2>>& segments,
                                                 bool follow_orientation) {
  const int ns = static_cast<int>(segments.size());
  if (ns == 0) return {};
  int lo = segments[0][0], hi = lo;
  for (const auto& s : segments)
    for (int v : s) lo = std::min(lo, v), hi = std::max(hi, v);
  const int nv = hi - lo + 1;
  // Segments incident to each vertex (CSR, in segment order); a segment with equal ends counts
  // twice at its vertex.
  std::vector<int> start(nv + 1, 0), incident(2 * static_cast<std::size_t>(ns));
  for (const auto& s : segments) ++start[s[0] - lo + 1], ++start[s[1] - lo + 1];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < ns; ++i)
      for (int e = 0; e < 2; ++e) incident[fill[segments[i][e] - lo]++] = i;
  }
  auto degree = [&](int v) { return start[v - lo + 1] - start[v - lo]; };
  std::vector<char> used(ns, 0);
  // From vertex v along unused segment s, through degree-2 vertices, until a node (degree ≠ 2)
  // or the first vertex again (a loop).
  auto walk = [&](int v, int s) {
    std::vector<int> line{v};
    const int first = v;
    while (s >= 0) {
      used[s] = 1;
      v = segments[s][0] == v ? segments[s][1] : segments[s][0];
      line.push_back(v);
      if (v == first || degree(v) != 2) break;
      s = -1;
      for (int j = start[v - lo]; j < start[v - lo + 1]; ++j)
        if (!used[incident[j]]) {
          s = incident[j];
          break;
        }
    }
    return line;
  };
  std::vector<std::vector<int>> lines;
  // Chains start at nodes. Following the orientation, a first pass only leaves a node along a
  // segment whose tail it is; the second pass takes the rest (inconsistently oriented input).
  for (int pass = follow_orientation ? 0 : 1; pass < 2; ++pass)
    for (int v = lo; v <= hi; ++v) {
      if (degree(v) == 0 || degree(v) == 2) continue;
      for (int j = start[v - lo]; j < start[v - lo + 1]; ++j) {
        const int s = incident[j];
        if (!used[s] && (pass == 1 || segments[s][0] == v)) lines.push_back(walk(v, s));
      }
    }
  for (int s = 0; s < ns; ++s)  // what remains are closed loops of degree-2 vertices
    if (!used[s]) lines.push_back(walk(segments[s][0], s));
  return lines;
}

std::vector<std::vector<int>> cut_polylines(const CutMesh& cut) {
  return chain_cut_segments(cut.segments, /*follow_orientation=*/true);
}

}  // namespace cutflow
