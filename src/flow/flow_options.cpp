#include "cutflow/flow/flow_options.h"

#include "flow_common.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cutflow {

std::string to_string(StopReason r) {
  switch (r) {
    case StopReason::MaxIterations:
      return "max_iterations";
    case StopReason::Converged:
      return "converged";
    case StopReason::CutVanished:
      return "cut_vanished";
    case StopReason::Interrupted:
      return "interrupted";
    case StopReason::Stalled:
      return "stalled";
  }
  return "unknown";
}

double redistance_band_width(const CutFlowOptions& options, double mean_edge, double tau) {
  if (!(options.redistance_band > 0)) return std::numeric_limits<double>::infinity();
  return std::max(options.redistance_band * mean_edge,
                  4.0 * std::sqrt(tau * internal::max_length_weight(options)));
}

CutFlowOptions two_region_descent(CutFlowOptions o) {
  o.line_search.max_move = 2.0;
  o.line_search.armijo = 1e-4;
  o.line_search.carry_tau = true;
  o.line_search.restore_rise = 0.01;
  // The N-region step control of issue 15 (nonmonotone window 30, carried trial level, one
  // halving after an exhausted search, noise-floor stop, stop window 60) is not the two-region
  // flow's: each field still at its N-region default takes the two-region value.
  const CutFlowOptions d;
  const auto two_region = [](auto& field, auto n_region_default, auto value) {
    if (field == n_region_default) field = value;
  };
  two_region(o.line_search.nonmonotone_window, d.line_search.nonmonotone_window, 10);
  two_region(o.line_search.grow_after, d.line_search.grow_after, 0);
  two_region(o.line_search.retries_after_exhausted, d.line_search.retries_after_exhausted, -1);
  two_region(o.stall_exhausted, d.stall_exhausted, 0);
  two_region(o.rest_window, d.rest_window, 0);
  two_region(o.stop_window, d.stop_window, 30);
  o.island_area = 0;
  o.keep_best = false;
  if (o.velocity_smoothing < 0) o.velocity_smoothing = 0;  // automatic: the raw σ
  return o;
}

}  // namespace cutflow
