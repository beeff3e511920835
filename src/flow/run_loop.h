#pragma once
// Internal: the iteration loop both flows (CutFlow, MultiRegionFlow) share.

#include "cutflow/flow/cut_flow.h"

#include <vector>

namespace cutflow::internal {

// Evaluates the initial cut if nothing is evaluated yet, then iterates (a step, its evaluation
// and any backtracking, all in `iterate`) until the iteration budget, a vanished cut or the
// stopping test over options.stop_window records. `report` sees every new record.
template <class Record, class Evaluate, class Iterate, class Report>
StopReason run_iterations(const CutFlowOptions& options, const std::vector<Record>& history,
                          Evaluate evaluate, Iterate iterate, Report report) {
  if (history.empty()) {
    evaluate();
    report(history.back());
  }
  for (int it = 0; it < options.max_iterations; ++it) {
    if (history.back().crossings == 0) return StopReason::CutVanished;
    iterate();
    report(history.back());
    const int w = options.stop_window, k = static_cast<int>(history.size()) - 1;
    if (k >= w && window_converged(history[k - w].E_total, history[k].E_total, w,
                                   options.stop_tolerance))
      return StopReason::Converged;
  }
  return history.back().crossings == 0 ? StopReason::CutVanished : StopReason::MaxIterations;
}

}  // namespace cutflow::internal
