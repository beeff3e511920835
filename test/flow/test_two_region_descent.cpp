// The plane/two-region inits run the one flow (MultiRegionFlow) from [φ, −φ] with
// two_region_descent(): it reproduces the former two-region flow (CutFlow), feature by feature.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <cmath>
#include <vector>

using namespace cutflow;

namespace {

// Runs the one flow from [φ, −φ] with two_region_descent() and compares every record's E_total
// with the former two-region flow's (CutFlow, removed in issue 18; pinned from the record-by-record
// comparison of both flows that passed at 1e-9 before it went).
void check_same_run(const TriangleMesh& tm, const Eigen::VectorXd& phi, CutFlowOptions opt,
                    const std::vector<double>& expected) {
  opt.stop_window = 0;
  MultiRegionFlow one(tm, two_region_level_sets(phi), two_region_descent(opt));
  one.run();
  const auto& b = one.history();
  REQUIRE(b.size() == expected.size());
  for (size_t i = 0; i < b.size(); ++i) {
    CAPTURE(i);
    CHECK(b[i].E_total == doctest::Approx(expected[i]).epsilon(1e-9));
    CHECK(b[i].regions == 2);
    CHECK(b[i].length_weight > 0);
  }
  CHECK(one.iteration_written() == static_cast<int>(b.size()) - 1);  // the last, as before
}

}  // namespace

TEST_CASE("one flow: two regions reproduce the two-region line search on spot") {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;  // Dirichlet, α 1, line search: the first trial moves up to 2 edges
  // Measured: the records agree to ~1e-15 for 8 iterations, then round-off (the N-column solves
  // sum in another order) grows about 5x per iteration, 1e-12 at 13 and 2e-8 at 20.
  opt.max_iterations = 12;
  check_same_run(tm, initial_level_set(tm, ""), opt,
                 {107.88315746536293, 103.33745472539489, 100.12754858700791, 97.849226486195164,
                  96.510483987217825, 95.497211785496916, 94.815868275487816, 94.59522270958999,
                  94.380021969306299, 94.154432065639071, 93.759449890606248, 93.511645886007344,
                  93.277496461971367});
}

TEST_CASE("one flow: two regions reproduce the two-region Hencky, rescaled and adaptive flows") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi =
      tm.V.col(2).array() - 0.2 - 0.1 * (tm.V.col(0).array().square() - tm.V.col(1).array());
  CutFlowOptions opt;
  opt.max_iterations = 12;
  opt.velocity_smoothing = 0;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.05;
  check_same_run(tm, phi, opt,
                 {0.36236588146335474, 0.31222116963187302, 0.29198892973152835,
                  0.28278690792523942, 0.2780310177833526, 0.27526646615569633, 0.27326305724799071,
                  0.27143586125016228, 0.26948459987828904, 0.26726700316984991,
                  0.26448733131897401, 0.26125284618311295, 0.25750273915575778});
  opt.energy = DistortionEnergy::RescaledDirichlet;
  opt.length_weight = 1;
  check_same_run(tm, phi, opt,
                 {7.3367768982438442, 7.1025368278305061, 6.9406013360461367, 6.8329650275303191,
                  6.7571877064551735, 6.7030634495976127, 6.6511898844339274, 6.6235139450112142,
                  6.5986018208349373, 6.5752656869680752, 6.5527219721631003, 6.5292275991932938,
                  6.5027854389155717});
  opt.energy = DistortionEnergy::Dirichlet;
  opt.step_control = StepControl::Adaptive;
  check_same_run(tm, phi, opt,
                 {7.3368170373953996, 7.2152326457333684, 7.1139886037394238, 7.028487364002924,
                  6.9576734054923097, 6.8985149554151901, 6.8480445233415921, 6.8043670107148664,
                  6.7359610601119471, 6.6859648939149361, 6.6471510019611983, 6.6167192245782323,
                  6.5897270801123309});
}

TEST_CASE("one flow: two regions reproduce the fixed step, length schedule and min_edge_move") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3 + 0.2 * tm.V.col(0).array();
  CutFlowOptions opt;
  opt.max_iterations = 8;
  opt.velocity_smoothing = 0;
  opt.step_control = StepControl::Fixed;
  opt.time_step = 2e-3;
  check_same_run(tm, phi, opt,
                 {7.6848782371794035, 7.029970980438649, 6.7808321778371354, 6.6827327089535942,
                  6.6480128534873977, 6.6319588606150903, 6.6271453991159142, 6.6245564061041495,
                  6.6224995590495705});
  opt = CutFlowOptions{};
  opt.max_iterations = 16;
  opt.velocity_smoothing = 0;
  opt.length_weight = 0.1;
  opt.length_weight_start = 2;
  opt.length_schedule_span = 8;
  opt.min_edge_move = 0.5;
  check_same_run(tm, phi, opt,
                 {9.378758259751681, 8.2140882019550983, 7.2105018932572555, 6.6189632325514935,
                  6.1804598451337283, 5.8098349673200635, 5.5815359677128171, 5.4103782881770854,
                  5.2722842186501788, 5.2257592400595705, 5.1942160085675875, 5.1584221352714765,
                  5.1131646725366142, 5.0780280687231292, 5.0379130045628218, 4.9835255777428529,
                  4.9306946940018657});
}

TEST_CASE("one flow: two regions reproduce the one-sided patch") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = initial_multi_level_set(tm, "patch:0,0,1,0.9").col(0);
  CutFlowOptions opt;
  opt.max_iterations = 15;
  opt.velocity_smoothing = 0;
  opt.one_sided.enabled = true;
  opt.one_sided.target_area = 0.3;  // of the unit-area copy: the patch grows
  check_same_run(tm, phi, opt,
                 {6.3889649077716877, 3.3180744673961873, 2.3056526730999605, 2.3014179279691751,
                  2.3055013487322817, 2.3013591802254707, 2.301211613397431, 2.3011469145474472,
                  2.3011229823417159, 2.3011086177494002, 2.3011045750471375, 2.3010992855140837,
                  2.3010963848439041, 2.3010917033710818, 2.3010913683918557, 2.3010915700218075});
}

TEST_CASE("one flow: the two-region cut mesh of [phi, -phi] is extract_cut_mesh(phi)") {
  const TriangleMesh tm = test::icosphere(3);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.2 + 0.3 * tm.V.col(0).array();
  const CutMesh a = extract_cut_mesh(tm, phi);
  const CutMesh b = two_region_cut_mesh(extract_multi_cut_mesh(tm, two_region_level_sets(phi)));
  CHECK(b.tm.V == a.tm.V);
  CHECK(b.tm.F == a.tm.F);
  CHECK(b.crossing_edges == a.crossing_edges);
  CHECK(b.crossing_t == a.crossing_t);
  CHECK(b.face_side == a.face_side);
  CHECK(b.vertex_side == a.vertex_side);
  CHECK(b.segments == a.segments);  // region 0 on the left, as side 0
  CHECK(cut_polylines(b) == cut_polylines(a));
  CHECK_THROWS_AS(two_region_cut_mesh(extract_multi_cut_mesh(tm, test::three_sectors(tm))),
                  InvalidInputError);
}
