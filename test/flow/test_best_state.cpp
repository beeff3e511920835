// Issue 15: the N-region flow writes its lowest-E_total state, not its last one. The line
// search's nonmonotone (GLL) acceptance and the exhausted searches it keeps let the last record
// sit above the best (up to 2% on spot at 300 steps); run() goes back to the best. The tests use
// the adaptive step with a long move (no energy guard), whose E_total swings by 10-25%, so that
// the last record is well above the lowest whatever the line search does. Where in the swing a
// given step count ends depends on round-off (the BLAS kernels the CPU selects), so each test
// first runs 40 steps and then reruns up to the last step that ended above the lowest before it.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/cutflow.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include <algorithm>
#include <string>
#include <vector>

using namespace cutflow;

namespace {

template <class Records, class Energy>
int lowest_record(const Records& h, Energy energy) {
  int best = 0;
  for (int i = 1; i < static_cast<int>(h.size()); ++i)
    if (energy(h[i]) < energy(h[best])) best = i;
  return best;
}

// The largest k such that E[k] is at least 1% above min(E[0..k-1]), or -1 if there is none.
int last_step_above_lowest(const std::vector<double>& E) {
  for (int k = static_cast<int>(E.size()) - 1; k > 0; --k)
    if (E[k] > 1.01 * *std::min_element(E.begin(), E.begin() + k)) return k;
  return -1;
}

// Three regions on a unit icosphere: north (z > 0.05), south, and a small cap of region 2 on the
// line between them (about 0.3% of the area).
std::vector<int> cap_labels(const TriangleMesh& tm) {
  const Eigen::Vector3d centre = Eigen::Vector3d(1.0, 0.2, 0.05).normalized();
  std::vector<int> labels(static_cast<size_t>(tm.num_vertices()));
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const Eigen::Vector3d x = tm.V.row(v).transpose();
    labels[v] = (x - centre).norm() < 0.12 ? 2 : x.z() > 0.05 ? 0 : 1;
  }
  return labels;
}

}  // namespace

TEST_CASE("multi flow: run() ends on the lowest E_total, not on the last record") {
  // Spot, Hencky, normals:10, alpha 0.01, adaptive step, max_move 4 (with AVX2 kernels the 28th
  // step ends 25% above the lowest record, measured).
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  opt.step_control = StepControl::Adaptive;
  opt.max_move = 4;
  opt.max_iterations = 40;
  opt.stop_window = 0;
  std::vector<double> swing;
  {
    MultiRegionFlow probe(tm, initial_multi_level_set(tm, "normals:10"), opt);
    probe.run();
    for (const MultiRegionRecord& r : probe.history()) swing.push_back(r.E_total);
  }
  const int steps = last_step_above_lowest(swing);
  REQUIRE(steps > 0);
  opt.max_iterations = steps;
  MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:10"), opt);
  flow.run();
  const auto& h = flow.history();
  REQUIRE(static_cast<int>(h.size()) == steps + 1);  // re-evaluating the best state adds no record
  CHECK(h.back().E_total == swing[steps]);  // the same trajectory, cut short
  const int best = lowest_record(h, [](const MultiRegionRecord& r) { return r.E_total; });
  CAPTURE(best);
  CAPTURE(h.back().E_total);
  CAPTURE(h[best].E_total);
  REQUIRE(h.back().E_total > h[best].E_total);  // the case this test is about
  CHECK(flow.iteration_written() == best);
  // The state the flow holds (its cut and Yamabe solution) is that record's, to the last digit.
  const double E_state =
      flow.yamabe().hencky_energy.sum() + opt.length_weight * cut_length(flow.cut());
  CHECK(E_state == doctest::Approx(h[best].E_total).epsilon(1e-12));
}

TEST_CASE("api: report.json final is the written (lowest E_total) record and says which") {
  Options o;
  o.init = "normals:10";
  o.energy = "hencky";
  o.length_weight = 0.01;
  o.step_control = "adaptive";
  o.max_move = 4;
  o.max_iterations = 40;
  o.stop_tolerance = 0;  // the stop test cannot fire while E_total swings
  o.flatten = false;
  std::vector<double> swing;
  for (const Iteration& it : cut_file(test::bundled_spot(), o).iterations) swing.push_back(it.E_total);
  const int steps = last_step_above_lowest(swing);
  REQUIRE(steps > 0);
  o.max_iterations = steps;
  const Result r = cut_file(test::bundled_spot(), o);
  REQUIRE(static_cast<int>(r.iterations.size()) == steps + 1);
  const int best = lowest_record(r.iterations, [](const Iteration& it) { return it.E_total; });
  REQUIRE(r.iterations.back().E_total > r.iterations[best].E_total);
  CHECK(r.iteration_written == best);
  const std::string report = report_json(r);
  const size_t at = report.find("\"final\":");
  REQUIRE(at != std::string::npos);
  const std::string final_line = report.substr(at, report.find('\n', at) - at);
  CHECK(final_line.find("\"iter\":" + std::to_string(best) + ",") != std::string::npos);
  CHECK(final_line.find("\"iteration_written\":" + std::to_string(best)) != std::string::npos);
  // The output files are the written state's: the cut's length is the record's.
  CHECK(r.cut_polylines.size() > 0);
  double length = 0;
  for (const auto& p : r.cut_polylines)
    for (Eigen::Index k = 1; k < p.rows(); ++k) length += (p.row(k) - p.row(k - 1)).norm();
  CHECK(length == doctest::Approx(r.iterations[best].cut_length).epsilon(1e-6));
}

TEST_CASE("multi flow: small_patches, hand_over_patch and restore_state (the tiny-chart pass)") {
  // The cap of the test below (0.3% of the area, region 2) on the line between north and south.
  const TriangleMesh tm = test::icosphere(4);
  const std::vector<int> labels = cap_labels(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  double cap = 0;
  int cap_vertices = 0, lowest = -1;
  for (int v = 0; v < tm.num_vertices(); ++v)
    if (labels[v] == 2) cap += area[v], ++cap_vertices, lowest = lowest < 0 ? v : lowest;
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  MultiRegionFlow flow(tm, level_set_from_labels(tm, labels, 3), opt);
  const MultiRegionRecord start = flow.evaluate();
  REQUIRE(start.region_patches[2] == 1);
  const std::vector<MultiRegionFlow::Patch> small = flow.small_patches(0.005);
  REQUIRE(small.size() == 1);  // north and south are half the sphere each
  CHECK(small[0].region == 2);
  CHECK(small[0].seed == lowest);
  CHECK(small[0].vertices == cap_vertices);
  // As cut: the region's parts of the faces at its vertices, near its vertices' dual area (the
  // cut runs about halfway between the cap's vertices and their neighbours).
  CHECK(small[0].area > 0.5 * cap / area.sum());
  CHECK(small[0].area < 1.5 * cap / area.sum());
  CHECK(flow.small_patches(0.5 * small[0].area).empty());
  const Eigen::MatrixXd state = flow.state();
  const MultiRegionRecord handed = flow.hand_over_patch(small[0].seed);
  CHECK(handed.region_patches[2] == 0);  // the line between north and south is whole again
  CHECK(handed.patches == start.patches - 1);
  CHECK(flow.small_patches(0.005).empty());
  const MultiRegionRecord back = flow.restore_state(state);
  CHECK(back.E_total == start.E_total);  // the same state, bitwise
  CHECK(back.region_patches == start.region_patches);
  CHECK(flow.history().size() == 3);  // each call is one evaluation, one record
}

TEST_CASE("multi flow: a patch under min_patch_area goes to its neighbours when E_total allows") {
  // Unit icosphere, three regions: north (z > 0.05), south, and a small cap of region 2 on the
  // line between them (0.3% of the area, under the default 0.5%). With no iterations run() ends
  // on the initial cut, then hands the cap to its neighbours (the line between north and south
  // is whole again; measured: E_total 0.2035 -> 0.2066, within the default 2%).
  const TriangleMesh tm = test::icosphere(4);
  const std::vector<int> labels = cap_labels(tm);
  const Eigen::VectorXd area = vertex_dual_areas(tm);
  double cap = 0;
  for (int v = 0; v < tm.num_vertices(); ++v) cap += labels[v] == 2 ? area[v] : 0.0;
  const double fraction = cap / area.sum();
  CAPTURE(fraction);
  REQUIRE(fraction > 0.001);
  REQUIRE(fraction < 0.005);
  const Eigen::MatrixXd phi = level_set_from_labels(tm, labels, 3);
  CutFlowOptions opt;
  opt.energy = DistortionEnergy::Hencky;
  opt.length_weight = 0.01;
  opt.max_iterations = 0;
  opt.stop_window = 0;
  MultiRegionFlow absorbed(tm, phi, opt);
  REQUIRE(absorbed.min_patch_area() == 0);  // off by default
  absorbed.set_min_patch_area(0.005, 0.02);
  absorbed.run();
  const auto& h = absorbed.history();
  REQUIRE(h.size() == 2);  // the initial cut, then the state without the cap
  CHECK(absorbed.iteration_written() == 1);
  CHECK(h[0].region_patches[2] == 1);
  CHECK(h[1].region_patches[2] == 0);
  CHECK(h[1].patches_absorbed == 1);
  MESSAGE("cap " << fraction << " of the area: E_total " << h[0].E_total << " -> " << h[1].E_total
                 << ", triple points " << h[0].triple_points << " -> " << h[1].triple_points);
  CHECK(h[1].E_total <= h[0].E_total * (1 + absorbed.min_patch_rise()));
  const double E_held =
      absorbed.yamabe().hencky_energy.sum() + opt.length_weight * cut_length(absorbed.cut());
  CHECK(E_held == doctest::Approx(h[1].E_total).epsilon(1e-12));  // the state held is the record's

  MultiRegionFlow kept(tm, phi, opt);
  kept.set_min_patch_area(0, 0.02);  // off
  kept.run();
  REQUIRE(kept.history().size() == 1);
  CHECK(kept.history()[0].region_patches[2] == 1);

  // A rise bound no state can meet: φ goes back, the written record is the initial one and the
  // state held is its own (same E_total).
  MultiRegionFlow back(tm, phi, opt);
  back.set_min_patch_area(0.005, -0.5);
  back.run();
  REQUIRE(back.history().size() == 1);
  CHECK(back.iteration_written() == 0);
  const double E_state =
      back.yamabe().hencky_energy.sum() + opt.length_weight * cut_length(back.cut());
  CHECK(E_state == doctest::Approx(back.history()[0].E_total).epsilon(1e-12));
}
