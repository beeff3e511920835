// Issue 15: a distortion target instead of a length weight (cut_to_distortion_target).

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/flow/distortion_target.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/levelset/multi_level_set.h"

#include <cmath>
#include <vector>

using namespace cutflow;

TEST_CASE("predicted distortion: the area-weighted mean of |2u|") {
  TriangleMesh tm;
  tm.V.resize(4, 3);
  tm.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 2, 0;  // two triangles of areas 0.5 and 1
  tm.F.resize(2, 3);
  tm.F << 0, 1, 2, 0, 2, 3;
  const FaceOperators faces = face_operators(tm);
  Eigen::VectorXd u(4);
  u << 0.1, 0.1, 0.1, 0.1;
  CHECK(predicted_mean_abs_log_area(u, tm, faces) == doctest::Approx(0.2));
  u << 0.3, -0.3, 0.0, 0.6;  // face 0: (0.6+0.6+0)/3 = 0.4; face 1: (0.6+0+1.2)/3 = 0.6
  CHECK(predicted_mean_abs_log_area(u, tm, faces) == doctest::Approx((0.5 * 0.4 + 1 * 0.6) / 1.5));
}

TEST_CASE("retarget: lowers the predicted bound by the flattening's loss") {
  CHECK(retarget(0.1, 0.08, 0.12) == doctest::Approx(0.95 * 0.1 * 0.08 / 0.12));
  CHECK(retarget(0.1, 0.08, 0.06) == doctest::Approx(0.095));  // never raised
  CHECK_THROWS(retarget(0, 0.1, 0.1));
}

namespace {
AlphaStage stage_of(double seam, double predicted, bool has_cut = true) {
  AlphaStage s;
  s.cut_length_normalized = seam;
  s.predicted_distortion = predicted;
  s.has_cut = has_cut;
  return s;
}
}  // namespace

TEST_CASE("retargeted search: the shortest seams whose flattening meets D, found by bisection") {
  // Fertility's case: the lowered bound picked the longest seams (chosen, flattened 0.090), while
  // shorter-seamed stages flatten within D = 0.1. A flattening's seam is the stage's plus its
  // cuts to disks (here 0.5, but 1.5 for stage 3).
  std::vector<AlphaStage> path = {stage_of(5.0, 0.12),  stage_of(5.5, 0.08, false),
                                  stage_of(6.0, 0.099), stage_of(7.0, 0.095),
                                  stage_of(8.0, 0.090), stage_of(9.0, 0.085)};
  const int chosen = 5;
  path[chosen].flattened_distortion = 0.090;
  path[chosen].flattened_seam = 9.5;
  const std::vector<double> flat = {0.13, 0.09, 0.105, 0.099, 0.096, 0.090};
  std::vector<double> extra = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  std::vector<int> tried;
  auto flatten = [&](int k) {
    tried.push_back(k);
    const auto i = static_cast<size_t>(k);
    return StageFlattening{flat[i], path[i].cut_length_normalized + extra[i]};
  };
  CHECK(shortest_flattened_within(path, chosen, 0.1, flatten) == 3);
  // Candidates 2, 3, 4 (prediction within D, a cut, shorter than the chosen's): 2 flattenings.
  CHECK(tried == std::vector<int>{3, 2});
  CHECK(path[3].flattened_distortion == 0.099);
  CHECK(path[3].flattened_seam == 7.5);
  CHECK(path[2].flattened_distortion == 0.105);
  CHECK(std::isnan(path[0].flattened_distortion));  // predicted above D: never flattened
  CHECK(std::isnan(path[1].flattened_distortion));  // no cut
  CHECK(std::isnan(path[4].flattened_distortion));

  // The output's seam decides between the flattenings that meet D: stage 3's cuts to disks make
  // it longer than the chosen stage's.
  for (AlphaStage& st : path) st.flattened_distortion = st.flattened_seam = NAN;
  path[chosen].flattened_distortion = 0.090;
  path[chosen].flattened_seam = 9.5;
  extra[3] = 3.0;
  tried.clear();
  CHECK(shortest_flattened_within(path, chosen, 0.1, flatten) == chosen);
  CHECK(tried == std::vector<int>{3, 2});

  // The chosen stage meets D and nothing shorter can: kept, nothing flattened.
  std::vector<AlphaStage> alone = {stage_of(4.0, 0.15), stage_of(6.0, 0.09)};
  alone[1].flattened_distortion = 0.095;
  alone[1].flattened_seam = 6.5;
  tried.clear();
  CHECK(shortest_flattened_within(alone, 1, 0.1, flatten) == 1);
  CHECK(tried.empty());

  // The chosen stage misses D: longer seams are candidates too; none meets, so the least
  // distorted flattening is kept.
  std::vector<AlphaStage> miss = {stage_of(6.0, 0.095), stage_of(7.0, 0.097), stage_of(8.0, 0.092)};
  miss[1].flattened_distortion = 0.112;
  miss[1].flattened_seam = 7.5;
  const std::vector<double> miss_flat = {0.104, 0.112, 0.103};
  tried.clear();
  CHECK(shortest_flattened_within(miss, 1, 0.1, [&](int k) {
          tried.push_back(k);
          return StageFlattening{miss_flat[static_cast<size_t>(k)], 8.5};
        }) == 2);
  CHECK(tried == std::vector<int>{2});  // the longest candidate misses: so would the shorter
  // Unmeasured chosen stage: refused.
  std::vector<AlphaStage> unmeasured = {stage_of(6.0, 0.09)};
  CHECK_THROWS(shortest_flattened_within(unmeasured, 0, 0.1, flatten));
}

namespace {
// The N-region flow on spot (Hencky, normals:6), small budgets.
struct SpotSearch {
  TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  CutFlowOptions options;
  DistortionTargetOptions target;
  SpotSearch() {
    options.energy = DistortionEnergy::Hencky;
    options.max_iterations = 25;
    target.stage_iterations = 10;
    target.max_stages = 5;
  }
  DistortionTargetResult run(std::unique_ptr<MultiRegionFlow>& flow) {
    return cut_to_distortion_target(tm, initial_multi_level_set(tm, "normals:6"), options, target,
                                    flow);
  }
};
}  // namespace

TEST_CASE("distortion target: the shortest seams of the stages that meet D, and a bracket") {
  SpotSearch s;
  // Between the stages' predictions, so that the search has to bracket α.
  s.target.max_distortion = 0.12;
  std::unique_ptr<MultiRegionFlow> flow;
  const DistortionTargetResult r = s.run(flow);
  REQUIRE(flow);
  REQUIRE(!r.path.empty());
  REQUIRE(r.chosen >= 0);
  CHECK(r.path[0].alpha == doctest::Approx(default_length_weight(DistortionEnergy::Hencky)));
  CHECK(r.final_alpha == r.path[r.chosen].alpha);
  CHECK(flow->options().length_weight == r.final_alpha);
  REQUIRE(r.stage_phi.size() == r.path.size());
  // Any stage can be rebuilt from its level set: the first stage's prediction again.
  std::unique_ptr<MultiRegionFlow> first;
  restore_stage(s.tm, s.options, r, 0, first);
  CHECK(first->options().length_weight == r.path[0].alpha);
  CHECK(predicted_mean_abs_log_area(first->yamabe().u, first->cut().tm, first->yamabe().faces) ==
        doctest::Approx(r.path[0].predicted_distortion).epsilon(0.02));
  // The returned flow is the chosen state: its own prediction and seam length.
  const double predicted =
      predicted_mean_abs_log_area(flow->yamabe().u, flow->cut().tm, flow->yamabe().faces);
  CHECK(predicted == doctest::Approx(r.path[r.chosen].predicted_distortion).epsilon(0.02));
  CHECK(flow->history().back().cut_length_normalized ==
        doctest::Approx(r.path[r.chosen].cut_length_normalized).epsilon(0.02));
  bool any_meets = false, any_fails = false;
  for (const AlphaStage& st : r.path) {
    CHECK(st.meets == (st.predicted_distortion <= 0.12));
    any_meets |= st.meets;
    any_fails |= !st.meets;
  }
  CHECK(r.reached == any_meets);
  if (any_meets) {
    CHECK(r.path[r.chosen].meets);
    for (const AlphaStage& st : r.path)
      if (st.meets) CHECK(r.path[r.chosen].cut_length_normalized <= st.cut_length_normalized);
  }
  // Larger α, shorter seams: among the stages, the largest α that met D is below the smallest
  // that did not (the search brackets the target from both sides).
  if (any_meets && any_fails) {
    double meet = 0, fail = 1e300;
    for (const AlphaStage& st : r.path)
      if (st.meets)
        meet = std::max(meet, st.alpha);
      else
        fail = std::min(fail, st.alpha);
    CHECK(meet < fail);
  }
}

TEST_CASE("distortion target: an unreachable D returns the least distorted stage, not reached") {
  SpotSearch s;
  s.target.max_distortion = 1e-6;
  s.target.max_stages = 3;
  std::unique_ptr<MultiRegionFlow> flow;
  const DistortionTargetResult r = s.run(flow);
  CHECK_FALSE(r.reached);
  REQUIRE(r.path.size() >= 2);
  REQUIRE(r.path.size() <= 3);
  // Never met: α only falls (longer seams, less distortion); the search ends early only when
  // the last fall improved the prediction by less than 2%.
  for (size_t k = 1; k < r.path.size(); ++k) CHECK(r.path[k].alpha < r.path[k - 1].alpha);
  if (r.path.size() == 2)
    CHECK(r.path[1].predicted_distortion > 0.98 * r.path[0].predicted_distortion);
  for (const AlphaStage& st : r.path)
    CHECK(r.path[r.chosen].predicted_distortion <= st.predicted_distortion);
}

TEST_CASE("distortion target: bad settings are refused") {
  SpotSearch s;
  std::unique_ptr<MultiRegionFlow> flow;
  s.target.max_distortion = 0;
  CHECK_THROWS_AS(s.run(flow), InvalidInputError);
  s.target.max_distortion = 0.1;
  s.target.growth = 1.0;
  CHECK_THROWS_AS(s.run(flow), InvalidInputError);
}

TEST_CASE("api: max_distortion searches the weight, checks the flattening, excludes --length") {
  Options o;
  o.max_distortion = 0.1;
  o.length_weight = 0.01;
  CHECK_THROWS_AS(validate(o), ArgumentError);
  o.length_weight.reset();
  o.max_distortion = 0.0;
  CHECK_THROWS_AS(validate(o), ArgumentError);

  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  o.max_distortion = 0.2;
  o.init = "normals:6";
  o.energy = "hencky";
  o.max_iterations = 15;
  const Result r = cut(tm.V, tm.F, o);
  REQUIRE(r.flattening);
  REQUIRE(r.options.length_weight);  // the weight found
  CHECK(*r.options.length_weight > 0);
  CHECK(!r.distortion_target_json.empty());
  const std::string report = report_json(r);
  CHECK(report.find("\"distortion_target\"") != std::string::npos);
  CHECK(report.find("\"final_alpha\"") != std::string::npos);
  const double flattened = r.flattening->metrics.area_distortion_mean_abs_log;
  // Reached, or the closest result with a warning saying so.
  bool warned = false;
  for (const auto& w : r.warnings) warned |= w.find("max_distortion") != std::string::npos;
  CHECK(warned == (flattened > 0.2));
  CHECK((r.status == "warning") == !r.warnings.empty());
}

TEST_CASE("api: max_distortion needs the flow (not with flatten, Options::flow false)") {
  Options o;
  o.flow = false;
  o.max_distortion = 0.1;
  CHECK_THROWS_AS(validate(o), ArgumentError);
  o.max_distortion.reset();
  CHECK_NOTHROW(validate(o));  // no default target without the flow
}

TEST_CASE("api: the default run searches the weight for D = 0.1, a length weight is one flow" *
          doctest::test_suite("slow")) {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  Options o;
  CHECK(o.init == "normals:8");
  CHECK(o.energy == "hencky");
  CHECK(!o.max_distortion);  // unset: the default target applies
  CHECK(effective_max_distortion(o) == kDefaultMaxDistortion);
  o.max_iterations = 5;
  const Result r = cut(tm.V, tm.F, o);  // the defaults but the iteration budget
  REQUIRE(r.options.max_distortion);
  CHECK(*r.options.max_distortion == kDefaultMaxDistortion);
  CHECK(!r.distortion_target_json.empty());
  CHECK(report_json(r).find("\"distortion_target\"") != std::string::npos);
  CHECK(r.iterations.size() > 6u);  // several stages
  // An explicit length weight: one flow at that weight and no target (not a clash).
  o.length_weight = 0.05;
  CHECK_NOTHROW(validate(o));
  CHECK(!effective_max_distortion(o));
  const Result fixed = cut(tm.V, tm.F, o);
  CHECK(!fixed.options.max_distortion);
  CHECK(fixed.distortion_target_json.empty());
  CHECK(fixed.iterations.size() <= 6u);
  CHECK(*fixed.options.length_weight == 0.05);
  // Both explicit: refused.
  o.max_distortion = 0.1;
  CHECK_THROWS_AS(validate(o), ArgumentError);
  // No default target where it cannot apply.
  Options other;
  other.max_iterations = 0;
  CHECK(!effective_max_distortion(other));
  other = Options();
  other.length_schedule = "1:0.1";
  CHECK(!effective_max_distortion(other));
  other = Options();
  other.flow = false;
  CHECK(!effective_max_distortion(other));
}
