// The plane/two-region inits run the one flow (MultiRegionFlow) from [φ, −φ] with
// two_region_descent(): it reproduces the former two-region flow, feature by feature.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/core/errors.h"
#include "cutflow/flow/cut_flow.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <cmath>
#include <cstdio>
#include <string>

using namespace cutflow;

namespace {

// Runs both flows from φ and compares every record: the same cuts and solves, so round-off only.
void check_same_run(const TriangleMesh& tm, const Eigen::VectorXd& phi, CutFlowOptions opt) {
  opt.stop_window = 0;
  CutFlow two(tm, phi, opt);
  MultiRegionFlow one(tm, two_region_level_sets(phi), two_region_descent(opt));
  two.run();
  one.run();
  const auto& a = two.history();
  const auto& b = one.history();
  REQUIRE(a.size() == b.size());
  int rejected = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i);
    CHECK(b[i].E_total == doctest::Approx(a[i].E_total).epsilon(1e-9));
    CHECK(b[i].cut_length == doctest::Approx(a[i].cut_length).epsilon(1e-9));
    CHECK(b[i].tau == a[i].tau);
    CHECK(b[i].rejected_steps == a[i].rejected_steps);
    CHECK(b[i].line_search_exhausted == a[i].line_search_exhausted);
    CHECK(b[i].crossings == a[i].crossings);
    CHECK(b[i].cut_loops == a[i].cut_loops);
    CHECK(b[i].length_weight == a[i].length_weight);
    CHECK(b[i].patch_area == doctest::Approx(a[i].patch_area).epsilon(1e-9));
    CHECK(b[i].patch_is_disk == a[i].patch_is_disk);
    rejected += a[i].rejected_steps;
  }
  std::string pins;  // the two-region flow's E_total, to pin once it is gone
  for (const auto& r : a) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g, ", r.E_total);
    pins += buf;
  }
  MESSAGE("E_total: " << pins);
  std::string diffs;  // relative E_total differences per record
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1e ", std::abs(b[i].E_total - a[i].E_total) / a[i].E_total);
    diffs += buf;
  }
  MESSAGE("relative differences: " << diffs);
  const int steps = static_cast<int>(a.size()) - 1;
  MESSAGE(steps << " steps, " << rejected << " rejected trials, E_total " << a.front().E_total
                << " -> " << a.back().E_total);
  CHECK(one.iteration_written() == static_cast<int>(b.size()) - 1);  // the last, as before
  CHECK((one.phi().col(0) - two.phi()).cwiseAbs().maxCoeff() < 1e-9 * two.scale());
}

}  // namespace

TEST_CASE("one flow: two regions reproduce the two-region line search on spot") {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;  // Dirichlet, α 1, line search: the first trial moves up to 2 edges
  // Measured: the records agree to ~1e-15 for 8 iterations, then round-off (the N-column solves
  // sum in another order) grows about 5x per iteration, 1e-12 at 13 and 2e-8 at 20.
  opt.max_iterations = 12;
  check_same_run(tm, initial_level_set(tm, ""), opt);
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
  check_same_run(tm, phi, opt);
  opt.energy = DistortionEnergy::RescaledDirichlet;
  opt.length_weight = 1;
  check_same_run(tm, phi, opt);
  opt.energy = DistortionEnergy::Dirichlet;
  opt.step_control = StepControl::Adaptive;
  check_same_run(tm, phi, opt);
}

TEST_CASE("one flow: two regions reproduce the fixed step, length schedule and min_edge_move") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.3 + 0.2 * tm.V.col(0).array();
  CutFlowOptions opt;
  opt.max_iterations = 8;
  opt.velocity_smoothing = 0;
  opt.step_control = StepControl::Fixed;
  opt.time_step = 2e-3;
  check_same_run(tm, phi, opt);
  opt = CutFlowOptions{};
  opt.max_iterations = 16;
  opt.velocity_smoothing = 0;
  opt.length_weight = 0.1;
  opt.length_weight_start = 2;
  opt.length_schedule_span = 8;
  opt.min_edge_move = 0.5;
  check_same_run(tm, phi, opt);
}

TEST_CASE("one flow: two regions reproduce the one-sided patch") {
  const TriangleMesh tm = test::icosphere(4);
  const Eigen::VectorXd phi = initial_multi_level_set(tm, "patch:0,0,1,0.9").col(0);
  CutFlowOptions opt;
  opt.max_iterations = 15;
  opt.velocity_smoothing = 0;
  opt.one_sided.enabled = true;
  opt.one_sided.target_area = 0.3;  // of the unit-area copy: the patch grows
  check_same_run(tm, phi, opt);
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
