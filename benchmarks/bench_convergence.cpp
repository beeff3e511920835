// Convergence benchmark of the two-region cut flow's step controls (CutFlowOptions::step_control):
// iterations and wall seconds to come within 1% of the reference energy, for the fixed step, the
// adaptive step (the default) and the line search on E_total.
//
// usage: bench_convergence [--iters N] [--no-stop] [--ls-max-move H] [--ls-armijo C] [MESH ...]
//   --iters N          iteration budget per run (default 100); every run also stops on the
//                      default convergence test (stop_window 10, stop_tolerance 1e-4) unless
//   --no-stop          is given
//   --ls-max-move H    line_search.max_move (default: CutFlowOptions' 2)
//   --ls-armijo C      line_search.armijo (default: CutFlowOptions' 1e-4)
//   --ls-nonmonotone M line_search.nonmonotone_window (default 0: monotone)
//   --only NAME        run only adaptive, line_search or fixed (with its fallback)
//   --reference E      use E as E* instead of the runs' lowest final E_total (for comparing
//                      option settings on one mesh)
//   MESH        default: spot.obj bunny_watertight.obj armadillo.obj kitten.obj from
//               ../shared/meshes (run from the repository root)
//
// Per mesh: one run per control from the same initial cut (the default plane), all other options
// at their defaults. The fixed step runs with the default τ = time_step first; if that run is
// unstable (see below) the largest τ of {1e-3, 1e-4, 1e-5} that is stable runs too ("fixed_best").
// A run is unstable when E_total becomes non-finite, the cut vanishes, the flow throws, or
// E_total rises above 1.5·E₀ (the run is then aborted), or when E_total rose above 1.01·E₀ at
// some iteration or its final E_total is not below E₀ (it wanders rather than descends).
//
// Reference E* = the lowest final E_total among the stable runs. Two criteria, per run, the first
// iteration (and the cumulative wall seconds of run(), rejected line-search trials included)
// where it holds:
//   "within_1pct_of_E"    : E_total ≤ 1.01·E*   (trivial when the whole decrease is < 1% of E*)
//   "within_1pct_of_drop" : E_total − E* ≤ 0.01·(E₀ − E*)   (E₀ the common initial energy)
// null when never reached. Prints one JSON object per mesh per line.

#include "cutflow/core/json_writer.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

using namespace cutflow;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Abort {};  // thrown from the progress callback to stop a diverging run

struct Run {
  std::string name;
  StepControl control = StepControl::Adaptive;
  double tau = 0;
  bool stable = true;
  std::string failure;  // why it is unstable
  std::string stop_reason;
  std::vector<double> E;         // E_total per iteration (0 = the initial cut)
  std::vector<double> t;         // cumulative wall seconds of run() at each record
  std::vector<double> tau_used;  // per iteration (0 for the initial cut)
  int rejected = 0;              // line search: rejected trials (extra evaluations)
  int exhausted = 0;             // line search: steps accepted without passing the test
  int final_loops = 0;           // cut loops of the last record
  double final_cut_length = 0;   // ℓ/√A of the last record
  double setup_seconds = 0;
  double run_seconds = 0;
};

Run run_flow(const TriangleMesh& tm, const Eigen::VectorXd& phi0, const std::string& name,
             StepControl control, double tau, CutFlowOptions opt) {
  Run r;
  r.name = name;
  r.control = control;
  r.tau = tau;
  opt.step_control = control;
  opt.time_step = tau;
  auto t0 = Clock::now();
  try {
    MultiRegionFlow flow(tm, two_region_level_sets(phi0), two_region_descent(opt));
    r.setup_seconds = since(t0);
    double E0 = 0;
    t0 = Clock::now();
    const StopReason stop = flow.run([&](const MultiRegionRecord& rec) {
      r.E.push_back(rec.E_total);
      r.t.push_back(since(t0));
      r.tau_used.push_back(rec.tau);
      r.rejected += rec.rejected_steps;
      r.exhausted += rec.line_search_exhausted;
      r.final_loops = rec.cut_loops;
      r.final_cut_length = rec.cut_length_normalized;
      if (rec.iter == 0) E0 = rec.E_total;
      if (!std::isfinite(rec.E_total)) {
        r.failure = "non-finite E_total at iteration " + std::to_string(rec.iter);
        throw Abort{};
      }
      if (rec.E_total > 1.5 * E0) {
        r.failure = "E_total above 1.5 E0 at iteration " + std::to_string(rec.iter);
        throw Abort{};
      }
    });
    r.run_seconds = since(t0);
    r.stop_reason = to_string(stop);
    double E_max = E0;
    for (double e : r.E) E_max = std::max(E_max, e);
    if (stop == StopReason::CutVanished)
      r.failure = "cut vanished";
    else if (!(r.E.back() < r.E.front()))
      r.failure = "final E_total not below E0";
    else if (E_max > 1.01 * E0)
      r.failure = "E_total rose to " + std::to_string(E_max / E0) + " E0 during the run";
  } catch (const Abort&) {
    r.run_seconds = since(t0);
    r.stop_reason = "aborted";
  } catch (const std::exception& e) {
    r.run_seconds = since(t0);
    r.stop_reason = "error";
    r.failure = e.what();
  }
  r.stable = r.failure.empty();
  return r;
}

// First index where pred(E) holds, or −1.
template <class Pred>
int first_index(const std::vector<double>& E, Pred pred) {
  for (size_t i = 0; i < E.size(); ++i)
    if (pred(E[i])) return static_cast<int>(i);
  return -1;
}

void write_reach(JsonWriter& j, const char* key, const Run& r, int i) {
  j.key(key).begin_object();
  if (i < 0) {
    j.key("iterations").null();
    j.key("seconds").null();
  } else {
    j.field("iterations", i).field("seconds", r.t[i]);
  }
  j.end_object();
}

void write_run(JsonWriter& j, const Run& r, double E_star, double E0) {
  j.key(r.name).begin_object();
  j.field("step_control", to_string(r.control)).field("time_step", r.tau);
  j.field("stable", r.stable);
  if (!r.failure.empty()) j.field("failure", r.failure);
  j.field("stop_reason", r.stop_reason);
  j.field("iterations", static_cast<int>(r.E.size()) - 1);
  j.field("rejected_steps", r.rejected);
  j.field("evaluations", static_cast<int>(r.E.size()) + r.rejected);
  if (r.control == StepControl::LineSearch) j.field("line_search_exhausted", r.exhausted);
  if (!r.E.empty()) {
    j.field("E_total_final", r.E.back());
    j.field("final_cut_loops", r.final_loops)
        .field("final_cut_length_over_sqrt_area", r.final_cut_length);
    double tau_min = std::numeric_limits<double>::infinity(), tau_max = 0, tau_sum = 0;
    for (size_t i = 1; i < r.tau_used.size(); ++i) {
      tau_min = std::min(tau_min, r.tau_used[i]);
      tau_max = std::max(tau_max, r.tau_used[i]);
      tau_sum += r.tau_used[i];
    }
    if (r.tau_used.size() > 1) {
      j.field("tau_min", tau_min).field("tau_max", tau_max);
      j.field("tau_mean", tau_sum / static_cast<double>(r.tau_used.size() - 1));
    }
    // An unstable run reaches nothing (a vanished cut has E_total 0).
    write_reach(j, "within_1pct_of_E", r,
                r.stable ? first_index(r.E, [&](double e) { return e <= 1.01 * E_star; }) : -1);
    write_reach(j, "within_1pct_of_drop", r,
                r.stable
                    ? first_index(r.E, [&](double e) { return e - E_star <= 0.01 * (E0 - E_star); })
                    : -1);
  }
  j.field("setup_seconds", r.setup_seconds).field("total_seconds", r.run_seconds);
  j.end_object();
}

}  // namespace

int main(int argc, char** argv) {
  int iters = 100;
  std::string only;             // run only this control (adaptive, line_search, fixed)
  double reference_energy = 0;  // > 0: E* given (one mesh), not the runs' lowest final energy
  CutFlowOptions opt;
  std::vector<std::string> meshes;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iters" && i + 1 < argc)
      iters = std::stoi(argv[++i]);
    else if (a == "--no-stop")
      opt.stop_window = 0;
    else if (a == "--ls-max-move" && i + 1 < argc)
      opt.line_search.max_move = std::stod(argv[++i]);
    else if (a == "--ls-armijo" && i + 1 < argc)
      opt.line_search.armijo = std::stod(argv[++i]);
    else if (a == "--ls-nonmonotone" && i + 1 < argc)
      opt.line_search.nonmonotone_window = std::stoi(argv[++i]);
    else if (a == "--only" && i + 1 < argc)
      only = argv[++i];
    else if (a == "--reference" && i + 1 < argc)
      reference_energy = std::stod(argv[++i]);
    else
      meshes.push_back(a);
  }
  opt.max_iterations = iters;
  if (meshes.empty())
    for (const char* name : {"spot.obj", "bunny_watertight.obj", "armadillo.obj", "kitten.obj"})
      meshes.push_back(std::string("../shared/meshes/") + name);

  const double default_tau = CutFlowOptions{}.time_step;
  for (const auto& path : meshes) {
    JsonWriter j;
    j.begin_object().field("mesh", path).field("iteration_budget", iters);
    j.field("stop_test", opt.stop_window > 0);
    j.field("line_search_max_move", opt.line_search.max_move);
    j.field("line_search_armijo", opt.line_search.armijo);
    j.field("line_search_nonmonotone_window", opt.line_search.nonmonotone_window);
    try {
      const TriangleMesh tm = to_triangle_mesh(load_mesh(path).mesh);
      j.field("vertices", tm.num_vertices()).field("faces", tm.num_faces());
      const Eigen::VectorXd phi0 = initial_level_set(tm, "");

      std::vector<Run> runs;
      auto wanted = [&](const char* name) { return only.empty() || only == name; };
      if (wanted("adaptive"))
        runs.push_back(run_flow(tm, phi0, "adaptive", StepControl::Adaptive, default_tau, opt));
      if (wanted("line_search"))
        runs.push_back(
            run_flow(tm, phi0, "line_search", StepControl::LineSearch, default_tau, opt));
      if (wanted("fixed"))
        runs.push_back(run_flow(tm, phi0, "fixed", StepControl::Fixed, default_tau, opt));
      // Every fixed τ tried: {tau, stable, failure}.
      JsonWriter ladder;
      ladder.begin_array();
      auto log_fixed = [&](const Run& r) {
        ladder.begin_object().field("tau", r.tau).field("stable", r.stable);
        if (!r.failure.empty()) ladder.field("failure", r.failure);
        ladder.end_object();
      };
      if (wanted("fixed")) log_fixed(runs.back());
      if (wanted("fixed") && !runs.back().stable) {
        for (double tau : {1e-3, 1e-4, 1e-5}) {
          if (tau >= default_tau) continue;  // the default already failed
          Run r = run_flow(tm, phi0, "fixed_best", StepControl::Fixed, tau, opt);
          log_fixed(r);
          const bool stable = r.stable;
          if (stable || tau == 1e-5) runs.push_back(std::move(r));
          if (stable) break;
        }
      }
      ladder.end_array();

      const double E0 = runs.front().E.front();
      double E_star = std::numeric_limits<double>::infinity();
      std::string reference;
      for (const auto& r : runs)
        if (r.stable && r.E.back() < E_star) E_star = r.E.back(), reference = r.name;
      if (reference_energy > 0) E_star = reference_energy, reference = "given";
      j.field("E_initial", E0).field("E_reference", E_star).field("reference_run", reference);
      j.field("relative_drop", (E0 - E_star) / E0);
      j.field("criteria",
              "within_1pct_of_E: first iteration with E_total <= 1.01*E_reference; "
              "within_1pct_of_drop: first with E_total - E_reference <= 0.01*(E_initial - "
              "E_reference); seconds = cumulative wall time of run() incl. rejected trials");
      if (wanted("fixed")) j.key("fixed_taus_tried").raw(ladder.str());
      j.key("runs").begin_object();
      for (const auto& r : runs) write_run(j, r, E_star, E0);
      j.end_object();
    } catch (const std::exception& e) {
      j.field("error", e.what());
    }
    j.end_object();
    std::cout << j.str() << std::endl;
  }
  return 0;
}
