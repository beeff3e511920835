// Issue 15: the flow keeps descending. The stopping test (no "converged" while E_total still
// falls, none while backtracking stalls the step), the Sobolev smoothing of the velocity along the
// cut, and the rejected-trial fraction of the N-region flow's energy guard.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/cutflow.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include "cutflow/flow/distortion_target.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/smooth_along_cut.h"
#include "cutflow/flow/step_control.h"
#include "cutflow/levelset/multi_level_set.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

using namespace cutflow;

TEST_CASE("line search: carried trial level, one halving after an exhausted search") {
  TrialLevel t;
  t.update(2, false, 2, 4);  // needed two halvings: the next first trial starts there
  CHECK(t.level == 2);
  t.update(3, false, 2, 4);  // at most max_retries
  CHECK(t.level == 4);
  t.update(0, false, 2, 4);  // one first-try acceptance: not yet
  CHECK(t.level == 4);
  t.update(0, false, 2, 4);  // two in a row: one level up
  CHECK(t.level == 3);
  t.update(1, false, 2, 4);  // a backtrack resets the streak
  t.update(0, false, 2, 4);
  CHECK(t.level == 4);
  t.update(4, true, 2, 4);  // exhausted: from the move bound's τ again
  CHECK(t.level == 0);
  t.update(0, false, 2, 4), t.update(0, false, 2, 4);
  CHECK(t.level == 0);
  CHECK(line_search_retries(4, 1, false) == 4);
  CHECK(line_search_retries(4, 1, true) == 1);
  CHECK(line_search_retries(4, -1, true) == 4);  // the two-region inits
  // The N-region defaults, and the two-region inits keep the former flow's.
  const CutFlowOptions n;
  CHECK(n.line_search.grow_after == 2);
  CHECK(n.line_search.nonmonotone_window == 30);
  CHECK(n.stop_window == 60);
  const CutFlowOptions two = two_region_descent(n);
  CHECK(two.line_search.grow_after == 0);
  CHECK(two.line_search.nonmonotone_window == 10);
  CHECK(two.line_search.retries_after_exhausted == -1);
  CHECK(two.stall_exhausted == 0);
  CHECK(two.stop_window == 30);
  CutFlowOptions monotone = n;  // a value the caller set is kept
  monotone.line_search.nonmonotone_window = 0;
  monotone.stop_window = 0;
  CHECK(two_region_descent(monotone).line_search.nonmonotone_window == 0);
  CHECK(two_region_descent(monotone).stop_window == 0);
}

TEST_CASE("line search: a probe of a larger trial that backtracks is tried again half as often") {
  TrialLevel t;
  t.level = 2;
  t.update(0, false, 2, 4, 2), t.update(0, false, 2, 4, 2);  // two first-try acceptances
  CHECK(t.level == 1);
  CHECK(t.probing);
  t.update(1, false, 2, 4, 2);  // the probe at 2τ backtracked: back to k = 2, b = 1
  CHECK(t.level == 2);
  CHECK(t.backoff == 1);
  for (int i = 0; i < 3; ++i) t.update(0, false, 2, 4, 2);
  CHECK(t.level == 2);  // now four acceptances are needed, not two
  t.update(0, false, 2, 4, 2);
  CHECK(t.level == 1);
  t.update(1, false, 2, 4, 2);  // failed again: b = 2 ...
  CHECK(t.backoff == 2);
  for (int i = 0; i < 8; ++i) t.update(0, false, 2, 4, 2);
  CHECK(t.level == 1);
  t.update(1, false, 2, 4, 2);  // ... and at most max_backoff
  CHECK(t.backoff == 2);
  for (int i = 0; i < 8; ++i) t.update(0, false, 2, 4, 2);
  t.update(0, false, 2, 4, 2);  // a probe that passes: b = 0, two acceptances again
  CHECK(t.backoff == 0);
  CHECK(t.level == 1);
  t.update(0, false, 2, 4, 2);
  CHECK(t.level == 0);
  t.level = 3, t.backoff = 2;
  t.update(4, true, 2, 4, 2);  // an exhausted search starts over
  CHECK(t.level == 0);
  CHECK(t.backoff == 0);
  // max_backoff 0 (the default argument): the former rule.
  TrialLevel u;
  u.level = 2;
  u.update(0, false, 2, 4), u.update(0, false, 2, 4), u.update(1, false, 2, 4);
  CHECK(u.backoff == 0);
  CHECK(CutFlowOptions().line_search.probe_backoff == 2);
}

TEST_CASE("line search: the first trial clips the speeds to the move bound at its own tau") {
  // 99 cut vertices at speed 1 and one outlier at 1000; the move bound 0.5: the 95th percentile
  // gives τ = 0.5 (from tau_max 1). Level 2: τ = 0.125, and every vertex moves at most 0.5, so the
  // outlier is clipped at 4, not at the level-0 bound's 1 (then it would move 0.125 while the
  // unclipped length step at that vertex is not scaled down with it).
  std::vector<double> speeds(99, 1.0);
  speeds.push_back(1000.0);
  const FirstTrial t0 = line_search_first_trial(speeds, 1.0, 0.5, 0);
  CHECK(t0.tau == 0.5);
  CHECK(t0.speed_limit == 1.0);
  const FirstTrial t2 = line_search_first_trial(speeds, 1.0, 0.5, 2);
  CHECK(t2.tau == 0.125);
  CHECK(t2.speed_limit == 4.0);
  CHECK(t2.tau * t2.speed_limit == 0.5);
  CHECK(adaptive_time_step(speeds, 1.0, 0.5) == t0.tau);  // the adaptive step: level 0
}

TEST_CASE("stop test: stalled at the noise floor only when most searches were exhausted") {
  std::vector<double> E(41, 1.0);
  E[0] = 2.0;  // fell, then flat from record 1 on
  std::vector<char> exhausted(41, 0);
  for (int i = 33; i <= 40; ++i) exhausted[i] = 1;  // 8 of the last 10
  CHECK(stalled_at_noise_floor(E, exhausted, 10, 8, 1e-5));
  exhausted[33] = 0;  // 7 of 10: not yet
  CHECK_FALSE(stalled_at_noise_floor(E, exhausted, 10, 8, 1e-5));
  exhausted[33] = 1;
  E[40] = 0.99;  // still falling (1% in the window): not stalled
  CHECK_FALSE(stalled_at_noise_floor(E, exhausted, 10, 8, 1e-5));
  E[40] = 1.0;
  CHECK_FALSE(stalled_at_noise_floor(E, exhausted, 10, 0, 1e-5));  // off
}

TEST_CASE("stop test: at rest only when steps ascend at the best state, without topology events") {
  // Fell, then a stage at rest: the last 4 steps backtracked twice and still rose a little.
  std::vector<double> E = {2.0, 1.0, 1.0, 1.00001, 1.00002, 1.00003};
  std::vector<char> ascent = {0, 0, 0, 1, 0, 1};
  std::vector<int> events(E.size(), 0);
  CHECK(at_rest(E, ascent, events, 4, 2, 1e-4, 0.01));
  CHECK_FALSE(at_rest(E, ascent, events, 4, 3, 1e-4, 0.01));  // one ascent short
  CHECK_FALSE(at_rest(E, ascent, events, 0, 2, 1e-4, 0.01));  // off
  CHECK_FALSE(at_rest(E, ascent, events, 4, 0, 1e-4, 0.01));  // off
  events[4] = 1;  // patches merged or split in the window: a barrier, not a rest
  CHECK_FALSE(at_rest(E, ascent, events, 4, 2, 1e-4, 0.01));
  events[4] = 0;
  std::vector<double> climbing = E;  // the last state 5% above the best: climbing a barrier
  climbing.back() = 1.05;
  CHECK_FALSE(at_rest(climbing, ascent, events, 4, 2, 1e-4, 0.01));
  std::vector<double> falling = E;  // the best fell 1% in the window: still descending
  falling[3] = 0.99;
  CHECK_FALSE(at_rest(falling, ascent, events, 4, 2, 1e-4, 0.01));
  CHECK_FALSE(at_rest({1.0, 1.0}, {0, 1}, {0, 0}, 4, 2, 1e-4, 0.01));  // too few records
  // The N-region default is on, the two-region inits keep theirs (off).
  const CutFlowOptions n;
  CHECK(n.rest_window > 0);
  CHECK(two_region_descent(n).rest_window == 0);
}

TEST_CASE("stop test: not converged while E_total still falls, not at a stalled step") {
  const int w = 30;
  const double tol = 1e-5;
  std::vector<double> E;
  std::vector<int> rejected;
  // Falling by 3e-5 relative per iteration (300 more iterations: ~1%): never converged.
  for (int k = 0; k <= 200; ++k) E.push_back(std::pow(1 - 3e-5, k)), rejected.push_back(0);
  for (size_t n = w + 1; n <= E.size(); ++n) {
    const std::vector<double> e(E.begin(), E.begin() + n);
    const std::vector<int> r(rejected.begin(), rejected.begin() + n);
    CHECK_FALSE(stop_test_converged(e, r, w, tol));
  }
  // Flat for a window with healthy steps: converged.
  std::vector<double> flat(E.begin(), E.begin() + 51);
  std::vector<int> ok(51, 0);
  for (int k = 0; k < w; ++k) flat.push_back(flat.back() * (1 - 1e-7)), ok.push_back(0);
  CHECK(stop_test_converged(flat, ok, w, tol));
  // The same energies, but half of the window's iterations backtracked: not converged ...
  std::vector<int> stalled = ok;
  for (size_t k = stalled.size() - w; k < stalled.size(); k += 2) stalled[k] = 2;
  CHECK_FALSE(stop_test_converged(flat, stalled, w, tol));
  // ... unless the caller accepts any backtracking (the flows' three-window "stalled" test).
  CHECK(stop_test_converged(flat, stalled, w, tol, 1.0));
  // Nonmonotone histories: the lowest E_total counts, not the last one (an accepted increase at
  // the end is no decrease, a fall hidden under a bump is one).
  std::vector<double> bump = flat;
  bump.back() *= 1.01;
  CHECK(stop_test_converged(bump, ok, w, tol));
  std::vector<double> fall = flat;
  fall[fall.size() - 5] *= 0.99;
  CHECK_FALSE(stop_test_converged(fall, ok, w, tol));
  CHECK_FALSE(stop_test_converged(flat, ok, 0, tol));  // window 0: off
}

TEST_CASE(
    "sobolev smoothing along the cut: damps zigzag, keeps the mean, stays a descent direction") {
  // A closed chain of 40 cut vertices on a circle (rows 1..40; row 0 a parent vertex).
  const int m = 40, n0 = 1;
  TriangleMesh tm;
  tm.V.resize(n0 + m, 3);
  tm.V.row(0) << 0, 0, 0;
  for (int c = 0; c < m; ++c)
    tm.V.row(n0 + c) << std::cos(2 * M_PI * c / m), std::sin(2 * M_PI * c / m), 0;
  std::vector<std::array<int, 2>> seg;
  for (int c = 0; c < m; ++c) seg.push_back({n0 + c, n0 + (c + 1) % m});
  const double h = 2 * std::sin(M_PI / m);  // segment length
  Eigen::MatrixXd b(m, 2);
  for (int c = 0; c < m; ++c) {
    b(c, 0) = 1.0 + (c % 2 ? 1.0 : -1.0);  // constant + zigzag
    b(c, 1) = std::sin(2 * M_PI * c / m);  // one smooth wave
  }
  Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic> active =
      Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic>::Ones(m, 2);
  active(3, 1) = 0;  // an inactive entry is returned unchanged
  const Eigen::MatrixXd x = sobolev_smooth_along_cut(tm, n0, seg, b, active, 2 * h);
  // The zigzag's symbol: 1 / (1 + (s/h)² · 4) = 1/17 of its amplitude survives.
  for (int c = 0; c < m; ++c)
    CHECK(x(c, 0) == doctest::Approx(1.0 + (c % 2 ? 1.0 : -1.0) / 17.0).epsilon(1e-9));
  CHECK(x(3, 1) == b(3, 1));
  // Column 1 (chain broken at vertex 3): ⟨b, x⟩ > 0 and the smooth wave mostly survives.
  CHECK(b.col(1).dot(x.col(1)) > 0.8 * b.col(1).squaredNorm());
  // s = 0: unchanged.
  CHECK((sobolev_smooth_along_cut(tm, n0, seg, b, active, 0.0) - b).norm() == 0);
}

TEST_CASE("multi flow: few rejected trials and a falling energy on spot, Hencky, 10 regions") {
  // Issue 15's configuration. Before (τ ≤ 1e-3, raw σ, monotone guard): 33 rejected trials in
  // these 60 iterations and E_total 0.168 -> 0.143; measured after: 0 rejected, 0.168 -> 0.083.
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  opt.max_iterations = 60;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:10"), opt);
  flow.run();
  const auto& h = flow.history();
  int rejected = 0;
  for (const auto& r : h) rejected += r.rejected_steps;
  CAPTURE(rejected);
  CAPTURE(h.back().E_total);
  CHECK(rejected <= 0.1 * (h.size() - 1));
  CHECK(h.back().E_total < 0.7 * h.front().E_total);
}

TEST_CASE("multi flow: hand at alpha 0.3 keeps descending, few trials rejected" *
          doctest::test_suite("slow")) {
  // Issue 15's weight sweep (Hencky, normals:10, 200 iterations) at its largest weight. Before,
  // from iteration 133 on a sub-resolution dart of region 8 into region 6 held region 6's
  // distortion down; the pull keeping it open sat on a few outlier cut vertices, clipped at the
  // move bound's τ while the trial was 2^−k of it, and the length step retracted the dart at
  // every trial τ: E_total climbed 1.10 -> 1.24, 28 of 201 trials rejected, lowest 1.0931. The
  // first trial now clips at its own τ (line_search_first_trial) and a failed probe of 2τ (the
  // length step there wipes out a small patch) backs off (TrialLevel). Measured after (AVX-512
  // machine): 18 rejected, lowest E_total 1.0296.
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::shared_mesh("hand.off")).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.3;
  opt.max_iterations = 200;
  MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:10"), opt);
  flow.run();
  const auto& h = flow.history();
  int rejected = 0;
  for (const auto& r : h) rejected += r.rejected_steps;
  const double best = h[static_cast<size_t>(flow.iteration_written())].E_total;
  CAPTURE(rejected);
  CAPTURE(h.size());
  CAPTURE(best);
  CHECK(rejected <= 0.1 * static_cast<double>(h.size()));
  CHECK(best < 1.07);
}

TEST_CASE("multi flow: an empty region never comes back, exhausted searches are flagged" *
          doctest::test_suite("slow")) {
  // Spot, Hencky, normals:10, α 0.01, 300 steps. Before the fix an empty region's column drifted
  // with the projections until it won a vertex again: regions 2, 4 and 8 flickered 0 -> 1 -> 0
  // for hundreds of iterations (each a topology event, most of them backtracked), and the run
  // reported "converged" at iteration 286 while 300 more iterations lowered E_total by 7.3%.
  // Measured after: no region comes back; over 317 iterations 94 trials rejected, 17 searches
  // exhausted (flagged), E_total 0.168 -> lowest 0.0658 (300 more iterations: unchanged).
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  opt.max_iterations = 300;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:10"), opt);
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 301);
  std::vector<char> emptied(static_cast<size_t>(flow.num_regions()), 0);
  int reappeared = 0, exhausted = 0, bad_flags = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    const MultiRegionRecord& r = h[i];
    for (int k = 0; k < flow.num_regions(); ++k) {
      if (r.region_patches[k] == 0)
        emptied[k] = 1;
      else if (emptied[k])
        ++reappeared;
    }
    exhausted += r.line_search_exhausted;
    // A flagged step used every halving allowed (max_retries, or retries_after_exhausted after
    // an exhausted search); an unflagged one with that many rejections passed.
    const int allowed = i == 0 ? 0
                               : line_search_retries(opt.line_search.max_retries,
                                                     opt.line_search.retries_after_exhausted,
                                                     h[i - 1].line_search_exhausted);
    if (r.line_search_exhausted && r.rejected_steps != allowed) ++bad_flags;
  }
  CAPTURE(exhausted);
  CHECK(reappeared == 0);
  CHECK(bad_flags == 0);
  // The lowest E_total (the last record may sit just after an exhausted, flagged step: at 300
  // steps it is 0.118, the lowest 0.0658).
  double lowest = h.front().E_total;
  for (const auto& r : h) lowest = std::min(lowest, r.E_total);
  CHECK(lowest < 0.45 * h.front().E_total);
  const size_t M = static_cast<size_t>(opt.line_search.nonmonotone_window);
  for (size_t i = 1; i < h.size(); ++i) {  // the guard: every unflagged step passed the GLL test
    if (h[i].line_search_exhausted) continue;
    double ref = h[i - 1].E_total;
    for (size_t j = i > M + 1 ? i - M - 1 : 0; j < i - 1; ++j) ref = std::max(ref, h[j].E_total);
    CHECK(h[i].E_total <= ref + 1e-12 * std::abs(ref));
  }
}

TEST_CASE("distortion target: later stages continue their start's trajectory, few trials rejected" *
          doctest::test_suite("slow")) {
  // hand.off, normals:8, Hencky, D 0.1 (the CLI's default search). The later stages start from
  // an already converged state; there the smoothed direction no longer lowers E_total and every
  // halving failed. Measured before the rest stop: 89 of 306 trials rejected (29%) in this
  // search, 54 of them in one 40-iteration stage whose E_total fell 0.02%. With the rest stop,
  // a later stage still began with an exhausted search (its start the only nonmonotone
  // reference); the reference now reaches into the start stage's records (set_prior_records()).
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::shared_mesh("hand.off")).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.velocity_smoothing = 2;  // the CLI's value for N regions at these weights
  DistortionTargetOptions target;
  std::unique_ptr<MultiRegionFlow> flow;
  int records = 0, rejected = 0, rises = 0;
  double E_start = 0, E_best = 0;
  const DistortionTargetResult found = cut_to_distortion_target(
      tm, initial_multi_level_set(tm, "normals:8"), opt, target, flow,
      [&](const MultiRegionRecord& r) {
        ++records, rejected += r.rejected_steps;
        if (r.iter == 0) E_start = E_best = r.E_total;
        E_best = std::min(E_best, r.E_total);
      },
      [&](const AlphaStage& s) {
        rises += s.E_total > E_start * (1 + 1e-12);  // the stage's state: its lowest E_total
        CHECK(s.E_total == doctest::Approx(E_best).epsilon(1e-12));
      });
  CAPTURE(rejected);
  CAPTURE(records);
  MESSAGE("hand, later stages: " << rejected << " of " << records << " trials rejected");
  CHECK(rises == 0);  // no stage ends above its start
  CHECK(rejected <= 0.10 * records);  // issue 15's target
  // D itself: with the first trial clipped at its own τ (line_search_first_trial) the stage at
  // α 0.05 gets further (prediction 0.1671 -> 0.1318), the next one lowers it by only 1.1%, and
  // this first search stops there ("lowering α no longer pays", 6 of 142 rejected) without
  // meeting it. What users run retargets the search from there and meets D: ok, 7 charts,
  // flattened 0.0950, seam/√A 5.34 (at 69f99fe: 6 charts, 0.0993, 5.34).
  if (!found.reached) {
    Options o;  // the defaults: normals:8, Hencky, max_distortion 0.1
    const Result r = cut(tm.V, tm.F, o);
    REQUIRE(r.flattening);
    CHECK(r.status == "ok");
    CHECK(r.flattening->metrics.area_distortion_mean_abs_log <= 0.1);
  }
}

TEST_CASE("with_penalty_scaled: the records as a flow with a relaxed seam penalty scores them") {
  // A distortion target search's relaxation stage (penalty factor 0.7 of its start stage's)
  // continues that stage's trajectory: its nonmonotone reference reads the start stage's records
  // at the relaxed penalty, E_total − 0.3 E_penalty, not at the penalty they were run with.
  MultiRegionRecord a, b;
  a.E_distortion = 0.2, a.E_penalty = 0.1, a.cut_length_normalized = 3, a.length_weight = 0.01;
  a.E_total = a.E_distortion + 0.01 * 3 + a.E_penalty;
  b = a, b.E_penalty = 0, b.E_total = 0.23;  // no seam under the penalty: unchanged
  const std::vector<MultiRegionRecord> r = with_penalty_scaled({a, b}, 0.7);
  REQUIRE(r.size() == 2);
  CHECK(r[0].E_penalty == doctest::Approx(0.07));
  CHECK(r[0].E_total == doctest::Approx(0.2 + 0.03 + 0.07));
  CHECK(r[0].E_distortion == a.E_distortion);
  CHECK(r[1].E_total == b.E_total);
  CHECK(with_penalty_scaled({a}, 1.0)[0].E_total == a.E_total);
}

TEST_CASE("multi flow: a continued trajectory's nonmonotone reference reaches into its records") {
  // set_prior_records(): a distortion target search's later stage starts where its start stage
  // ended, and the first steps' reference is the largest E_total of the last M + 1 records of
  // both, at this flow's α_L. A prior record 10x above the start makes the first M steps pass
  // at their first trial; the same continuation without it backtracks there (window M = 2,
  // moves of up to 8 mean edge lengths).
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  opt.max_iterations = 30;
  opt.stop_window = 0;
  MultiRegionFlow first(tm, initial_multi_level_set(tm, "normals:10"), opt);
  first.run();
  MultiRegionRecord high = first.history()[static_cast<size_t>(first.iteration_written())];
  const double alpha_next = 0.005;  // the next stage's weight: priors are compared at it
  high.E_total *= 10;
  opt.length_weight = alpha_next;
  opt.max_iterations = 6;
  opt.line_search.nonmonotone_window = 2;
  opt.line_search.max_move = 8;  // first trials that overshoot: E_total rises without the prior
  MultiRegionFlow with_prior(tm, first.phi(), opt), without(tm, first.phi(), opt);
  with_prior.set_prior_records({high});
  with_prior.run();
  without.run();
  const auto& a = with_prior.history();
  const auto& b = without.history();
  REQUIRE(a.size() == 7);
  REQUIRE(b.size() == 7);
  CHECK(a[0].E_total == b[0].E_total);  // the same start
  CHECK(a[1].rejected_steps + a[2].rejected_steps == 0);
  CHECK(b[1].rejected_steps + b[2].rejected_steps > 0);  // the case exercises the reference
  // From the third step on the prior is out of the window: each unflagged step passed the test
  // against its own last M + 1 records.
  for (size_t i = 3; i < a.size(); ++i) {
    if (a[i].line_search_exhausted) continue;
    const double ref = std::max({a[i - 1].E_total, a[i - 2].E_total, a[i - 3].E_total});
    CHECK(a[i].E_total <= ref + 1e-12 * std::abs(ref));
  }
}
