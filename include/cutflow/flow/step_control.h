#pragma once
/// \file step_control.h
/// \brief How the flows choose their step size τ, and when they stop.

#include <string>
#include <vector>

namespace cutflow {

/// \brief How the two-region flow chooses its step size τ (CutFlowOptions::step_control).
/// - Fixed: τ = time_step every step, σ not clipped (the paper's plain explicit scheme, Sec. 6).
/// - Adaptive: τ = time_step·2^−k, halved until the cut moves ≤ max_move mean edge lengths at the
///   95th percentile of |σ| (faster outliers clipped). The default.
/// - LineSearch: backtracking on E_total (a true objective), see MultiRegionFlow::run().
enum class StepControl { Fixed, Adaptive, LineSearch };
/// "fixed", "adaptive", "line-search".
std::string to_string(StepControl c);
/// \brief Inverse of to_string (also accepts "line_search").
/// \throws ArgumentError for any other name.
StepControl parse_step_control(const std::string& name);

/// \brief The adaptive step (shared by both flows): τ is halved from `tau_max` until
/// τ·speed ≤ max_move_length at the 95th percentile of `speeds`, at most 30 times.
double adaptive_time_step(std::vector<double> speeds, double tau_max, double max_move_length);

/// \brief A line search's first trial: τ = adaptive_time_step(speeds, tau_max, max_move_length)·
/// 2^−level, and the speed σ is clipped to, max_move_length / τ at that τ. Every cut vertex then
/// moves by τσ, but at most max_move_length: the move bound is a box around the cut, as τ
/// shrinks fewer vertices reach it, and the step tends to the unclipped gradient step. Clipping
/// at the move bound's τ instead (before the 2^−level) kept the outliers at 2^−level of the
/// bound: where the distortion's pull sits on a few outliers (a sub-resolution dart's tip) the
/// unclipped length step then won, every trial raised E_total and the flow climbed (issue 15:
/// hand, Hencky, normals:10, α 0.3: 28 of 201 trials rejected, E_total 1.10 → 1.24).
struct FirstTrial {
  double tau = 0;
  double speed_limit = 0;
};
FirstTrial line_search_first_trial(const std::vector<double>& speeds, double tau_max,
                                   double max_move_length, int level);

/// \brief The stopping test: E changed by at most tolerance·window relative over `window` steps.
bool window_converged(double E_before, double E_now, int window, double tolerance);

/// \brief The flows' stopping test (CutFlowOptions::stop_window): over the last `window` records
/// (E[0] the initial cut's E_total, rejected[i] the trials record i rejected), the lowest E_total
/// so far fell by at most tolerance·window relative, and at most the fraction `max_backtracked`
/// of those iterations backtracked (a healthy step: a run stalled by rejections has not converged).
bool stop_test_converged(const std::vector<double>& E, const std::vector<int>& rejected, int window,
                         double tolerance, double max_backtracked = 0.25);

}  // namespace cutflow

namespace cutflow {

/// \brief The line search's halvings for one step: `max_retries`, or at most
/// `retries_after_exhausted` (negative: max_retries) when the step's origin came from an
/// exhausted search (CutFlowOptions::LineSearch::retries_after_exhausted).
int line_search_retries(int max_retries, int retries_after_exhausted, bool after_exhausted);

/// \brief The carried trial level k of the line search (CutFlowOptions::LineSearch::grow_after):
/// the first trial is the move bound's τ·2^−k.
struct TrialLevel {
  int level = 0;    ///< k
  int streak = 0;   ///< first-try acceptances since k last changed
  int backoff = 0;  ///< b: k is lowered after grow_after·2^b first-try acceptances
  bool probing = false;  ///< the last update tried to lower k: the next step is a probe
  /// After a step that needed `rejected` halvings (exhausted: all failed): k += rejected (at most
  /// max_level), or k = 0 after an exhausted search, or k −= 1 after grow_after·2^b first-try
  /// acceptances in a row. A probe (the step after that) that backtracks raises b by one (at most
  /// max_backoff), one accepted at its first trial sets b = 0, as does an exhausted search: a
  /// τ that failed is tried again half as often. Without it, where a feature caps τ below the
  /// move bound's (hand, Hencky, normals:10, α 0.3: the length step at 2τ wipes out a small
  /// patch, E_total +30%), every third step probed 2τ and was rejected.
  void update(int rejected, bool exhausted, int grow_after, int max_level, int max_backoff = 0);
};

/// \brief The noise-floor stop (CutFlowOptions::stall_exhausted): over the last `window` records
/// (E[i] the E_total, exhausted[i] whether record i's line search was exhausted) at least
/// `min_exhausted` searches were exhausted and the lowest E_total fell by at most
/// tolerance·window relative. False when window or min_exhausted is 0.
bool stalled_at_noise_floor(const std::vector<double>& E, const std::vector<char>& exhausted,
                            int window, int min_exhausted, double tolerance);

/// \brief The rest point of the smoothed flow (CutFlowOptions::rest_window): over the last
/// `window` records (E[i] the E_total; ascent[i]: step i backtracked and its kept trial still
/// ended above its origin's E_total; events[i]: topology events of record i) at least
/// `min_ascents` steps were ascents, no topology event happened, the lowest E_total fell by at
/// most tolerance·window relative, and the last E_total is within `band` (relative) of that
/// lowest. There the direction no longer lowers E_total at any τ tried while the state stays at
/// its best: a barrier the flow is climbing (E_total well above its best, or patches merging or
/// splitting) is not a rest. False when window or min_ascents is 0.
bool at_rest(const std::vector<double>& E, const std::vector<char>& ascent,
             const std::vector<int>& events, int window, int min_ascents, double tolerance,
             double band);

}  // namespace cutflow
