// --uv atlas: charts packed into [0,1]² at one texel density, padded apart, orientation kept.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/pack_atlas.h"

#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

using namespace cutflow;

namespace {

// A torus cut by two planes into four pieces: charts of different sizes.
FlattenResult four_charts() {
  const TriangleMesh tm = test::torus(1.0, 0.4, 48, 20);
  Eigen::VectorXd phi(tm.num_vertices());
  for (int v = 0; v < tm.num_vertices(); ++v)
    phi[v] = std::sin(1.5 * std::atan2(tm.V(v, 1), tm.V(v, 0)) + 0.3);
  return flatten_cut(extract_cut_mesh(tm, phi));
}

double signed_area(const Eigen::MatrixX2d& uv, const TriangleMesh& disk, int f) {
  const Eigen::RowVector2d a = uv.row(disk.F(f, 0)), b = uv.row(disk.F(f, 1)),
                           c = uv.row(disk.F(f, 2));
  return 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

}  // namespace

TEST_CASE("atlas: charts in the unit square, padded apart, one scale, orientation and area kept") {
  const FlattenResult fr = four_charts();
  REQUIRE(fr.charts.size() >= 3);
  AtlasOptions opt;
  opt.resolution = 512;
  opt.padding = 6;
  const Atlas atlas = pack_atlas(fr, opt);
  REQUIRE(atlas.chart_uv.size() == fr.charts.size());
  CHECK(atlas.texels_per_unit > 0);
  double area = 0, area_in = 0;
  int outside = 0, orientation_changed = 0, off_scale = 0;
  for (size_t c = 0; c < fr.charts.size(); ++c) {
    const Chart& ch = fr.charts[c];
    const Eigen::MatrixX2d& uv = atlas.chart_uv[c];
    const double pad_uv = 0.5 * opt.padding / opt.resolution - 1e-12;
    for (int v = 0; v < uv.rows(); ++v)
      outside +=
          uv(v, 0) < pad_uv || uv(v, 1) < pad_uv || uv(v, 0) > 1 - pad_uv || uv(v, 1) > 1 - pad_uv;
    const double k = atlas.texels_per_unit / opt.resolution;  // atlas units per input unit
    for (int f = 0; f < ch.disk.num_faces(); ++f) {
      const double a0 = signed_area(ch.uv, ch.disk, f), a1 = signed_area(uv, ch.disk, f);
      orientation_changed += (a0 > 0) != (a1 > 0);
      off_scale += std::abs(a1 - a0 * k * k) > 1e-9 * std::max(1.0, std::abs(a0 * k * k)) + 1e-15;
      area += std::abs(a1);
      area_in += std::abs(a0);
    }
  }
  CHECK(outside == 0);
  CHECK(orientation_changed == 0);
  CHECK(off_scale == 0);  // a similarity per chart, the same scale for all
  CHECK(atlas.utilization == doctest::Approx(area).epsilon(1e-9));
  CHECK(atlas.utilization > 0.3);
  CHECK(atlas.utilization < 1.0);
  // Any two charts are at least `padding` texels apart (Chebyshev distance, vertices).
  double closest = 1e300;
  for (size_t a = 0; a < fr.charts.size(); ++a)
    for (size_t b = a + 1; b < fr.charts.size(); ++b)
      for (int i : fr.charts[a].boundary)
        for (int j : fr.charts[b].boundary) {
          const Eigen::RowVector2d d =
              (atlas.chart_uv[a].row(i) - atlas.chart_uv[b].row(j)) * opt.resolution;
          closest = std::min(closest, std::max(std::abs(d.x()), std::abs(d.y())));
        }
  CHECK(closest >= opt.padding - 1e-6);
  // Corner UVs follow the charts.
  const FlattenResult tex = with_atlas_uv(fr, atlas);
  const Chart& ch = tex.charts[0];
  CHECK((tex.corner_uv.row(3 * ch.face_to_cut[0]) - ch.uv.row(ch.disk.F(0, 0))).norm() == 0);
  // More padding: less room, lower utilization.
  opt.padding = 40;
  CHECK(pack_atlas(fr, opt).utilization < atlas.utilization);
}

TEST_CASE("atlas: resolution and padding out of range are argument errors naming the option") {
  const FlattenResult fr = four_charts();
  AtlasOptions opt;
  opt.resolution = 8;
  CHECK_THROWS_WITH_AS(pack_atlas(fr, opt), doctest::Contains("--atlas-resolution"), ArgumentError);
  opt.resolution = 256;
  opt.padding = 33;
  CHECK_THROWS_WITH_AS(pack_atlas(fr, opt), doctest::Contains("--padding"), ArgumentError);
  opt.padding = -1;
  CHECK_THROWS_WITH_AS(pack_atlas(fr, opt), doctest::Contains("--padding"), ArgumentError);
}

TEST_CASE(
    "cli atlas: --uv atlas writes cut_mesh.obj's vt in the unit square and reports the "
    "utilization") {
  const std::string mesh = std::string(CUTFLOW_EXAMPLES_DATA_DIR) + "/spot.obj";
  const std::string out = test::cli_scratch("atlas_spot");
  const test::RunResult r = test::run_cli(
      "flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
      " --init normals:4 --iters 2 --uv atlas --atlas-resolution 512 --padding 4 --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.find("\"atlas\":{\"resolution\":512,\"padding\":4,\"utilization\":0.") !=
        std::string::npos);
  CHECK(report.find("\"uv\":\"atlas\"") != std::string::npos);
  std::istringstream obj(test::slurp(out + "/cut_mesh.obj"));
  std::string line;
  int vt = 0, outside = 0;
  while (std::getline(obj, line))
    if (line.rfind("vt ", 0) == 0) {
      std::istringstream in(line.substr(3));
      double u = -1, v = -1;
      in >> u >> v;
      ++vt;
      outside += !(u >= 0 && u <= 1 && v >= 0 && v <= 1);
    }
  CHECK(vt > 1000);
  CHECK(outside == 0);
}

TEST_CASE("cli atlas: bad --uv, --padding and --atlas-resolution exit 2 naming the option") {
  const std::string mesh = std::string(CUTFLOW_EXAMPLES_DATA_DIR) + "/spot.obj";
  const std::string out = test::shell_quote(test::cli_scratch("atlas_bad"));
  for (const auto& [args, flag] : std::vector<std::pair<std::string, std::string>>{
           {"--uv texture", "--uv"},
           {"--padding 2", "--padding"},
           {"--uv atlas --padding 1000", "--padding"},
           {"--uv atlas --atlas-resolution 4", "--atlas-resolution"}}) {
    const test::RunResult r =
        test::run_cli("flow " + test::shell_quote(mesh) + " -o " + out + " " + args);
    CHECK_MESSAGE(r.status == 2, args);
    CHECK_MESSAGE(r.err.find(flag) != std::string::npos, args, ": ", r.err);
  }
}
