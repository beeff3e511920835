// Issue 15 part 4: nucleation of new cuts from the topological derivative (flow/nucleation.h).
// A unit-area sphere cut by one geodesic cap (patch init): the rest of the sphere is a nearly
// closed region whose |u| peaks at the antipode, so a disk there pays; cut into two near
// hemispheres instead, a disk's seam costs more than it relieves.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/flow/nucleation.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"

#include <string>

using namespace cutflow;

namespace {

TriangleMesh unit_area_sphere() {
  TriangleMesh tm = test::icosphere(4);  // 2562 vertices
  tm.V /= std::sqrt(face_areas(tm).sum());
  return tm;
}

// E_total of the best candidate's nucleated state, evaluated as the flow evaluates a trial
// (projected, redistanced, extracted, Yamabe solve), minus the current state's.
double measured_change(const TriangleMesh& tm, MultiRegionFlow& flow, const NucleationCandidate& c,
                       const CutFlowOptions& opt) {
  const Eigen::MatrixXd phi =
      nucleated_level_sets(flow.phi(), fast_marching_distance(tm, {c.vertex}, {0.0}), c.radius,
                           c.region, flow.num_regions());
  MultiRegionFlow trial(tm, phi, opt);
  return trial.evaluate().E_total - flow.history().back().E_total;
}

}  // namespace

TEST_CASE("nucleation: a disk at the antipode of a small cap pays, as predicted") {
  // Measured: predicted dE_total -23.87 (closed form -u^2/g -24.64 plus the rim's cost 0.95),
  // measured -23.37 after extraction and the Yamabe solve; E_total 32.38 -> 9.00.
  const TriangleMesh tm = unit_area_sphere();
  const Eigen::MatrixXd phi = initial_multi_level_set(tm, "patch:0,0,1,0.1");
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Dirichlet;
  opt.length_weight = 1.0;
  opt.max_iterations = 1;
  opt.nucleation.max_tries = 1;
  opt.nucleation.stagnation = 0;  // a check at the first iteration
  MultiRegionFlow flow(tm, phi, opt);
  const MultiRegionRecord before = flow.evaluate();
  const std::vector<NucleationCandidate> cands = flow.nucleation_candidates();
  REQUIRE(!cands.empty());
  const NucleationCandidate& c = cands.front();
  CHECK(c.region == 1);              // the big region, not the cap
  CHECK(tm.V(c.vertex, 2) < -0.27);  // at the south pole (sphere radius 0.282)
  CHECK(c.radius >= opt.nucleation.min_radius * mean_edge_length(tm) * (1 - 1e-9));
  // The criterion: the Dirichlet gain u^2 / g_r against alpha |rim| ~ alpha 2 pi r.
  CHECK(c.rim_length == doctest::Approx(2 * M_PI * c.radius).epsilon(0.1));
  CHECK(c.added_length_cost == doctest::Approx(opt.length_weight * c.rim_length));
  CHECK(c.predicted_distortion_change ==
        doctest::Approx(c.predicted_dirichlet_change).epsilon(0.05));
  REQUIRE(c.predicted_change < -10);
  const double measured = measured_change(tm, flow, c, opt);
  CAPTURE(c.predicted_change);
  CAPTURE(measured);
  CHECK(measured == doctest::Approx(c.predicted_change).epsilon(0.05));

  // run(): the first iteration is the nucleation (no step), kept, one region more.
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() == 2);
  CHECK(h[1].nucleated);
  CHECK(h[1].regions == before.regions + 1);
  CHECK(flow.num_regions() == 3);
  CHECK(h[1].E_total < before.E_total - 10);
  REQUIRE(flow.nucleation_log().size() == 1);
  CHECK(flow.nucleation_log()[0].kept);
  CHECK(flow.nucleation_log()[0].E_after == doctest::Approx(before.E_total + measured));

  // Off (the default): the same run takes a step instead.
  CutFlowOptions off = opt;
  off.nucleation.max_tries = 0;
  MultiRegionFlow plain(tm, phi, off);
  plain.run();
  CHECK(!plain.history().back().nucleated);
  CHECK(plain.num_regions() == 2);
  CHECK(plain.nucleation_log().empty());
}

TEST_CASE("nucleation: two near hemispheres under a strong length weight are left alone") {
  // Hencky, alpha 1: the best disk is predicted to raise E_total by 0.18 (its distortion gain
  // 0.074 < the rim's 0.257); forced, it raises E_total by 0.17 (measured). The flow makes no
  // trial and its records equal those of the flow without nucleation.
  const TriangleMesh tm = unit_area_sphere();
  const Eigen::MatrixXd phi = initial_multi_level_set(tm, "patch:0,0,1,0.44");
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 1.0;
  opt.max_iterations = 12;
  opt.nucleation.max_tries = 4;
  opt.nucleation.interval = 1;  // a check before every step
  opt.nucleation.stagnation = 0;
  MultiRegionFlow flow(tm, phi, opt);
  flow.evaluate();
  const std::vector<NucleationCandidate> cands = flow.nucleation_candidates();
  REQUIRE(cands.size() == 2);  // one per hemisphere
  for (const auto& c : cands) CHECK(c.predicted_change > 0.1);
  const double measured = measured_change(tm, flow, cands.front(), opt);
  CAPTURE(cands.front().predicted_change);
  CHECK(measured > 0.1);  // forced, it does raise E_total
  CHECK(measured == doctest::Approx(cands.front().predicted_change).epsilon(0.15));

  flow.run();
  CHECK(flow.nucleation_log().empty());
  CutFlowOptions off = opt;
  off.nucleation.max_tries = 0;
  MultiRegionFlow plain(tm, phi, off);
  plain.run();
  REQUIRE(flow.history().size() == plain.history().size());
  for (size_t i = 0; i < plain.history().size(); ++i)
    CHECK(flow.history()[i].E_total == plain.history()[i].E_total);
  CHECK(flow.num_regions() == 2);
}

TEST_CASE("nucleation: by default only once the flow stagnates") {
  // The cap of the first test: while E_total falls by more than 1% per window of 2 records no
  // check is made (the disk that would pay at once is not seeded); with stagnation 0 it is.
  const TriangleMesh tm = unit_area_sphere();
  const Eigen::MatrixXd phi = initial_multi_level_set(tm, "patch:0,0,1,0.1");
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Dirichlet;
  opt.length_weight = 1.0;
  opt.max_iterations = 6;
  opt.nucleation.max_tries = 4;
  opt.nucleation.interval = 2;
  REQUIRE(opt.nucleation.stagnation == 0.01);
  MultiRegionFlow flow(tm, phi, opt);
  flow.run();
  const auto& h = flow.history();
  for (size_t i = 2; i < h.size(); ++i)
    REQUIRE(h[i].E_total < 0.99 * std::min(h[i - 2].E_total, h[i - 1].E_total));
  CHECK(flow.nucleation_log().empty());
  opt.nucleation.stagnation = 0;
  MultiRegionFlow eager(tm, phi, opt);
  eager.run();
  CHECK(!eager.nucleation_log().empty());
  CHECK(eager.history()[1].nucleated);
}

TEST_CASE("nucleation: off with a one-sided patch, and where the library refuses it") {
  const TriangleMesh tm = unit_area_sphere();
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Dirichlet;
  opt.length_weight = 1.0;
  opt.max_iterations = 2;
  opt.nucleation.max_tries = 4;
  opt.nucleation.interval = 1;
  opt.one_sided.enabled = true;
  // The cap as the one-sided patch; the flow still measures its own distortion only, and the
  // large outside (where a disk would pay, see above) is free: nothing is seeded.
  const Eigen::VectorXd cap = initial_multi_level_set(tm, "patch:0,0,1,0.1").col(0);
  MultiRegionFlow flow(tm, two_region_level_sets(cap), two_region_descent(opt));
  flow.run();
  CHECK(flow.nucleation_log().empty());
  CHECK(flow.num_regions() == 2);

  Options o;
  o.init = "plane:0,0,1,0";
  o.nucleation = 3;
  CHECK_THROWS_WITH_AS(validate(o), doctest::Contains("nucleation (--nucleate) applies"),
                       ArgumentError);
  o.init = "patch:0,0,1,0.1";
  o.one_sided = true;
  CHECK_THROWS_WITH_AS(validate(o), doctest::Contains("nucleation (--nucleate) applies"),
                       ArgumentError);
  o.one_sided = false;
  CHECK_NOTHROW(validate(o));  // an N-region init
  o.symmetry = "auto";
  CHECK_THROWS_WITH_AS(validate(o), doctest::Contains("nucleation (--nucleate) applies"),
                       ArgumentError);
  o.symmetry.clear();
  o.nucleation = -1;
  CHECK_THROWS_WITH_AS(validate(o), doctest::Contains("nucleation (--nucleate) must be"),
                       ArgumentError);
}

TEST_CASE("cli flow: --nucleate on|off|N reaches the library, bad values exit 2") {
  using test::cli_scratch;
  using test::run_cli;
  using test::shell_quote;
  const std::string mesh = cli_scratch("nucleate_sphere.off");
  test::write_off(unit_area_sphere(), mesh);
  const std::string out = cli_scratch("nucleate_on");
  const std::string base = "flow " + shell_quote(mesh) + " -o " + shell_quote(out) +
                           " --init patch:0,0,0.28,0.1 --energy dirichlet --length 1 --iters 3"
                           " --no-flatten --quiet --nucleate ";
  test::RunResult r = run_cli(base + "on");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  CHECK(test::slurp(out + "/report.json").find("\"nucleation\":8") != std::string::npos);
  r = run_cli(base + "off");
  REQUIRE(r.status == 0);
  CHECK(test::slurp(out + "/report.json").find("\"nucleation\":0") != std::string::npos);
  r = run_cli(base + "sometimes");
  CHECK(r.status == 2);
  CHECK(r.err.find("--nucleate") != std::string::npos);
  r = run_cli("flow " + shell_quote(mesh) + " -o " + shell_quote(out) +
              " --init plane:0,0,1,0 --nucleate 2 --quiet");
  CHECK(r.status == 2);
  CHECK(r.err.find("nucleation (--nucleate) applies") != std::string::npos);
}
