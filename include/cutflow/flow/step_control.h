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

/// \brief The stopping test: E changed by at most tolerance·window relative over `window` steps.
bool window_converged(double E_before, double E_now, int window, double tolerance);

/// \brief The flows' stopping test (CutFlowOptions::stop_window): over the last `window` records
/// (E[0] the initial cut's E_total, rejected[i] the trials record i rejected), the lowest E_total
/// so far fell by at most tolerance·window relative, and at most the fraction `max_backtracked`
/// of those iterations backtracked (a healthy step: a run stalled by rejections has not converged).
bool stop_test_converged(const std::vector<double>& E, const std::vector<int>& rejected, int window,
                         double tolerance, double max_backtracked = 0.25);

}  // namespace cutflow
