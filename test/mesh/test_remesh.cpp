// Tests of the preprocessing (paper Sec. 6.1): isotropic remeshing, curvature-driven refinement,
// the triangulation quality report, and the per-component default initialization.

#include <doctest/doctest.h>

#include "support/test_paths.h"

#include "cutflow/flow/initialize.h"
#include "cutflow/flow/multi_region_flow.h"
#include "cutflow/geometry/curvature.h"
#include "cutflow/geometry/operators.h"
#include "cutflow/geometry/topology.h"
#include "cutflow/mesh/load_mesh.h"
#include "cutflow/mesh/mesh_conversion.h"
#include "cutflow/mesh/mesh_quality.h"
#include "cutflow/mesh/remesh.h"
#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include <algorithm>
#include <cmath>
#include <string>

using namespace cutflow;

namespace {

double total_area(const TriangleMesh& tm) { return face_areas(tm).sum(); }

// Two meshes as one (b's indices shifted), b translated by `offset`.
TriangleMesh disjoint_union(const TriangleMesh& a, const TriangleMesh& b,
                            const Eigen::RowVector3d& offset) {
  TriangleMesh out;
  out.V.resize(a.V.rows() + b.V.rows(), 3);
  out.V << a.V, b.V.rowwise() + offset;
  out.F.resize(a.F.rows() + b.F.rows(), 3);
  out.F << a.F, b.F.array() + static_cast<int>(a.V.rows());
  return out;
}

}  // namespace

TEST_CASE("remesh: spot at target 1.0 keeps area and genus, makes edge lengths more uniform") {
  const LoadResult loaded = load_mesh(cutflow::test::bundled_spot());
  const TriangleMesh before = to_triangle_mesh(loaded.mesh);
  const RemeshResult r = remesh_isotropic(loaded.mesh, RemeshOptions{});
  const TriangleMesh after = to_triangle_mesh(r.mesh);
  CHECK(r.faces_before == before.num_faces());
  CHECK(r.faces_after == after.num_faces());
  CHECK(r.target_edge_length == doctest::Approx(mean_edge_length(before)));
  const double a0 = total_area(before), a1 = total_area(after);
  CAPTURE(a0);
  CAPTURE(a1);
  CHECK(std::abs(a1 - a0) < 0.02 * a0);
  CHECK(euler_characteristic(after) == euler_characteristic(before));
  const std::vector<char> boundary = boundary_vertex_flags(after);
  CHECK(std::count(boundary.begin(), boundary.end(), 1) == 0);  // still closed
  int components = 0;
  vertex_components(after, &components);
  CHECK(components == 1);
  const MeshQualityReport q0 = assess_mesh_quality(before), q1 = assess_mesh_quality(after);
  CAPTURE(q0.edge_length_cv);
  CAPTURE(q1.edge_length_cv);
  CAPTURE(q0.edge_length_ratio_p99_p1);
  CAPTURE(q1.edge_length_ratio_p99_p1);
  CHECK(q1.edge_length_cv < 0.8 * q0.edge_length_cv);
  CHECK(q1.edge_length_ratio_p99_p1 < q0.edge_length_ratio_p99_p1);
  CHECK(r.mean_edge_after == doctest::Approx(r.target_edge_length).epsilon(0.25));
}

TEST_CASE("remesh: an open cylinder keeps its boundary circles") {
  const TriangleMesh cyl = test::open_cylinder(2.0, 24, 8);
  const RemeshResult r = remesh_isotropic(to_surface_mesh(cyl), RemeshOptions{0.5, 3, true});
  const TriangleMesh after = to_triangle_mesh(r.mesh);
  CHECK(after.num_faces() > 2 * cyl.num_faces());  // half the edge length: about 4× the faces
  const std::vector<char> boundary = boundary_vertex_flags(after);
  int on_boundary = 0;
  for (int v = 0; v < after.num_vertices(); ++v) {
    if (!boundary[v]) continue;
    ++on_boundary;
    CAPTURE(v);
    const double z = after.V(v, 2);
    const double z_min = cyl.V.col(2).minCoeff(), z_max = cyl.V.col(2).maxCoeff();
    CHECK((std::abs(z - z_min) < 1e-9 || std::abs(z - z_max) < 1e-9));
    CHECK(after.V.row(v).head<2>().norm() <= 1.0 + 1e-9);  // on the input's polygon
  }
  CHECK(on_boundary >= 2 * 24);
  CHECK(euler_characteristic(after) == 0);
}

TEST_CASE("refine_curvature: a coarse icosphere ends below the bound, same surface") {
  const TriangleMesh ico = test::icosphere(1);
  const double bound = 0.05;
  const double k0 = face_gaussian_curvature(ico).cwiseAbs().maxCoeff();
  REQUIRE(k0 > bound);
  CurvatureRefineOptions opt;
  opt.bound = bound;
  const CurvatureRefineResult r = refine_curvature(ico, opt);
  CAPTURE(r.rounds);
  CAPTURE(r.faces_after);
  CHECK(r.converged);
  CHECK_FALSE(r.cap_hit);
  CHECK(r.max_abs_curvature_before == doctest::Approx(k0));
  const Eigen::VectorXd K = face_gaussian_curvature(r.mesh);
  CHECK(K.cwiseAbs().maxCoeff() < bound);
  CHECK(r.max_abs_curvature_after == doctest::Approx(K.cwiseAbs().maxCoeff()));
  CHECK(K.sum() == doctest::Approx(4 * M_PI));                    // Gauss–Bonnet still holds
  CHECK(total_area(r.mesh) == doctest::Approx(total_area(ico)));  // points on straight edges
  CHECK(euler_characteristic(r.mesh) == 2);
  CHECK(r.faces_after > ico.num_faces());
}

TEST_CASE("refine_curvature: the face cap stops refinement and is reported") {
  const TriangleMesh ico = test::icosphere(0);
  CurvatureRefineOptions opt;
  opt.bound = 1e-3;
  opt.max_faces = 100;
  const CurvatureRefineResult r = refine_curvature(ico, opt);
  CHECK(r.cap_hit);
  CHECK_FALSE(r.converged);
  CHECK(r.faces_after <= 100);
  CHECK(r.max_abs_curvature_after < r.max_abs_curvature_before);
}

TEST_CASE("assess_mesh_quality: a good icosphere passes, a squashed one is flagged") {
  const TriangleMesh good = test::icosphere(2);
  const MeshQualityReport q = assess_mesh_quality(good);
  CHECK(q.slivers == 0);
  CHECK(q.max_valence == 6);
  CHECK(q.warnings.empty());
  CHECK(q.edges == 3 * good.num_faces() / 2);

  TriangleMesh squashed = good;
  squashed.V.col(2) *= 0.002;  // a pancake: the rim's faces become needles
  const MeshQualityReport s = assess_mesh_quality(squashed);
  CAPTURE(s.max_aspect_ratio);
  CHECK(s.slivers > 0);
  CHECK(s.max_aspect_ratio > 20);
  REQUIRE_FALSE(s.warnings.empty());
  CHECK(s.warnings[0].find("slivers") != std::string::npos);
  CHECK(s.to_json().find("\"slivers\":") != std::string::npos);
}

TEST_CASE("init: the default cuts each of two far-apart spheres") {
  const TriangleMesh a = test::icosphere(3);
  TriangleMesh b = test::icosphere(2);
  b.V *= 0.3;  // small and far: a global plane through the centroid would miss it
  const TriangleMesh tm = disjoint_union(a, b, Eigen::RowVector3d(10, 4, 0));
  CHECK(effective_init_spec(tm, "") == "plane-per-component");
  CHECK(effective_init_spec(a, "").rfind("plane:", 0) == 0);  // connected: spelled out as before
  const Eigen::VectorXd phi = initial_level_set(tm, "");
  const int na = a.num_vertices();
  CHECK(phi.head(na).minCoeff() < 0);
  CHECK(phi.head(na).maxCoeff() > 0);
  CHECK(phi.tail(b.num_vertices()).minCoeff() < 0);
  CHECK(phi.tail(b.num_vertices()).maxCoeff() > 0);

  CutFlowOptions opt;
  opt.max_iterations = 3;
  opt.stop_window = 0;
  MultiRegionFlow flow(tm, two_region_level_sets(phi), two_region_descent(opt));
  flow.run();
  for (const auto& rec : flow.history()) {
    CAPTURE(rec.iter);
    CHECK(rec.cut_loops == 2);  // one seam per sphere, kept by the flow
  }
  const Eigen::VectorXd phi_end = flow.phi().col(0);
  CHECK(phi_end.tail(b.num_vertices()).minCoeff() < 0);
  CHECK(phi_end.tail(b.num_vertices()).maxCoeff() > 0);
}

TEST_CASE("cli flow: --remesh and --refine-curvature run on the preprocessed surface") {
  // A squashed icosphere: slivers in the input (warned about), fixed by remeshing.
  TriangleMesh tm = test::icosphere(2);
  tm.V.col(2) *= 0.05;
  const std::string mesh = test::cli_scratch("pancake.off");
  test::write_off(tm, mesh);
  const std::string out = test::cli_scratch("flow_remesh");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --remesh 1 --refine-curvature 0.25 --iters 1 --no-flatten");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  CHECK(r.err.find("warning:") != std::string::npos);  // not --quiet: warnings on stderr
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.find("\"quality\":{\"faces\":320") != std::string::npos);
  CHECK(report.find("\"warnings\":[\"") != std::string::npos);
  CHECK(report.find("\"remeshed\":{\"vertices_before\":162,\"faces_before\":320") !=
        std::string::npos);
  CHECK(report.find("\"refine_curvature\":{\"bound\":0.25,") != std::string::npos);
  // By default (--output-on input) fields.ply is back on the input's 162 vertices, with those
  // added on its edges after them (report.json output_transfer.vertices_added); with
  // --output-on remeshed it stays on the preprocessed surface.
  const size_t added_at = report.find("\"vertices_added\":");
  REQUIRE(added_at != std::string::npos);
  const int added = std::stoi(report.substr(added_at + 17));
  CHECK(test::slurp(out + "/fields.ply")
            .find("element vertex " + std::to_string(162 + added) + "\n") != std::string::npos);
  const std::string kept = test::cli_scratch("flow_remesh_kept");
  const test::RunResult k =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(kept) +
                    " --remesh 1 --refine-curvature 0.25 --iters 1 --no-flatten"
                    " --output-on remeshed --quiet");
  REQUIRE(k.status == 0);
  CHECK(test::slurp(kept + "/fields.ply").find("element vertex 162\n") == std::string::npos);

  const test::RunResult bad = test::run_cli("flow " + test::shell_quote(mesh) + " -o " +
                                            test::shell_quote(out) + " --remesh 0 --quiet");
  CHECK(bad.status == 2);
}
