// Issue 14: `--glue SD` (glue_charts.h): charts glued back together along their seams, and slits
// zipped from their tips, under a bound on the pattern's symmetric Dirichlet energy.

#include <doctest/doctest.h>

#include "cutflow/flatten/chart_report.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/glue_charts.h"
#include "cutflow/geometry/topology.h"
#include "support/cli_runner.h"
#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include <cmath>

using namespace cutflow;

namespace {

bool is_disk(const TriangleMesh& tm) {
  return euler_characteristic(tm) == 1 && boundary_loops(tm).size() == 1;
}

FlattenOptions isometric(bool glue, double bound = 4.1) {
  FlattenOptions o;
  o.map = FlattenMap::Isometric;
  o.glue = glue;
  o.glue_options.max_symmetric_dirichlet = bound;
  return o;
}

}  // namespace

TEST_CASE("glue: two halves of a developable sheet glue into one disk, seams shorter by the arc") {
  const TriangleMesh sheet = test::rolled_sheet(60);
  // Cut straight across the sheet (t = 0.5055, inside one column of planar rectangles).
  Eigen::VectorXd phi(sheet.num_vertices());
  for (int v = 0; v < sheet.num_vertices(); ++v) phi[v] = double(v / 9) / 60 - 0.5055;
  const CutMesh cut = extract_cut_mesh(sheet, phi);
  const FlattenResult apart = flatten_cut(cut, isometric(false));
  const FlattenResult glued = flatten_cut(cut, isometric(true));
  REQUIRE(apart.charts.size() == 2);
  CHECK(apart.metrics.seam_length == doctest::Approx(1.5).epsilon(1e-9));
  REQUIRE(glued.charts.size() == 1);
  const Chart& c = glued.charts[0];
  CHECK(is_disk(c.disk));
  CHECK(c.disk.num_faces() == cut.tm.num_faces());
  CHECK(c.flipped_triangles == 0);
  CHECK(glued.metrics.flipped_triangles == 0);
  CHECK(c.boundary_simple);
  CHECK(c.glued_from == std::vector<int>{0, 1});
  CHECK(c.method_name() == "isometric_glued");
  CHECK(c.as_predicted());
  CHECK(glued.glue.glues == 1);
  CHECK(glued.glue.zips == 0);
  // Exactly the shared arc, whole: the seam is gone (the sheet's own boundary is no seam).
  CHECK(glued.glue.glued_length == doctest::Approx(apart.metrics.seam_length).epsilon(1e-12));
  CHECK(std::abs(glued.metrics.seam_length) < 1e-12);
  CHECK(c.glued_length == doctest::Approx(glued.glue.glued_length).epsilon(1e-12));
  CHECK(glued.metrics.symmetric_dirichlet_mean < 4.001);
  CHECK(glued.glue.symmetric_dirichlet_after ==
        doctest::Approx(glued.metrics.symmetric_dirichlet_mean).epsilon(1e-9));
  const std::string pc = per_chart_json(glued);
  CHECK(pc.find("\"glued_from\"") != std::string::npos);
  CHECK(pc.find("isometric_glued") != std::string::npos);
  CHECK(flatten_warning(glued).empty());
  // The conformal map never glues: the option is an isometric-mode stage.
  FlattenOptions conformal = isometric(true);
  conformal.map = FlattenMap::Conformal;
  CHECK(flatten_cut(cut, conformal).charts.size() == 2);
}

TEST_CASE("glue: nothing is glued when every union would exceed the bound") {
  // Two caps of a sphere: their union is not developable, so under a bound just above the
  // pattern's own energy no glue fits; the charts stay as they were.
  const TriangleMesh s = test::icosphere(3);
  const CutMesh cut = extract_cut_mesh(s, s.V.col(2).array() - 0.31);
  const FlattenResult apart = flatten_cut(cut, isometric(false));
  REQUIRE(apart.charts.size() == 2);
  const double sd = apart.metrics.symmetric_dirichlet_mean;
  const FlattenResult tight = flatten_cut(cut, isometric(true, sd + 1e-4));
  CHECK(tight.charts.size() == 2);
  CHECK(tight.glue.trials > 0);
  CHECK(tight.glue.glues + tight.glue.zips == 0);
  CHECK(tight.metrics.seam_length == doctest::Approx(apart.metrics.seam_length).epsilon(1e-12));
  CHECK(tight.metrics.symmetric_dirichlet_mean == doctest::Approx(sd).epsilon(1e-12));
  // A loose bound glues part or all of the equator; every chart a disk without flips.
  const FlattenResult loose = flatten_cut(cut, isometric(true, 6));
  MESSAGE("sphere: " << apart.charts.size() << " charts, SD " << sd
                     << "; loose: " << loose.charts.size() << " charts, seam "
                     << loose.metrics.seam_length << " of " << apart.metrics.seam_length << ", SD "
                     << loose.metrics.symmetric_dirichlet_mean);
  CHECK(loose.glue.glues == 1);
  CHECK(loose.charts.size() == 1);
  CHECK(loose.metrics.seam_length < apart.metrics.seam_length);
  CHECK(loose.metrics.seam_length ==
        doctest::Approx(apart.metrics.seam_length - loose.glue.glued_length).epsilon(1e-12));
  CHECK(loose.metrics.symmetric_dirichlet_mean <= 6);
  CHECK(loose.metrics.flipped_triangles == 0);
  for (const Chart& c : loose.charts) {
    CHECK(is_disk(c.disk));
    CHECK(c.boundary_simple);
  }
}

TEST_CASE("glue: a slit is zipped from its tip") {
  // A flat square [-1, 1]² with a slit along y = 0 from its left side to the centre: the
  // vertices on the slit (not the tip) are doubled, those below take the copies.
  const int n = 8;
  TriangleMesh sq = test::grid_mesh(
      n, n, [](double t, double z) { return Eigen::Vector3d(2 * t - 1, 2 * z - 1, 0); });
  const int nv = sq.num_vertices();
  std::vector<int> copy(nv, -1);
  int next = nv;
  for (int i = 0; i < n / 2; ++i) copy[i * (n + 1) + n / 2] = next++;  // x < 0, y = 0
  sq.V.conservativeResize(next, 3);
  std::vector<int> to_cut(next);
  for (int v = 0; v < nv; ++v) to_cut[v] = v;
  for (int v = 0; v < nv; ++v)
    if (copy[v] >= 0) {
      sq.V.row(copy[v]) = sq.V.row(v);
      to_cut[copy[v]] = v;
    }
  for (int f = 0; f < sq.num_faces(); ++f) {
    const double cy = (sq.V(sq.F(f, 0), 1) + sq.V(sq.F(f, 1), 1) + sq.V(sq.F(f, 2), 1)) / 3;
    if (cy < 0)
      for (int k = 0; k < 3; ++k)
        if (copy[sq.F(f, k)] >= 0) sq.F(f, k) = copy[sq.F(f, k)];
  }
  REQUIRE(is_disk(sq));
  const FlattenDiskResult flat = flatten_disk(sq);
  REQUIRE(flat.flipped_triangles == 0);
  const IsometricMapResult iso = isometric_map(sq, flat.uv, flat.boundary);
  REQUIRE(iso.started);
  std::vector<Chart> charts(1);
  Chart& c = charts[0];
  c.disk = sq;
  c.vertex_to_cut = to_cut;
  for (int f = 0; f < sq.num_faces(); ++f) c.face_to_cut.push_back(f);
  c.uv = iso.uv;
  c.boundary = flat.boundary;
  c.isometric = true;
  Eigen::MatrixXd corners(3 * sq.num_faces(), 2);
  for (int f = 0; f < sq.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) corners.row(3 * f + k) = iso.uv.row(sq.F(f, k));
  c.metrics = distortion_metrics(sq, corners);
  const double sd_slit = c.metrics.symmetric_dirichlet_mean;
  REQUIRE(c.boundary.size() == 4 * n + 2 * (n / 2));
  const GlueChartsResult r = glue_charts(charts);
  MESSAGE("slit square: SD " << sd_slit << " -> " << r.symmetric_dirichlet_after << ", " << r.zips
                             << " zips, " << r.glued_length << " closed");
  REQUIRE(charts.size() == 1);
  CHECK(r.zips >= 1);
  CHECK(r.glues == 0);
  CHECK(r.glued_length == doctest::Approx(1.0).epsilon(1e-12));  // the whole slit
  const Chart& z = charts[0];
  CHECK(is_disk(z.disk));
  CHECK(z.disk.num_vertices() == nv);
  CHECK(z.boundary.size() == 4 * n);
  CHECK(z.flipped_triangles == 0);
  CHECK(z.boundary_simple);
  CHECK(z.metrics.symmetric_dirichlet_mean < 4.001);  // the flat square, undistorted
  CHECK(z.boundary_length == doctest::Approx(8.0).epsilon(1e-12));
  CHECK(z.glued_from == std::vector<int>{0});
}

TEST_CASE("glue: --glue needs --map isometric and a bound above 4") {
  const std::string out = test::cli_scratch("glue_bad");
  const std::string spot = test::shell_quote(test::bundled_spot());
  const test::RunResult a = test::run_cli("flow " + spot + " -o " + out + " --glue 4.1");
  CHECK(a.status == 2);
  CHECK(a.err.find("glue (--glue)") != std::string::npos);
  const test::RunResult b =
      test::run_cli("flow " + spot + " -o " + out + " --map isometric --glue 3.9");
  CHECK(b.status == 2);
  CHECK(b.err.find("glue (--glue) must be") != std::string::npos);
}
