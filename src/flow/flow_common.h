#pragma once
// Internal: the flow's (MultiRegionFlow) setup and iteration loop, and the options it checks.

#include "cutflow/core/errors.h"
#include "cutflow/flow/flow_options.h"
#include "cutflow/flow/interrupt.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/redistance/redistance.h"
#include "cutflow/solve/dirichlet_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

namespace cutflow {
struct MultiCutMesh;
}

namespace cutflow::internal {

/// Values at every cut-mesh vertex from per-parent-vertex `values`: linear along crossed edges;
/// a triple point takes the mean of its parent face's corners (multi_region_flow.cpp).
Eigen::VectorXd multi_cut_values(const MultiCutMesh& cut, const TriangleMesh& parent,
                                 const Eigen::VectorXd& values);

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Checks the options both flows read, then scales `tm` to unit area (every weight of the flow is
// then dimensionless) and returns the factor √A it was divided by. `who` prefixes errors.
inline double scale_to_unit_area(TriangleMesh& tm, const CutFlowOptions& options,
                                 const std::string& who) {
  CUTFLOW_CHECK(options.time_step > 0 && std::isfinite(options.time_step),
                who + ": time step must be positive");
  CUTFLOW_CHECK(options.length_weight >= 0 && std::isfinite(options.length_weight),
                who + ": length weight must be non-negative");
  const Eigen::VectorXd& eta = options.length_penalty;
  CUTFLOW_CHECK(eta.size() == 0 ||
                    (eta.size() == tm.num_vertices() && eta.allFinite() && eta.minCoeff() >= 0),
                who + ": the length penalty needs one finite value >= 0 per vertex");
  const double area = face_areas(tm).sum();
  CUTFLOW_CHECK(area > 0 && std::isfinite(area), who + ": mesh has zero area");
  const double scale = std::sqrt(area);
  tm.V /= scale;
  return scale;
}

// Pointwise face curvature K_f = Θ_f / 𝒜_f (Eq. 24), split later by sub-face area; 0 on
// degenerate faces.
inline Eigen::VectorXd pointwise_face_curvature(const TriangleMesh& tm) {
  const Eigen::VectorXd theta = face_gaussian_curvature(tm);
  const Eigen::VectorXd areas = face_areas(tm);
  Eigen::VectorXd K = Eigen::VectorXd::Zero(tm.num_faces());
  for (int f = 0; f < tm.num_faces(); ++f)
    if (areas[f] > 0) K[f] = theta[f] / areas[f];
  return K;
}

// Every cut vertex is fixed in the Yamabe and extension problems, so their matrices fit the
// parent's pattern and split into blocks, one per piece between cuts (dirichlet_solver.h). The
// Yamabe factorization also serves the adjoint solves and, on closed meshes, the extension;
// with a mesh boundary the extension frees the boundary vertices, a second factorization.
inline void set_solver_parents(const TriangleMesh& tm, DirichletSolver& yamabe,
                               DirichletSolver& extension, const std::string& who) {
  yamabe.set_parent(tm, who + " yamabe");
  const std::vector<char> on_boundary = boundary_vertex_flags(tm);
  if (std::find(on_boundary.begin(), on_boundary.end(), char(1)) != on_boundary.end())
    extension.set_parent(yamabe);  // the same parent: no second analysis of it
}

// The largest weight of the length step, max_i (α_L + η_i) (α_L without a penalty), and
// whether there is a length step at all.
inline double max_length_weight(const CutFlowOptions& options) {
  const auto& eta = options.length_penalty;
  return options.length_weight + (eta.size() > 0 ? std::max(0.0, eta.maxCoeff()) : 0.0);
}
inline bool has_length_step(const CutFlowOptions& options) {
  return max_length_weight(options) > 0;
}

// Trust region on the implicit length step: the largest τ = time_step·2^−k whose diffusion
// length √(τα) is at most 1.5 mean edge lengths. At α 0.01 on spot this is time_step itself;
// at α 1 (Dirichlet's default) the length step alone would otherwise shrink the seams by a
// quarter of the surface's size per step. It stays α_L with a seam penalty: max(α_L + η) here
// cut τ 16-fold on decimated_knight (W 10, --length 1) and moved its hidden cut from 47% to 56%
// of the free run's visible length, at 1.27x its distortion instead of 1.01x (issue 19).
inline double length_step_cap(const CutFlowOptions& options, double mean_edge) {
  double tau = options.time_step;
  const double bound = (1.5 * mean_edge) * (1.5 * mean_edge);
  for (int k = 0; k < 30 && tau * options.length_weight > bound; ++k) tau *= 0.5;
  return tau;
}

// Before a step of τ: widens `band` if the last redistancing's is too narrow for this τ (the
// length step diffuses φ over √(τα)) and returns true; the caller then redistances φ again.
// Values inside the old band are unchanged (fast marching accepts vertices in the same order),
// so the cut does not move.
inline bool widen_band_for_step(const CutFlowOptions& options, double mean_edge, double tau,
                                FastMarchingOptions& band) {
  const double width = redistance_band_width(options, mean_edge, tau);
  if (!options.redistance || !(width > band.max_distance)) return false;
  band.max_distance = width;
  return true;
}

// Evaluates the initial cut if nothing is evaluated yet, then iterates (a step, its evaluation
// and any backtracking, all in `iterate`) until the iteration budget, a vanished cut or the
// stopping test over options.stop_window records. `report` sees every new record. The stopping
// test reads the records from `first_stop_record` on (the end of a length schedule: before it
// E_total changes with α_L).
template <class Record, class Evaluate, class Iterate, class Report>
StopReason run_iterations(const CutFlowOptions& options, const std::vector<Record>& history,
                          Evaluate evaluate, Iterate iterate, Report report,
                          int first_stop_record = 0) {
  if (history.empty()) {
    evaluate();
    report(history.back());
  }
  for (int it = 0; it < options.max_iterations; ++it) {
    if (flow_interrupt_requested.load(std::memory_order_relaxed)) return StopReason::Interrupted;
    if (history.back().crossings == 0) return StopReason::CutVanished;
    iterate();
    report(history.back());
    const size_t first = static_cast<size_t>(std::max(0, first_stop_record));
    if (options.stop_window > 0 && history.size() > first &&
        static_cast<int>(history.size() - first) > options.stop_window) {
      std::vector<double> E(history.size() - first);
      std::vector<int> rejected(history.size() - first);
      for (size_t i = first; i < history.size(); ++i)
        E[i - first] = history[i].E_total, rejected[i - first] = history[i].rejected_steps;
      if (stop_test_converged(E, rejected, options.stop_window, options.stop_tolerance))
        return StopReason::Converged;
      // Backtracking often, but over three windows the best E_total did not fall either: the
      // steps are at the discrete energy's noise floor (cut crossings jumping between edges).
      if (stop_test_converged(E, rejected, 3 * options.stop_window, options.stop_tolerance, 1.0))
        return StopReason::Stalled;
      // Most of the last 10 searches exhausted and no progress: the direction no longer
      // descends at any τ tried (CutFlowOptions::stall_exhausted).
      std::vector<char> exhausted(history.size() - first);
      for (size_t i = first; i < history.size(); ++i)
        exhausted[i - first] = history[i].line_search_exhausted;
      if (stalled_at_noise_floor(E, exhausted, 10, options.stall_exhausted, options.stop_tolerance))
        return StopReason::Stalled;
    }
    // At the smoothed flow's rest point the direction no longer descends at any τ tried
    // (CutFlowOptions::rest_window): from the first records on, also in a short stage.
    if (options.stop_window > 0 && options.rest_window > 0 && history.size() > first &&
        static_cast<int>(history.size() - first) > options.rest_window) {
      std::vector<double> E(history.size() - first);
      std::vector<char> ascent(history.size() - first);
      std::vector<int> events(history.size() - first);
      for (size_t i = first; i < history.size(); ++i) {
        E[i - first] = history[i].E_total, ascent[i - first] = history[i].ascent;
        events[i - first] = history[i].topology_events;
      }
      if (at_rest(E, ascent, events, options.rest_window, options.rest_ascents,
                  options.rest_tolerance, options.rest_band))
        return StopReason::Stalled;
    }
  }
  return history.back().crossings == 0 ? StopReason::CutVanished : StopReason::MaxIterations;
}

}  // namespace cutflow::internal
