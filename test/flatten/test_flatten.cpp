#include <doctest/doctest.h>

#include "support/mesh_generators.h"
#include "support/test_paths.h"
#include "support/xml_check.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/cut_to_disk.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/split_patches.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"
#include "cutflow/levelset/multi_level_set.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/solve/yamabe.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace cutflow;

namespace {

CutMesh plane_cut(const TriangleMesh& tm, const Eigen::Vector3d& normal, double offset) {
  const Eigen::VectorXd phi = (tm.V * normal).array() - offset;
  return extract_cut_mesh(tm, phi);
}

Eigen::MatrixXd chart_corner_uv(const Chart& c) {
  Eigen::MatrixXd uv(3 * c.disk.num_faces(), 2);
  for (int f = 0; f < c.disk.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) uv.row(3 * f + k) = c.uv.row(c.disk.F(f, k));
  return uv;
}

double loop_length_3d(const Chart& c) {
  double l = 0;
  const size_t n = c.boundary.size();
  for (size_t i = 0; i < n; ++i)
    l += (c.disk.V.row(c.boundary[i]) - c.disk.V.row(c.boundary[(i + 1) % n])).norm();
  return l;
}

double loop_length_uv(const Chart& c) {
  double l = 0;
  const size_t n = c.boundary.size();
  for (size_t i = 0; i < n; ++i)
    l += (c.uv.row(c.boundary[i]) - c.uv.row(c.boundary[(i + 1) % n])).norm();
  return l;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int count_substr(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("flatten: topology helpers and cut_to_disk on closed and bounded surfaces") {
  SUBCASE("a flat disk is already a disk") {
    const TriangleMesh d = test::flat_disk(4);
    CHECK(euler_characteristic(d) == 1);
    CHECK(boundary_loops(d).size() == 1);
    const DiskCutResult r = cut_to_disk(d);
    CHECK(r.was_disk);
    CHECK(r.extra_cut_length == 0);
  }
  SUBCASE("closed torus: genus 1, cut into a disk along two generator loops") {
    const TriangleMesh t = test::torus(1.0, 0.4, 32, 16);
    const DiskCutResult r = cut_to_disk(t);
    CHECK(r.genus_before == 1);
    CHECK(r.boundary_loops_before == 0);
    CHECK(euler_characteristic(r.disk) == 1);
    CHECK(boundary_loops(r.disk).size() == 1);
    // The shortest generators are a meridian (2π·0.4 ≈ 2.51) and a roughly inner equator
    // (2π·0.6 ≈ 3.77); a cut graph much longer than their sum would mean the greedy choice failed.
    CHECK(r.extra_cut_length < 1.2 * (2 * M_PI * 0.4 + 2 * M_PI * 0.6));
  }
  SUBCASE("closed sphere: slit along a path") {
    const DiskCutResult r = cut_to_disk(test::icosphere(2));
    CHECK(euler_characteristic(r.disk) == 1);
    CHECK(boundary_loops(r.disk).size() == 1);
    CHECK_THROWS_AS(cut_to_disk(test::icosphere(1), DiskCutOptions{false}), TopologyError);
  }
  SUBCASE("closed sphere whose every vertex neighbours the first: the slit gets two legs") {
    // A one-edge slit leaves two boundary edges on the same two vertices, which reads as a
    // sphere again (peterbilt_truck's fan-triangulated closed panels): a tetrahedron, and a
    // closed fan of 6 rim vertices around vertex 0 capped from one rim vertex.
    TriangleMesh tet;
    tet.V.resize(4, 3);
    tet.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
    tet.F.resize(4, 3);
    tet.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
    TriangleMesh fan;
    const int n = 6;
    fan.V.resize(n + 1, 3);
    fan.V.row(0) << 0, 0, 1;
    for (int i = 0; i < n; ++i)
      fan.V.row(i + 1) << std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0;
    fan.F.resize(2 * n - 2, 3);
    for (int i = 0; i < n; ++i) fan.F.row(i) << 0, 1 + i, 1 + (i + 1) % n;
    for (int i = 1; i + 1 < n; ++i) fan.F.row(n + i - 1) << 1, 2 + i, 1 + i;  // the cap
    for (const TriangleMesh* m : {&tet, &fan}) {
      REQUIRE(euler_characteristic(*m) == 2);
      REQUIRE(boundary_loops(*m).empty());
      const DiskCutResult r = cut_to_disk(*m);
      CHECK(r.cut_edges.size() >= 2);
      CHECK(euler_characteristic(r.disk) == 1);
      CHECK(boundary_loops(r.disk).size() == 1);
    }
  }
  SUBCASE("open cylinder: two loops joined by one path") {
    const TriangleMesh c = test::open_cylinder(2.0, 24, 8);
    const DiskCutResult r = cut_to_disk(c);
    CHECK(r.boundary_loops_before == 2);
    CHECK(euler_characteristic(r.disk) == 1);
    CHECK(boundary_loops(r.disk).size() == 1);
    // The shortest path between the rims is the height 2 (a straight vertical line of edges,
    // if the mesh has them; a zig-zag is at most ≈ 2·√2).
    CHECK(r.extra_cut_length >= 2.0 - 1e-9);
    CHECK(r.extra_cut_length < 2.0 * std::sqrt(2.0) + 1e-9);
  }
}

TEST_CASE("flatten: skipped patches are named in a warning, their faces left without UVs") {
  const CutMesh cut = plane_cut(test::flat_disk(8), Eigen::Vector3d(1, 0.3, 0), 0.1);
  CHECK(skipped_patches_warning(flatten_cut(cut)).empty());
  FlattenOptions fo;
  fo.min_patch_faces = 1 << 20;  // every patch is "too small"
  const FlattenResult r = flatten_cut(cut, fo);
  CHECK(r.charts.empty());
  CHECK(r.skipped_patches == 2);
  const std::string w = skipped_patches_warning(r);
  CAPTURE(w);
  CHECK(w.rfind("2 patches not flattened (their faces have no UVs", 0) == 0);
  CHECK(count_substr(w, "skipped: too small") == 2);
}

TEST_CASE("flatten: a flat disk flattens isometrically") {
  const TriangleMesh d = test::flat_disk(8);
  const FlattenDiskResult r = flatten_disk(d);
  Eigen::MatrixXd uv(3 * d.num_faces(), 2);
  for (int f = 0; f < d.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) uv.row(3 * f + k) = r.uv.row(d.F(f, k));
  const DistortionMetrics m = distortion_metrics(d, uv);
  CAPTURE(m.quasi_conformal_max);
  CAPTURE(m.area_distortion_max_abs_log);
  // K = 0 and Θ = π on the rim give u = 0 and the rim's own turning angles: the polygon is the
  // rim itself, and the cotan Laplacian reproduces linear functions exactly. Only rounding is left.
  CHECK(r.u.cwiseAbs().maxCoeff() < 1e-12);
  CHECK(r.closure_error < 1e-9);
  CHECK(m.flipped_triangles == 0);
  CHECK(m.area_distortion_max_abs_log < 1e-6);
  CHECK(m.quasi_conformal_max - 1 < 1e-6);
  CHECK(std::abs(m.symmetric_dirichlet_mean - 4) < 1e-6);

  SUBCASE("and through flatten_cut, cut by a line into two flat patches") {
    const CutMesh cut = plane_cut(d, Eigen::Vector3d(1, 0.3, 0), 0.1);
    const FlattenResult fr = flatten_cut(cut);
    REQUIRE(fr.charts.size() == 2);
    CHECK(fr.metrics.flipped_triangles == 0);
    CHECK(fr.metrics.area_distortion_max_abs_log < 1e-6);  // as above: exact up to rounding
    CHECK(fr.metrics.quasi_conformal_max - 1 < 1e-6);
    CHECK(fr.extra_cut_length == 0);
    CHECK(std::abs(fr.metrics.area_2d - fr.metrics.area_3d) < 1e-9);
  }
}

TEST_CASE("flatten: hemisphere keeps its rim length and its area distortion is 2u") {
  const TriangleMesh sphere = test::icosphere(4);  // 2562 vertices
  const CutMesh cut = plane_cut(sphere, Eigen::Vector3d(0, 0, 1), 0.0);
  const FlattenResult fr = flatten_cut(cut);
  REQUIRE(fr.charts.size() == 2);
  CHECK(fr.metrics.flipped_triangles == 0);
  CHECK(fr.extra_cut_length == 0);
  CHECK(fr.fallbacks == 0);

  // u from the cut-mesh Yamabe solve (parent pointwise curvature), for comparison.
  const Eigen::VectorXd K =
      (face_gaussian_curvature(sphere).array() / face_areas(sphere).array()).matrix();
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, K, solver);

  for (const Chart& c : fr.charts) {
    CAPTURE(c.side);
    CHECK(c.topology.was_disk);
    CHECK(c.flipped_triangles == 0);
    // u = 0 on the rim keeps its length; only the closure adjustment changes it, by O(h²).
    const double l3 = loop_length_3d(c), l2 = loop_length_uv(c);
    CAPTURE(l3);
    CAPTURE(l2);
    CHECK(std::abs(l2 - l3) / l3 < 1e-3);

    const Eigen::VectorXd logr = face_log_area_ratios(c.disk, chart_corner_uv(c));
    const Eigen::VectorXd A = face_areas(c.disk);
    double w = 0, diff = 0, mag = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int f = 0; f < c.disk.num_faces(); ++f) {
      double two_u = 0;
      for (int k = 0; k < 3; ++k) two_u += 2.0 / 3.0 * y.u[c.vertex_to_cut[c.disk.F(f, k)]];
      w += A[f];
      diff += A[f] * std::abs(logr[f] - two_u);
      mag += A[f] * std::abs(two_u);
      sx += A[f] * two_u, sy += A[f] * logr[f];
      sxx += A[f] * two_u * two_u, syy += A[f] * logr[f] * logr[f], sxy += A[f] * two_u * logr[f];
    }
    const double corr = (sxy / w - sx * sy / (w * w)) /
                        std::sqrt((sxx / w - sx * sx / (w * w)) * (syy / w - sy * sy / (w * w)));
    const double rel = diff / mag;
    CAPTURE(rel);
    CAPTURE(corr);
    MESSAGE("hemisphere side " << c.side << ": rim " << l3 << " → " << l2
                               << ", mean |log(A2/A3) − 2u| / mean|2u| = " << rel
                               << ", correlation " << corr << ", quasi-conformal mean "
                               << c.metrics.quasi_conformal_mean << " max "
                               << c.metrics.quasi_conformal_max);
    // The harmonic extension of the conformal boundary is conformal up to discretisation, so the
    // area factor is e^{2u}; 2u spans [−1.39, 0] here and the per-face error is O(h) from piecewise
    // linear u and angle noise of the icosphere (measured 0.15% at 2562 vertices; 1% bound).
    CHECK(rel < 0.01);
    CHECK(corr > 0.99);
    CHECK(c.metrics.quasi_conformal_mean < 1.05);  // near conformal: 5% mean anisotropy at most
  }
}

TEST_CASE("flatten: icosphere halves and a torus cut by planes have no flipped triangles") {
  SUBCASE("icosphere, oblique plane") {
    const CutMesh cut =
        plane_cut(test::icosphere(3), Eigen::Vector3d(0.3, -0.2, 1).normalized(), 0.25);
    const FlattenResult fr = flatten_cut(cut);
    CHECK(fr.charts.size() == 2);
    CHECK(fr.metrics.flipped_triangles == 0);
    CHECK(fr.corner_uv.allFinite());
  }
  SUBCASE("torus cut by z = 0.1: two annuli, each cut to a disk") {
    const CutMesh cut = plane_cut(test::torus(1.0, 0.4, 48, 24), Eigen::Vector3d(0, 0, 1), 0.1);
    const FlattenResult fr = flatten_cut(cut);
    REQUIRE(fr.charts.size() == 2);
    for (const Chart& c : fr.charts) {
      CHECK(c.topology.euler_characteristic_before == 0);
      CHECK(c.topology.boundary_loops_before == 2);
      CHECK(euler_characteristic(c.disk) == 1);
      CHECK(boundary_loops(c.disk).size() == 1);
      CHECK(c.flipped_triangles == 0);
    }
    CHECK(fr.extra_cut_length > 0);
    CHECK(fr.metrics.flipped_triangles == 0);
    MESSAGE("torus z=0.1: extra cut " << fr.extra_cut_length << ", area |log| mean "
                                      << fr.metrics.area_distortion_mean_abs_log << ", qc mean "
                                      << fr.metrics.quasi_conformal_mean << ", fallbacks "
                                      << fr.fallbacks);
  }
  SUBCASE("torus cut by x = 1.2: a cap and a punctured torus (genus 1)") {
    const CutMesh cut = plane_cut(test::torus(1.0, 0.4, 48, 24), Eigen::Vector3d(1, 0, 0), 1.2);
    const FlattenResult fr = flatten_cut(cut);
    REQUIRE(fr.charts.size() == 2);
    int genus_one = 0;
    for (const Chart& c : fr.charts) {
      genus_one += c.topology.genus_before == 1;
      CHECK(euler_characteristic(c.disk) == 1);
      CHECK(boundary_loops(c.disk).size() == 1);
      CHECK(c.flipped_triangles == 0);
    }
    CHECK(genus_one == 1);
    CHECK(fr.metrics.flipped_triangles == 0);
    MESSAGE("torus x=1.2: extra cut " << fr.extra_cut_length << ", area |log| mean "
                                      << fr.metrics.area_distortion_mean_abs_log << ", qc mean "
                                      << fr.metrics.quasi_conformal_mean << ", fallbacks "
                                      << fr.fallbacks);
  }
}

TEST_CASE("flatten: layout separates charts and split_patches keeps maps") {
  const CutMesh cut = plane_cut(test::icosphere(3), Eigen::Vector3d(0, 0, 1), 0.2);
  const std::vector<Patch> patches = split_patches(cut);
  REQUIRE(patches.size() == 2);
  for (const Patch& p : patches)
    for (int f = 0; f < p.tm.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) {
        CHECK(cut.face_side[p.face_to_cut[f]] == p.side);
        CHECK(p.vertex_to_cut[p.tm.F(f, k)] == cut.tm.F(p.face_to_cut[f], k));
      }
  const FlattenResult fr = flatten_cut(cut);
  REQUIRE(fr.charts.size() == 2);
  // Bounding boxes of the laid-out charts must not overlap (the shelf packer leaves a gutter).
  Eigen::Vector2d lo[2], hi[2];
  for (int c = 0; c < 2; ++c) {
    lo[c] = fr.charts[c].uv.colwise().minCoeff().transpose();
    hi[c] = fr.charts[c].uv.colwise().maxCoeff().transpose();
  }
  const bool separated = hi[0].x() < lo[1].x() || hi[1].x() < lo[0].x() || hi[0].y() < lo[1].y() ||
                         hi[1].y() < lo[0].y();
  CHECK(separated);
}

TEST_CASE("flatten: offset polygon of a square") {
  Eigen::MatrixX2d sq(4, 2);
  sq << 0, 0, 1, 0, 1, 1, 0, 1;
  const Eigen::MatrixX2d o = offset_polygon(sq, 0.1);
  REQUIRE(o.rows() == 4);  // right-angle miters are shorter than the 4d limit: no bevels
  CHECK(o(0, 0) == doctest::Approx(-0.1));
  CHECK(o(0, 1) == doctest::Approx(-0.1));
  CHECK(o(2, 0) == doctest::Approx(1.1));
  CHECK(o(2, 1) == doctest::Approx(1.1));
}

TEST_CASE("flatten: OBJ and SVG outputs") {
  const CutMesh cut = plane_cut(test::torus(1.0, 0.4, 32, 16), Eigen::Vector3d(0, 0, 1), 0.1);
  const FlattenResult fr = flatten_cut(cut);
  const std::string dir =
      (std::filesystem::temp_directory_path() / "cutflow_test_flatten").string();
  PatternSvgOptions o;
  o.seam_allowance = 5;
  write_flatten_outputs(dir, fr, cut.tm, o);
  const std::string svg = read_text(dir + "/pattern.svg");
  // Well-formed XML, checked by a real parser.
  CHECK(cutflow::test::xml_error(dir + "/pattern.svg") == "");
  // One closed outline and one allowance per chart.
  CHECK(count_substr(svg, "class=\"outline\"") == static_cast<int>(fr.charts.size()));
  CHECK(count_substr(svg, "class=\"allowance\"") == static_cast<int>(fr.charts.size()));
  CHECK(count_substr(svg, " Z\"") == 2 * static_cast<int>(fr.charts.size()));
  // Seams: each label appears on both panels. Two annuli glued along two circles plus one extra
  // cut per annulus give at least 4 seams.
  const std::vector<SeamLabel> seams = pattern_seams(fr);
  CHECK(seams.size() >= 4);
  for (const SeamLabel& s : seams)
    CHECK(count_substr(svg, ">" + s.label + "<") >= 2);  // repeated on long seams
  // Seam lengths add up to the cut plus the extra cuts (each seam counted once).
  double total = 0;
  for (const SeamLabel& s : seams) total += s.length;
  CHECK(total == doctest::Approx(fr.metrics.seam_length).epsilon(1e-9));

  const std::string obj = read_text(dir + "/pattern.obj");
  CHECK(count_substr(obj, "\nvt ") == 3 * cut.tm.num_faces());
  CHECK(count_substr(obj, "\ng chart_") == static_cast<int>(fr.charts.size()));
  CHECK(count_substr(obj, "\nf ") == cut.tm.num_faces());
  CHECK(read_text(dir + "/flatten_report.json").find("\"flipped_triangles\"") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("flatten: polygon_is_simple") {
  Eigen::MatrixX2d sq(4, 2), bow(4, 2), fold(4, 2), touch(6, 2);
  sq << 0, 0, 1, 0, 1, 1, 0, 1;
  bow << 0, 0, 1, 1, 1, 0, 0, 1;                 // bow tie: edges 0 and 2 cross
  fold << 0, 0, 2, 0, 1, 0, 1, 1;                // edge 1 folds back onto edge 0
  touch << 0, 0, 2, 0, 2, 2, 1, 0, 0, 2, -1, 1;  // vertex 3 touches edge 0
  CHECK(polygon_is_simple(sq));
  CHECK_FALSE(polygon_is_simple(bow));
  CHECK_FALSE(polygon_is_simple(fold));
  CHECK_FALSE(polygon_is_simple(touch));
  // A keyhole: a square ring cut open along y = 2, the slit's sides at 2 -/+ e. Closed to
  // rounding (e = 1e-15, as a flat annulus's isometric map gives) the exact test alone passes it,
  // but a UV file welds it shut: not simple. Open (e = 1e-3): simple.
  for (const double e : {1e-15, 1e-3}) {
    Eigen::MatrixX2d key(12, 2);
    key << 0, 2 - e, 0, 0, 4, 0, 4, 4, 0, 4, 0, 2 + e, 1, 2 + e, 1, 3, 3, 3, 3, 1, 1, 1, 1, 2 - e;
    CAPTURE(e);
    CHECK(polygon_is_simple(key) == (e > 1e-6));
  }
}

TEST_CASE("flatten: degenerate faces count as flipped only if they had an orientation") {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), m(0.5, 0, 0);
  const Eigen::Vector2d ua(0, 0), ub(1, 0), uc(0, 1), um(0.5, 0);
  CHECK_FALSE(face_is_flipped(a, b, c, ua, ub, uc));
  CHECK(face_is_flipped(a, b, c, ua, uc, ub));        // reversed
  CHECK(face_is_flipped(a, b, c, ua, ub, um));        // collapsed
  CHECK_FALSE(face_is_flipped(a, b, m, ua, ub, um));  // degenerate in 3D and in UV
  CHECK(face_is_flipped(a, b, m, ua, uc, ub));        // degenerate in 3D but inverted in UV
}

namespace {

// One seam (a pair of charts): its 3D length and the 2D length of each of its two copies.
struct SeamTotals {
  double l3 = 0, l2[2] = {0, 0};
};

// Per pair of charts (a ≤ b), the seam's 3D length and the 2D length of each of its two copies.
// Every chart boundary edge, as a cut-mesh vertex pair, must occur exactly twice.
std::map<std::pair<int, int>, SeamTotals> seam_totals(const FlattenResult& fr,
                                                      const TriangleMesh& cut_tm, int* unmatched) {
  struct Copy {
    int chart;
    double l2;
  };
  std::map<std::pair<int, int>, std::vector<Copy>> edges;
  for (size_t c = 0; c < fr.charts.size(); ++c) {
    const Chart& ch = fr.charts[c];
    const size_t n = ch.boundary.size();
    for (size_t i = 0; i < n; ++i) {
      const int p = ch.boundary[i], q = ch.boundary[(i + 1) % n];
      const int a = ch.vertex_to_cut[p], b = ch.vertex_to_cut[q];
      edges[{std::min(a, b), std::max(a, b)}].push_back(
          {static_cast<int>(c), (ch.uv.row(p) - ch.uv.row(q)).norm()});
    }
  }
  std::map<std::pair<int, int>, SeamTotals> seams;
  *unmatched = 0;
  for (const auto& [e, copies] : edges) {
    if (copies.size() != 2) {
      ++*unmatched;
      continue;
    }
    const int lo = copies[0].chart <= copies[1].chart ? 0 : 1;
    SeamTotals& s = seams[{copies[lo].chart, copies[1 - lo].chart}];
    s.l3 += (cut_tm.V.row(e.first) - cut_tm.V.row(e.second)).norm();
    s.l2[0] += copies[lo].l2;
    s.l2[1] += copies[1 - lo].l2;
  }
  return seams;
}

}  // namespace

// Issue 6 on real meshes: the multi-region flow from normals:8, 30 iterations, then flatten_cut().
// Runtime ≈ 12 s for all eight in a Release build on 2 cores (feline_half, 20k faces, ≈ 6 s).
TEST_CASE(
    "flatten: real meshes after the multi-region flow have no flips, disk charts, matching seams" *
    doctest::test_suite("slow")) {
  const std::string dir = cutflow::test::shared_mesh_dir();
  const std::vector<std::pair<std::string, int>> meshes = {
      {"spot.obj", 30},    {"bob_torus.ply", 30},  {"fertility.off", 30},
      {"hand.off", 30},    {"sphere966.off", 30},  {"decimated_knight.off", 30},
      {"trefoil.obj", 30}, {"feline_half.obj", 30}};
  for (const auto& [name, iters] : meshes) {
    CAPTURE(name);
    const std::string path = dir + "/" + name;
    REQUIRE_MESSAGE(std::filesystem::exists(path), "missing test mesh " << path);
    const auto t0 = std::chrono::steady_clock::now();
    const TriangleMesh tm = to_triangle_mesh(load_mesh(path).mesh);
    CutFlowOptions o;
    o.max_iterations = iters;
    // The flow's default step settings. With them feline_half's cut has a 27-face split part
    // whose conformal boundary angles leave a gap of 12% of its perimeter; its closure used to
    // change a seam edge's length by 29% (BFF's length closure above a 0.25 rad turn) and now
    // turns the angles instead (flatten_disk.h, BoundaryClosure::Angles).
    MultiRegionFlow flow(tm, initial_multi_level_set(tm, "normals:8"), o);
    flow.run();
    CutMesh cut = as_cut_mesh(flow.cut());
    cut.tm = flow.cut_mesh_input_units();
    const FlattenResult fr = flatten_cut(cut);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    CHECK(fr.skipped_patches == 0);
    CHECK(fr.metrics.flipped_triangles == 0);
    CHECK(fr.metrics.faces == cut.tm.num_faces());
    for (const Chart& c : fr.charts) {
      CHECK(c.flipped_triangles == 0);
      CHECK(euler_characteristic(c.disk) == 1);
      CHECK(boundary_loops(c.disk).size() == 1);
      Eigen::MatrixX2d poly(c.boundary.size(), 2);
      for (size_t i = 0; i < c.boundary.size(); ++i)
        poly.row(static_cast<Eigen::Index>(i)) = c.uv.row(c.boundary[i]);
      CHECK(polygon_is_simple(poly));  // with no flips: the chart does not overlap itself
    }
    // Seams: u = 0 on the boundary keeps every boundary edge's length; the default closure turns
    // angles and keeps lengths exactly, and the circle fallback is the cyclic polygon of the same
    // lengths, so seams agree to rounding (measured ≤ 2e-12). 2% is the contract when a chart
    // falls back to BFF's length closure (ℓ̃ = ℓ(1 − T·λ), measured up to 14% on feline_half with
    // it, so this check does fail without the angle closure). Floor 1e-6·√A for tiny seams.
    int unmatched = 0;
    const auto seams = seam_totals(fr, cut.tm, &unmatched);
    CHECK(unmatched == 0);  // closed meshes: every chart boundary edge is a seam
    const double floor = 1e-6 * std::sqrt(fr.metrics.area_3d);
    double worst = 0;
    for (const auto& [charts, s] : seams) {
      CAPTURE(charts.first);
      CAPTURE(charts.second);
      CAPTURE(to_string(fr.charts[charts.first].method));
      CAPTURE(to_string(fr.charts[charts.second].method));
      CAPTURE(s.l3);
      for (int k = 0; k < 2; ++k) {
        const double rel = std::abs(s.l2[k] - s.l3) / std::max(s.l3, floor);
        worst = std::max(worst, rel);
        CHECK(rel < 0.02);
      }
    }
    MESSAGE(name << ": " << iters << " iters, " << fr.charts.size() << " charts, " << seams.size()
                 << " seams, " << fr.fallbacks << " fallbacks, harmonic flips "
                 << fr.harmonic_flipped_triangles << ", self-intersecting boundaries "
                 << fr.self_overlapping_boundaries << ", worst seam " << worst << ", area |log| "
                 << fr.metrics.area_distortion_mean_abs_log << ", " << secs << " s");
  }
}
