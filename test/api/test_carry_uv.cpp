// Output on the input (issue 21): a chart of the input may take the UVs of its counterpart on the
// flow's finer surface, carried over by closest point (src/api/carry_uv.h), when that map is
// injective and less distorted than its own flattening (prefer_alternative_map()).

#include <doctest/doctest.h>

#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/geometry/topology.h"
#include "support/mesh_generators.h"

// Internal to src/api (not installed), reached through the test include directory.
#include "../src/api/carry_uv.h"

#include <algorithm>
#include <cmath>

using namespace cutflow;

namespace {

// A planar nx x ny grid over [0, nx] x [0, ny] at z = 0, counter-clockwise faces; vertex (i, j)
// is row i * (ny + 1) + j.
TriangleMesh grid(int nx, int ny) {
  return test::grid_mesh(nx, ny,
                         [&](double t, double z) { return Eigen::Vector3d(nx * t, ny * z, 0); });
}

Eigen::MatrixXd corners(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::MatrixXd c(3 * tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) c.row(3 * f + k) = uv.row(tm.F(f, k));
  return c;
}

// A chart of `disk` with the map `uv`, measured as flatten_cut() measures its own maps.
Chart chart_of(const TriangleMesh& disk, const Eigen::MatrixX2d& uv) {
  Chart c;
  c.disk = disk;
  c.uv = uv;
  c.boundary = boundary_loops(disk).at(0);
  c.metrics = distortion_metrics(disk, corners(disk, uv));
  c.flipped_triangles = c.metrics.flipped_triangles;
  Eigen::MatrixX2d polygon(static_cast<Eigen::Index>(c.boundary.size()), 2);
  for (size_t i = 0; i < c.boundary.size(); ++i)
    polygon.row(static_cast<Eigen::Index>(i)) = uv.row(c.boundary[i]);
  c.boundary_simple = polygon_is_simple(polygon);
  for (size_t i = 0; i < c.boundary.size(); ++i) {
    const int u = c.boundary[i], w = c.boundary[(i + 1) % c.boundary.size()];
    const double l = (disk.V.row(u) - disk.V.row(w)).norm();
    c.boundary_length_error =
        std::max(c.boundary_length_error, std::abs((uv.row(u) - uv.row(w)).norm() - l) / l);
  }
  return c;
}

// A spherical cap (unit sphere, polar angle up to 1 rad) in `rings` rings of `sectors` sectors
// around the pole, each ring's vertices turned by `twist` sectors against the previous one.
TriangleMesh cap(int rings, int sectors, double twist = 0) {
  TriangleMesh tm;
  tm.V.resize(1 + rings * sectors, 3);
  tm.V.row(0) << 0, 0, 1;
  for (int r = 1; r <= rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      const double theta = 1.0 * r / rings, a = 2 * M_PI * (s + twist * r) / sectors;
      tm.V.row(1 + (r - 1) * sectors + s) << std::sin(theta) * std::cos(a),
          std::sin(theta) * std::sin(a), std::cos(theta);
    }
  std::vector<Eigen::Vector3i> f;
  for (int s = 0; s < sectors; ++s) f.emplace_back(0, 1 + s, 1 + (s + 1) % sectors);
  for (int r = 1; r < rings; ++r)
    for (int s = 0; s < sectors; ++s) {
      const int a = 1 + (r - 1) * sectors + s, b = 1 + (r - 1) * sectors + (s + 1) % sectors;
      const int c = a + sectors, d = b + sectors;
      f.emplace_back(a, c, d);
      f.emplace_back(a, d, b);
    }
  tm.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) tm.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return tm;
}

// The whole mesh as one patch of side `side`, uncut.
CutMesh one_patch(const TriangleMesh& tm, int side) {
  CutMesh cut;
  cut.tm = tm;
  cut.num_parent_vertices = tm.num_vertices();
  cut.face_parent.resize(static_cast<size_t>(tm.num_faces()));
  for (int f = 0; f < tm.num_faces(); ++f) cut.face_parent[static_cast<size_t>(f)] = f;
  cut.face_side.assign(static_cast<size_t>(tm.num_faces()), side);
  cut.vertex_side.assign(static_cast<size_t>(tm.num_vertices()), side);
  return cut;
}

}  // namespace

TEST_CASE("prefer_alternative_map: injective and less distorted, or the own map not injective") {
  const TriangleMesh disk = grid(6, 3);
  const Eigen::MatrixX2d xy = disk.V.leftCols(2);
  const Chart scaled = chart_of(disk, 1.2 * xy);  // own map: every area 1.44x
  REQUIRE(scaled.flipped_triangles == 0);
  REQUIRE(scaled.metrics.area_distortion_mean_abs_log == doctest::Approx(std::log(1.44)));
  DistortionMetrics m;
  // The isometry: injective, no distortion.
  CHECK(prefer_alternative_map(scaled, xy, &m));
  CHECK(m.area_distortion_mean_abs_log < 1e-12);
  // Mirrored: no distortion, but every face flipped.
  Eigen::MatrixX2d mirrored = xy;
  mirrored.col(0) *= -1;
  CHECK(!prefer_alternative_map(scaled, mirrored, &m));
  CHECK(m.flipped_triangles == disk.num_faces());
  // One interior vertex, (3, 1), pushed across the boundary y = 0: its faces flip.
  Eigen::MatrixX2d dented = xy;
  dented.row(3 * 4 + 1) << 3, -0.5;
  CHECK(!prefer_alternative_map(scaled, dented));
  // Injective but more distorted than the own map.
  CHECK(!prefer_alternative_map(scaled, 1.3 * xy));
  CHECK(prefer_alternative_map(scaled, 1.1 * xy));
  // Own map not injective: an injective map replaces it, even a more distorted one, unless its
  // seams no longer match (boundary edges more than 2% off their 3D lengths on average).
  const Chart flipped = chart_of(disk, mirrored);
  REQUIRE(flipped.flipped_triangles > 0);
  CHECK(prefer_alternative_map(flipped, 1.01 * xy));
  CHECK(!prefer_alternative_map(flipped, 1.01 * mirrored));
  CHECK(!prefer_alternative_map(flipped, 1.05 * xy));
  // The own map 20% off on its boundary: a map 10% off is allowed (1.1 * xy above), 25% not,
  // even where less distorted.
  Eigen::MatrixX2d stretched = xy;
  stretched.col(0) *= 1.25;
  stretched.col(1) /= 1.25;  // area kept: no distortion at all
  CHECK(!prefer_alternative_map(scaled, stretched, &m));
  CHECK(m.area_distortion_mean_abs_log < 1e-12);
  // Wrong size or non-finite: never.
  CHECK(!prefer_alternative_map(scaled, xy.topRows(5)));
  Eigen::MatrixX2d nan = xy;
  nan(0, 0) = std::nan("");
  CHECK(!prefer_alternative_map(scaled, nan));
}

TEST_CASE("prefer_alternative_map: a flip-free map whose boundary overlaps itself is not taken") {
  // A 40 x 1 strip wound 1.25 times around the origin: every face counter-clockwise, but the
  // strip overlaps itself, which only the boundary polygon shows.
  const TriangleMesh strip = grid(40, 1);
  Eigen::MatrixX2d wound(strip.num_vertices(), 2);
  for (int v = 0; v < strip.num_vertices(); ++v) {
    const double a = 2.5 * M_PI * strip.V(v, 0) / 40, r = 10 - 0.5 * strip.V(v, 1);
    wound.row(v) << r * std::cos(a), r * std::sin(a);
  }
  REQUIRE(count_flipped_faces(strip, wound) == 0);
  Eigen::MatrixX2d xy = strip.V.leftCols(2);
  const Chart own = chart_of(strip, 3.0 * xy);  // injective, far more distorted
  DistortionMetrics m;
  CHECK(!prefer_alternative_map(own, wound, &m));
  CHECK(m.flipped_triangles == 0);
  CHECK(m.area_distortion_mean_abs_log < own.metrics.area_distortion_mean_abs_log);
  // Wound 0.75 times: the same strip without the overlap is taken.
  for (int v = 0; v < strip.num_vertices(); ++v) {
    const double a = 1.5 * M_PI * strip.V(v, 0) / 40, r = 10 - 0.5 * strip.V(v, 1);
    wound.row(v) << r * std::cos(a), r * std::sin(a);
  }
  CHECK(prefer_alternative_map(own, wound));
}

TEST_CASE("carried UVs: a coarse chart reads the fine surface's map at its vertices") {
  // As after a remesh: the flow's surface lies on the input's faces (here the coarse cap, 3
  // rings of 8 sectors, each ring twisted by half a sector: long thin faces, split 1-to-4 three
  // times at edge midpoints). Each flattened as one chart.
  const TriangleMesh coarse = cap(3, 8, 0.5), fine = test::midpoint_subdivided(coarse, 3);
  const FlattenResult from = flatten_cut(one_patch(fine, 2));
  REQUIRE(from.charts.size() == 1);
  const FlattenResult own = flatten_cut(one_patch(coarse, 2));
  REQUIRE(own.charts.size() == 1);
  const api::CarriedUv carry(from);
  const Chart& c = own.charts[0];
  CHECK(carry.matched_chart(c) == 0);
  const Eigen::MatrixX2d uv = carry(c);
  REQUIRE(uv.rows() == coarse.num_vertices());
  // Every coarse vertex is a fine vertex (the split keeps them first, in order): the carried UV
  // there is the fine map's.
  const Chart& f = from.charts[0];
  for (int v = 0; v < c.disk.num_vertices(); ++v) {
    int at = -1;
    for (int w = 0; w < f.disk.num_vertices(); ++w)
      if ((f.disk.V.row(w) - c.disk.V.row(v)).norm() < 1e-12) at = w;
    REQUIRE(at >= 0);
    CHECK((uv.row(v) - f.uv.row(at)).norm() < 1e-9);
  }
  // A point off the chart (beyond its rim, in the rim's plane) gets the map of the nearest face
  // extended linearly, not clamped to the rim: a chart copied and pushed out by 10% reads a UV
  // polygon 10% larger around the same centre.
  Chart wider = c;
  const Eigen::RowVector3d pole = c.disk.V.row(0);
  for (int v = 0; v < wider.disk.num_vertices(); ++v)
    wider.disk.V.row(v) = pole + 1.1 * (c.disk.V.row(v) - pole);
  const Eigen::MatrixX2d pushed = carry(wider);
  REQUIRE(pushed.rows() == uv.rows());
  const double r_in = (uv.row(1 + 2 * 8) - uv.row(0)).norm(),
               r_out = (pushed.row(1 + 2 * 8) - pushed.row(0)).norm();
  CHECK(r_out > 1.05 * r_in);
  // Side mismatch: no counterpart.
  Chart other = c;
  other.side = 1;
  CHECK(carry.matched_chart(other) == -1);
  CHECK(carry(other).rows() == 0);

  // Through flatten_cut(): the candidate is injective, its distortion on the coarse chart near
  // the fine map's (measured: carried 0.371, fine 0.308, the coarse chart's own map 0.341: the
  // fine map read only at the coarse vertices is not the best map of the coarse faces);
  // flatten_cut() takes it exactly when it is less distorted than the own map.
  FlattenOptions fo;
  fo.alternative_map = [&carry](const Chart& ch) { return carry(ch); };
  const FlattenResult got = flatten_cut(one_patch(coarse, 2), fo);
  REQUIRE(got.charts.size() == 1);
  CHECK(got.alternative_maps_tried == 1);
  const DistortionMetrics m = distortion_metrics(coarse, corners(coarse, uv));
  const double d_own = own.charts[0].metrics.area_distortion_mean_abs_log;
  const double d_fine = f.metrics.area_distortion_mean_abs_log;
  const double d_carried = m.area_distortion_mean_abs_log;
  CAPTURE(d_own);
  CAPTURE(d_fine);
  CAPTURE(d_carried);
  CHECK(m.flipped_triangles == 0);
  CHECK(std::abs(d_carried - d_fine) < 0.08);  // measured 0.063 (0.371 vs 0.308)
  const bool taken = d_carried < d_own;
  CHECK(got.alternative_maps_taken == (taken ? 1 : 0));
  const Chart& g = got.charts[0];
  CHECK(g.carried == taken);
  CHECK(g.flipped_triangles == 0);
  CHECK(got.metrics.flipped_triangles == 0);
  CHECK(g.boundary_simple);
  CHECK(g.method_name() == (taken ? "carried" : "conformal"));
  CHECK(g.metrics.area_distortion_mean_abs_log == doctest::Approx(std::min(d_own, d_carried)));
}

TEST_CASE(
    "flatten_cut: a chart whose carried map is far less distorted but flips is split where it "
    "flips") {
  // A spherical cap (polar angle up to 1 rad) flattened as one chart: its own conformal map
  // (boundary lengths kept) concentrates the cap's curvature in area distortion. The offered
  // map is the equal-area (Lambert) map, but with one vertex next to the rim pushed past it, so
  // it flips triangles there, as a carried map does at an input chart's thin tongue. Refused as
  // it is, it is far less distorted than the own map, so the chart is split where the offered
  // map fails, and each part is flattened again (spider.obj, --remesh auto: 0.0949 -> 0.0878).
  const TriangleMesh tm = cap(8, 32);
  const int pushed = 1 + 6 * 32 + 5;  // ring 7 of 8
  const auto lambert = [&](const TriangleMesh& disk) {
    Eigen::MatrixX2d uv(disk.num_vertices(), 2);
    for (int v = 0; v < disk.num_vertices(); ++v) {
      const Eigen::Vector3d p = disk.V.row(v);
      const double theta = std::acos(std::clamp(p.z(), -1.0, 1.0)), a = std::atan2(p.y(), p.x());
      const double r = 2 * std::sin(theta / 2);
      uv.row(v) << r * std::cos(a), r * std::sin(a);
      if ((p - tm.V.row(pushed).transpose()).norm() < 1e-12) uv.row(v) *= 1.6;
    }
    return uv;
  };
  const FlattenResult own = flatten_cut(one_patch(tm, 2));
  REQUIRE(own.charts.size() == 1);
  FlattenOptions fo;
  fo.alternative_map = [&](const Chart& ch) { return lambert(ch.disk); };
  const FlattenResult got = flatten_cut(one_patch(tm, 2), fo);
  const double d_own = own.charts[0].metrics.area_distortion_mean_abs_log;
  const DistortionMetrics offered = distortion_metrics(tm, corners(tm, lambert(tm)));
  CAPTURE(d_own);
  CAPTURE(offered.area_distortion_mean_abs_log);
  REQUIRE(offered.flipped_triangles > 0);
  REQUIRE(d_own > 2 * offered.area_distortion_mean_abs_log + 0.05);
  CHECK(got.charts.size() >= 2);
  CHECK(got.split_length > 0);
  CHECK(got.metrics.flipped_triangles == 0);
  for (const Chart& c : got.charts) {
    CHECK(c.flipped_triangles == 0);
    CHECK(c.boundary_simple);
    CHECK(euler_characteristic(c.disk) == 1);
  }
  // Measured: own 0.272, offered 0.033 with 2 flips; split into 3 charts, 0.140 (the offered
  // map is not taken on the parts: its rim is 14% longer than the cap's).
  CHECK(got.metrics.area_distortion_mean_abs_log < 0.7 * d_own);
  // Without an offered map nothing is split: the rule needs the far better map.
  CHECK(own.split_length == 0);
}
