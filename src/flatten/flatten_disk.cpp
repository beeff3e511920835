#include "cutflow/flatten/flatten_disk.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/discrete_conformal.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/intrinsic_conformal.h"
#include "cutflow/flatten/untangle_map.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/solve/dirichlet_solver.h"
#include "edge_paths.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>

namespace cutflow {

std::string to_string(FlattenMethod m) {
  switch (m) {
    case FlattenMethod::Tutte:
      return "tutte";
    case FlattenMethod::TutteCircle:
      return "tutte_circle";
    default:
      return "harmonic";
  }
}

Eigen::VectorXd signed_uv_areas(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::VectorXd a(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f) {
    const Eigen::RowVector2d e1 = uv.row(tm.F(f, 1)) - uv.row(tm.F(f, 0));
    const Eigen::RowVector2d e2 = uv.row(tm.F(f, 2)) - uv.row(tm.F(f, 0));
    a[f] = 0.5 * (e1.x() * e2.y() - e1.y() * e2.x());
  }
  return a;
}

namespace {

double cross2(const Eigen::RowVector2d& a, const Eigen::RowVector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Σ A₃ |log(A₂/A₃)| / Σ A₃ over the faces with A₃ > 0 (a flipped face counts its |A₂|).
double mean_abs_log_area(const TriangleMesh& disk, const Eigen::MatrixX2d& uv) {
  const Eigen::VectorXd a2 = signed_uv_areas(disk, uv), a3 = face_areas(disk);
  double sum = 0, total = 0;
  for (int f = 0; f < disk.num_faces(); ++f)
    if (a3[f] > 0 && a2[f] != 0) {
      sum += a3[f] * std::abs(std::log(std::abs(a2[f]) / a3[f]));
      total += a3[f];
    }
  return total > 0 ? sum / total : 0.0;
}

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
Kernel::Point_2 pt(const Eigen::MatrixX2d& P, int i) { return {P(i, 0), P(i, 1)}; }

// Weighted graph Laplacian (PSD) of the mesh edges, weight w(cot) per face side: a convex-
// combination operator whenever every edge's summed weight is positive.
template <class Weight>
SparseMatrix edge_laplacian(const TriangleMesh& tm, Weight weight) {
  std::vector<Triplet> t;
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = tm.F(f, k), j = tm.F(f, (k + 1) % 3), o = tm.F(f, (k + 2) % 3);
      const Eigen::Vector3d a = tm.V.row(i) - tm.V.row(o), b = tm.V.row(j) - tm.V.row(o);
      const double w = weight(a.dot(b) / std::max(a.cross(b).norm(), 1e-300));
      t.emplace_back(i, j, -w);
      t.emplace_back(j, i, -w);
      t.emplace_back(i, i, w);
      t.emplace_back(j, j, w);
    }
  SparseMatrix L(tm.num_vertices(), tm.num_vertices());
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

// (6) The interior moved towards the conformal metric e^{2u} g: local–global minimization of
// Σ_f Σ_{edges ij of f} ½cot_k |(x_i − x_j) − e^{u_f} R_f (p_i − p_j)|² (ARAP with the target
// scale e^{u_f}, u_f the corner mean of u; p the face in its own 2D frame), boundary fixed. The
// global step is L x = b with the same cotan Laplacian, so `solver` (already factored) is reused.
// An iterate is kept only if it has no more flips than the best so far; returns the iterations run.
int refine_towards_metric(const TriangleMesh& disk, const Eigen::VectorXd& u,
                          const DirichletSolver& solver, const Eigen::MatrixXd& g, int iterations,
                          Eigen::MatrixX2d& uv, int& flips) {
  const int nf = disk.num_faces();
  std::vector<Eigen::Matrix<double, 3, 2>> P(nf);
  std::vector<Eigen::Vector3d> W(nf);  // ½cot at corner k: weight of the edge opposite it
  Eigen::VectorXd scale(nf);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3d p0 = disk.V.row(disk.F(f, 0)), p1 = disk.V.row(disk.F(f, 1)),
                          p2 = disk.V.row(disk.F(f, 2));
    const Eigen::Vector3d e1 = p1 - p0, e2 = p2 - p0;
    const double l1 = e1.norm();
    const Eigen::Vector3d x = l1 > 0 ? Eigen::Vector3d(e1 / l1) : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d yv = e2 - e2.dot(x) * x;
    const Eigen::Vector3d y =
        yv.norm() > 0 ? Eigen::Vector3d(yv.normalized()) : Eigen::Vector3d::UnitY();
    P[f] << 0, 0, l1, 0, e2.dot(x), e2.dot(y);
    const Eigen::Vector3d q[3] = {p0, p1, p2};
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = q[(k + 1) % 3] - q[k], b = q[(k + 2) % 3] - q[k];
      W[f][k] = 0.5 * a.dot(b) / std::max(a.cross(b).norm(), 1e-300);
    }
    scale[f] = std::exp((u[disk.F(f, 0)] + u[disk.F(f, 1)] + u[disk.F(f, 2)]) / 3);
  }
  const int n = disk.num_vertices();
  Eigen::MatrixX2d x = uv;
  int done = 0;
  for (int it = 0; it < iterations; ++it) {
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 2);
    for (int f = 0; f < nf; ++f) {
      Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
      for (int k = 0; k < 3; ++k) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;
        S += W[f][k] * (x.row(disk.F(f, i)) - x.row(disk.F(f, j))).transpose() *
             (P[f].row(i) - P[f].row(j));
      }
      const double theta = std::atan2(S(1, 0) - S(0, 1), S(0, 0) + S(1, 1));
      Eigen::Matrix2d R;
      R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
      R *= scale[f];
      for (int k = 0; k < 3; ++k) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;
        const Eigen::RowVector2d d =
            W[f][k] * (R * (P[f].row(i) - P[f].row(j)).transpose()).transpose();
        rhs.row(disk.F(f, i)) += d;
        rhs.row(disk.F(f, j)) -= d;
      }
    }
    x = solver.solve(rhs, g);
    if (!x.allFinite()) break;
    ++done;
    const int fl = count_flipped_faces(disk, x);
    if (fl <= flips) {
      const double change = (x - uv).cwiseAbs().maxCoeff();
      uv = x;
      flips = fl;
      const double size = (uv.colwise().maxCoeff() - uv.colwise().minCoeff()).maxCoeff();
      if (change <= 1e-6 * size) break;
    }
  }
  return done;
}

}  // namespace

std::vector<std::array<int, 2>> polygon_self_intersections(const Eigen::MatrixX2d& P,
                                                           int max_pairs) {
  const int n = static_cast<int>(P.rows());
  std::vector<std::array<int, 2>> out;
  if (n < 3 || max_pairs <= 0) return out;
  auto full = [&] { return static_cast<int>(out.size()) >= max_pairs; };
  // Adjacent edges only meet at their shared vertex unless one has length zero or they fold
  // back (the three points collinear, the turn a zero angle). Exact predicates throughout.
  for (int i = 0; i < n && !full(); ++i) {
    const int prev = (i + n - 1) % n, next = (i + 1) % n;
    if (pt(P, i) == pt(P, next))
      out.push_back({i, i});
    else if (CGAL::collinear(pt(P, prev), pt(P, i), pt(P, next)) &&
             CGAL::angle(pt(P, prev), pt(P, i), pt(P, next)) == CGAL::ACUTE)
      out.push_back({prev, i});
  }
  // Sweep: edges by increasing min x; an edge leaves the active set once its max x is passed.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto xmin = [&](int i) { return std::min(P(i, 0), P((i + 1) % n, 0)); };
  auto xmax = [&](int i) { return std::max(P(i, 0), P((i + 1) % n, 0)); };
  std::sort(order.begin(), order.end(), [&](int a, int b) { return xmin(a) < xmin(b); });
  std::vector<int> active;
  for (int i : order) {
    if (full()) break;
    const double x0 = xmin(i);
    active.erase(std::remove_if(active.begin(), active.end(), [&](int j) { return xmax(j) < x0; }),
                 active.end());
    const double y0 = std::min(P(i, 1), P((i + 1) % n, 1)),
                 y1 = std::max(P(i, 1), P((i + 1) % n, 1));
    const Kernel::Segment_2 si(pt(P, i), pt(P, (i + 1) % n));
    for (int j : active) {
      if (j == (i + 1) % n || i == (j + 1) % n) continue;  // adjacent: checked above
      if (std::max(P(j, 1), P((j + 1) % n, 1)) < y0 || std::min(P(j, 1), P((j + 1) % n, 1)) > y1)
        continue;
      if (CGAL::do_intersect(si, Kernel::Segment_2(pt(P, j), pt(P, (j + 1) % n)))) {
        out.push_back({std::min(i, j), std::max(i, j)});
        if (full()) break;
      }
    }
    active.push_back(i);
  }
  return out;
}

// Up to max_pairs pairs (i, j), i < j, of vertices of P within tol of each other (a sweep over x).
std::vector<std::array<int, 2>> close_vertex_pairs(const Eigen::MatrixX2d& P, double tol,
                                                   int max_pairs) {
  std::vector<std::array<int, 2>> out;
  std::vector<int> order(static_cast<size_t>(P.rows()));
  for (int i = 0; i < P.rows(); ++i) order[static_cast<size_t>(i)] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return P(a, 0) < P(b, 0); });
  for (size_t i = 0; i < order.size(); ++i)
    for (size_t j = i + 1; j < order.size() && P(order[j], 0) - P(order[i], 0) <= tol; ++j)
      if ((P.row(order[i]) - P.row(order[j])).norm() <= tol) {
        out.push_back({std::min(order[i], order[j]), std::max(order[i], order[j])});
        if (static_cast<int>(out.size()) >= max_pairs) return out;
      }
  return out;
}

double close_vertex_tolerance(const Eigen::MatrixX2d& P) {
  const double diameter = (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm();
  return 1e-9 * (1 + diameter);
}

bool polygon_is_simple(const Eigen::MatrixX2d& P) {
  if (P.rows() < 3 || !polygon_self_intersections(P, 1).empty()) return false;
  // A slit closed to rounding (a flat annulus cut open and mapped isometrically: both sides of
  // the cut at the same points up to 1e-15) passes the exact test, but a UV file welds it shut.
  return close_vertex_pairs(P, close_vertex_tolerance(P), 1).empty();
}

FlattenDiskResult flatten_disk(const TriangleMesh& disk, const FlattenDiskOptions& options) {
  const int n = disk.num_vertices();
  const EdgeGraph edges = build_edge_graph(disk);
  const std::vector<std::vector<int>> loops = boundary_loops(disk, edges);
  const int chi = euler_characteristic(disk, edges);
  if (loops.size() != 1 || chi != 1)
    throw TopologyError("flatten_disk: not a disk (χ = " + std::to_string(chi) + ", " +
                        std::to_string(loops.size()) + " boundary loops, " +
                        std::to_string(disk.num_faces()) + " faces)");
  FlattenDiskResult r;
  r.boundary = loops[0];
  const std::vector<int>& b = r.boundary;
  const int nb = static_cast<int>(b.size());
  std::vector<char> fixed(n, 0);
  for (int v : b) fixed[v] = 1;

  // (1) Yamabe on the disk: L_II u_I = −(W_F K)_I, u_B = 0 (L PSD, K integrated per face).
  const SparseMatrix L = cotan_laplacian(disk);
  const Eigen::VectorXd face_k = face_gaussian_curvature(disk);
  Eigen::VectorXd source = Eigen::VectorXd::Zero(n);
  for (int f = 0; f < disk.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) source[disk.F(f, k)] += face_k[f] / 3.0;
  DirichletSolver solver;
  solver.factor(L, fixed, "flatten_disk");
  r.u = solver.solve(-source, Eigen::VectorXd::Zero(n)).col(0);

  // (2)–(3) Integrated outward normal derivative v = L u + W_F K on the boundary (yamabe.cpp's
  // integration by parts) and the target exterior angles κ̃ = (π − Θ) + v.
  const Eigen::VectorXd Lu = L * r.u;
  const Eigen::VectorXd theta = vertex_angle_sums(disk);
  r.target_angles.resize(nb);
  for (int i = 0; i < nb; ++i) r.target_angles[i] = M_PI - theta[b[i]] + Lu[b[i]] + source[b[i]];

  // (0) The exact discrete conformal map for these boundary values, from the linear u: its
  // triangles have the lengths ℓ e^{(u_i+u_j)/2}, so their areas follow the scale factors face by
  // face; boundary lengths are kept exactly. Kept only if injective (no flip, simple boundary).
  const Eigen::VectorXd u_linear = r.u, angles_linear = r.target_angles;
  if (options.discrete_conformal) {
    const auto ell0 = [&](int i) {
      return (disk.V.row(b[(i + 1) % nb]) - disk.V.row(b[i])).norm();
    };
    const Eigen::VectorXd A = face_areas(disk);
    const auto mean_abs = [&](const Eigen::VectorXd& log_area) {
      double sum = 0, total = 0;
      for (int f = 0; f < disk.num_faces(); ++f) sum += A[f] * std::abs(log_area[f]), total += A[f];
      return total > 0 ? sum / total : 0.0;
    };
    // Keeps an exact map when it is injective and its layout kept every boundary length; else
    // returns why not.
    const auto try_keep = [&](Eigen::MatrixX2d& uv, Eigen::VectorXd& u,
                              const char* what) -> std::string {
      Eigen::MatrixX2d polygon(nb, 2);
      for (int i = 0; i < nb; ++i) polygon.row(i) = uv.row(b[i]);
      const int flips = count_flipped_faces(disk, uv);
      const bool simple = polygon_is_simple(polygon);
      double length_error = 0;  // the layout's rounding on the boundary (seams must match)
      for (int i = 0; i < nb; ++i) {
        const double l = ell0(i);
        if (l > 0)
          length_error = std::max(
              length_error, std::abs((polygon.row((i + 1) % nb) - polygon.row(i)).norm() - l) / l);
      }
      if (flips == 0 && simple && length_error <= 1e-9) {
        r.uv = std::move(uv);
        r.u = std::move(u);
        r.discrete_conformal = true;
        for (int i = 0; i < nb; ++i) {
          const Eigen::RowVector2d e0 = r.uv.row(b[i]) - r.uv.row(b[(i + nb - 1) % nb]);
          const Eigen::RowVector2d e1 = r.uv.row(b[(i + 1) % nb]) - r.uv.row(b[i]);
          r.target_angles[i] = std::atan2(cross2(e0, e1), e0.dot(e1));
        }
        return "";
      }
      if (flips == 0 && simple)
        return std::string(what) + "'s layout is " + std::to_string(length_error) +
               " off a boundary length";
      return std::string(what) + " " +
             (flips > 0 ? "flips " + std::to_string(flips) + " triangles" : std::string()) +
             (flips > 0 && !simple ? ", " : "") + (simple ? "" : "boundary crosses itself");
    };
    DiscreteConformalResult dc = discrete_conformal_map(disk, fixed, r.u);
    r.discrete_conformal_iterations = dc.iterations;
    if (dc.converged) {
      r.discrete_mean_abs_log_area = mean_abs(dc.face_log_area);
      r.discrete_conformal_note = try_keep(dc.uv, dc.u, "discrete conformal map");
    } else {
      r.discrete_conformal_note = "discrete conformal map: " + dc.note;
    }
    // (0b) When Newton stopped short (a triangle inequality, as a rule), the same map on an
    // intrinsic Delaunay triangulation (intrinsic_conformal.h), where it cannot stop there. Not
    // when the exact map exists but its boundary crosses itself: the crossing is the chart's
    // shape (measured on spot: the map with flips crossed itself on all 10 such disks), and a
    // split is the cure.
    if (options.intrinsic_flips && !dc.converged) {
      IntrinsicConformalResult ic = intrinsic_conformal_map(disk, fixed, r.u);
      r.discrete_conformal_iterations += ic.iterations;
      if (ic.converged) {
        // The mesh's faces drawn straight between the laid-out vertices can flip a few
        // triangles where edges were flipped: move those few interior vertices into their
        // 1-ring's kernel, the exact map kept everywhere else (untangle_map.h).
        const UntangleResult untangled = untangle_map(disk, fixed, ic.uv);
        if (untangled.moved_vertices > 0) {
          const Eigen::VectorXd a2 = signed_uv_areas(disk, ic.uv), a3 = face_areas(disk);
          for (int f = 0; f < disk.num_faces(); ++f)
            ic.face_log_area[f] = a2[f] > 0 && a3[f] > 0 ? std::log(a2[f] / a3[f])
                                                         : std::numeric_limits<double>::quiet_NaN();
        }
        const bool all_faces = ic.face_log_area.allFinite();
        const std::string why = try_keep(ic.uv, ic.u, "with flips, the map");
        if (r.discrete_conformal) {
          r.discrete_conformal_flips = ic.flipped_edges;
          r.untangled_vertices = untangled.moved_vertices;
          r.untangled_triangles = untangled.flipped_before;
          r.discrete_conformal_note.clear();
          if (all_faces) r.discrete_mean_abs_log_area = mean_abs(ic.face_log_area);
        } else {
          r.discrete_conformal_note += "; " + why;
        }
        if (all_faces) r.discrete_mean_abs_log_area = mean_abs(ic.face_log_area);
      } else {
        r.discrete_conformal_note += "; with flips: " + ic.note;
      }
    }
  }
  // (0c) An exact map was kept: with compare_harmonic, steps (4)–(6) run too and the lower mean
  // |log area| wins (below); the harmonic map starts from the linear u again.
  std::optional<FlattenDiskResult> exact;
  if (r.discrete_conformal) {
    if (!options.compare_harmonic) return r;
    exact = r;
    r.u = u_linear;
    r.target_angles = angles_linear;
    r.discrete_conformal = false;
  }

  // (4) Boundary polygon: edge i runs b[i] → b[i+1]; the tangent turns by κ̃_i at b[i].
  Eigen::VectorXd ell(nb);
  Eigen::MatrixX2d T(nb, 2);
  double phi = 0;
  for (int i = 0; i < nb; ++i) {
    if (i > 0) phi += r.target_angles[i];
    T.row(i) << std::cos(phi), std::sin(phi);
    ell[i] = (disk.V.row(b[(i + 1) % nb]) - disk.V.row(b[i])).norm();
  }
  const Eigen::Vector2d gap = T.transpose() * ell;
  r.closure_error = gap.norm();
  Eigen::VectorXd ell_new = ell;
  bool closed = false;
  if (options.closure == BoundaryClosure::Angles) {
    // Lengths kept exactly (seams then match their partner panel edge for edge); the edge
    // directions φ_i turn instead, by the least Σ ℓ_i δφ_i² closing Σ ℓ_i T(φ_i) = 0. Gauss–Newton:
    // δφ_i = T_i⊥·μ with (Σ ℓ T⊥ T⊥ᵀ) μ = −gap, a smooth rotation field along the boundary.
    Eigen::VectorXd phis(nb);
    for (int i = 0; i < nb; ++i) phis[i] = std::atan2(T(i, 1), T(i, 0));
    const Eigen::VectorXd phis0 = phis;
    const double L = ell.sum();
    Eigen::MatrixX2d Tn = T;
    for (int it = 0; it < 30; ++it) {
      const Eigen::Vector2d gp = Tn.transpose() * ell;
      if (gp.norm() <= 1e-13 * L) {
        closed = true;
        break;
      }
      Eigen::MatrixX2d Tp(nb, 2);
      Tp.col(0) = -Tn.col(1);
      Tp.col(1) = Tn.col(0);
      const Eigen::Matrix2d M = Tp.transpose() * ell.asDiagonal() * Tp;
      const Eigen::Vector2d mu = M.fullPivLu().solve(-gp);
      if (!mu.allFinite()) break;
      phis += Tp * mu;
      for (int i = 0; i < nb; ++i) Tn.row(i) << std::cos(phis[i]), std::sin(phis[i]);
    }
    // Large turns mean the conformal angles were far from closing (small, coarse charts: a
    // 27-face part of feline_half needed 0.31 rad for a gap of 12% of its perimeter). The turns
    // are still taken: BFF's length change instead (29% on that edge) would break the seams,
    // while turned angles only cost distortion, which Chart::as_predicted() measures, and a
    // polygon they make cross itself is split further (split_chart.h). Only a closure that does
    // not converge, or needs turns beyond π/2 (no longer a perturbation), changes lengths.
    const double max_turn = (phis - phis0).cwiseAbs().maxCoeff();
    if (closed && max_turn < 0.5 * M_PI) {
      T = Tn;
      r.max_angle_change = max_turn;
    } else {
      closed = false;
      r.warnings.push_back("closing by angles failed (max turn " + std::to_string(max_turn) +
                           " rad); closed by changing lengths");
    }
  }
  if (!closed) {
    // Closure with the least change Σ (ℓ̃ − ℓ)²/ℓ subject to Σ ℓ̃ T = 0 (BFF): ℓ̃_i = ℓ_i(1 − T_i·λ)
    // with (Σ ℓ T Tᵀ) λ = Σ ℓ T.
    Eigen::Matrix2d M = T.transpose() * ell.asDiagonal() * T;
    const Eigen::Vector2d lambda = M.fullPivLu().solve(gap);
    if (lambda.allFinite())
      for (int i = 0; i < nb; ++i) ell_new[i] = ell[i] * (1.0 - T.row(i).dot(lambda));
    else
      r.warnings.push_back("boundary closure system is singular; polygon left open");
  }
  for (int i = 0; i < nb; ++i) {
    if (ell[i] > 0)
      r.max_length_change = std::max(r.max_length_change, std::abs(ell_new[i] / ell[i] - 1));
    if (ell_new[i] <= 0) {
      r.warnings.push_back("closing the boundary made an edge length non-positive");
      break;
    }
  }
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 2);
  Eigen::RowVector2d p(0, 0);
  for (int i = 0; i < nb; ++i) {
    g.row(b[i]) = p;
    p += ell_new[i] * T.row(i);
  }

  // (5) Interior: cotan-harmonic extension of both coordinates (reuses the Yamabe factorization).
  r.uv = solver.solve(Eigen::MatrixXd::Zero(n, 2), g);
  Eigen::MatrixX2d polygon(nb, 2);
  for (int i = 0; i < nb; ++i) polygon.row(i) = g.row(b[i]);
  r.harmonic_flipped_triangles = r.flipped_triangles = count_flipped_faces(disk, r.uv);
  r.harmonic_boundary_simple = r.boundary_simple = polygon_is_simple(polygon);
  if (options.metric_iterations > 0 && r.boundary_simple)
    r.metric_iterations = refine_towards_metric(disk, r.u, solver, g, options.metric_iterations,
                                                r.uv, r.flipped_triangles);
  if (exact) {
    // (0c) Both maps keep every boundary length (u = 0 there; the closure turned angles only).
    // The exact one realises the vertex angle defects, the harmonic one the face-spread linear
    // u the flow measured: on hand (defaults) a 641-face chart's exact map measured 0.132
    // against the linear prediction 0.074.
    const double exact_mal = mean_abs_log_area(disk, exact->uv);
    const bool injective = r.flipped_triangles == 0 && r.boundary_simple &&
                           r.max_length_change == 0 && r.uv.allFinite() && r.u.allFinite();
    const double harmonic_mal = injective ? mean_abs_log_area(disk, r.uv) : 0.0;
    if (!injective || !(harmonic_mal < exact_mal)) return *exact;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the exact discrete conformal map's mean |log area| %.4g is above the "
                  "harmonic map's %.4g",
                  exact_mal, harmonic_mal);
    r.discrete_conformal_note = buf;
    r.discrete_conformal_flips = r.untangled_triangles = r.untangled_vertices = 0;
    return r;
  }
  if ((r.flipped_triangles == 0 && r.boundary_simple) || !options.tutte_fallback) {
    if (r.flipped_triangles > 0 || !r.boundary_simple)
      r.warnings.push_back("harmonic map flips " + std::to_string(r.flipped_triangles) +
                           " triangles" + (r.boundary_simple ? "" : ", boundary self-intersects") +
                           "; fallback disabled");
    if (!r.uv.allFinite() || !r.u.allFinite())
      throw SolverError("flatten_disk: non-finite UV (" + std::to_string(n) + " vertices)");
    return r;
  }
  std::string why = r.flipped_triangles > 0
                        ? "harmonic map flips " + std::to_string(r.flipped_triangles) + " triangles"
                        : std::string();
  if (!r.boundary_simple)
    why += std::string(why.empty() ? "" : ", ") + "boundary polygon self-intersects";

  // Fallback boundaries: the conformal polygon if it is convex (every turn counter-clockwise,
  // strictly, so no boundary triangle can collapse on a straight run), else the circle.
  bool convex = r.boundary_simple;
  for (int i = 0; i < nb && convex; ++i) {
    const Eigen::RowVector2d e0 = polygon.row(i) - polygon.row((i + nb - 1) % nb);
    const Eigen::RowVector2d e1 = polygon.row((i + 1) % nb) - polygon.row(i);
    convex = cross2(e0, e1) > 0;
  }
  std::vector<std::pair<FlattenMethod, Eigen::MatrixXd>> boundaries;
  if (convex) boundaries.emplace_back(FlattenMethod::Tutte, g);
  {
    // Circle with every edge at its 3D length: the cyclic polygon, central angles
    // α_i = 2 asin(ℓ_i/2R) with Σ α_i = 2π. f(R) = Σ α_i decreases in R, and f(L/2π) ≥ 2π ≥
    // f(L/4) (x ≤ asin x ≤ πx/2), so bisect on [max(ℓ_max/2, L/2π), L/4]. If even R = ℓ_max/2
    // gives Σ α_i < 2π (one edge longer than the rest can span), place by arc length on the
    // circle of perimeter L instead.
    const double L = ell.sum();
    const auto total_angle = [&](double R) {
      double t = 0;
      for (int i = 0; i < nb; ++i) t += 2 * std::asin(std::min(1.0, ell[i] / (2 * R)));
      return t;
    };
    double lo = std::max(ell.maxCoeff() / 2, L / (2 * M_PI)), hi = std::max(lo, L / 4);
    const bool cyclic = total_angle(lo) >= 2 * M_PI;
    for (int it = 0; it < 200 && cyclic && hi - lo > 1e-15 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      (total_angle(mid) >= 2 * M_PI ? lo : hi) = mid;
    }
    const double R = cyclic ? 0.5 * (lo + hi) : L / (2 * M_PI);
    Eigen::MatrixXd gc = Eigen::MatrixXd::Zero(n, 2);
    double angle = 0;
    for (int i = 0; i < nb; ++i) {
      gc.row(b[i]) << R * std::cos(angle), R * std::sin(angle);
      angle += cyclic ? 2 * std::asin(std::min(1.0, ell[i] / (2 * R))) : 2 * M_PI * ell[i] / L;
    }
    boundaries.emplace_back(FlattenMethod::TutteCircle, gc);
  }
  // Positive weights make every map below a convex combination: clamped cotan (½ cot per face
  // side, at least 1e-3 so obtuse triangles keep a positive, tiny pull) and uniform (½ per side).
  const auto cotan_plus = [](double cot) { return std::max(0.5 * cot, 1e-3); };
  const auto uniform = [](double) { return 0.5; };
  const std::pair<const char*, SparseMatrix> weights[2] = {
      {"cotan+", edge_laplacian(disk, cotan_plus)}, {"uniform", edge_laplacian(disk, uniform)}};
  int best = -1;
  std::string tried;
  for (const auto& [method, gb] : boundaries) {
    for (const auto& [name, W] : weights) {
      DirichletSolver tutte;
      tutte.factor(W, fixed, "flatten_disk (Tutte fallback)");
      const Eigen::MatrixX2d uv_t = tutte.solve(Eigen::MatrixXd::Zero(n, 2), gb);
      const int flips = uv_t.allFinite() ? count_flipped_faces(disk, uv_t) : disk.num_faces();
      tried += std::string(tried.empty() ? "" : ", ") + to_string(method) + "/" + name + ": " +
               std::to_string(flips) + " flips";
      if (best < 0 || flips < best) {
        best = flips;
        r.uv = uv_t;
        r.flipped_triangles = flips;
        r.method = method;
        r.weights = name;
      }
      if (best == 0) break;
    }
    if (best == 0) break;
  }
  // The fallback boundary is convex, hence simple; the flag follows the returned map.
  r.boundary_simple = true;
  r.warnings.push_back(why + "; fallback " + to_string(r.method) + " (" + r.weights +
                       " weights), " + std::to_string(r.flipped_triangles) + " flips [" + tried +
                       "]");
  if (!r.uv.allFinite() || !r.u.allFinite())
    throw SolverError("flatten_disk: non-finite UV (" + std::to_string(n) + " vertices)");
  return r;
}

}  // namespace cutflow
