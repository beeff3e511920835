#pragma once
// The Newton solve and the layout shared by discrete_conformal_map() (the mesh's triangulation)
// and intrinsic_conformal_map() (an intrinsic Delaunay triangulation that edge flips change):
// both find the log scale factors u whose metric has angle sum 2π at every free vertex, by
// Newton on the convex energy whose gradient is the angle defect and whose Hessian is the cotan
// Laplacian of the current metric, with the same backtracking; both lay the flat metric out face
// by face. They differ only in how a u becomes triangles (the `evaluate` callback below).

#include "cutflow/geometry/triangle_mesh.h"
#include "cutflow/solve/linear_solver.h"

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace cutflow::conformal {

/// Triangles of a metric on vertices 0..n−1: corner k of face f is vertex fv[f][k]; length[f][k]
/// is the edge opposite it (between corners k+1 and k+2); angle and cot are at corner k.
struct Faces {
  std::vector<std::array<int, 3>> fv;
  std::vector<std::array<double, 3>> length, angle, cot;
};

/// The angle at corner k from side lengths l[] (half-angle formula, accurate unless the triangle
/// is a sliver); NaN if they do not form a triangle.
double length_angle(const double l[3], int k);

/// Per mesh face and corner: the 3D angle (atan2, accurate for any shape) minus the length-based
/// one of the 3D lengths. Added to the length-based angle of the new lengths while a face is the
/// mesh's own, so at u = 0 the angles are exactly the 3D ones and, as u moves, the rounding of a
/// sliver's length-based angle cancels to first order (a near-developable chart of slivers
/// otherwise lays out its boundary edges up to 1e-5 off their lengths).
std::vector<std::array<double, 3>> angle_corrections(const TriangleMesh& tm);

/// Angles and cotangents of m's faces from m.length; correction[f] is added to face f's angles
/// where original is empty or original[f] != 0. False if a triangle inequality fails (strictly).
bool measure(Faces& m, const std::vector<std::array<double, 3>>& correction,
             const std::vector<char>& original);

/// #n angle sums − 2π at free vertices, 0 at fixed ones.
Eigen::VectorXd angle_defect(const Faces& m, const std::vector<char>& fixed);

/// Lays m out face by face, breadth first from face 0 across `across[f][k]` (the face on the other
/// side of the edge opposite corner k, −1 on the boundary): a vertex is placed once, from the first
/// face that reaches it, at the intersection of the circles of its two edge lengths about the
/// placed edge's ends, on its left (counter-clockwise faces). For a flat metric on a disk every
/// order gives the same positions up to rounding. False if some face is not reached.
bool lay_out(const Faces& m, const std::vector<std::array<int, 3>>& across, int n,
             Eigen::MatrixX2d& uv);

/// How newton() runs and names itself in its notes ("Newton", "Newton with flips").
struct NewtonSettings {
  int max_iterations = 12;
  double tolerance = 1e-11;  ///< on the largest |angle defect| (radians)
  int max_halvings = 12;     ///< step halvings per iteration
  std::string name = "Newton";
};

/// What newton() reached: u and its largest defect; note empty when converged.
struct NewtonOutcome {
  Eigen::VectorXd u;
  int iterations = 0;
  double max_angle_defect = 0;
  std::string note;
  bool converged() const { return note.empty(); }
};

/// One Newton step δ: (cotan Laplacian of m on the free vertices `index`) δ = defect. False
/// (with `note`) if the factorization fails.
bool newton_step(const Faces& m, const Eigen::VectorXd& defect, const std::vector<int>& index,
                 int free_vertices, PositiveDefiniteSolver& solver, Eigen::VectorXd& step,
                 std::string& note);

/// Newton from `u` (fixed entries kept) with backtracking: a step is taken when the energy still
/// falls at its end (slope ≤ 0) or the largest defect fell. `state` holds the triangles of the
/// current u (already evaluated at `u` by the caller); evaluate(u, trial) turns u into the
/// triangles of `trial` (a copy of the current state) and returns false if that u is not valid.
/// State has members `Faces m` and `Eigen::VectorXd defect`.
template <class State, class Evaluate>
NewtonOutcome newton(const std::vector<char>& fixed, Eigen::VectorXd u, State& state,
                     Evaluate&& evaluate, const NewtonSettings& settings, const char* context) {
  NewtonOutcome r;
  const int n = static_cast<int>(u.size());
  std::vector<int> index(n, -1);
  int ni = 0;
  for (int i = 0; i < n; ++i)
    if (!fixed[i]) index[i] = ni++;
  r.max_angle_defect = state.defect.size() ? state.defect.cwiseAbs().maxCoeff() : 0.0;
  PositiveDefiniteSolver solver;
  solver.set_context(context);
  solver.set_simplicial(true);
  while (r.max_angle_defect > settings.tolerance && ni > 0) {
    if (r.iterations >= settings.max_iterations) {
      r.note = settings.name + " did not converge in " + std::to_string(settings.max_iterations) +
               " iterations (angle defect " + std::to_string(r.max_angle_defect) + ")";
      break;
    }
    ++r.iterations;
    Eigen::VectorXd step;
    if (!newton_step(state.m, state.defect, index, ni, solver, step, r.note)) break;
    double slope0 = 0;
    for (int i = 0; i < n; ++i)
      if (index[i] >= 0) slope0 -= state.defect[i] * step[index[i]];
    double t = 1;
    bool taken = false;
    for (int tries = 0; tries < settings.max_halvings && !taken; ++tries, t *= 0.5) {
      Eigen::VectorXd trial_u = u;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) trial_u[i] += t * step[index[i]];
      State trial = state;
      if (!evaluate(trial_u, trial)) continue;
      double slope = 0;
      for (int i = 0; i < n; ++i)
        if (index[i] >= 0) slope -= trial.defect[i] * step[index[i]];
      const double worst = trial.defect.cwiseAbs().maxCoeff();
      if ((slope <= 0 && slope0 < 0) || worst < r.max_angle_defect) {
        u = std::move(trial_u);
        state = std::move(trial);
        r.max_angle_defect = worst;
        taken = true;
      }
    }
    if (!taken) {
      r.note = settings.name + " line search failed (angle defect " +
               std::to_string(r.max_angle_defect) + ")";
      break;
    }
  }
  r.u = std::move(u);
  return r;
}

/// Copies newton()'s outcome into a result with members u, iterations, max_angle_defect and note;
/// true if it converged.
template <class Result>
bool take_outcome(NewtonOutcome&& outcome, Result& r) {
  r.u = std::move(outcome.u);
  r.iterations = outcome.iterations;
  r.max_angle_defect = outcome.max_angle_defect;
  r.note = std::move(outcome.note);
  return r.note.empty();
}

}  // namespace cutflow::conformal
