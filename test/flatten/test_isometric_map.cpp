// Issue 14: `--map isometric`, the flip-free, overlap-free symmetric Dirichlet minimizer
// (isometric_map.h) and its seam-length mismatch.

#include <doctest/doctest.h>

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/flatten/chart_report.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/isometric_map.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "support/cli_runner.h"
#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <Eigen/Dense>
#include <cmath>

using namespace cutflow;

namespace {

// Boundary loop of a grid mesh (counter-clockwise in (t, z)).
std::vector<int> grid_boundary(int nt, int nz) {
  std::vector<int> b;
  for (int i = 0; i < nt; ++i) b.push_back(i * (nz + 1));
  for (int j = 0; j < nz; ++j) b.push_back(nt * (nz + 1) + j);
  for (int i = nt; i > 0; --i) b.push_back(i * (nz + 1) + nz);
  for (int j = nz; j > 0; --j) b.push_back(j);
  return b;
}

double mean_symmetric_dirichlet(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::MatrixXd c(3 * tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) c.row(3 * f + k) = uv.row(tm.F(f, k));
  return distortion_metrics(tm, c).symmetric_dirichlet_mean;
}

// Independent of polygon_is_simple(): every pair of non-adjacent boundary edges tested with
// exact constructions (O(n²)), adjacent edges for folding back (collinear and overlapping).
bool boundary_overlaps_exactly(const Eigen::MatrixX2d& uv, const std::vector<int>& loop) {
  using K = CGAL::Exact_predicates_exact_constructions_kernel;
  const int n = static_cast<int>(loop.size());
  std::vector<K::Point_2> p;
  for (int v : loop) p.emplace_back(uv(v, 0), uv(v, 1));
  for (int i = 0; i < n; ++i) {
    const K::Segment_2 si(p[i], p[(i + 1) % n]);
    const K::Segment_2 next(p[(i + 1) % n], p[(i + 2) % n]);
    const auto meet = CGAL::intersection(si, next);
    if (meet && !boost::get<K::Point_2>(&*meet)) return true;  // a shared segment: folded back
    for (int j = i + 2; j < n; ++j) {
      if ((j + 1) % n == i) continue;
      if (CGAL::do_intersect(si, K::Segment_2(p[j], p[(j + 1) % n]))) return true;
    }
  }
  return false;
}

CutMesh uncut(const TriangleMesh& tm) {
  return extract_cut_mesh(tm, Eigen::VectorXd::Constant(tm.num_vertices(), -1.0));
}

// A spherical cap of the unit sphere over the disk of radius `rho` (projected flat_disk).
TriangleMesh spherical_cap(double rho, int rings) {
  TriangleMesh tm = test::flat_disk(rings);
  for (int v = 0; v < tm.num_vertices(); ++v) {
    const double x = rho * tm.V(v, 0), y = rho * tm.V(v, 1);
    tm.V.row(v) << x, y, std::sqrt(1 - x * x - y * y);
  }
  return tm;
}

}  // namespace

TEST_CASE("isometric map: a rolled-up developable sheet reaches symmetric Dirichlet < 4.001") {
  const TriangleMesh sheet = test::rolled_sheet(90);
  const std::vector<int> loop = grid_boundary(90, 8);
  SUBCASE("from a strongly distorted injective start (a sheared, tapered rectangle)") {
    // Total arc length of the spiral: the flat sheet is its length × 1.5; start at 0.6× its
    // length, tapering from 1× to 1.5× its height.
    Eigen::MatrixX2d start(sheet.num_vertices(), 2);
    for (int i = 0; i <= 90; ++i)
      for (int j = 0; j <= 8; ++j) {
        const double t = i / 90.0, z = 1.5 * j / 8.0;
        start.row(i * 9 + j) << 0.6 * 20 * t, z * (1 + 0.5 * t);
      }
    REQUIRE(count_flipped_faces(sheet, start) == 0);
    REQUIRE_FALSE(boundary_overlaps_exactly(start, loop));
    const IsometricMapResult r = isometric_map(sheet, start, loop);
    MESSAGE("rolled sheet: symmetric Dirichlet " << r.energy_start << " -> " << r.energy << " in "
                                                 << r.iterations << " iterations " << r.note);
    CHECK(r.started);
    CHECK(r.energy_start > 4.5);
    CHECK(r.energy < 4.001);
    CHECK(r.energy >= 4.0 - 1e-12);  // the analytic minimum
    CHECK(mean_symmetric_dirichlet(sheet, r.uv) == doctest::Approx(r.energy).epsilon(1e-9));
    CHECK(count_flipped_faces(sheet, r.uv) == 0);
    CHECK_FALSE(boundary_overlaps_exactly(r.uv, loop));
  }
  SUBCASE("through flatten_cut with FlattenMap::Isometric") {
    FlattenOptions o;
    o.map = FlattenMap::Isometric;
    const FlattenResult fr = flatten_cut(uncut(sheet), o);
    REQUIRE(fr.charts.size() == 1);
    const Chart& c = fr.charts[0];
    CHECK(c.method_name() == "isometric");
    CHECK(c.isometric);
    CHECK(c.metrics.symmetric_dirichlet_mean < 4.001);
    CHECK(c.flipped_triangles == 0);
    CHECK(c.boundary_simple);
    CHECK_FALSE(boundary_overlaps_exactly(c.uv, c.boundary));
    CHECK(fr.seam_mismatch_max == 0);  // no seams
    CHECK(per_chart_json(fr).find("\"method\":\"isometric\"") != std::string::npos);
  }
}

TEST_CASE(
    "isometric map: on a spherical cap it lowers symmetric Dirichlet and area distortion against "
    "conformal") {
  const TriangleMesh cap = spherical_cap(0.9, 12);
  FlattenOptions conf, iso;
  iso.map = FlattenMap::Isometric;
  const FlattenResult fc = flatten_cut(uncut(cap), conf), fi = flatten_cut(uncut(cap), iso);
  REQUIRE(fc.charts.size() == 1);
  REQUIRE(fi.charts.size() == 1);
  const Chart& c = fi.charts[0];
  MESSAGE("cap: symmetric Dirichlet conformal "
          << fc.metrics.symmetric_dirichlet_mean << " isometric "
          << fi.metrics.symmetric_dirichlet_mean << "; mean |log area| "
          << fc.metrics.area_distortion_mean_abs_log << " -> "
          << fi.metrics.area_distortion_mean_abs_log << ", " << c.isometric_iterations
          << " iterations");
  CHECK(c.conformal_metrics.symmetric_dirichlet_mean ==
        doctest::Approx(fc.metrics.symmetric_dirichlet_mean));
  CHECK(fi.metrics.symmetric_dirichlet_mean < fc.metrics.symmetric_dirichlet_mean - 0.05);
  CHECK(fi.metrics.area_distortion_mean_abs_log < fc.metrics.area_distortion_mean_abs_log);
  CHECK(c.flipped_triangles == 0);
  CHECK_FALSE(boundary_overlaps_exactly(c.uv, c.boundary));
  CHECK(c.isometric_note.empty());  // converged
  // Its boundary is no longer at its 3D lengths, which is allowed for this map.
  CHECK(c.boundary_length_error > 0.01);
  CHECK(c.as_predicted());
}

TEST_CASE(
    "isometric map: the boundary barrier and the exact check keep a strip that wants to overlap "
    "injective") {
  // A flat annulus strip of 1.2 turns in the plane, lifted by a slight helix (z = 0.02 θ): its
  // isometric image would overlap itself. Start from the same strip squeezed to 0.7 of its
  // angle (0.84 turns, injective): the energy pulls it open until its ends meet.
  const double turns = 1.2;
  const int nt = 180, nr = 5;
  const TriangleMesh strip = test::grid_mesh(nt, nr, [&](double t, double s) {
    const double th = 2 * M_PI * turns * t, r = 1 + 0.3 * s;
    return Eigen::Vector3d(r * std::cos(th), r * std::sin(th), 0.02 * th);
  });
  const std::vector<int> loop = grid_boundary(nt, nr);
  Eigen::MatrixX2d start(strip.num_vertices(), 2);
  for (int i = 0; i <= nt; ++i)
    for (int j = 0; j <= nr; ++j) {
      const double th = 0.7 * 2 * M_PI * turns * i / nt, r = 1 + 0.3 * j / nr;
      start.row(i * (nr + 1) + j) << r * std::cos(th), r * std::sin(th);
    }
  // The grid runs (θ, r) with θ first: (t, z) counter-clockwise means (θ, r) is, and the map
  // (θ, r) → plane is orientation-reversing, so mirror the start.
  if (count_flipped_faces(strip, start) > 0) start.col(1) *= -1;
  REQUIRE(count_flipped_faces(strip, start) == 0);
  REQUIRE_FALSE(boundary_overlaps_exactly(start, loop));
  for (double eps : {0.25, 0.0}) {
    CAPTURE(eps);
    IsometricMapOptions o;
    o.barrier_distance = eps;
    const IsometricMapResult r = isometric_map(strip, start, loop, o);
    MESSAGE("strip (barrier " << eps << "): symmetric Dirichlet " << r.energy_start << " -> "
                              << r.energy << " in " << r.iterations << " iterations, "
                              << r.barrier_pairs << " barrier pairs " << r.note);
    CHECK(r.started);
    CHECK(r.energy < r.energy_start - 0.05);
    CHECK(count_flipped_faces(strip, r.uv) == 0);
    CHECK_FALSE(boundary_overlaps_exactly(r.uv, loop));
  }
}

TEST_CASE("isometric map: a start that is not injective is returned unchanged") {
  const TriangleMesh cap = spherical_cap(0.5, 4);
  Eigen::MatrixX2d start = cap.V.leftCols(2);
  start.row(0) << 5, 5;  // the centre vertex far outside: its triangles flip
  std::vector<int> loop;
  for (const auto& l : boundary_loops(cap)) loop = l;
  const IsometricMapResult r = isometric_map(cap, start, loop);
  CHECK_FALSE(r.started);
  CHECK(r.note.find("not injective") != std::string::npos);
  CHECK(r.uv == start);
}

TEST_CASE("isometric map: a two-region sphere has seam-length mismatch, conformal none") {
  const TriangleMesh s = test::icosphere(3);
  Eigen::VectorXd phi = s.V.col(2).array() - 0.31;
  const CutMesh cut = extract_cut_mesh(s, phi);
  FlattenOptions iso;
  iso.map = FlattenMap::Isometric;
  const FlattenResult fc = flatten_cut(cut, FlattenOptions{}), fi = flatten_cut(cut, iso);
  MESSAGE("sphere: seam mismatch conformal "
          << fc.seam_mismatch_max << ", isometric max " << fi.seam_mismatch_max << " mean "
          << fi.seam_mismatch_mean << "; symmetric Dirichlet "
          << fc.metrics.symmetric_dirichlet_mean << " -> " << fi.metrics.symmetric_dirichlet_mean);
  CHECK(fc.seam_mismatch_max < 1e-9);
  CHECK(fi.seam_mismatch_max > 1e-3);
  CHECK(fi.seam_mismatch_mean > 0);
  CHECK(fi.seam_mismatch_mean <= fi.seam_mismatch_max);
  CHECK(fi.metrics.symmetric_dirichlet_mean < fc.metrics.symmetric_dirichlet_mean);
  CHECK(fi.metrics.flipped_triangles == 0);
  for (const Chart& c : fi.charts) CHECK_FALSE(boundary_overlaps_exactly(c.uv, c.boundary));
}

TEST_CASE(
    "isometric map: Options::map is validated and reported - --map foo exits 2 listing the "
    "choices") {
  Options o;
  o.map = "foo";
  CHECK_THROWS_WITH_AS(validate(o), "map (--map) must be conformal or isometric", ArgumentError);
  const TriangleMesh s = test::icosphere(2);
  o.map = "isometric";
  o.max_iterations = 3;
  const Result r = cut(s.V, s.F, o);
  REQUIRE(r.flattening);
  for (const Chart& c : r.flattening->charts) CHECK(c.isometric);
  const std::string json = report_json(r);
  CHECK(json.find("\"map\":\"isometric\"") != std::string::npos);
  CHECK(json.find("\"seam_mismatch_max\":") != std::string::npos);
  CHECK(json.find("\"seam_mismatch_mean\":") != std::string::npos);

  const test::RunResult bad = test::run_cli("flow x.obj -o d --map foo");
  CHECK(bad.status == 2);
  CAPTURE(bad.err);
  CHECK(bad.err.find("conformal") != std::string::npos);
  CHECK(bad.err.find("isometric") != std::string::npos);
  CHECK(test::run_cli("flow --help").out.find("--map KIND") != std::string::npos);
}

TEST_CASE("isometric map: spot cut by a plane, every chart injective and no worse than conformal") {
  const TriangleMesh spot = to_triangle_mesh(load_mesh(test::bundled_spot()).mesh);
  const Eigen::VectorXd phi = spot.V.col(1).array() - spot.V.col(1).mean();
  const CutMesh cut = extract_cut_mesh(spot, phi);
  FlattenOptions iso;
  iso.map = FlattenMap::Isometric;
  const FlattenResult fc = flatten_cut(cut, FlattenOptions{}), fi = flatten_cut(cut, iso);
  MESSAGE("spot plane cut: " << fi.charts.size() << " charts, symmetric Dirichlet "
                             << fc.metrics.symmetric_dirichlet_mean << " -> "
                             << fi.metrics.symmetric_dirichlet_mean << ", mean |log area| "
                             << fc.metrics.area_distortion_mean_abs_log << " -> "
                             << fi.metrics.area_distortion_mean_abs_log << ", seam mismatch mean "
                             << fi.seam_mismatch_mean << " max " << fi.seam_mismatch_max
                             << ", isometric " << fi.isometric_seconds << " s");
  REQUIRE(fi.charts.size() == fc.charts.size());
  for (size_t c = 0; c < fi.charts.size(); ++c) {
    CAPTURE(c);
    const Chart& ch = fi.charts[c];
    CHECK(ch.isometric);
    CHECK(ch.flipped_triangles == 0);
    CHECK_FALSE(boundary_overlaps_exactly(ch.uv, ch.boundary));
    // The energy it minimizes (the barrier is zero at the start) never rises.
    CHECK(ch.metrics.symmetric_dirichlet_mean <=
          fc.charts[c].metrics.symmetric_dirichlet_mean + 1e-9);
  }
  CHECK(fi.metrics.symmetric_dirichlet_mean < fc.metrics.symmetric_dirichlet_mean);
  CHECK(fi.metrics.flipped_triangles == 0);
  CHECK(fc.seam_mismatch_max < 1e-9);
  // A poor cut (one chart of conformal mean |log area| 2.5) needs a very different boundary:
  // the mismatch is large but finite, and the mean never above the max.
  CHECK(std::isfinite(fi.seam_mismatch_max));
  CHECK(fi.seam_mismatch_max > 0.01);
  CHECK(fi.seam_mismatch_mean <= fi.seam_mismatch_max);
}

TEST_CASE("isometric map: the closed-form projected Hessian is the eigenvalue-clamped one") {
  // The Hessian of |J|²(1 + det J⁻²) in vec(J) = (J00, J01, J10, J11), by its formula, clamped by
  // an eigensolver: what isometric_map() used before the closed form.
  const auto clamped = [](const Eigen::Matrix2d& J, double& smallest) {
    const Eigen::Vector4d j(J(0, 0), J(0, 1), J(1, 0), J(1, 1));
    const double det = J.determinant(), n = j.squaredNorm();
    const Eigen::Vector4d gdet(j[3], -j[2], -j[1], j[0]);
    Eigen::Matrix4d hdet = Eigen::Matrix4d::Zero();
    hdet(0, 3) = hdet(3, 0) = 1;
    hdet(1, 2) = hdet(2, 1) = -1;
    const double g = 1 + 1 / (det * det);
    const Eigen::Vector4d gg = -2 / (det * det * det) * gdet;
    const Eigen::Matrix4d hg =
        6 / std::pow(det, 4) * gdet * gdet.transpose() - 2 / (det * det * det) * hdet;
    const Eigen::Matrix4d H = 2 * g * Eigen::Matrix4d::Identity() + 2 * j * gg.transpose() +
                              2 * gg * j.transpose() + n * hg;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(H);
    smallest = es.eigenvalues().minCoeff();
    return Eigen::Matrix4d(es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).asDiagonal() *
                           es.eigenvectors().transpose());
  };
  bool some_negative = false;
  const Eigen::Matrix2d cases[] = {
      (Eigen::Matrix2d() << 1, 0, 0, 1).finished(),
      (Eigen::Matrix2d() << 0.3, 0, 0, 0.5).finished(),  // compressed: twist < 0
      (Eigen::Matrix2d() << 2.0, 0.7, -0.4, 0.9).finished(),
      (Eigen::Matrix2d() << 0.2, -0.9, 0.6, 0.1).finished(),
      (Eigen::Matrix2d() << 0.7, 0.7, 0.0, 0.7).finished(),
      (Eigen::Matrix2d() << 3.0, 0.0, 0.0, 3.0).finished()};
  for (const Eigen::Matrix2d& J : cases) {
    REQUIRE(J.determinant() > 0);
    double smallest = 0;
    const Eigen::Matrix4d want = clamped(J, smallest);
    some_negative = some_negative || smallest < -1e-3;
    const Eigen::Matrix4d got = symmetric_dirichlet_projected_hessian(J);
    CAPTURE(J);
    CHECK((got - want).norm() <= 1e-9 * (1 + want.norm()));
  }
  CHECK(some_negative);  // the clamp was exercised
}
