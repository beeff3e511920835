#include "cutflow/flow/step_control.h"

#include "cutflow/core/errors.h"

#include <algorithm>
#include <cmath>

namespace cutflow {

double adaptive_time_step(std::vector<double> speeds, double tau_max, double max_move_length) {
  double tau = tau_max;
  if (speeds.empty()) return tau;
  // The 95th percentile, so a few outliers (clipped by the caller) do not stall the flow.
  const size_t q = static_cast<size_t>(0.95 * static_cast<double>(speeds.size() - 1));
  std::nth_element(speeds.begin(), speeds.begin() + q, speeds.end());
  const double speed = speeds[q];
  for (int k = 0; k < 30 && tau * speed > max_move_length; ++k) tau *= 0.5;
  return tau;
}

std::string to_string(StepControl c) {
  switch (c) {
    case StepControl::Fixed:
      return "fixed";
    case StepControl::Adaptive:
      return "adaptive";
    case StepControl::LineSearch:
      return "line-search";
  }
  return "unknown";
}

StepControl parse_step_control(const std::string& name) {
  if (name == "fixed") return StepControl::Fixed;
  if (name == "adaptive") return StepControl::Adaptive;
  if (name == "line-search" || name == "line_search") return StepControl::LineSearch;
  throw ArgumentError("unknown step control '" + name + "' (fixed, adaptive, line-search)");
}

bool window_converged(double E_before, double E_now, int window, double tolerance) {
  return window > 0 && std::abs(E_before - E_now) <= tolerance * window * std::abs(E_now);
}

bool stop_test_converged(const std::vector<double>& E, const std::vector<int>& rejected, int window,
                         double tolerance, double max_backtracked) {
  const int k = static_cast<int>(E.size()) - 1;
  if (window <= 0 || k < window || rejected.size() != E.size()) return false;
  double best_before = E[0];
  for (int i = 1; i <= k - window; ++i) best_before = std::min(best_before, E[i]);
  double best_now = best_before;
  int backtracked = 0;
  for (int i = k - window + 1; i <= k; ++i) {
    best_now = std::min(best_now, E[i]);
    backtracked += rejected[i] > 0;
  }
  if (!(best_before - best_now <= tolerance * window * std::abs(best_now))) return false;
  return backtracked <= max_backtracked * window;  // healthy: τ not cut down by backtracking
}

}  // namespace cutflow

namespace cutflow {

int line_search_retries(int max_retries, int retries_after_exhausted, bool after_exhausted) {
  if (!after_exhausted || retries_after_exhausted < 0) return max_retries;
  return std::min(max_retries, retries_after_exhausted);
}

void TrialLevel::update(int rejected, bool exhausted, int grow_after, int max_level,
                        int max_backoff) {
  const bool probe = probing;
  probing = false;
  if (exhausted) {
    level = 0, streak = 0, backoff = 0;
  } else if (rejected > 0) {
    if (probe) backoff = std::min(backoff + 1, std::max(0, max_backoff));
    level = std::min(std::max(0, max_level), level + rejected), streak = 0;
  } else {
    if (probe) backoff = 0;
    if (++streak >= (grow_after << backoff)) level = std::max(0, level - 1), streak = 0, probing = true;
  }
}

FirstTrial line_search_first_trial(const std::vector<double>& speeds, double tau_max,
                                   double max_move_length, int level) {
  FirstTrial t;
  t.tau = std::ldexp(adaptive_time_step(speeds, tau_max, max_move_length), -std::max(0, level));
  t.speed_limit = max_move_length / t.tau;
  return t;
}

bool stalled_at_noise_floor(const std::vector<double>& E, const std::vector<char>& exhausted,
                            int window, int min_exhausted, double tolerance) {
  const int k = static_cast<int>(E.size()) - 1;
  if (window <= 0 || min_exhausted <= 0 || k < window || exhausted.size() != E.size()) return false;
  double best_before = E[0];
  for (int i = 1; i <= k - window; ++i) best_before = std::min(best_before, E[i]);
  double best_now = best_before;
  int count = 0;
  for (int i = k - window + 1; i <= k; ++i)
    best_now = std::min(best_now, E[i]), count += exhausted[i];
  return count >= min_exhausted &&
         best_before - best_now <= tolerance * window * std::abs(best_now);
}

bool at_rest(const std::vector<double>& E, const std::vector<char>& ascent,
             const std::vector<int>& events, int window, int min_ascents, double tolerance,
             double band) {
  // The noise-floor test with ascents for the exhausted searches, no topology event in the
  // window, and the last E_total near the lowest.
  if (events.size() != E.size() ||
      !stalled_at_noise_floor(E, ascent, window, min_ascents, tolerance))
    return false;
  const int k = static_cast<int>(E.size()) - 1;
  for (int i = k - window + 1; i <= k; ++i)
    if (events[i] > 0) return false;
  const double best = *std::min_element(E.begin(), E.end());
  return E[k] - best <= band * std::abs(best);
}

}  // namespace cutflow
