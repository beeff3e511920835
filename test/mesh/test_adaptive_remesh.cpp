// Tests of the curvature-adaptive remeshing (issue 21): sizes follow curvature, sharp features
// and boundaries survive, slivers go, and the two ways of building the sizing are compared.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "cutflow/geometry/closest_point.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/transfer_fields.h"
#include "cutflow/mesh/adaptive_remesh.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"

// Internal to src/api (not installed), reached through the test include directory: the level-set
// transfer onto the input is tested on its own below.
#include "../src/api/output_on_input.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

using namespace cutflow;

namespace {

// [0,1]^2 in n x n cells, each split along the diagonal (i, j)-(i+1, j+1), or with `flip` the
// other one.
TriangleMesh unit_square_grid(int n, bool flip = false) {
  TriangleMesh tm;
  tm.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) tm.V.row(j * (n + 1) + i) << double(i) / n, double(j) / n, 0;
  tm.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      if (flip)
        tm.F.row(f++) << a, b, c, tm.F.row(f++) << b, d, c;
      else
        tm.F.row(f++) << a, b, d, tm.F.row(f++) << a, d, c;
    }
  return tm;
}

// A CAD-style closed cylinder (radius 1, height 2, n segments): each side strip two long
// triangles, each cap a fan from one rim vertex, so nearly every face is a sliver; the rims are
// 90-degree creases.
TriangleMesh cad_cylinder(int n) {
  TriangleMesh tm;
  tm.V.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    tm.V.row(i) << std::cos(t), std::sin(t), -1;
    tm.V.row(n + i) << std::cos(t), std::sin(t), 1;
  }
  std::vector<Eigen::RowVector3i> F;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    F.emplace_back(i, j, n + j);
    F.emplace_back(i, n + j, n + i);
  }
  for (int i = 1; i + 1 < n; ++i) {
    F.emplace_back(0, i + 1, i);          // bottom, facing -z
    F.emplace_back(n, n + i, n + i + 1);  // top, facing +z
  }
  tm.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) tm.F.row(static_cast<Eigen::Index>(f)) = F[f];
  return tm;
}

// A unit-square prism (height 1) with a square notch of side d cut out of one vertical edge,
// tessellated CAD-style: each side a strip of two triangles, each cap a fan from (0, 0). Every
// polygon corner is a 90-degree crease, so the notch's two faces are strips d wide between
// feature lines, and its rim edges (length d) join corners.
TriangleMesh notched_prism(double d) {
  const double poly[6][2] = {{0, 0}, {1, 0}, {1, 1 - d}, {1 - d, 1 - d}, {1 - d, 1}, {0, 1}};
  const int n = 6;
  TriangleMesh tm;
  tm.V.resize(2 * n, 3);
  for (int i = 0; i < n; ++i) {
    tm.V.row(i) << poly[i][0], poly[i][1], 0;
    tm.V.row(n + i) << poly[i][0], poly[i][1], 1;
  }
  std::vector<Eigen::RowVector3i> F;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    F.emplace_back(i, j, n + j);
    F.emplace_back(i, n + j, n + i);
  }
  for (int i = 1; i + 1 < n; ++i) {
    F.emplace_back(0, i + 1, i);
    F.emplace_back(n, n + i, n + i + 1);
  }
  tm.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) tm.F.row(static_cast<Eigen::Index>(f)) = F[f];
  return tm;
}

// peterbilt_truck's worst part in small (issue 21): a bar L x w x t (1520 x 6.1 x 0.3 there), each
// side two triangles, each end two, so its long faces are needles of aspect ratio L / w and L / t;
// plus a 5-unit tetrahedron 1580 away, so that the diagonal, and with it the chord error (2.16)
// and the sizes, are the truck's.
TriangleMesh thin_bar(double L, double w, double t) {
  TriangleMesh tm;
  tm.V.resize(12, 3);
  for (int i = 0; i < 8; ++i) tm.V.row(i) << (i & 4 ? L : 0), (i & 2 ? w : 0), (i & 1 ? t : 0);
  tm.V.row(8) << 0, 1500, 500;
  tm.V.row(9) << 5, 1500, 500;
  tm.V.row(10) << 0, 1505, 500;
  tm.V.row(11) << 0, 1500, 505;
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  std::vector<Eigen::RowVector3i> F;
  for (const auto& q : quads) {
    F.emplace_back(q[0], q[1], q[2]);
    F.emplace_back(q[0], q[2], q[3]);
  }
  F.emplace_back(8, 10, 9);
  F.emplace_back(8, 9, 11);
  F.emplace_back(8, 11, 10);
  F.emplace_back(9, 10, 11);
  tm.F.resize(static_cast<Eigen::Index>(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) tm.F.row(static_cast<Eigen::Index>(f)) = F[f];
  return tm;
}

long euler(const TriangleMesh& tm) {
  return tm.num_vertices() - assess_mesh_quality(tm).edges + tm.num_faces();
}

// A zero-thickness two-sided panel in the plane z = 0: the quad (0, 0), (L, -h), (1.05 L, 0),
// (L, h), its tip at the origin `degrees` wide, the front split along one diagonal and the back
// (the same quad reversed) along the other, as peterbilt_truck's panels are.
TriangleMesh two_sided_tip(double L, double degrees) {
  const double h = std::tan(degrees * M_PI / 360) * L;
  TriangleMesh tm;
  tm.V.resize(4, 3);
  tm.V << 0, 0, 0, L, -h, 0, 1.05 * L, 0, 0, L, h, 0;
  tm.F.resize(4, 3);
  tm.F << 0, 1, 2, 0, 2, 3, 0, 3, 1, 1, 3, 2;
  return tm;
}

// The largest distance from points of `from` (its vertices and a grid of 28 points on each face)
// to the surface `to`, through CGAL's AABB tree (not the remesher's own point-triangle distance).
double one_sided_distance(const TriangleMesh& from, const TriangleMesh& to) {
  const ClosestPointTree tree(to);
  double worst = 0;
  for (Eigen::Index f = 0; f < from.F.rows(); ++f)
    for (int i = 0; i <= 6; ++i)
      for (int j = 0; i + j <= 6; ++j) {
        const Eigen::Vector3d x = (i * from.V.row(from.F(f, 0)).transpose() +
                                   j * from.V.row(from.F(f, 1)).transpose() +
                                   (6 - i - j) * from.V.row(from.F(f, 2)).transpose()) / 6;
        worst = std::max(worst, tree.closest(x).distance);
      }
  return worst;
}

}  // namespace

TEST_CASE("adaptive remesh: a CAD cylinder of slivers becomes good triangles, rims kept") {
  const TriangleMesh in = cad_cylinder(64);
  const MeshQualityReport q0 = assess_mesh_quality(in);
  REQUIRE(q0.slivers > in.num_faces() / 2);
  for (auto method :
       {AdaptiveRemeshOptions::Method::SizingField, AdaptiveRemeshOptions::Method::SizeClasses}) {
    AdaptiveRemeshOptions o;
    o.method = method;
    const AdaptiveRemeshResult r = remesh_adaptive(to_surface_mesh(in), o);
    const TriangleMesh out = to_triangle_mesh(r.mesh);
    const MeshQualityReport q1 = assess_mesh_quality(out);
    const bool field = method == AdaptiveRemeshOptions::Method::SizingField;
    CAPTURE(field);
    CAPTURE(out.num_faces());
    CAPTURE(q1.max_aspect_ratio);
    CAPTURE(q1.slivers);
    MESSAGE((field ? "sizing field: " : "size classes: ")
            << out.num_faces() << " faces, max aspect " << q1.max_aspect_ratio << ", median "
            << q1.median_aspect_ratio << ", slivers " << q1.slivers << ", " << r.seconds << " s");
    CHECK(r.feature_edges_before == 128);  // the two rims
    CHECK(r.faces_after == out.num_faces());
    CHECK(euler(out) == 2);
    CHECK(boundary_vertex_flags(out) == std::vector<char>(out.num_vertices(), 0));
    // Every vertex on the surface: on the side (r = 1 within the chord error) or on a cap.
    const double eps = r.chord_error;
    for (int v = 0; v < out.num_vertices(); ++v) {
      const double x = out.V(v, 0), y = out.V(v, 1), z = out.V(v, 2);
      const double rad = std::hypot(x, y);
      const bool on_cap = std::abs(std::abs(z) - 1) < 1e-9 && rad <= 1 + 1e-9;
      const bool on_side = std::abs(z) <= 1 + 1e-9 && rad > 1 - 2 * eps && rad <= 1 + 1e-9;
      if (!(on_cap || on_side)) {
        CAPTURE(v);
        CAPTURE(rad);
        CAPTURE(z);
        CHECK(false);
        break;
      }
    }
    // The rims survive as constrained edges: their vertices lie on the two circles.
    CHECK(r.feature_edges_after >= 128);
    if (field) {
      CHECK(q1.slivers == 0);
      CHECK(q1.max_aspect_ratio <= 10);
      CHECK(face_areas(out).sum() == doctest::Approx(face_areas(in).sum()).epsilon(0.01));
    }
  }
}

TEST_CASE("adaptive remesh: the size follows curvature (small sphere finer than the big one)") {
  // Two spheres of radius 1 and 4 in one mesh: the chord-error length grows with sqrt(radius).
  TriangleMesh a = test::icosphere(3), b = test::icosphere(3);
  b.V *= 4;
  b.V.col(0).array() += 12;
  TriangleMesh both;
  both.V.resize(a.V.rows() + b.V.rows(), 3);
  both.V << a.V, b.V;
  both.F.resize(a.F.rows() + b.F.rows(), 3);
  both.F << a.F, b.F.array() + static_cast<int>(a.V.rows());
  AdaptiveRemeshOptions o;
  o.size_max = 0.2;
  const AdaptiveRemeshResult r = remesh_adaptive(to_surface_mesh(both), o);
  const TriangleMesh out = to_triangle_mesh(r.mesh);
  double len_small = 0, len_big = 0;
  int n_small = 0, n_big = 0;
  for (int f = 0; f < out.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const double l = (out.V.row(out.F(f, k)) - out.V.row(out.F(f, (k + 1) % 3))).norm();
      if (out.V(out.F(f, k), 0) < 6)
        len_small += l, ++n_small;
      else
        len_big += l, ++n_big;
    }
  len_small /= n_small;
  len_big /= n_big;
  CAPTURE(len_small);
  CAPTURE(len_big);
  // Expected: sqrt(6 eps R) for each, ratio sqrt(4) = 2.
  CHECK(len_big / len_small == doctest::Approx(2.0).epsilon(0.25));
  CHECK(len_small == doctest::Approx(std::sqrt(6 * r.chord_error * 1.0)).epsilon(0.35));
  CHECK(assess_mesh_quality(out).max_aspect_ratio <= 10);
}

TEST_CASE("adaptive remesh: a notch narrower than the chord error is merged, no needles left") {
  // d = 1e-4 against a chord error of 1e-3 x the diagonal (1.7e-3): the notch's corners are
  // merged into their neighbours; before that merge 8 needles between corners stayed (max 625).
  const TriangleMesh in = notched_prism(1e-4);
  const AdaptiveRemeshResult r = remesh_adaptive(to_surface_mesh(in));
  const TriangleMesh out = to_triangle_mesh(r.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(assess_mesh_quality(out).max_aspect_ratio <= 10);
  CHECK(euler(out) == 2);
  CHECK(boundary_vertex_flags(out) == std::vector<char>(out.num_vertices(), 0));
  // The volume's outline kept: every vertex within the chord error of the prism's surface.
  for (int v = 0; v < out.num_vertices(); ++v) {
    const double x = out.V(v, 0), y = out.V(v, 1), z = out.V(v, 2);
    const double inside = std::min({x, y, 1 - x, 1 - y, z, 1 - z});
    CHECK(inside >= -1e-9);
    CHECK(inside <= r.chord_error);
  }
  CHECK(face_areas(out).sum() == doctest::Approx(face_areas(in).sum()).epsilon(1e-3));
}

namespace {
// Distance in the plane from (x, y) to the triangle t (0 inside).
double distance_to_triangle(double x, double y, const double t[3][2]) {
  const auto cross = [&](int i) {
    const int j = (i + 1) % 3;
    return (t[j][0] - t[i][0]) * (y - t[i][1]) - (t[j][1] - t[i][1]) * (x - t[i][0]);
  };
  const double c0 = cross(0), c1 = cross(1), c2 = cross(2);
  if ((c0 >= 0 && c1 >= 0 && c2 >= 0) || (c0 <= 0 && c1 <= 0 && c2 <= 0)) return 0;
  double d = HUGE_VAL;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    const double ex = t[j][0] - t[i][0], ey = t[j][1] - t[i][1];
    const double u =
        std::clamp(((x - t[i][0]) * ex + (y - t[i][1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
    d = std::min(d, std::hypot(t[i][0] + u * ex - x, t[i][1] + u * ey - y));
  }
  return d;
}
}  // namespace

TEST_CASE(
    "adaptive remesh: a strip narrower than the minimum size and a sharp wedge end at "
    "aspect ratio <= 10") {
  // Three flat pieces: a unit square, a 1 x 6e-4 strip (two triangles of aspect ratio ~1700;
  // the minimum size is 3.1e-3, the chord error 1.6e-3) and a wedge of 0.03 rad (aspect ratio
  // 33 at any size: its tip is trimmed). Before the strip sizing and the tip trim the strip's
  // faces stayed as they were.
  const double w = 6e-4;
  const double tris[5][3][2] = {{{0, 0}, {1, 0}, {1, 1}},
                                {{0, 0}, {1, 1}, {0, 1}},
                                {{0, 1.1}, {1, 1.1}, {1, 1.1 + w}},
                                {{0, 1.1}, {1, 1.1 + w}, {0, 1.1 + w}},
                                {{0, 1.25}, {1, 1.25}, {1, 1.28}}};
  TriangleMesh in;
  in.V.resize(15, 3);
  in.F.resize(5, 3);
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k) {
      in.V.row(3 * f + k) << tris[f][k][0], tris[f][k][1], 0;
      in.F(f, k) = 3 * f + k;
    }
  // Shared corners of the square and of the strip joined: three components.
  in.F.row(1) << 0, 2, 5;
  in.V.row(5) << 0, 1, 0;
  in.F.row(3) << 6, 8, 11;
  in.V.row(11) << 0, 1.1 + w, 0;
  LoadResult loaded = load_mesh(in.V, in.F, "pieces");
  REQUIRE(loaded.mesh.number_of_faces() == 5);
  const AdaptiveRemeshResult r = remesh_adaptive(loaded.mesh);
  const TriangleMesh out = to_triangle_mesh(r.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CAPTURE(r.tips_trimmed);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(assess_mesh_quality(out).max_aspect_ratio <= 10);
  CHECK(r.tips_trimmed > 0);
  CHECK(euler(out) == 3);  // three disks still
  for (int v = 0; v < out.num_vertices(); ++v) {
    double d = HUGE_VAL;
    for (const auto& t : tris) d = std::min(d, distance_to_triangle(out.V(v, 0), out.V(v, 1), t));
    CHECK(std::abs(out.V(v, 2)) < 1e-12);
    CHECK(d <= r.chord_error);
  }
  // The area kept but for the wedge's trimmed tip (within the chord error of its end).
  CHECK(face_areas(out).sum() == doctest::Approx(face_areas(in).sum()).epsilon(1e-3));
}

TEST_CASE("adaptive remesh: bad options throw") {
  const Mesh m = to_surface_mesh(test::icosphere(1));
  AdaptiveRemeshOptions o;
  o.tolerance = -1;
  CHECK_THROWS_AS(remesh_adaptive(m, o), ArgumentError);
  o = {};
  o.tolerance = std::nan("");
  CHECK_THROWS_AS(remesh_adaptive(m, o), ArgumentError);
  o = {};
  o.feature_angle = 400;
  CHECK_THROWS_AS(remesh_adaptive(m, o), ArgumentError);
  o = {};
  o.size_min = 0.1;
  o.size_max = 0.01;
  CHECK_THROWS_AS(remesh_adaptive(m, o), ArgumentError);
}

TEST_CASE("cli flow: --remesh auto remeshes a CAD mesh of slivers and says why - none keeps it") {
  const std::string mesh = test::cli_scratch("cad_cylinder.off");
  test::write_off(cad_cylinder(48), mesh);  // 188 faces, nearly all slivers
  const std::string out = test::cli_scratch("flow_remesh_auto");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --remesh auto --iters 2 --no-flatten");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.find("--remesh auto: remeshed adaptively") != std::string::npos);
  // The input's sliver warning says what was done instead of "consider --remesh", once.
  CHECK(r.err.find("consider --remesh") == std::string::npos);
  const size_t said = r.err.find("are slivers (aspect ratio > 20, max");
  REQUIRE(said != std::string::npos);
  CHECK(r.err.find("are slivers (aspect ratio > 20, max", said + 1) == std::string::npos);
  CHECK(r.err.find("; remeshed adaptively (--remesh auto): ", said) != std::string::npos);
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.find("consider --remesh") == std::string::npos);
  CHECK(report.find("\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":true") !=
        std::string::npos);
  CHECK(report.find("\"adaptive\":{\"mode\":\"auto\",\"tolerance\":0.001") != std::string::npos);
  CHECK(report.find("\"feature_edges_before\":96") != std::string::npos);
  CHECK(report.find("\"slivers\":0,") != std::string::npos);
  CHECK(report.find("\"remesh\":\"auto\"") != std::string::npos);  // options.preprocessing
  CHECK(report.find("\"output_on\":\"input\"") != std::string::npos);
  // On the input: its 96 vertices, then those added on its edges (output_on_input.cpp).
  const size_t added_at = report.find("\"vertices_added\":");
  REQUIRE(added_at != std::string::npos);
  const int added = std::stoi(report.substr(added_at + 17));
  CHECK(test::slurp(out + "/fields.ply")
            .find("element vertex " + std::to_string(96 + added) + "\n") != std::string::npos);

  const std::string kept = test::cli_scratch("flow_remesh_none");
  const test::RunResult n =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(kept) +
                    " --remesh none --iters 1 --no-flatten --quiet");
  REQUIRE(n.status == 0);
  CHECK(test::slurp(kept + "/fields.ply").find("element vertex 96\n") != std::string::npos);
  CHECK(test::slurp(kept + "/report.json").find("; consider --remesh") != std::string::npos);
  CHECK(test::slurp(kept + "/report.json").find("\"remeshed\":") == std::string::npos);

  // A clean mesh under auto: untouched, and the report says so.
  const std::string ico = test::cli_scratch("ico_clean.off");
  test::write_off(test::icosphere(2), ico);
  const std::string clean = test::cli_scratch("flow_remesh_clean");
  const test::RunResult c =
      test::run_cli("flow " + test::shell_quote(ico) + " -o " + test::shell_quote(clean) +
                    " --remesh auto --iters 1 --no-flatten --quiet");
  REQUIRE(c.status == 0);
  const std::string cr = test::slurp(clean + "/report.json");
  CHECK(cr.find("\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":false,\"slivers\":0") !=
        std::string::npos);
  CHECK(cr.find("\"remeshed\":{") == std::string::npos);
  CHECK(test::slurp(clean + "/fields.ply").find("element vertex 162\n") != std::string::npos);
}

TEST_CASE("cli flow: bad --remesh, --remesh-size and --feature-angle exit 2 saying why") {
  const std::string mesh = test::cli_scratch("ico_bad_remesh.off");
  test::write_off(test::icosphere(1), mesh);
  const std::string out = test::cli_scratch("flow_remesh_bad");
  const std::pair<const char*, const char*> cases[] = {
      {"--remesh adaptive:-1", "chord tolerance"},
      {"--remesh adaptive:nan", "chord tolerance"},
      {"--remesh sideways", "must be auto, none, adaptive"},
      {"--feature-angle 400", "feature_angle (--feature-angle) must be > 0 and <= 180"},
      {"--remesh-size 0.1:0.01", "MIN:MAX"},
      {"--remesh-size 0.01", "MIN:MAX"},
      {"--remesh 2 --remesh-size 0.01:0.1", "applies to --remesh adaptive or auto"},
  };
  for (const auto& [flags, why] : cases) {
    const test::RunResult r = test::run_cli("flow " + test::shell_quote(mesh) + " -o " +
                                            test::shell_quote(out) + " " + flags + " --quiet");
    CAPTURE(flags);
    CAPTURE(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find(why) != std::string::npos);
  }
}

TEST_CASE("remesh auto: spot, bunny and armadillo of the shared set are left as they are" *
          doctest::test_suite("slow")) {
  for (const char* name : {"spot.obj", "bunny_watertight.obj", "armadillo.obj"}) {
    const std::string out = test::cli_scratch(std::string("flow_auto_") + name);
    const test::RunResult r =
        test::run_cli("flow " + test::shell_quote(test::shared_mesh(name)) + " -o " +
                      test::shell_quote(out) + " --remesh auto --iters 0 --no-flatten --quiet");
    CAPTURE(name);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const std::string report = test::slurp(out + "/report.json");
    CHECK(report.find("\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":false") !=
          std::string::npos);
    CHECK(report.find("\"remeshed\":{") == std::string::npos);
  }
}

TEST_CASE("adaptive remesh: oak_chair (17% slivers) ends with every face at aspect ratio <= 10" *
          doctest::test_suite("slow")) {
  const LoadResult loaded = load_mesh(test::shared_mesh("oak_chair.obj"));
  const AdaptiveRemeshResult r = remesh_adaptive(loaded.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CHECK(r.slivers_before > r.faces_before / 10);
  CHECK(r.slivers_after == 0);
  CHECK(r.max_aspect_after <= 10);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.feature_edges_after > 0);
}

// peterbilt_truck's failure in small (issue 21). Midpoint bisection of a thin rectangle with its
// diagonal halves length and width alike, so the pieces keep the aspect ratio L / w and their
// number grows 4x per level: on the truck the first split round went to the face limit (906,665
// faces), and this bar ended with 780 faces, 76 above aspect 10 (max 351) at 7fd0dab-86a80f1.
// With two split passes per round and quality flips before the collapses (968556f): 0 above 10,
// its 0.3-wide sides meshed (not zipped) into some 37,700 faces, 0.3 s. Zipping the sides before
// the splits was tried on 69f99fe: the bar becomes a two-sided sheet on shared vertices, whose
// flips and last zips are refused (1,574 faces, 13 above 10).
TEST_CASE("adaptive remesh: peterbilt's thin bar ends with every face at aspect ratio <= 10") {
  const TriangleMesh in = thin_bar(1520, 6.1, 0.3);
  const AdaptiveRemeshResult r = remesh_adaptive(to_surface_mesh(in));
  MESSAGE("thin bar: " << r.faces_after << " faces, " << r.faces_above_max_aspect
                       << " above aspect 10, max " << r.max_aspect_after << ", " << r.seconds
                       << " s");
  CHECK(r.slivers_before == 12);
  CHECK(!r.face_limit_hit);
  CHECK(euler(to_triangle_mesh(r.mesh)) == 4);  // two closed components
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.max_aspect_after <= 10);
}

// Three of peterbilt_truck's pipes (radius 1.9, 10-16 facets 1.16 wide and 48-60 long around),
// with the truck's diagonal (test/data/peterbilt_pipes.obj): remeshed at edges of 4.3, two or
// three around, the relaxation's projected centroids made caps whose flips fold by more than 60
// degrees. 86a80f1: 555 faces, 33 above aspect 10, max 1.8e7.
TEST_CASE("adaptive remesh: thin pipes of peterbilt_truck end with every face at aspect <= 10") {
  const LoadResult loaded = load_mesh(test::bundled_mesh("peterbilt_pipes.obj"));
  const AdaptiveRemeshResult r = remesh_adaptive(loaded.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CHECK(r.slivers_before > r.faces_before / 4);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.max_aspect_after <= 10);
  CHECK(r.feature_edges_after > 0);
  CHECK(euler(to_triangle_mesh(r.mesh)) == euler(to_triangle_mesh(loaded.mesh)));
}

// One 1,547-face part of peterbilt_truck with the truck's diagonal
// (test/data/peterbilt_part_c007.obj). At 69f99fe it hung in the loop's collapses (a degree-2
// interior end, 9b001d0). At 86a80f1: 4 faces above aspect 10, max 1e8: the loader leaves three
// lone triangles 0.06-3.2 long (faces repeated in the input), and fill_tiny_holes() made the two
// smaller than the chord error into two-face pillows, one of which then lost all its area.
TEST_CASE("adaptive remesh: a peterbilt_truck part ends, with every face at aspect <= 10") {
  const LoadResult loaded = load_mesh(test::bundled_mesh("peterbilt_part_c007.obj"));
  const AdaptiveRemeshResult r = remesh_adaptive(loaded.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CHECK(r.tiny_component_faces_removed == 2);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.max_aspect_after <= 10);
  CHECK(r.feature_edges_after > 0);
}

// A two-sided panel whose two fold lines meet at 2.6 degrees (peterbilt_truck's, 100 long here):
// every face at the tip has an angle below asin(1 / 10) there, so an aspect ratio above 10, in any
// triangulation while the tip is kept. At 1593b0a: 1,018 faces, 9 above aspect 10, max 12.8. Its
// tip is cut off at half the chord error (blunt_needles): both sides together, so they stay on
// the plane and cover each other (as much area facing up as down, no face turned on its edge).
TEST_CASE("adaptive remesh: the tip of a two-sided panel at 2.6 degrees is cut, every face <= 10") {
  const TriangleMesh in = two_sided_tip(100, 2.6);
  const AdaptiveRemeshResult r = remesh_adaptive(to_surface_mesh(in));
  const TriangleMesh out = to_triangle_mesh(r.mesh);
  MESSAGE("two-sided tip: " << r.faces_after << " faces, max aspect " << r.max_aspect_after);
  CHECK(r.needles_blunted == 1);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.max_aspect_after <= 10);
  CHECK(euler(out) == 2);  // still one closed surface
  double up = 0, down = 0, max_z = 0;
  for (Eigen::Index f = 0; f < out.F.rows(); ++f) {
    const Eigen::Vector3d a = out.V.row(out.F(f, 0)), b = out.V.row(out.F(f, 1)),
                          c = out.V.row(out.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    CHECK(std::abs(n.z()) > (1 - 1e-9) * n.norm());
    (n.z() > 0 ? up : down) += 0.5 * n.norm();
    for (const Eigen::Vector3d& x : {a, b, c}) max_z = std::max(max_z, std::abs(x.z()));
  }
  CHECK(max_z < 1e-9);
  CHECK(std::abs(up - down) < 1e-9 * up);
  // The surface moved by less than the chord error, both ways.
  CHECK(one_sided_distance(out, in) < 1e-9);
  const double moved = one_sided_distance(in, out);
  CHECK(moved > 0.4 * r.chord_error);  // the tip went
  CHECK(moved <= r.chord_error);
}

// Two parts of peterbilt_truck with the truck's diagonal (test/data/peterbilt_needles.obj): a
// two-sided panel whose fold lines meet at 2.6 degrees, and a part with a fin that the loop turns
// into a spike of three faces (4.9, 5.1 and 9.5 degrees at its tip, 1.3 long), cut in the last
// resort (blunt_spike) only as far as keeps the input within the chord error (2.16) of the
// surface: the input is 2.14 from it after the cut, 1.73 at 1593b0a (436 faces, 21 above aspect
// 10, max 24.5), 2.46 with a cut of half the chord error.
TEST_CASE("adaptive remesh: peterbilt's needle tip and spike are cut, every face <= 10") {
  const LoadResult loaded = load_mesh(test::bundled_mesh("peterbilt_needles.obj"));
  const AdaptiveRemeshResult r = remesh_adaptive(loaded.mesh);
  CAPTURE(r.faces_after);
  CAPTURE(r.max_aspect_after);
  CHECK(r.needles_blunted == 1);
  CHECK(r.spikes_blunted == 1);
  CHECK(r.faces_above_max_aspect == 0);
  CHECK(r.max_aspect_after <= 10);
  const TriangleMesh in = to_triangle_mesh(loaded.mesh), out = to_triangle_mesh(r.mesh);
  CHECK(one_sided_distance(out, in) <= r.chord_error);
  CHECK(one_sided_distance(in, out) <= r.chord_error);
}

TEST_CASE("adaptive remesh: splitting stops at max_faces and says so, the surface stays closed") {
  // A unit sphere asked for edges of 0.02 x the diagonal: about 6000 faces.
  const Mesh sphere = to_surface_mesh(test::icosphere(2));
  AdaptiveRemeshOptions o;
  o.size_min = o.size_max = 0.02;
  const AdaptiveRemeshResult free_run = remesh_adaptive(sphere, o);
  CAPTURE(free_run.faces_after);
  CHECK(!free_run.face_limit_hit);
  CHECK(free_run.faces_after > 4000);
  o.max_faces = 2000;
  const AdaptiveRemeshResult r = remesh_adaptive(sphere, o);
  CAPTURE(r.faces_after);
  CHECK(r.face_limit_hit);
  CHECK(r.faces_after <= 2002);  // a split adds two faces; the check comes before each
  CHECK(r.faces_after > 320);
  const TriangleMesh out = to_triangle_mesh(r.mesh);
  CHECK(euler(out) == 2);
  CHECK(boundary_vertex_flags(out) == std::vector<char>(out.num_vertices(), 0));
  o.max_faces = -1;
  CHECK_THROWS_AS(remesh_adaptive(sphere, o), ArgumentError);
}

TEST_CASE("output on the input: a region inside long input faces survives the transfer") {
  // A CAD-like strip [0,1] x [0,0.1] of two long slivers, and the flow's surface a 40 x 4 grid
  // over it. The middle region |x - 0.5| < 0.1 holds no input vertex: carried to the input's
  // four vertices alone it would vanish (chair.off's leg: three charts on the remeshed surface,
  // one of mean |log area| 0.45 on the input). The input is refined on its edges instead: the
  // crossings on the input's edges lie exactly at x = 0.4 and 0.6 (phi is linear in x between
  // the two vertices added around each), those on the new diagonals within the faces may be off
  // (phi interpolated linearly over the kink at x = 0.5).
  TriangleMesh input;
  input.V.resize(4, 3);
  input.V << 0, 0, 0, 1, 0, 0, 1, 0.1, 0, 0, 0.1, 0;
  input.F.resize(2, 3);
  input.F << 0, 1, 2, 0, 2, 3;
  TriangleMesh surface;
  const int nx = 40, ny = 4;
  surface.V.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i)
      surface.V.row(j * (nx + 1) + i) << double(i) / nx, 0.1 * j / ny, 0;
  surface.F.resize(2 * nx * ny, 3);
  for (int j = 0, f = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      surface.F.row(f++) << a, b, d;
      surface.F.row(f++) << a, d, c;
    }
  Eigen::MatrixXd phi(surface.num_vertices(), 2);
  for (int v = 0; v < surface.num_vertices(); ++v)
    phi.row(v) << 0, std::abs(surface.V(v, 0) - 0.5) - 0.1;  // region 1 in the middle
  for (const bool multi : {true, false}) {
    CAPTURE(multi);
    const api::InputSurfaceCut c =
        multi ? api::cut_on_input(input, surface, phi, true, TriangleMesh{}, {})
              : api::cut_on_input(input, surface, phi.col(1), false, TriangleMesh{}, {});
    CAPTURE(c.json);
    CHECK(c.json.find("\"edges_refined\":0,") == std::string::npos);
    // The input's vertices first, unchanged; every added vertex on an input edge (y = 0,
    // y = 0.1 or the diagonal y = 0.1 x); every face inside one input face.
    REQUIRE(c.surface.num_vertices() > 4);
    CHECK(c.surface.V.topRows(4) == input.V);
    CHECK(c.cut.tm.V.topRows(c.surface.num_vertices()) == c.surface.V);
    for (int v = 4; v < c.surface.num_vertices(); ++v) {
      const double x = c.surface.V(v, 0), y = c.surface.V(v, 1);
      CHECK(std::min({std::abs(y), std::abs(y - 0.1), std::abs(y - 0.1 * x)}) < 1e-12);
    }
    REQUIRE(c.fields.front().second.size() == c.surface.num_vertices());
    REQUIRE(c.cut.face_parent.size() == static_cast<size_t>(c.cut.tm.num_faces()));
    for (int f : c.cut.face_parent) CHECK((f == 0 || f == 1));
    // The middle region on the input: crossings on the input's edges at x = 0.4 and 0.6 (four),
    // its faces between x = 0.3 and 0.7, its area within 20% of 0.2 x 0.1 (0 without the added
    // vertices).
    long exact = 0;
    for (int v = c.surface.num_vertices(); v < c.cut.tm.num_vertices(); ++v) {
      const double x = c.cut.tm.V(v, 0), y = c.cut.tm.V(v, 1);
      const bool on_input_edge = std::min({std::abs(y), std::abs(y - 0.1), std::abs(y - 0.1 * x)}) < 1e-12;
      exact += on_input_edge && std::abs(std::abs(x - 0.5) - 0.1) < 1e-9;
    }
    CHECK(exact >= 4);
    const int middle = multi ? 1 : 0;  // two regions: side 0 is phi < 0
    const Eigen::VectorXd area = face_areas(c.cut.tm);
    double in_middle = 0, total = 0;
    for (int f = 0; f < c.cut.tm.num_faces(); ++f) {
      total += area[f];
      if (c.cut.face_side[static_cast<size_t>(f)] != middle) continue;
      in_middle += area[f];
      double x = 0;
      for (int k = 0; k < 3; ++k) x += c.cut.tm.V(c.cut.tm.F(f, k), 0) / 3;
      CHECK(std::abs(x - 0.5) < 0.2);
    }
    CHECK(total == doctest::Approx(0.1).epsilon(1e-12));
    CHECK(in_middle == doctest::Approx(0.02).epsilon(0.2));
  }
}

TEST_CASE("output on the input: a region that reaches an input vertex by a hair leaves no island") {
  // The input a 4 x 4 grid of the unit square, the flow's surface a 40 x 40 grid over it, and
  // region 1 a disk of radius 0.06 whose rim passes 1e-3 beyond the input vertex (0.5, 0.5):
  // that vertex is in region 1, its neighbours are not, and no input edge crosses the disk
  // twice (so the edge refinement adds nothing). Carried over, region 1 would be a star of
  // near-empty triangles around the vertex, about 3e-6 of the area (chair.off at the defaults:
  // 147 patches on the input for the flow's 38, 152 of 172 charts under 0.1% of the area). It
  // goes to region 0. A disk centred on the vertex (a region the input can hold: its star is
  // ~1% of the area) stays.
  const TriangleMesh input = unit_square_grid(4), surface = unit_square_grid(40);
  const double r = 0.06;
  for (const double cx : {0.5 + r - 1e-3, 0.5}) {
    const bool hair = cx != 0.5;
    Eigen::MatrixXd phi(surface.num_vertices(), 2);  // [region 0, region 1], signed distances
    for (int v = 0; v < surface.num_vertices(); ++v) {
      const double d = std::hypot(surface.V(v, 0) - cx, surface.V(v, 1) - 0.5) - r;
      phi.row(v) << -d, d;
    }
    for (const bool multi : {true, false}) {
      CAPTURE(hair);
      CAPTURE(multi);
      // Two regions: phi < 0 is side 0, so region 1 is side 0 there.
      const api::InputSurfaceCut c =
          multi ? api::cut_on_input(input, surface, phi, true, TriangleMesh{}, {})
                : api::cut_on_input(input, surface, phi.col(1), false, TriangleMesh{}, {});
      CAPTURE(c.json);
      const int disk = multi ? 1 : 0;
      CHECK(c.json.find("\"edges_refined\":0,") != std::string::npos);
      CHECK(c.surface.V == input.V);
      const Eigen::VectorXd area = face_areas(c.cut.tm);
      double in_disk = 0;
      for (int f = 0; f < c.cut.tm.num_faces(); ++f)
        if (c.cut.face_side[static_cast<size_t>(f)] == disk) in_disk += area[f];
      CHECK(area.sum() == doctest::Approx(1.0).epsilon(1e-12));
      REQUIRE(c.cut.face_parent.size() == static_cast<size_t>(c.cut.tm.num_faces()));
      for (int f : c.cut.face_parent) CHECK((f >= 0 && f < input.num_faces()));
      if (hair) {
        CHECK(c.json.find("\"patches_removed\":1,") != std::string::npos);
        CHECK(in_disk == 0);
        CHECK(c.lines.empty());
      } else {
        CHECK(c.json.find("\"patches_removed\":0,") != std::string::npos);
        CHECK(in_disk > 0.005);
        CHECK(in_disk < 0.02);
      }
    }
  }
}

TEST_CASE("output on the input: a closed part keeps the small patch it is cut open at") {
  // The input an octahedron, the flow's surface the same octahedron subdivided 4 times, and
  // region 1 a ball whose surface passes 1e-3 beyond the input vertex (1, 0, 0). On the input
  // region 1 is a star of near-empty triangles around that vertex, region 0 the rest: handed
  // over, region 0 would be a closed patch, which the flattening cuts open along a shortest
  // path (chair.off: a closed part of 56 faces at mean |log area| 4.46 against the flow's
  // expected 3.44). So the star stays.
  const TriangleMesh input = test::octahedron();
  const TriangleMesh surface = test::midpoint_subdivided(input, 4);
  int tip = -1;
  for (int v = 0; v < input.num_vertices(); ++v)
    if ((input.V.row(v) - Eigen::RowVector3d(1, 0, 0)).norm() < 1e-12) tip = v;
  REQUIRE(tip >= 0);
  const double r = 0.1;
  const Eigen::RowVector3d centre(1 - (r - 1e-3), 0, 0);
  Eigen::MatrixXd phi(surface.num_vertices(), 2);
  for (int v = 0; v < surface.num_vertices(); ++v) {
    const double d = (surface.V.row(v) - centre).norm() - r;
    phi.row(v) << -d, d;
  }
  const api::InputSurfaceCut c = api::cut_on_input(input, surface, phi, true, TriangleMesh{}, {});
  CAPTURE(c.json);
  CHECK(c.json.find("\"edges_refined\":0,") != std::string::npos);
  CHECK(c.json.find("\"patches_removed\":0,") != std::string::npos);
  const Eigen::VectorXd area = face_areas(c.cut.tm);
  double in_ball = 0;
  for (int f = 0; f < c.cut.tm.num_faces(); ++f)
    if (c.cut.face_side[static_cast<size_t>(f)] == 1) in_ball += area[f];
  CHECK(in_ball > 0);
  CHECK(in_ball < 1e-4 * area.sum());  // the star: below the removal's threshold
  CHECK(c.json.find("\"patch_min_area\":") != std::string::npos);
  CHECK(c.fields.front().second[tip] == 1);
}

TEST_CASE("output on the input: a small patch around a sharp cone tip is not handed over") {
  // An open square pyramid of height h (4 input faces), the flow's surface the same pyramid
  // subdivided 4 times, and region 1 the cap within 0.02 of the apex: on the input a star of 4
  // small triangles around the apex (h = 2: 0.009% of the area), under the removal's threshold
  // (the surface's mean vertex area, 0.18%). At h = 2 the apex is a cone point of angle defect
  // 4.4 (above pi): given to region 0 it would lie inside that region's chart, whose conformal
  // flattening scales the area at distance r from it by r^4.6 (r^(2(2pi/theta - 1)), theta its
  // angle sum; artdemo_nonmanifold with the flow's islands kept: tips of defect 5.3 inside
  // 100-200-face charts of mean |log area| 10-13). So the cap stays, the hole that holds the
  // cone. At h = 0.2 (defect 0.3) it goes to region 0 as before.
  for (const double h : {2.0, 0.2}) {
    TriangleMesh input;
    input.V.resize(5, 3);
    input.V << 0, 0, h, -0.5, -0.5, 0, 0.5, -0.5, 0, 0.5, 0.5, 0, -0.5, 0.5, 0;
    input.F.resize(4, 3);
    input.F << 0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1;
    const TriangleMesh surface = test::midpoint_subdivided(input, 4);
    Eigen::MatrixXd phi(surface.num_vertices(), 2);
    for (int v = 0; v < surface.num_vertices(); ++v) {
      const double d = (surface.V.row(v) - input.V.row(0)).norm() - 0.02;
      phi.row(v) << -d, d;
    }
    for (const bool multi : {true, false}) {
      const bool sharp = h > 1;
      CAPTURE(sharp);
      CAPTURE(multi);
      const api::InputSurfaceCut c =
          multi ? api::cut_on_input(input, surface, phi, true, TriangleMesh{}, {})
                : api::cut_on_input(input, surface, phi.col(1), false, TriangleMesh{}, {});
      CAPTURE(c.json);
      CHECK(c.json.find("\"edges_refined\":0,") != std::string::npos);
      const int cap = multi ? 1 : 0;  // two regions: phi < 0 is side 0
      const Eigen::VectorXd area = face_areas(c.cut.tm);
      double in_cap = 0;
      for (int f = 0; f < c.cut.tm.num_faces(); ++f)
        if (c.cut.face_side[static_cast<size_t>(f)] == cap) in_cap += area[f];
      CHECK(in_cap < area.sum() / surface.num_vertices());  // below the removal's threshold
      if (sharp) {
        CHECK(c.json.find("\"patches_removed\":0,") != std::string::npos);
        CHECK(in_cap > 0);
        CHECK(c.lines.size() == 1);  // the cap's rim
      } else {
        CHECK(c.json.find("\"patches_removed\":1,") != std::string::npos);
        CHECK(in_cap == 0);
        CHECK(c.lines.empty());
      }
    }
  }
}

// --- Results on the user's mesh (Options::output_on, issue 21) ---

TEST_CASE(
    "transfer_vertex_fields: a linear field between two triangulations of a square is exact") {
  const TriangleMesh from = unit_square_grid(7), to = unit_square_grid(11, true);
  Eigen::MatrixXd values(from.num_vertices(), 2);
  for (int v = 0; v < from.num_vertices(); ++v)
    values.row(v) << from.V(v, 0) + 2 * from.V(v, 1) - 0.5, -3 * from.V(v, 0);
  Eigen::MatrixXd points = to.V;
  points.col(2).setConstant(0.25);  // off the surface: the closest point is straight below
  FieldTransferStats stats;
  const Eigen::MatrixXd got = transfer_vertex_fields(from, values, points, &stats);
  REQUIRE(got.rows() == to.num_vertices());
  for (int v = 0; v < to.num_vertices(); ++v) {
    CHECK(got(v, 0) == doctest::Approx(to.V(v, 0) + 2 * to.V(v, 1) - 0.5).epsilon(1e-12));
    CHECK(got(v, 1) == doctest::Approx(-3 * to.V(v, 0)).epsilon(1e-12));
  }
  CHECK(stats.max_distance == doctest::Approx(0.25));
  CHECK_THROWS_AS(transfer_vertex_fields(from, values.topRows(3), points), InvalidInputError);
}

namespace {

Eigen::MatrixXi faces_of(const TriangleMesh& tm) { return tm.F; }

// Every flattened chart flip-free, the cut mesh's first vertices the input's (same order,
// same positions; then those added on its edges, see output_on_input.cpp), one parent per face.
void check_on_input(const cutflow::Result& r, const TriangleMesh& in) {
  CHECK(r.output_on == "input");
  CHECK(!r.output_transfer_json.empty());
  REQUIRE(r.cut.num_parent_vertices >= in.num_vertices());
  CHECK(r.cut.tm.V.topRows(in.num_vertices()) == in.V);
  CHECK(r.surface.num_vertices() == r.cut.num_parent_vertices);
  CHECK(r.surface.V.topRows(in.num_vertices()) == in.V);
  REQUIRE(r.cut.face_parent.size() == static_cast<size_t>(r.cut.tm.num_faces()));
  for (int f : r.cut.face_parent) {
    CHECK(f >= 0);
    CHECK(f < in.num_faces());
  }
  REQUIRE(r.flattening);
  CHECK(r.flattening->metrics.flipped_triangles == 0);
  for (const auto& ch : r.flattening->charts) {
    CHECK(ch.flipped_triangles == 0);
    CHECK(ch.disk.num_vertices() - assess_mesh_quality(ch.disk).edges + ch.disk.num_faces() == 1);
  }
}

}  // namespace

TEST_CASE(
    "output on the input: a remeshed CAD cylinder's cut and charts come back on its own vertices") {
  const TriangleMesh in = cad_cylinder(48);  // 96 vertices, 188 slivers
  cutflow::Options o;
  o.preprocessing.remesh = "adaptive";
  o.preprocessing.remesh_size = std::array<double, 2>{0.02, 0.06};
  o.init = "plane-per-component";  // the two-region flow, Dirichlet at a fixed weight
  o.energy = "dirichlet";
  o.max_iterations = 3;
  o.length_weight = 1;
  SUBCASE("two regions") {
    const cutflow::Result r = cutflow::cut(in.V, faces_of(in), o);
    CHECK(r.fields.front().first == "phi");
    CHECK(r.fields.front().second.size() == r.surface.num_vertices());
    check_on_input(r, in);
  }
  SUBCASE("N regions") {
    o.init = "normals:3";
    const cutflow::Result r = cutflow::cut(in.V, faces_of(in), o);
    CHECK(r.multi_region);
    CHECK(r.fields.front().first == "region");
    check_on_input(r, in);
  }
  SUBCASE("remeshed keeps the flow's surface") {
    o.output_on = "remeshed";
    const cutflow::Result r = cutflow::cut(in.V, faces_of(in), o);
    CHECK(r.output_on == "remeshed");
    CHECK(r.output_transfer_json.empty());
    CHECK(r.cut.num_parent_vertices > 96);
  }
}

TEST_CASE(
    "cli flow: --output-on input writes cut_mesh.obj over the input's vertices and "
    "face_parent.txt") {
  const TriangleMesh in = cad_cylinder(48);
  const std::string mesh = test::cli_scratch("cad_cylinder_on_input.off");
  test::write_off(in, mesh);
  const std::string out = test::cli_scratch("flow_output_on_input");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --remesh adaptive --remesh-size 0.02:0.06 --iters 2 --length 1 --quiet");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  std::ifstream obj(out + "/cut_mesh.obj");
  std::string line;
  std::vector<Eigen::Vector3d> v;
  long faces = 0;
  while (std::getline(obj, line)) {
    std::istringstream is(line);
    std::string tag;
    is >> tag;
    if (tag == "v") {
      Eigen::Vector3d p;
      is >> p.x() >> p.y() >> p.z();
      v.push_back(p);
    } else if (tag == "f") {
      ++faces;
    }
  }
  REQUIRE(v.size() >= 96);
  for (int i = 0; i < 96; ++i) CHECK((v[i] - in.V.row(i).transpose()).norm() < 1e-9);
  std::ifstream parents(out + "/face_parent.txt");
  long count = 0, bad = 0;
  for (int f; parents >> f; ++count) bad += f < 0 || f >= in.num_faces();
  CHECK(count == faces);
  CHECK(bad == 0);
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.find("\"output_on\":\"input\"") != std::string::npos);
  CHECK(report.find("\"output_transfer\":") != std::string::npos);
  CHECK(report.find("face_parent") == std::string::npos);  // kept out of report.json

  const std::string kept = test::cli_scratch("flow_output_on_remeshed");
  const test::RunResult k =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(kept) +
                    " --remesh adaptive --remesh-size 0.02:0.06 --iters 2 --length 1 --quiet"
                    " --output-on remeshed");
  REQUIRE(k.status == 0);
  CHECK(test::slurp(kept + "/report.json").find("\"output_on\":\"remeshed\"") != std::string::npos);
  CHECK(!std::ifstream(kept + "/face_parent.txt"));

  const test::RunResult bad_flag =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(kept) +
                    " --output-on sideways --quiet");
  CHECK(bad_flag.status == 2);
  CHECK(bad_flag.err.find("output_on (--output-on) must be input or remeshed") !=
        std::string::npos);
}

TEST_CASE("cli flow: a --penalty file is carried onto the remeshed surface (no exit 3)") {
  const TriangleMesh in = cad_cylinder(48);
  const std::string mesh = test::cli_scratch("cad_cylinder_penalty.off");
  test::write_off(in, mesh);
  const std::string eta = test::cli_scratch("cad_cylinder_penalty.txt");
  {
    std::ofstream f(eta);
    for (int v = 0; v < in.num_vertices(); ++v) f << (in.V(v, 0) > 0 ? 20 : 0) << "\n";
  }
  const std::string out = test::cli_scratch("flow_penalty_remeshed");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --remesh adaptive --remesh-size 0.02:0.06 --iters 1 --length 1 "
                    "--no-flatten --penalty " +
                    test::shell_quote(eta));
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.find("penalty: carried from the 96 loaded vertices") != std::string::npos);
  CHECK(r.err.find("eta in [0, 20]") != std::string::npos);
}
