// The one-call API (include/cutflow/cutflow.h): validation, cut on arrays, cancellation, the
// report, write_outputs and the CGAL view of the result.
#include <doctest/doctest.h>

#include "cutflow/core/errors.h"
#include "cutflow/cutflow.h"
#include "support/mesh_generators.h"
#include "support/test_paths.h"

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace cutflow;

namespace {

std::string message_of(const Options& o) {
  try {
    validate(o);
  } catch (const ArgumentError& e) {
    return e.what();
  }
  return "";
}

Result sphere_result(int iterations, const IterationCallback& cb = {}) {
  const TriangleMesh s = test::icosphere(3);
  Options o;
  o.init = "";  // the two-region plane (spelled out in the result), Dirichlet at weight 1: one flow
  o.energy = "dirichlet";
  o.max_iterations = iterations;
  o.length_weight = 1.0;  // a fixed weight (one flow, no distortion-target stages)
  return cut(s.V, s.F, o, cb);
}

}  // namespace

TEST_CASE("api: options are validated in the library, naming the field and the CLI flag") {
  CHECK(message_of(Options{}).empty());
  Options o;
  o.max_iterations = -1;
  CHECK(message_of(o) == "max_iterations (--iters) must be >= 0");
  o = Options{};
  o.redistance_band = -2;
  CHECK(message_of(o) == "redistance_band (--band) must be >= 0");
  o = Options{};
  o.pattern.svg_scale = 0;
  CHECK(message_of(o) == "pattern.svg_scale (--svg-scale) must be > 0");
  o = Options{};
  o.init = "normals:4";
  o.step_control = "fixed";  // the N-region flow takes the fixed step too
  CHECK(message_of(o).empty());
  o.step_control = "armijo";
  CHECK(message_of(o).find("armijo") != std::string::npos);
  o = Options{};
  o.init = "sphere:1";
  CHECK(message_of(o).find("sphere:1") != std::string::npos);
  o = Options{};
  o.energy = "elastic";
  CHECK_THROWS_AS(validate(o), ArgumentError);
  const TriangleMesh s = test::icosphere(1);
  o = Options{};
  o.time_step = 0;
  CHECK_THROWS_AS(cut(s.V, s.F, o), ArgumentError);  // before any work
}

TEST_CASE("api: cut on arrays gives the cut in input units, charts with UVs and the report") {
  const Result r = sphere_result(3);
  CHECK(r.status == "ok");
  CHECK(r.stop_reason == "max_iterations");
  REQUIRE(r.iterations.size() == 4);  // the initial cut and three steps
  CHECK(r.iterations.back().iter == 3);
  CHECK(r.options.init.rfind("plane:", 0) == 0);  // spelled out
  REQUIRE(r.options.length_weight);
  CHECK(*r.options.length_weight == 1.0);
  REQUIRE(!r.cut_polylines.empty());
  for (const auto& line : r.cut_polylines)
    for (Eigen::Index k = 0; k < line.rows(); ++k)
      CHECK(line.row(k).norm() == doctest::Approx(1).epsilon(0.05));  // on the unit sphere
  REQUIRE(r.flattening);
  CHECK(r.flattening->charts.size() >= 2);
  CHECK(r.flattening->corner_uv.rows() == 3 * r.cut.tm.num_faces());
  CHECK(r.fields.size() == 2);
  CHECK(r.fields[0].first == "phi");
  const std::string report = report_json(r);
  for (const char* key : {"\"max_iterations\":3", "\"time_step\":0.0625", "\"length_weight\":1",
                          "\"regions_mode\":\"two\"", "\"path\":\"\"", "\"per_chart\":"})
    CHECK_MESSAGE(report.find(key) != std::string::npos, key);
}

TEST_CASE("api: a callback returning false stops the flow with the state so far") {
  int calls = 0;
  const Result r = sphere_result(20, [&](const Iteration& it) {
    ++calls;
    return it.iter < 2;
  });
  CHECK(calls == 3);
  CHECK(r.stop_reason == "interrupted");
  CHECK(r.status == "interrupted");
  CHECK(r.iterations.size() == 3);
  CHECK(r.flattening);  // the best state so far is still cut and flattened
}

TEST_CASE("api: write_outputs writes the CLI's files and to_surface_mesh carries the maps") {
  Result r = sphere_result(1);
  const std::string dir = (std::filesystem::temp_directory_path() / "cutflow_api_outputs").string();
  std::filesystem::remove_all(dir);
  write_outputs(r, dir);
  for (const char* f : {"report.json", "cut.obj", "cut_mesh.obj", "fields.ply", "pattern.svg",
                        "pattern.dxf", "seams.json", "preview.png"})
    CHECK_MESSAGE(std::filesystem::exists(dir + "/" + f), f);
  std::ifstream in(dir + "/report.json");
  std::stringstream text;
  text << in.rdbuf();
  CHECK(text.str() == report_json(r));  // the pattern summary is recorded in r
  REQUIRE(r.pattern);
  const Mesh m = to_surface_mesh(r);
  CHECK(static_cast<int>(m.number_of_faces()) == r.cut.tm.num_faces());
  const auto phi = m.property_map<VertexIndex, double>("v:phi");
  const auto chart = m.property_map<FaceIndex, int>("f:chart");
  const auto uv = m.property_map<HalfedgeIndex, Eigen::Vector2d>("h:uv");
  REQUIRE((phi.second && chart.second && uv.second));
  for (FaceIndex f : m.faces()) {
    CHECK(chart.first[f] == r.flattening->face_chart[static_cast<int>(f)]);
    const HalfedgeIndex h = m.halfedge(f);
    const int fi = static_cast<int>(f);
    int k = 0;
    while (r.cut.tm.F(fi, k) != static_cast<int>(m.target(h))) ++k;
    CHECK((uv.first[h] - r.flattening->corner_uv.row(3 * fi + k).transpose()).norm() == 0);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("api: bad meshes and files fail with the loader's one-line reason") {
  const TriangleMesh s = test::icosphere(1);
  Eigen::MatrixXi F = s.F;
  F(0, 0) = 1000;
  CHECK_THROWS_AS(cut(s.V, F, Options{}), InvalidInputError);
  Result r;
  CHECK_THROWS_AS(cut_file(r, "/nonexistent/mesh.obj", Options{}), IoError);
  CHECK(r.status == "error");
  CHECK(r.error.find("/nonexistent/mesh.obj") != std::string::npos);
  CHECK(report_json(r).find("\"status\":\"error\"") != std::string::npos);
}

TEST_CASE("api: N regions from cut_file report the regions field and triple points") {
  Options o;
  o.init = "normals:4";
  o.max_iterations = 1;
  const Result r = cut_file(test::bundled_spot(), o);
  CHECK(r.multi_region);
  CHECK(r.input);
  CHECK(r.fields[0].first == "region");
  CHECK(r.flattening->charts.size() >= 4);
  CHECK(report_json(r).find("\"regions_mode\":\"multi\"") != std::string::npos);
}

TEST_CASE("api: flow off flattens given labels directly, a single label included") {
  const TriangleMesh s = test::icosphere(3);
  const auto dir = std::filesystem::temp_directory_path() / "cutflow_api_labels";
  std::filesystem::create_directories(dir);
  for (int regions : {1, 2}) {
    CAPTURE(regions);
    const std::string file = (dir / ("labels" + std::to_string(regions) + ".txt")).string();
    std::ofstream out(file);
    for (int v = 0; v < s.num_vertices(); ++v)
      out << (regions == 2 && s.V(v, 2) > 0.2 ? 1 : 0) << "\n";
    out.close();
    Options o;
    o.init = "labels:" + file;
    o.flow = false;
    const Result r = cut(s.V, s.F, o);
    CHECK(r.iterations.empty());  // no flow, no Yamabe solve
    REQUIRE(r.flattening);
    CHECK(r.flattening->charts.size() >= static_cast<size_t>(regions));
    CHECK(r.flattening->metrics.flipped_triangles == 0);
    CHECK(r.cut_polylines.size() == static_cast<size_t>(regions - 1));
    const std::string report = report_json(r);
    CHECK(report.find("\"final\":{\"charts\":") != std::string::npos);
    CHECK(report.find("\"flow\":false") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}
