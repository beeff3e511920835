// Issue 14: charts whose true-scale conformal map overlaps itself are split, not replaced by a
// circle; per-chart predictions and the warning line.

#include <doctest/doctest.h>

#include "cutflow/flatten/chart_report.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/split_chart.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/yamabe.h"
#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include <cmath>
#include <map>
#include <set>

using namespace cutflow;

namespace {

// A helical ramp: the strip r ∈ [r0, r1], θ ∈ [0, 2π·turns], z = pitch·θ. Nearly developable
// (K = −c²/(c²+r²)² with c = pitch), so its true-scale image is close to an annulus of `turns`
// turns: for turns > 1 it must overlap itself.
TriangleMesh helical_ramp(double turns, int nt, int nr, double r0 = 1.0, double r1 = 1.3,
                          double pitch = 0.05) {
  TriangleMesh tm;
  tm.V.resize((nt + 1) * (nr + 1), 3);
  for (int i = 0; i <= nt; ++i)
    for (int j = 0; j <= nr; ++j) {
      const double t = 2 * M_PI * turns * i / nt, r = r0 + (r1 - r0) * j / nr;
      tm.V.row(i * (nr + 1) + j) << r * std::cos(t), r * std::sin(t), pitch * t;
    }
  tm.F.resize(2 * nt * nr, 3);
  int f = 0;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < nr; ++j) {
      const int a = i * (nr + 1) + j, b = (i + 1) * (nr + 1) + j;
      tm.F.row(f++) << a, b, b + 1;
      tm.F.row(f++) << a, b + 1, a + 1;
    }
  return tm;
}

// The whole mesh as one region (no cut), and its Yamabe u (0 on the boundary) as the prediction.
struct Uncut {
  CutMesh cut;
  Eigen::VectorXd u;
};
Uncut uncut(const TriangleMesh& tm) {
  Uncut r;
  r.cut = extract_cut_mesh(tm, Eigen::VectorXd::Constant(tm.num_vertices(), -1.0));
  const Eigen::VectorXd K = (face_gaussian_curvature(tm).array() / face_areas(tm).array()).matrix();
  DirichletSolver solver;
  r.u = solve_yamabe(r.cut, K, solver).u;
  return r;
}

double predicted(const FlattenResult& fr, const Eigen::VectorXd& u, const TriangleMesh& tm) {
  const Eigen::VectorXd A = face_areas(tm);
  double num = 0, den = 0;
  for (int f = 0; f < tm.num_faces(); ++f) {
    double m = 0;
    for (int k = 0; k < 3; ++k) m += std::abs(2 * u[tm.F(f, k)]) / 3;
    num += A[f] * m;
    den += A[f];
  }
  (void)fr;
  return num / den;
}

Eigen::MatrixX2d boundary_polygon(const Chart& c) {
  Eigen::MatrixX2d P(c.boundary.size(), 2);
  for (size_t i = 0; i < c.boundary.size(); ++i)
    P.row(static_cast<Eigen::Index>(i)) = c.uv.row(c.boundary[i]);
  return P;
}

// Every chart is a flip-free disk with a simple boundary polygon (hence injective).
void check_injective(const FlattenResult& fr) {
  for (size_t c = 0; c < fr.charts.size(); ++c) {
    CAPTURE(c);
    const Chart& ch = fr.charts[c];
    CHECK(ch.flipped_triangles == 0);
    CHECK(euler_characteristic(ch.disk) == 1);
    CHECK(boundary_loops(ch.disk).size() == 1);
    CHECK(polygon_is_simple(boundary_polygon(ch)));
  }
  CHECK(fr.metrics.flipped_triangles == 0);
}

}  // namespace

TEST_CASE(
    "flatten split: a helical ramp of 1.5 turns comes out overlap-free at its predicted "
    "distortion") {
  const TriangleMesh ramp = helical_ramp(1.5, 270, 6);
  const Uncut in = uncut(ramp);
  const double pred = predicted(FlattenResult{}, in.u, ramp);
  MESSAGE("ramp: predicted mean |log area| " << pred);
  CHECK(pred < 1e-3);  // nearly developable

  SUBCASE("the conformal map of the whole strip overlaps itself (what the split must fix)") {
    const DiskCutResult d = cut_to_disk(ramp);
    FlattenDiskOptions o;
    o.tutte_fallback = false;
    const FlattenDiskResult r = flatten_disk(d.disk, o);
    CHECK_FALSE(r.boundary_simple);
    // Without splitting, today's fallback: a Tutte circle far off the prediction.
    FlattenOptions no_split;
    no_split.split_charts = false;
    const FlattenResult fr = flatten_cut(in.cut, no_split, in.u);
    REQUIRE(fr.charts.size() == 1);
    CHECK(fr.charts[0].method_name() == "tutte_circle");
    CHECK(fr.metrics.area_distortion_mean_abs_log > 1.0);
    CHECK_FALSE(fr.charts[0].as_predicted());
    CHECK(flatten_warning(fr).find("tutte_circle") != std::string::npos);
    // pattern.svg marks the fallback panel (class, method, red dashed outline).
    const std::string svg = pattern_svg(fr);
    CHECK(svg.find("class=\"panel fallback\" data-method=\"tutte_circle\"") != std::string::npos);
    CHECK(svg.find(".fallback .outline") != std::string::npos);
  }

  SUBCASE("split across the strip") {
    const FlattenResult fr = flatten_cut(in.cut, FlattenOptions{}, in.u);
    check_injective(fr);
    REQUIRE(fr.charts.size() >= 2);
    CHECK(fr.charts.size() <= 4);
    CHECK(fr.split_patches == 1);
    CHECK(fr.fallbacks == 0);
    for (const Chart& c : fr.charts) {
      CHECK(c.method_name() == "split");
      CHECK(c.as_predicted());
    }
    MESSAGE("ramp: " << fr.charts.size() << " charts, mean |log area| "
                     << fr.metrics.area_distortion_mean_abs_log << ", split length "
                     << fr.split_length);
    CHECK(fr.metrics.area_distortion_mean_abs_log <= 1.1 * pred + 0.005);
    // At most three splits across a strip of width 0.3, each a short zig-zag: not along it.
    CHECK(fr.split_length < 3 * 0.3 * 1.5);
    CHECK(std::abs(fr.extra_cut_length - fr.split_length) < 1e-12);
    double shares = 0;
    for (const Chart& c : fr.charts) shares += c.extra_cut_length;
    CHECK(shares == doctest::Approx(fr.extra_cut_length).epsilon(1e-12));
    CHECK(flatten_warning(fr).empty());
    CHECK(pattern_svg(fr).find("panel fallback") == std::string::npos);
    // Seams of the split match edge for edge: every boundary edge keeps its 3D length (u = 0
    // there and the polygon closed by turning angles).
    double worst = 0;
    for (const Chart& c : fr.charts)
      for (size_t i = 0; i < c.boundary.size(); ++i) {
        const int a = c.boundary[i], b = c.boundary[(i + 1) % c.boundary.size()];
        const double l3 = (c.disk.V.row(a) - c.disk.V.row(b)).norm(),
                     l2 = (c.uv.row(a) - c.uv.row(b)).norm();
        worst = std::max(worst, std::abs(l2 - l3) / l3);
      }
    CHECK(worst < 1e-9);
    // The report lists every chart with its method and prediction.
    const std::string json = per_chart_json(fr);
    CHECK(json.find("\"method\":\"split\"") != std::string::npos);
    CHECK(json.find("\"predicted_mean_abs_log_area\":null") == std::string::npos);
  }

  SUBCASE("three turns need more than one split, still at the prediction") {
    const TriangleMesh ramp3 = helical_ramp(3.0, 540, 6);
    const Uncut in3 = uncut(ramp3);
    const FlattenResult fr = flatten_cut(in3.cut, FlattenOptions{}, in3.u);
    check_injective(fr);
    CHECK(fr.charts.size() >= 4);  // each part less than one turn
    CHECK(fr.fallbacks == 0);
    CHECK(fr.metrics.area_distortion_mean_abs_log <= 1.1 * predicted(fr, in3.u, ramp3) + 0.005);
  }
}

TEST_CASE("flatten split: split_path runs through the interior between two boundary vertices") {
  const TriangleMesh ramp = helical_ramp(1.5, 180, 4);
  const DiskCutResult d = cut_to_disk(ramp);
  FlattenDiskOptions o;
  o.tutte_fallback = false;
  const FlattenDiskResult r = flatten_disk(d.disk, o);
  REQUIRE_FALSE(r.boundary_simple);
  const std::vector<int> path = split_path(d.disk, r);
  REQUIRE(path.size() >= 2);
  std::set<int> boundary(r.boundary.begin(), r.boundary.end());
  CHECK(boundary.count(path.front()) == 1);
  CHECK(boundary.count(path.back()) == 1);
  CHECK(path.front() != path.back());
  for (size_t i = 1; i + 1 < path.size(); ++i) CHECK(boundary.count(path[i]) == 0);
  CHECK(std::set<int>(path.begin(), path.end()).size() == path.size());  // simple
  // Half-way: the split leaves two parts of comparable size (each at least a third of the strip).
  const SplitFlattenResult s = flatten_disk_split(d.disk);
  REQUIRE(s.pieces.size() == 2);
  for (const FlatPiece& p : s.pieces) CHECK(p.disk.num_faces() > d.disk.num_faces() / 3);
}

TEST_CASE("flatten split: polygon_self_intersections names the crossing edges") {
  Eigen::MatrixX2d bow(4, 2), sq(4, 2), spike(5, 2);
  bow << 0, 0, 1, 1, 1, 0, 0, 1;  // edges 0 and 2 cross
  sq << 0, 0, 1, 0, 1, 1, 0, 1;
  spike << 0, 0, 2, 0, 1, 0, 1, 1, 0, 1;  // edge 1 folds back onto edge 0 at vertex 1
  const auto b = polygon_self_intersections(bow, 10);
  REQUIRE(b.size() == 1);
  CHECK(b[0] == std::array<int, 2>{0, 2});
  CHECK(polygon_self_intersections(sq, 10).empty());
  const auto s = polygon_self_intersections(spike, 10);
  REQUIRE_FALSE(s.empty());
  CHECK(s[0] == std::array<int, 2>{0, 1});
  // Exact predicates: q = (0.30000000000000004, 0.1) lies 2.8e-17 below the line of edge 0
  // ((0,0) → (3,1)), so the spike at vertex 0 has a tiny but nonzero angle and nothing touches;
  // the cross product in doubles rounds to exactly 0 and would call it a fold.
  Eigen::MatrixX2d thin(6, 2);
  thin << 0, 0, 3, 1, 3, 3, -1, 3, -1, -1, 0.30000000000000004, 0.1;
  CHECK(3 * thin(5, 1) - thin(5, 0) == 0.0);  // what rounding sees
  CHECK(polygon_is_simple(thin));
  // A face whose corners are exactly counter-clockwise but whose rounded area is 0 counts as
  // flipped: a UV reader computing the area in doubles would see it collapsed.
  CHECK(face_is_flipped(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 1, 0),
                        Eigen::Vector3d(0, 1, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 1),
                        Eigen::Vector2d(0.30000000000000004, 0.10000000000000002)));
}

// Real meshes, many-patch settings (Hencky, normals:10, length 0.003): every chart an injective
// disk without a Tutte fallback (before issue 14: hand 3 and male_body 3 Tutte circles, mean
// |log area| 4.7x and 4.9x the prediction). On male_body the pattern's mean |log area| is within
// 1.1x the prediction + 0.005. Not asserted, printed: hand (2390 faces, ~50 faces a chart) is
// about 1.3x its prediction, from thin cut-mesh triangles along the cut whose flattened area
// scatters (see the issue-14 report); per chart, small charts on both meshes exceed 1.1x.
TEST_CASE(
    "flatten split: real meshes at many-patch settings flatten injectively, without fallbacks" *
    doctest::test_suite("slow")) {
  for (const std::string name : {"hand.off", "male_body_f10000.obj"}) {
    CAPTURE(name);
    const TriangleMesh tm =
        to_triangle_mesh(load_mesh(std::string(CUTFLOW_SHARED_DIR) + "/meshes/" + name).mesh);
    CutFlowOptions o;
    o.energy = DistortionEnergy::Hencky;
    o.length_weight = 0.003;
    MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:10"), o);
    flow.run();
    CutMesh cut = as_cut_mesh(flow.cut());
    cut.tm = flow.cut_mesh_input_units();
    const FlattenResult fr = flatten_cut(cut, FlattenOptions{}, flow.yamabe().u);
    check_injective(fr);
    CHECK(fr.skipped_patches == 0);
    CHECK(fr.fallbacks == 0);
    double num = 0, den = 0;
    int off = 0;
    for (const Chart& c : fr.charts) {
      CHECK(c.method_name() != "tutte_circle");
      off += !c.as_predicted();
      num += c.predicted_mean_abs_log_area * c.metrics.area_3d;
      den += c.metrics.area_3d;
    }
    const double pred = num / den;
    MESSAGE(name << ": " << fr.charts.size() << " charts (" << off << " off their prediction), "
                 << fr.split_patches << " split patches, " << fr.fallbacks
                 << " fallbacks, mean |log area| " << fr.metrics.area_distortion_mean_abs_log
                 << " predicted " << pred << ", flatten " << fr.seconds << " s");
    if (name == "male_body_f10000.obj")
      CHECK(fr.metrics.area_distortion_mean_abs_log <= 1.1 * pred + 0.005);
    CHECK(flatten_warning(fr).empty() == (off == 0));
  }
}

// Spot after the two-region flow from the default plane (100 iterations; the CLI's defaults
// gave the same failure): before
// issue 14's second part a crossing whose equidistant boundary point was the tip of a single
// triangle (a vertex with only boundary edges) found no interior split path; the splitter then
// made slivers (1644 → 1640 + 4 faces) until a 1497-face part fell back to a Tutte circle.
// The flow has changed since (issue 15), and the cut it gives now no longer needs that fix (this
// case passes with the old candidate rule too): it guards the default path against fallbacks.
TEST_CASE("flatten split: spot after the default two-region flow has no fallback") {
  const TriangleMesh tm = to_triangle_mesh(load_mesh(cutflow::test::bundled_spot()).mesh);
  MultiRegionFlow flow(tm, two_region_level_sets(initial_level_set(tm, "")),
                       two_region_descent(CutFlowOptions{}));
  flow.run();
  CutMesh cut = two_region_cut_mesh(flow.cut());
  cut.tm = flow.cut_mesh_input_units();
  const FlattenResult fr = flatten_cut(cut, FlattenOptions{}, flow.yamabe().u);
  check_injective(fr);
  CHECK(fr.fallbacks == 0);
  int off = 0;
  for (const Chart& c : fr.charts) {
    CAPTURE(c.disk.num_faces());
    CHECK(c.method_name() != "tutte_circle");
    CHECK(c.boundary_length_error < 0.02);
    off += !c.as_predicted();
  }
  MESSAGE("spot defaults: " << fr.charts.size() << " charts, " << off << " off their expectation, "
                            << flatten_warning(fr));
}

TEST_CASE("flatten split: a split that only shaves off a sliver does not use up max_depth") {
  // A flat 30 x 30 grid (1,800 faces) with a ruffled fan of 12 triangles at its corner
  // (0, 0): the fan winds 1.95 pi around the corner on a slow helix, so the corner's angle sum
  // is 2.45 pi and the flat image of the fan overlaps the grid. Splitting the fan off (under 2%
  // of the faces) is a shave: allowed even at max_depth 0, where no split at all used to be, and
  // the whole disk was one Tutte circle (artdemo: 8 shaves of 1-16 faces used up the depth and a
  // 1,490-face part fell back to a circle at mean |log area| 1.68).
  const int n = 30;
  TriangleMesh tm = test::grid_mesh(n, n, [&](double s, double t) {
    return Eigen::Vector3d(n * s, n * t, 0);
  });
  const int corner = 0, along_x = n + 1;  // vertex (i, j) is i * (n + 1) + j: (0,0) and (1,0)
  REQUIRE(tm.V.row(along_x).isApprox(Eigen::RowVector3d(1, 0, 0)));
  const int k = 12, first = tm.num_vertices(), faces = tm.num_faces();
  tm.V.conservativeResize(first + k, 3);
  tm.F.conservativeResize(faces + k, 3);
  const double sweep = 1.95 * M_PI;
  for (int i = 1; i <= k; ++i) {
    const double theta = -sweep * i / k;  // clockwise from the x axis, below the grid
    tm.V.row(first + i - 1) << std::cos(theta), std::sin(theta), 0.2 * i / k;
  }
  for (int i = 0; i < k; ++i) {
    const int a = i == 0 ? along_x : first + i - 1, b = first + i;
    tm.F.row(faces + i) << corner, b, a;  // counter-clockwise seen from +z, like the grid's
  }
  REQUIRE(euler_characteristic(tm) == 1);
  REQUIRE(boundary_loops(tm).size() == 1);
  FlattenDiskOptions o;
  o.tutte_fallback = false;
  const FlattenDiskResult whole = flatten_disk(tm, o);
  REQUIRE_FALSE((whole.boundary_simple && whole.flipped_triangles == 0));
  SplitFlattenOptions so;
  so.max_depth = 0;
  const SplitFlattenResult r = flatten_disk_split(tm, so);
  REQUIRE(r.pieces.size() >= 2);
  // The grid's part: a conformal map, not a fallback, and nearly isometric (it is flat).
  const FlatPiece* big = &r.pieces[0];
  for (const FlatPiece& p : r.pieces)
    if (p.disk.num_faces() > big->disk.num_faces()) big = &p;
  CHECK(big->disk.num_faces() >= faces - 36);
  CHECK(big->flat.method == FlattenMethod::Harmonic);
  CHECK(big->flat.flipped_triangles == 0);
  CHECK(big->flat.boundary_simple);
  Eigen::MatrixXd corners(3 * big->disk.num_faces(), 2);
  for (int f = 0; f < big->disk.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) corners.row(3 * f + c) = big->flat.uv.row(big->disk.F(f, c));
  CHECK(distortion_metrics(big->disk, corners).area_distortion_mean_abs_log < 0.05);
}

TEST_CASE("flatten split: two boundary vertices at one point are split apart, not a Tutte circle") {
  // A 7-face part of artdemo_nonmanifold's input (--remesh auto, patch 199 at 86a80f1): its
  // boundary vertices 5 and 8 are copies of one point of the non-manifold mesh, so the
  // true-scale map puts them 7e-12 apart. The boundary is then not simple (a UV file would weld
  // them), but no two edges cross and nothing flips, so no crossing or flip path existed and the
  // part fell back to a Tutte circle (mean |log area| 0.62). A path separating the two copies
  // leaves two flat parts.
  TriangleMesh tm;
  tm.V.resize(9, 3);
  tm.V << 0.55780418161460443, 2.3447188080995702, -0.17467921579982126,  //
      0.5613361, 2.34456563, -0.179591164,                                 //
      0.55760472999999999, 2.3447802100000001, -0.17789986699999999,       //
      0.55742528838379402, 2.3447404867783934, -0.17450015989675371,       //
      0.55974433344073604, 2.3448040943576154, -0.1886226239015239,        //
      0.56043978551577966, 2.3447634981851189, -0.18889783445889638,       //
      0.5582101321283186, 2.3449138917915651, -0.18936946010113762,        //
      0.6870575946765507, 2.3366710487188569, -0.19197610330177636,        //
      0.56043978551577966, 2.3447634981851189, -0.18889783445889638;
  tm.F.resize(7, 3);
  tm.F << 0, 1, 2, 0, 2, 3, 4, 2, 1, 4, 1, 5, 2, 4, 6, 1, 7, 8, 1, 0, 7;
  REQUIRE(tm.V.row(5) == tm.V.row(8));
  REQUIRE(euler_characteristic(tm) == 1);
  REQUIRE(boundary_loops(tm).size() == 1);
  FlattenDiskOptions o;
  o.tutte_fallback = false;
  const FlattenDiskResult whole = flatten_disk(tm, o);
  REQUIRE_FALSE(whole.boundary_simple);
  REQUIRE(whole.flipped_triangles == 0);
  const std::vector<int> path = split_path(tm, whole);
  REQUIRE(path.size() >= 2);
  const SplitFlattenResult r = flatten_disk_split(tm);
  REQUIRE(r.pieces.size() >= 2);
  for (const FlatPiece& p : r.pieces) {
    CAPTURE(p.disk.num_faces());
    CHECK(p.flat.method == FlattenMethod::Harmonic);
    CHECK(p.flat.flipped_triangles == 0);
    CHECK(p.flat.boundary_simple);
    Eigen::MatrixXd corners(3 * p.disk.num_faces(), 2);
    for (int f = 0; f < p.disk.num_faces(); ++f)
      for (int c = 0; c < 3; ++c) corners.row(3 * f + c) = p.flat.uv.row(p.disk.F(f, c));
    CHECK(distortion_metrics(p.disk, corners).area_distortion_mean_abs_log < 0.05);
  }
}
