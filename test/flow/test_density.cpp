// Space-filling curves (paper Sec. 7.4): the density source of the Yamabe equation, the length
// schedule, the smallest-edge step bound and the uniformity of the resulting curve.

#include <doctest/doctest.h>

#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_reader.h"
#include "cutflow/core/vertex_values_file.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/cutflow.h"
#include "cutflow/flow/density.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/operators.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

using namespace cutflow;

namespace {

TriangleMesh ellipsoid(int levels) {
  TriangleMesh tm = test::icosphere(levels);
  tm.V.col(0) *= 1.6;
  tm.V.col(2) *= 0.8;
  return tm;
}

std::vector<Eigen::MatrixX3d> polylines_of(const MultiCutMesh& cut, double scale) {
  std::vector<Eigen::MatrixX3d> out;
  for (const auto& line : cut_polylines(cut)) {
    Eigen::MatrixX3d p(line.size(), 3);
    for (size_t k = 0; k < line.size(); ++k) p.row(k) = cut.tm.V.row(line[k]) * scale;
    out.push_back(p);
  }
  return out;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = "density_test_" + name + ".txt";
  std::ofstream(path) << text;
  return path;
}

std::string message_of(const std::string& path, int count) {
  try {
    read_vertex_values(path, count, "density file");
  } catch (const InvalidInputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("density source: uniform and painted integrate to 4 pi, curvature is K") {
  const TriangleMesh tm = ellipsoid(2);
  const Eigen::VectorXd area = face_areas(tm);
  DensityOptions d;
  const Eigen::VectorXd K = yamabe_face_source(tm, d);
  CHECK(K.dot(area) == doctest::Approx(4 * M_PI).epsilon(1e-9));  // Gauss–Bonnet, genus 0
  CHECK(K.maxCoeff() > 2 * K.minCoeff());                         // the tips are more curved
  d.kind = DensityOptions::Kind::Uniform;
  const Eigen::VectorXd u = yamabe_face_source(tm, d);
  CHECK(u.dot(area) == doctest::Approx(4 * M_PI).epsilon(1e-12));
  CHECK(u.maxCoeff() == doctest::Approx(u.minCoeff()).epsilon(1e-12));
  d.kind = DensityOptions::Kind::Painted;
  d.vertex_weights = Eigen::VectorXd::Ones(tm.num_vertices());
  for (int v = 0; v < tm.num_vertices(); ++v)
    if (tm.V(v, 0) > 0) d.vertex_weights[v] = 10;
  const Eigen::VectorXd p = yamabe_face_source(tm, d);
  CHECK(p.dot(area) == doctest::Approx(4 * M_PI).epsilon(1e-12));
  CHECK(p.maxCoeff() == doctest::Approx(10 * p.minCoeff()).epsilon(1e-12));
  d.vertex_weights.setZero();
  CHECK_THROWS_AS(yamabe_face_source(tm, d), InvalidInputError);
  d.vertex_weights = Eigen::VectorXd::Ones(3);
  CHECK_THROWS_AS(yamabe_face_source(tm, d), InvalidInputError);
}

TEST_CASE(
    "density source: uniform density inside a circle on a flat disk gives u = c(r^2 - R^2)/4") {
  // K = 0 on the flat disk, so the curvature-driven u vanishes; the uniform density c = 4π/area
  // (unit area: c = 4π) gives ∇·∇u = c inside the cut circle of radius R, u(0) = −cR²/4.
  const TriangleMesh disk = test::flat_disk(24);
  const double R = 0.5;
  const Eigen::VectorXd phi = disk.V.leftCols(2).rowwise().norm().array() - R;
  Eigen::Index centre = 0;
  disk.V.rowwise().squaredNorm().minCoeff(&centre);
  CutFlowOptions opt;
  opt.max_iterations = 0;
  MultiRegionFlow curvature(disk, two_region_level_sets(phi), two_region_descent(opt));
  curvature.evaluate();
  CHECK(std::abs(curvature.parent_u()[centre]) < 1e-9);
  opt.density.kind = DensityOptions::Kind::Uniform;
  MultiRegionFlow uniform(disk, two_region_level_sets(phi), two_region_descent(opt));
  uniform.evaluate();
  const double area = face_areas(disk).sum();                 // ≈ π
  const double R_unit = R / std::sqrt(area);                  // the flow's unit-area radius
  const double expected = -4 * M_PI * R_unit * R_unit / 4.0;  // ≈ −0.25
  CAPTURE(uniform.parent_u()[centre]);
  CHECK(uniform.parent_u()[centre] == doctest::Approx(expected).epsilon(0.02));
}

TEST_CASE("shape derivative with a uniform density matches the finite difference") {
  // The Hadamard formula dE_D = ∮ (∂u/∂n)² w holds for any source fixed on the surface, so the
  // flow's σ is unchanged; the Neumann data v now carries the density. Central difference of E_D.
  const TriangleMesh tm = ellipsoid(4);
  DensityOptions d;
  d.kind = DensityOptions::Kind::Uniform;
  const Eigen::VectorXd rho = yamabe_face_source(tm, d);
  const Eigen::VectorXd phi = tm.V.col(0).array() - 0.5;
  const Eigen::VectorXd g = (0.3 + tm.V.col(1).array() + 0.5 * tm.V.col(2).array()).matrix();
  auto energy = [&](const Eigen::VectorXd& p) {
    DirichletSolver solver;
    return solve_yamabe(extract_cut_mesh(tm, p), rho, solver).total_dirichlet_energy();
  };
  const CutMesh cut = extract_cut_mesh(tm, phi);
  DirichletSolver solver;
  const YamabeResult y = solve_yamabe(cut, rho, solver);
  const Eigen::VectorXd sigma =
      distortion_shape_gradient(DistortionEnergy::Dirichlet, cut, y, solver, {});
  const Eigen::VectorXd ell = cut_vertex_dual_lengths(cut);
  double predicted = 0;
  for (int k = 0; k < cut.num_crossings(); ++k) {
    const auto [a, b] = cut.crossing_edges[k];
    const double t = cut.crossing_t[k];
    // |∇φ| of φ = x on the ellipsoid x²/a² + y²/b² + z²/c² = 1: the tangential part of e_x.
    const Eigen::Vector3d p = cut.tm.V.row(cut.num_parent_vertices + k);
    const Eigen::Vector3d n = Eigen::Vector3d(p.x() / 2.56, p.y(), p.z() / 0.64).normalized();
    const double grad_phi = std::sqrt(1 - n.x() * n.x());
    predicted += -ell[k] * sigma[k] * ((1 - t) * g[a] + t * g[b]) / grad_phi;
  }
  const double delta = 1e-3;
  const double measured = (energy(phi + delta * g) - energy(phi - delta * g)) / (2 * delta);
  CAPTURE(predicted);
  CAPTURE(measured);
  CHECK(std::abs(measured) > 0.1);
  CHECK(std::abs(predicted - measured) < 0.05 * std::abs(measured));
}

TEST_CASE("length schedule: geometric from FROM to TO on a ladder of 2^(1/8), then TO") {
  CHECK(scheduled_length_weight(0.05, 0.002, 100, 0) == doctest::Approx(0.05));
  CHECK(scheduled_length_weight(0.05, 0.002, 100, 100) == 0.002);
  CHECK(scheduled_length_weight(0.05, 0.002, 100, 500) == 0.002);
  const double mid = scheduled_length_weight(0.05, 0.002, 100, 50);
  CHECK(mid == doctest::Approx(std::sqrt(0.05 * 0.002)).epsilon(0.05));  // within 2^(1/16)
  double previous = 1;
  int distinct = 0;
  for (int k = 0; k <= 100; ++k) {
    const double a = scheduled_length_weight(0.05, 0.002, 100, k);
    CHECK(a <= previous);
    CHECK(a >= 0.002);
    distinct += a != previous;
    previous = a;
  }
  CHECK(distinct <= 8 * std::log2(0.05 / 0.002) + 2);
  CHECK(scheduled_length_weight(0.05, 0.002, 0, 0) == 0.002);  // span 0: off
}

TEST_CASE("cut flow: a length schedule sets alpha per record, E_total at that alpha") {
  const TriangleMesh tm = ellipsoid(3);
  CutFlowOptions opt;
  opt.density.kind = DensityOptions::Kind::Uniform;
  opt.length_weight = 0.005;
  opt.length_weight_start = 0.05;
  opt.length_schedule_span = 10;
  opt.max_iterations = 14;
  opt.stop_window = 2;  // the stop test may only end the run after the schedule
  const Eigen::VectorXd phi = tm.V.col(0).array() - 1.2;  // a small circle near the +x tip
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  flow.run();
  const auto& h = flow.history();
  REQUIRE(h.size() >= 11);
  for (size_t k = 0; k < h.size(); ++k) {
    CAPTURE(k);
    CHECK(h[k].length_weight == doctest::Approx(scheduled_length_weight(0.05, 0.005, 10, int(k))));
    CHECK(h[k].E_total ==
          doctest::Approx(h[k].E_distortion + h[k].length_weight * h[k].cut_length_normalized));
  }
  CHECK(h.back().length_weight == 0.005);
}

TEST_CASE(
    "cut flow: min_edge_move bounds every step's move of the cut by a fraction of the smallest "
    "edge") {
  const TriangleMesh tm = ellipsoid(3);
  CutFlowOptions opt;
  opt.density.kind = DensityOptions::Kind::Uniform;
  opt.length_weight = 0;  // no length step: the explicit step is the only move
  opt.min_edge_move = 0.25;
  const Eigen::VectorXd phi = tm.V.col(0).array() - 1.2;
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  flow.evaluate();
  const double min_edge = face_edge_lengths(tm).minCoeff();
  const double bound = opt.min_edge_move * min_edge;
  double largest = 0;
  for (int it = 0; it < 8; ++it) {
    const auto before = polylines_of(flow.cut(), flow.scale());
    flow.step();
    flow.evaluate();
    // Every new crossing lies within the bound of the old cut.
    TriangleMesh points;
    points.V = flow.cut().tm.V.bottomRows(flow.cut().num_crossings()) * flow.scale();
    points.F.resize(0, 3);
    largest = std::max(largest, curve_spacing(points, before).max_distance);
  }
  CAPTURE(bound);
  CAPTURE(largest);
  CHECK(largest > 0.05 * bound);   // the cut moves
  CHECK(largest <= 1.25 * bound);  // and no farther than the bound (crossing interpolation slack)
}

TEST_CASE("density file: one weight a line - wrong count, negative or NaN names the line") {
  const std::string good = write_temp("good", "# weights\n1\n\n2.5\n0\n");
  const Eigen::VectorXd w = read_vertex_values(good, 3, "density file");
  CHECK(w.size() == 3);
  CHECK(w[1] == 2.5);
  CHECK(message_of(good, 4).find("3 values (the last on line 5) for the mesh's 4 vertices") !=
        std::string::npos);
  CHECK(message_of(good, 2).find("line 5: one value more than the mesh's 2 vertices") !=
        std::string::npos);
  CHECK(message_of(write_temp("neg", "1\n-0.5\n1\n"), 3).find("line 2: '-0.5' is negative") !=
        std::string::npos);
  CHECK(message_of(write_temp("nan", "1\n1\nnan\n"), 3).find("line 3: 'nan' is not finite") !=
        std::string::npos);
  CHECK(message_of(write_temp("word", "1\n1 2\n1\n"), 3).find("line 2: '1 2' is not one number") !=
        std::string::npos);
  CHECK_THROWS_AS(read_vertex_values("no_such_density_file.txt", 3, "density file"), IoError);
  VertexValuesRules signed_values;
  signed_values.allow_negative = true;
  CHECK(read_vertex_values(write_temp("signed", "-1\n2\n"), 2, "penalty file", signed_values)[0] ==
        -1);
  for (const char* name : {"good", "neg", "nan", "word", "signed"})
    std::remove(("density_test_" + std::string(name) + ".txt").c_str());
}

TEST_CASE(
    "uniform density spaces the curve evenly: distance CV <= 0.7x the curvature-driven flow's" *
    doctest::test_suite("slow")) {
  // The target on a smooth ellipsoid (2, 1, 0.5; K from 0.06 at the flat sides to 16 at
  // the tips), from a small circle near the +x tip at length weight 0.002, both flows with the
  // same settings (the smallest-edge step bound 0.5, 600 iterations). The curvature-driven curve
  // crowds the tips; the uniform one fills the surface.
  TriangleMesh tm = test::icosphere(4);
  tm.V.col(0) *= 2.0;
  tm.V.col(2) *= 0.5;
  cutflow::Options o;
  o.init = "plane:1,0,0,1.85";
  o.energy = "dirichlet";  // the setting the target was measured with (no longer the default)
  o.length_weight = 0.002;
  o.min_edge_move = 0.5;
  o.max_iterations = 600;
  o.flatten = false;
  double cv[2] = {0, 0};
  int k = 0;
  for (const char* density : {"curvature", "uniform"}) {
    o.density = density;
    const cutflow::Result r = cutflow::cut(tm.V, tm.F, o);
    const CurveSpacing s = curve_spacing(r.surface, r.cut_polylines);
    MESSAGE(std::string(density) << ": " << r.iterations.size() - 1 << " iterations, curve length "
                                 << s.curve_length << ", mean distance " << s.mean_distance
                                 << ", cv " << s.cv);
    cv[k++] = s.cv;
  }
  CHECK(cv[0] > 0.8);  // the curvature-driven curve leaves the flat sides sparse
  CHECK(cv[1] <= 0.7 * cv[0]);
}

TEST_CASE(
    "one-sided patch: the area term's derivative matches the finite difference - a sphere patch "
    "grows towards its target") {
  // E_area = W (A/A_t − 1)²: moving the rim outward by δ changes A by ℓ δ, so dE/dδ = ℓ·dE/dA.
  OneSidedOptions o;
  o.enabled = true;
  o.target_area = 0.2;
  o.area_weight = 3;
  const double A = 0.15, h = 1e-6;
  CHECK(area_gradient(o, A) ==
        doctest::Approx((area_energy(o, A + h) - area_energy(o, A - h)) / (2 * h)).epsilon(1e-6));
  CHECK(area_gradient(o, 0.2) == 0);
  CHECK(area_gradient(o, 0.1) < 0);  // too small: σ < 0 grows side 0
  // The API on a unit sphere: a cap of radius 0.5 around the north pole, target 1.5 (≈ 12% of
  // the sphere), Dirichlet on the inside only. The patch stays one disk and grows to the target.
  const TriangleMesh tm = test::icosphere(3);
  cutflow::Options opt;
  opt.init = "patch:0,0,1,0.5";
  opt.one_sided = true;
  opt.target_area = 1.5;
  opt.length_weight = 0.01;
  opt.max_iterations = 60;
  const cutflow::Result r = cutflow::cut(tm.V, tm.F, opt);
  REQUIRE(r.flattening);
  CHECK(r.flattening->charts.size() == 1);
  CHECK(r.flattening->metrics.flipped_triangles == 0);
  const double area = face_areas(r.cut.tm).sum();
  CAPTURE(area);
  // The cap starts at 2π(1 − cos 0.5) ≈ 0.77 (49% below); measured after 60 steps at the
  // default W = 30: 1.491 (0.6% below: the inside's Dirichlet pressure balances the area term
  // short of A_t). Before the area step was capped it zig-zagged (0.73, 1.81, 0.82, ...).
  CHECK(std::abs(area / 1.5 - 1) < 0.05);
  // No zig-zag: from step 10 on the area stays within 10% of the target (measured: 7.0% at
  // most; uncapped it swung 45% either side).
  for (size_t k = 10; k < r.iterations.size(); ++k) {
    const double a = parse_json(r.iterations[k].json, "record").number_at("patch_area", 0);
    CAPTURE(k);
    CAPTURE(a);
    CHECK(std::abs(a / 1.5 - 1) < 0.1);
  }
  CHECK(r.patch_json.find("\"is_disk\":true") != std::string::npos);
  CHECK(r.cut_parent_vertex.size() < static_cast<size_t>(tm.num_vertices()));  // only the patch
  cutflow::Options bad = opt;
  bad.init = "plane:0,0,1,0";
  CHECK_THROWS_AS(cutflow::validate(bad), ArgumentError);  // --one-sided needs a patch init
  bad = opt;
  bad.target_area = -1;
  CHECK_THROWS_AS(cutflow::validate(bad), ArgumentError);
}
