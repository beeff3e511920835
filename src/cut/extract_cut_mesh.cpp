#include "cutflow/cut/extract_cut_mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "cutflow/core/errors.h"
#include "cut_geometry.h"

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

double cut_length(const CutMesh& cut) {
  double total = 0.0;
  for (const auto& s : cut.segments) total += (cut.tm.V.row(s[1]) - cut.tm.V.row(s[0])).norm();
  return total;
}

Eigen::VectorXd cut_vertex_dual_lengths(const CutMesh& cut) {
  Eigen::VectorXd ell = Eigen::VectorXd::Zero(cut.num_crossings());
  for (const auto& s : cut.segments) {
    const double half = 0.5 * (cut.tm.V.row(s[1]) - cut.tm.V.row(s[0])).norm();
    ell[s[0] - cut.num_parent_vertices] += half;
    ell[s[1] - cut.num_parent_vertices] += half;
  }
  return ell;
}

std::vector<std::vector<int>> cut_polylines(const CutMesh& cut) {
  const int nc = cut.num_crossings();
  const int ns = static_cast<int>(cut.segments.size());
  const int base = cut.num_parent_vertices;
  // Segments incident to each crossing, in segment order (CSR layout keeps this linear). On a
  // manifold every crossing has one (boundary edge) or two (interior edge) segments.
  std::vector<int> start(nc + 1, 0), incident(2 * static_cast<std::size_t>(ns));
  for (const auto& s : cut.segments) {
    ++start[s[0] - base + 1];
    ++start[s[1] - base + 1];
  }
  for (int c = 0; c < nc; ++c) start[c + 1] += start[c];
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i = 0; i < ns; ++i)
      for (int e = 0; e < 2; ++e) incident[fill[cut.segments[i][e] - base]++] = i;
  }
  std::vector<char> used(ns, 0);

  // Walks from crossing vertex `v` along unused segment `s`, then through any unused segment at
  // each reached vertex, until none is left; a walk back to its first vertex closes the loop.
  auto walk = [&](int v, int s) {
    std::vector<int> line{v};
    const int first = v;
    while (s >= 0) {
      used[s] = 1;
      v = cut.segments[s][0] == v ? cut.segments[s][1] : cut.segments[s][0];
      line.push_back(v);
      if (v == first) break;
      s = -1;
      for (int j = start[v - base]; j < start[v - base + 1]; ++j)
        if (!used[incident[j]]) {
          s = incident[j];
          break;
        }
    }
    return line;
  };

  std::vector<std::vector<int>> lines;
  // Open chains start at a degree-1 crossing; prefer the tail so the chain follows the segment
  // orientation (the second pass only matters for inconsistently oriented input).
  for (int pass = 0; pass < 2; ++pass)
    for (int c = 0; c < nc; ++c) {
      if (start[c + 1] - start[c] != 1) continue;
      const int s = incident[start[c]];
      if (used[s] || (pass == 0 && cut.segments[s][0] != base + c)) continue;
      lines.push_back(walk(base + c, s));
    }
  // What remains are closed loops.
  for (int s = 0; s < ns; ++s)
    if (!used[s]) lines.push_back(walk(cut.segments[s][0], s));
  return lines;
}

}  // namespace cutflow
