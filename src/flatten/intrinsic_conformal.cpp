#include "cutflow/flatten/intrinsic_conformal.h"

#include "conformal_newton.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

namespace cutflow {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A triangulation of the disk's vertices that edge flips change. Corner k of face f is vertex
// fv[f][k]; fe[f][k] is the edge opposite it (between corners k+1 and k+2). Edge e has one or two
// sides (face, corner opposite e there); side 1 is (−1, −1) on the boundary. l0 is its Penner
// length at u = 0 (the 3D length for a mesh edge, Ptolemy's for a flipped one).
struct Triangulation {
  std::vector<std::array<int, 3>> fv, fe;
  std::vector<std::array<int, 2>> side_face, side_corner;
  std::vector<double> l0;
  std::vector<char> original;   // per face: still the mesh's face, corners in the mesh's order
  std::vector<char> mesh_edge;  // per edge: a mesh edge (never flipped)

  int num_faces() const { return static_cast<int>(fv.size()); }
  int num_edges() const { return static_cast<int>(l0.size()); }
  bool interior(int e) const { return side_face[e][1] >= 0; }
  std::array<int, 2> ends(int e) const {
    const int f = side_face[e][0], c = side_corner[e][0];
    return {fv[f][(c + 1) % 3], fv[f][(c + 2) % 3]};
  }
};

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

Triangulation from_mesh(const TriangleMesh& tm) {
  Triangulation t;
  const int nf = tm.num_faces();
  t.fv.resize(nf);
  t.fe.resize(nf);
  t.original.assign(nf, 1);
  std::unordered_map<std::uint64_t, int> index;
  index.reserve(3 * static_cast<size_t>(nf));
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      t.fv[f][k] = tm.F(f, k);
      const int a = tm.F(f, (k + 1) % 3), b = tm.F(f, (k + 2) % 3);
      const auto [it, fresh] = index.emplace(edge_key(a, b), t.num_edges());
      if (fresh) {
        t.l0.push_back((tm.V.row(a) - tm.V.row(b)).norm());
        t.side_face.push_back({f, -1});
        t.side_corner.push_back({k, -1});
      } else {
        t.side_face[it->second][1] = f;
        t.side_corner[it->second][1] = k;
      }
      t.fe[f][k] = it->second;
    }
  t.mesh_edge.assign(t.l0.size(), 1);
  return t;
}

// Flips interior edge e (two distinct faces i j k and j i l) to k l; l0 by Ptolemy.
void flip(Triangulation& t, int e) {
  const int f1 = t.side_face[e][0], c1 = t.side_corner[e][0];
  const int f2 = t.side_face[e][1], c2 = t.side_corner[e][1];
  const int k = t.fv[f1][c1], i = t.fv[f1][(c1 + 1) % 3], j = t.fv[f1][(c1 + 2) % 3];
  const int l = t.fv[f2][c2];
  const int e_jk = t.fe[f1][(c1 + 1) % 3], e_ki = t.fe[f1][(c1 + 2) % 3];
  const int e_il = t.fe[f2][(c2 + 1) % 3], e_lj = t.fe[f2][(c2 + 2) % 3];
  // Which side of each outer edge is the one in f1/f2, found before anything moves (an edge can
  // be two of the four when the triangulation has multiple edges).
  auto side_of = [&](int edge, int f, int c) {
    return t.side_face[edge][0] == f && t.side_corner[edge][0] == c ? 0 : 1;
  };
  const int s_jk = side_of(e_jk, f1, (c1 + 1) % 3), s_ki = side_of(e_ki, f1, (c1 + 2) % 3);
  const int s_il = side_of(e_il, f2, (c2 + 1) % 3), s_lj = side_of(e_lj, f2, (c2 + 2) % 3);
  t.l0[e] = (t.l0[e_ki] * t.l0[e_lj] + t.l0[e_il] * t.l0[e_jk]) / t.l0[e];
  t.fv[f1] = {k, i, l};
  t.fe[f1] = {e_il, e, e_ki};
  t.fv[f2] = {l, j, k};
  t.fe[f2] = {e_jk, e, e_lj};
  t.side_face[e_il][s_il] = f1, t.side_corner[e_il][s_il] = 0;
  t.side_face[e_ki][s_ki] = f1, t.side_corner[e_ki][s_ki] = 2;
  t.side_face[e_jk][s_jk] = f2, t.side_corner[e_jk][s_jk] = 0;
  t.side_face[e_lj][s_lj] = f2, t.side_corner[e_lj][s_lj] = 2;
  t.side_face[e] = {f1, f2};
  t.side_corner[e] = {1, 1};
  t.original[f1] = t.original[f2] = 0;
  t.mesh_edge[e] = 0;
}

double scaled_length(const Triangulation& t, int e, const Eigen::VectorXd& u) {
  const auto [a, b] = t.ends(e);
  return t.l0[e] * std::exp(0.5 * (u[a] + u[b]));
}

// (b² + c² − a²)/(bc) for the side (f, c) of its edge a: 2 cos of the angle opposite, from lengths
// (defined whether or not the lengths form a triangle).
double opposite_term(const Triangulation& t, const std::vector<double>& L, int f, int c) {
  const double a = L[t.fe[f][c]], b = L[t.fe[f][(c + 1) % 3]], d = L[t.fe[f][(c + 2) % 3]];
  return (b * b + d * d - a * a) / (b * d);
}

// Flips interior edges until each has opposite terms summing to ≥ 0 (the Delaunay condition in
// Penner coordinates). L: the scaled lengths, kept up to date. False if the flips do not end.
bool make_delaunay(Triangulation& t, const Eigen::VectorXd& u, std::vector<double>& L, int& flips) {
  const int ne = t.num_edges();
  L.resize(ne);
  for (int e = 0; e < ne; ++e) L[e] = scaled_length(t, e, u);
  std::vector<int> stack;
  std::vector<char> queued(ne, 0);
  for (int e = 0; e < ne; ++e)
    if (t.interior(e)) stack.push_back(e), queued[e] = 1;
  const long limit = 50L * ne + 1000;
  long done = 0;
  while (!stack.empty()) {
    const int e = stack.back();
    stack.pop_back();
    queued[e] = 0;
    const int f1 = t.side_face[e][0], f2 = t.side_face[e][1];
    if (f1 == f2) continue;  // both sides in one face: not flippable
    const double sum =
        opposite_term(t, L, f1, t.side_corner[e][0]) + opposite_term(t, L, f2, t.side_corner[e][1]);
    if (!(sum < -1e-12)) continue;
    if (++done > limit) return false;
    const double Lij = L[e];
    const int c1 = t.side_corner[e][0], c2 = t.side_corner[e][1];
    const int outer[4] = {t.fe[f1][(c1 + 1) % 3], t.fe[f1][(c1 + 2) % 3], t.fe[f2][(c2 + 1) % 3],
                          t.fe[f2][(c2 + 2) % 3]};
    // Ptolemy in the scaled lengths, the same relation as flip() applies to l0.
    const double Lkl = (L[outer[1]] * L[outer[3]] + L[outer[2]] * L[outer[0]]) / Lij;
    flip(t, e);
    L[e] = Lkl;
    ++flips;
    for (int o : outer)
      if (t.interior(o) && !queued[o]) stack.push_back(o), queued[o] = 1;
  }
  return true;
}

// The state at one u: the Delaunay triangulation, its scaled lengths, its faces' angles and
// cotangents, and the edge flips made so far.
struct State {
  Triangulation tri;
  std::vector<double> L;
  conformal::Faces m;
  Eigen::VectorXd defect;  // Σα − 2π at free vertices, 0 at fixed ones
  int flips = 0;
};

// Flips tri to Delaunay for u and measures it; false if the flips do not end or a triangle
// inequality fails. The 3D angle correction applies to faces that are still the mesh's own.
bool evaluate(State& s, const Eigen::VectorXd& u, const std::vector<char>& fixed,
              const std::vector<std::array<double, 3>>& correction) {
  if (!make_delaunay(s.tri, u, s.L, s.flips)) return false;
  const int nf = s.tri.num_faces();
  s.m.fv = s.tri.fv;
  s.m.length.resize(nf);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) s.m.length[f][k] = s.L[s.tri.fe[f][k]];
  if (!conformal::measure(s.m, correction, s.tri.original)) return false;
  s.defect = conformal::angle_defect(s.m, fixed);
  return true;
}

}  // namespace

IntrinsicConformalResult intrinsic_conformal_map(const TriangleMesh& tm,
                                                 const std::vector<char>& fixed,
                                                 const Eigen::VectorXd& u0,
                                                 const IntrinsicConformalOptions& options) {
  IntrinsicConformalResult r;
  const int n = tm.num_vertices(), nf = tm.num_faces();
  r.u = u0;
  const std::vector<std::array<double, 3>> correction = conformal::angle_corrections(tm);
  State s;
  s.tri = from_mesh(tm);
  if (!evaluate(s, r.u, fixed, correction)) {
    // As in discrete_conformal_map(): u = 0 inside is the 3D metric, valid whenever the fixed
    // values are.
    for (int i = 0; i < n; ++i)
      if (!fixed[i]) r.u[i] = 0;
    s = State{};
    s.tri = from_mesh(tm);
    if (!evaluate(s, r.u, fixed, correction)) {
      r.note = "the start violates a triangle inequality at the boundary";
      return r;
    }
  }
  // The Hessian's pattern changes with the flips; factorize() analyzes again when it does.
  conformal::NewtonSettings settings;
  settings.max_iterations = options.max_iterations;
  settings.tolerance = options.tolerance;
  settings.max_halvings = options.max_halvings;
  settings.name = "Newton with flips";
  const auto trial = [&](const Eigen::VectorXd& u, State& t) {
    return evaluate(t, u, fixed, correction);
  };
  if (!conformal::take_outcome(
          conformal::newton(fixed, r.u, s, trial, settings, "intrinsic discrete conformal map"), r))
    return r;
  for (int e = 0; e < s.tri.num_edges(); ++e) r.flipped_edges += !s.tri.mesh_edge[e];
  std::vector<std::array<int, 3>> across(s.tri.num_faces());
  for (int f = 0; f < s.tri.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int e = s.tri.fe[f][k];
      const int side = s.tri.side_face[e][0] == f && s.tri.side_corner[e][0] == k ? 1 : 0;
      across[f][k] = s.tri.side_face[e][side];
    }
  if (!conformal::lay_out(s.m, across, n, r.uv) || !r.uv.allFinite()) {
    r.note = "layout of the intrinsic triangulation did not reach every face";
    return r;
  }
  r.face_log_area.resize(nf);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d p0 = tm.V.row(tm.F(f, 0)), p1 = tm.V.row(tm.F(f, 1)),
                          p2 = tm.V.row(tm.F(f, 2));
    const double a3 = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    const Eigen::RowVector2d e1 = r.uv.row(tm.F(f, 1)) - r.uv.row(tm.F(f, 0));
    const Eigen::RowVector2d e2 = r.uv.row(tm.F(f, 2)) - r.uv.row(tm.F(f, 0));
    const double a2 = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
    r.face_log_area[f] = a2 > 0 && a3 > 0 ? std::log(a2 / a3) : kNaN;
  }
  r.converged = true;
  return r;
}

}  // namespace cutflow
