// Step controls of the cut flow from a plane (two regions, two_region_descent())
// (CutFlowOptions::step_control): fixed, adaptive (the pinned) and the line search on E_total (the
// default); and the CLI's --step flag.

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <cmath>
#include <string>
#include <vector>

using namespace cutflow;

namespace {

const TriangleMesh& spot_mesh() {
  static const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::bundled_spot()).mesh);
  return tm;
}

// The flow on spot from the default plane cut, `iters` iterations, no stopping test.
std::vector<MultiRegionRecord> spot_history(StepControl control, int iters, int nonmonotone = -1) {
  const TriangleMesh& tm = spot_mesh();
  CutFlowOptions opt;
  if (nonmonotone >= 0) opt.line_search.nonmonotone_window = nonmonotone;
  opt.step_control = control;
  opt.max_iterations = iters;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                       two_region_descent(opt));
  flow.run();
  return flow.history();
}

// log2(time_step / τ) is a whole number: τ stays on the length step's cached ladder.
bool on_power_of_two_ladder(double tau, double time_step) {
  const double k = std::log2(time_step / tau);
  return k > -0.5 && std::abs(k - std::round(k)) < 1e-9;
}

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

}  // namespace

TEST_CASE("step control: names round-trip, an unknown name is an argument error") {
  for (StepControl c : {StepControl::Fixed, StepControl::Adaptive, StepControl::LineSearch})
    CHECK(parse_step_control(to_string(c)) == c);
  CHECK(parse_step_control("line_search") == StepControl::LineSearch);
  CHECK_THROWS_AS(parse_step_control("armijo"), ArgumentError);
  CHECK(CutFlowOptions{}.step_control == StepControl::LineSearch);  // the default
}

TEST_CASE("step control: adaptive is unchanged on spot") {
  // Pinned before the step controls were added (then the default).
  const double E[] = {107.88315746536188, 105.3166035687531, 104.34896278521568, 103.59206835539891,
                      102.7879504003009};
  const double tau[] = {0, 1.5625e-05, 7.8125e-06, 3.90625e-06, 7.8125e-06};
  const TriangleMesh& tm = spot_mesh();
  CutFlowOptions opt;
  opt.step_control = StepControl::Adaptive;
  opt.max_iterations = 4;
  opt.time_step = 1e-3;  // the defaults of the time of the pin
  opt.velocity_smoothing = 0;
  MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                       two_region_descent(opt));
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 5);
  for (int k = 0; k < 5; ++k) {
    CAPTURE(k);
    CHECK(h[k].E_total == doctest::Approx(E[k]).epsilon(1e-9));
    CHECK(h[k].tau == tau[k]);
    CHECK(h[k].rejected_steps == 0);
    CHECK(!h[k].line_search_exhausted);
  }
}

TEST_CASE("step control: fixed takes tau = time_step every step") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3;
  CutFlowOptions opt;
  opt.step_control = StepControl::Fixed;
  opt.time_step = 2e-5;
  opt.max_iterations = 3;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 4);
  for (size_t k = 1; k < h.size(); ++k) {
    CHECK(h[k].tau == opt.time_step);
    CHECK(h[k].rejected_steps == 0);
  }
  CHECK(h.back().E_total < h.front().E_total);
}

TEST_CASE(
    "line search: no accepted increase of E_total over the nonmonotone reference unless the "
    "retries ran out") {
  const int iters = 70;  // long enough to backtrack with the monotone test
  // The plane init's line search (two_region_descent: its nonmonotone window is 10).
  for (const int M : {0, two_region_descent(CutFlowOptions{}).line_search.nonmonotone_window}) {
    CAPTURE(M);
    const std::vector<MultiRegionRecord> h = spot_history(StepControl::LineSearch, iters, M);
    REQUIRE(h.size() == static_cast<size_t>(iters) + 1);  // rejected trials leave no record
    CutFlowOptions defaults;
    defaults.line_search.nonmonotone_window = M;
    defaults = two_region_descent(defaults);  // what spot_history() runs
    int rejected = 0;
    for (size_t k = 1; k < h.size(); ++k) {
      CAPTURE(k);
      CHECK(h[k].iter == static_cast<int>(k));
      CHECK(on_power_of_two_ladder(h[k].tau, defaults.time_step));
      rejected += h[k].rejected_steps;
      // Every halving allowed was used: max_retries, or retries_after_exhausted when the step
      // started from an exhausted search.
      const int allowed = line_search_retries(defaults.line_search.max_retries,
                                              defaults.line_search.retries_after_exhausted,
                                              h[k - 1].line_search_exhausted);
      if (h[k].line_search_exhausted) {
        CHECK(h[k].rejected_steps == allowed);
      } else {  // nonmonotone (GLL): against the largest E_total of the last M + 1 records
        double reference = h[k - 1].E_total;
        const size_t M = static_cast<size_t>(defaults.line_search.nonmonotone_window);
        for (size_t i = k - 1 > M ? k - 1 - M : 0; i < k; ++i)
          reference = std::max(reference, h[i].E_total);
        CHECK(h[k].E_total <= reference + 1e-12 * std::abs(reference));
        CHECK(h[k].rejected_steps <= defaults.line_search.max_retries);
      }
      if (h[k].rejected_steps > 0) {  // the rejected trials' time is in the iteration's seconds
        REQUIRE(h[k].stages.count("rejected_trials") == 1);
        CHECK(h[k].seconds >= h[k].stages.at("rejected_trials"));
      }
    }
    // Monotone: the backtracking is exercised (measured: 15 rejected trials). Nonmonotone (the
    // default since issue 15): at most 10% of the iterations (measured: none; 30 before, monotone
    // with τ ≤ 1e-3).
    if (M == 0)
      CHECK(rejected > 0);
    else
      CHECK(rejected <= iters / 10);
  }
}

TEST_CASE("line search: lower E_total than the adaptive step after 40 iterations on spot") {
  // Measured (deterministic): after 40 iterations adaptive is at ~93 (1 to 3 cut loops, its steps
  // capped at 0.5 mean edge lengths), the line search well below 80. The margin is wide because the
  // trajectories are sensitive to round-off (cut topology changes).
  const double adaptive = spot_history(StepControl::Adaptive, 40).back().E_total;
  const double line_search = spot_history(StepControl::LineSearch, 40).back().E_total;
  CAPTURE(adaptive);
  CAPTURE(line_search);
  CHECK(line_search < 0.9 * adaptive);
}

TEST_CASE("cli flow: --step selects the step control, a bad value exits 2") {
  using namespace cutflow::test;
  const std::string spot = cutflow::test::bundled_spot();
  for (const std::string& args :
       std::vector<std::string>{"flow x.obj -o d --step armijo", "flow x.obj -o d --step"}) {
    CAPTURE(args);
    const RunResult r = run_cli(args);
    CHECK(r.status == 2);
    CHECK(r.err.rfind("cutflow: error: ", 0) == 0);
  }
  CHECK(contains(run_cli("flow --help").out, "--step MODE"));
  const std::string out = cli_scratch("flow_step_line_search");
  const RunResult r = run_cli("flow " + shell_quote(spot) + " -o " + shell_quote(out) +
                              " --iters 3 --no-flatten --quiet --step line-search");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"step_control\":\"line-search\""));
  CHECK(contains(report, "\"rejected_steps\":"));
  CHECK(contains(report, "\"iter\":3,"));
}

// The N-region flow takes the fixed step too (the paper's explicit scheme): τ = --tau on every
// iteration, no trial rejected, and with a small τ the energy falls monotonically.
TEST_CASE("cli flow: --step fixed with an N-region init keeps tau and never rejects") {
  using namespace cutflow::test;
  const std::string out = cli_scratch("flow_step_fixed_normals");
  const RunResult r =
      run_cli("flow " + shell_quote(cutflow::test::bundled_spot()) + " -o " + shell_quote(out) +
              " --step fixed --tau 1e-5 --init normals:6 --energy hencky --length 0.01 --iters 10"
              " --no-flatten --quiet");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"step_control\":\"fixed\""));
  CHECK(contains(report, "\"iter\":10,"));
  // The iteration records: iter 0 (the initial state) to 10.
  const std::string records = report.substr(report.find("\"iterations\":"));
  auto count = [&](const std::string& key) {
    size_t n = 0;
    for (size_t at = records.find(key); at != std::string::npos; at = records.find(key, at + 1))
      ++n;
    return n;
  };
  CHECK(count("\"tau\":1e-05,") == 10);  // iter 0 took no step (tau 0)
  CHECK(count("\"rejected_steps\":0,") == 11);
  std::vector<double> energies;
  for (size_t at = records.find("\"E_total\":"); at != std::string::npos;
       at = records.find("\"E_total\":", at + 1))
    energies.push_back(std::stod(records.substr(at + 10)));
  REQUIRE(energies.size() == 11);
  for (size_t i = 1; i < energies.size(); ++i) CHECK(energies[i] <= energies[i - 1]);
  CHECK(energies.back() < energies.front());
}
