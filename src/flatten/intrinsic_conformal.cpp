#include "cutflow/flatten/intrinsic_conformal.h"

#include "cutflow/solve/linear_solver.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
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

// The angle at corner k from side lengths l[] (half-angle formula); NaN if not a triangle.
double length_angle(const double l[3], int k) {
  const double s = 0.5 * (l[0] + l[1] + l[2]);
  const double d[3] = {s - l[0], s - l[1], s - l[2]};
  return 2 * std::atan(std::sqrt(d[(k + 1) % 3] * d[(k + 2) % 3] / (s * d[k])));
}

// Per mesh face and corner: the 3D angle (atan2) minus the length-based one, added while the face
// is still the mesh's own, so at u = 0 the angles are exactly the 3D ones (see
// discrete_conformal.cpp).
std::vector<std::array<double, 3>> angle_corrections(const TriangleMesh& tm) {
  std::vector<std::array<double, 3>> c(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    double l[3];
    for (int k = 0; k < 3; ++k)
      l[k] = (tm.V.row(tm.F(f, (k + 1) % 3)) - tm.V.row(tm.F(f, (k + 2) % 3))).norm();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = tm.V.row(tm.F(f, k));
      const Eigen::Vector3d a = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 1) % 3))) - p;
      const Eigen::Vector3d b = Eigen::Vector3d(tm.V.row(tm.F(f, (k + 2) % 3))) - p;
      const double by_length = length_angle(l, k);
      c[f][k] = by_length == by_length ? std::atan2(a.cross(b).norm(), a.dot(b)) - by_length : 0.0;
    }
  }
  return c;
}

// The state at one u: the Delaunay triangulation, its scaled lengths, angles and cotangents.
struct State {
  Triangulation tri;
  std::vector<double> L;
  std::vector<std::array<double, 3>> angle, cot;
  Eigen::VectorXd defect;  // Σα − 2π at free vertices, 0 at fixed ones
};

// Flips tri to Delaunay for u and measures it; false if the flips do not end or a triangle
// inequality fails.
bool evaluate(State& s, const Eigen::VectorXd& u, const std::vector<char>& fixed,
              const std::vector<std::array<double, 3>>& correction, int& flips) {
  if (!make_delaunay(s.tri, u, s.L, flips)) return false;
  const int nf = s.tri.num_faces();
  s.angle.resize(nf);
  s.cot.resize(nf);
  s.defect = Eigen::VectorXd::Zero(u.size());
  for (int f = 0; f < nf; ++f) {
    double l[3];
    for (int k = 0; k < 3; ++k) l[k] = s.L[s.tri.fe[f][k]];
    const double h = 0.5 * (l[0] + l[1] + l[2]);
    const double d[3] = {h - l[0], h - l[1], h - l[2]};
    if (!(d[0] > 0 && d[1] > 0 && d[2] > 0)) return false;
    const double area = std::sqrt(h * d[0] * d[1] * d[2]);
    if (!(area > 0)) return false;
    for (int k = 0; k < 3; ++k) {
      s.angle[f][k] = length_angle(l, k) + (s.tri.original[f] ? correction[f][k] : 0.0);
      const double b = l[(k + 1) % 3], c = l[(k + 2) % 3];
      s.cot[f][k] = (b * b + c * c - l[k] * l[k]) / (4 * area);
      s.defect[s.tri.fv[f][k]] += s.angle[f][k];
    }
  }
  for (int i = 0; i < s.defect.size(); ++i) s.defect[i] = fixed[i] ? 0.0 : s.defect[i] - 2 * M_PI;
  return true;
}

// Lays the flat metric out face by face across interior edges (breadth first); each vertex is
// placed once, from the first face that reaches it. False if a face is not reached.
bool lay_out(const State& s, int n, Eigen::MatrixX2d& uv) {
  const Triangulation& t = s.tri;
  const int nf = t.num_faces();
  uv = Eigen::MatrixX2d::Zero(n, 2);
  if (nf == 0) return true;
  std::vector<char> placed(n, 0), done(nf, 0);
  {
    const int a = t.fv[0][0], b = t.fv[0][1];
    if (a == b) return false;
    uv.row(a) << 0, 0;
    uv.row(b) << s.L[t.fe[0][2]], 0;
    placed[a] = placed[b] = 1;
  }
  std::deque<int> queue = {0};
  done[0] = 1;
  int reached = 1;
  while (!queue.empty()) {
    const int f = queue.front();
    queue.pop_front();
    for (int k = 0; k < 3; ++k) {
      const int vk = t.fv[f][k];
      if (placed[vk]) continue;
      const int vi = t.fv[f][(k + 1) % 3], vj = t.fv[f][(k + 2) % 3];
      if (!placed[vi] || !placed[vj]) continue;
      const Eigen::RowVector2d e = uv.row(vj) - uv.row(vi);
      const double len = e.norm();
      if (!(len > 0)) return false;
      // Circles of radius ℓ_ik about vi and ℓ_jk about vj, on the left of vi→vj.
      const double lik = s.L[t.fe[f][(k + 2) % 3]], ljk = s.L[t.fe[f][(k + 1) % 3]];
      const double a = (lik * lik - ljk * ljk + len * len) / (2 * len);
      const double h = std::sqrt(std::max(lik * lik - a * a, 0.0));
      const Eigen::RowVector2d d = e / len;
      uv.row(vk) = uv.row(vi) + a * d + h * Eigen::RowVector2d(-d.y(), d.x());
      placed[vk] = 1;
    }
    for (int k = 0; k < 3; ++k) {
      const int e = t.fe[f][k];
      for (int side = 0; side < 2; ++side) {
        const int g = t.side_face[e][side];
        if (g >= 0 && !done[g]) {
          done[g] = 1;
          ++reached;
          queue.push_back(g);
        }
      }
    }
  }
  return reached == nf;
}

}  // namespace

IntrinsicConformalResult intrinsic_conformal_map(const TriangleMesh& tm,
                                                 const std::vector<char>& fixed,
                                                 const Eigen::VectorXd& u0,
                                                 const IntrinsicConformalOptions& options) {
  IntrinsicConformalResult r;
  const int n = tm.num_vertices(), nf = tm.num_faces();
  r.u = u0;
  std::vector<int> index(n, -1);
  int ni = 0;
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) index[i] = ni++;
  const std::vector<std::array<double, 3>> correction = angle_corrections(tm);
  int flips = 0;
  State s;
  s.tri = from_mesh(tm);
  if (!evaluate(s, r.u, fixed, correction, flips)) {
    // As in discrete_conformal_map(): u = 0 inside is the 3D metric, valid whenever the fixed
    // values are.
    for (int i = 0; i < n; ++i)
      if (!fixed[i]) r.u[i] = 0;
    s.tri = from_mesh(tm);
    if (!evaluate(s, r.u, fixed, correction, flips)) {
      r.note = "the start violates a triangle inequality at the boundary";
      return r;
    }
  }
  r.max_angle_defect = s.defect.cwiseAbs().maxCoeff();
  PositiveDefiniteSolver solver;
  solver.set_context("intrinsic discrete conformal map");
  solver.set_simplicial(true);
  std::vector<Triplet> trip;
  while (r.max_angle_defect > options.tolerance && ni > 0) {
    if (r.iterations >= options.max_iterations) {
      r.note = "Newton with flips did not converge in " + std::to_string(options.max_iterations) +
               " iterations (angle defect " + std::to_string(r.max_angle_defect) + ")";
      return r;
    }
    ++r.iterations;
    // Hessian: the cotan Laplacian of the current triangulation on the free vertices. Its
    // pattern changes with the flips; factorize() analyzes again when it does.
    trip.clear();
    for (int f = 0; f < s.tri.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = index[s.tri.fv[f][(k + 1) % 3]], b = index[s.tri.fv[f][(k + 2) % 3]];
        const double w = 0.5 * s.cot[f][k];
        if (a >= 0) trip.emplace_back(a, a, w);
        if (b >= 0) trip.emplace_back(b, b, w);
        if (a >= 0 && b >= 0) {
          trip.emplace_back(a, b, -w);
          trip.emplace_back(b, a, -w);
        }
      }
    SparseMatrix H(ni, ni);
    H.setFromTriplets(trip.begin(), trip.end());
    Eigen::VectorXd rhs(ni);
    for (int i = 0; i < n; ++i)
      if (index[i] >= 0) rhs[index[i]] = s.defect[i];
    Eigen::VectorXd step;
    try {
      solver.factorize(H);
      step = solver.solve(rhs);
    } catch (const std::exception& e) {
      r.note = std::string("Newton system failed: ") + e.what();
      return r;
    }
    // The same backtracking as discrete_conformal_map(): a step is taken when the energy still
    // falls at its end (slope ≤ 0) or the largest defect fell.
    const double slope0 = -rhs.dot(step);
    double tstep = 1;
    bool taken = false;
    for (int tries = 0; tries < options.max_halvings && !taken; ++tries, tstep *= 0.5) {
      Eigen::VectorXd u = r.u;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) u[i] += tstep * step[index[i]];
      State trial;
      trial.tri = s.tri;
      int trial_flips = 0;
      if (!evaluate(trial, u, fixed, correction, trial_flips)) continue;
      double slope = 0;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) slope -= trial.defect[i] * step[index[i]];
      const double worst = trial.defect.cwiseAbs().maxCoeff();
      if ((slope <= 0 && slope0 < 0) || worst < r.max_angle_defect) {
        r.u = std::move(u);
        s = std::move(trial);
        flips += trial_flips;
        r.max_angle_defect = worst;
        taken = true;
      }
    }
    if (!taken) {
      r.note = "Newton with flips: line search failed (angle defect " +
               std::to_string(r.max_angle_defect) + ")";
      return r;
    }
  }
  for (int e = 0; e < s.tri.num_edges(); ++e) r.flipped_edges += !s.tri.mesh_edge[e];
  if (!lay_out(s, n, r.uv) || !r.uv.allFinite()) {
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
