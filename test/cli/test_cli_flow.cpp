// Tests of `cutflow flow` and `cutflow flatten` through the built binary: outputs, report fields,
// argument errors, multi-region and flatten-only runs.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/test_paths.h"
#include "support/xml_check.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using namespace cutflow::test;
namespace fs = std::filesystem;

namespace {

std::string spot() { return cutflow::test::bundled_spot(); }

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

// Well-formed XML, checked by a real parser (the message says where it is not).
bool is_well_formed_xml(const std::string& path) {
  const std::string error = xml_error(path);
  CAPTURE(error);
  return error.empty();
}

}  // namespace

TEST_CASE("cli flow: --iters 0 writes the initial state and every output") {
  const std::string out = cli_scratch("flow_iters0");
  const RunResult r =
      run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) + " --iters 0 --quiet");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  for (const char* f : {"report.json", "cut.obj", "cut_mesh.obj", "fields.ply", "pattern.svg"})
    CHECK(fs::exists(fs::path(out) / f));
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"status\":\"ok\""));
  CHECK(contains(report, "\"iterations\":[{\"iter\":0,"));
  CHECK(!contains(report, "\"iter\":1,"));  // no step was taken
  CHECK(contains(report, "\"stop_reason\":\"max_iterations\""));
  CHECK(contains(report, "\"init\":\"normals:8\""));   // the default init
  CHECK(contains(report, "\"energy\":\"hencky\""));    // the default energy
  CHECK(contains(report, "\"max_distortion\":null"));  // --iters 0: no distortion target
  for (const char* key :
       {"\"E_dirichlet\"", "\"E_hencky\"", "\"E_distortion\"", "\"cut_length\"", "\"E_total\"",
        "\"regions\"", "\"seconds\"", "\"stages\"", "\"charts\"", "\"flipped_triangles\"",
        "\"area_distortion_mean_abs_log\"", "\"quasi_conformal_mean\"",
        "\"symmetric_dirichlet_mean\"", "\"seam_length_over_sqrt_area\""})
    CHECK_MESSAGE(contains(report, key), key);
  const std::string obj = slurp(out + "/cut_mesh.obj");
  CHECK(contains(obj, "\nvt "));
  CHECK(contains(obj, "\ng chart_0\n"));
  CHECK(contains(slurp(out + "/cut.obj"), "\nl "));
  CHECK(contains(slurp(out + "/fields.ply"), "property double region\nproperty double u\n"));
  CHECK(is_well_formed_xml(out + "/pattern.svg"));
}

TEST_CASE("cli flow: bad arguments exit 2 with one line") {
  for (const std::string& args : std::vector<std::string>{
           "flow", "flow " + shell_quote(spot()), "flow x.obj -o d --tau -1",
           "flow x.obj -o d --bogus", "flow x.obj -o d --energy elastic",
           "flow x.obj -o d --iters many", "flow x.obj -o d --length 1 --max-distortion 0.1"}) {
    CAPTURE(args);
    const RunResult r = run_cli(args);
    CHECK(r.status == 2);
    CHECK(r.err.rfind("cutflow: error: ", 0) == 0);
  }
  CHECK(run_cli("flow --help").status == 0);
  CHECK(contains(run_cli("flow --help").out, "--init SPEC"));
}

TEST_CASE("cli flow: an unknown init exits 2 before anything is loaded or created") {
  const std::string out = cli_scratch("flow_bad_init");
  const RunResult r = run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
                              " --init sphere:1 --quiet");
  CHECK(r.status == 2);
  CAPTURE(r.err);
  CHECK(contains(r.err, "sphere:1"));
  for (const char* form :
       {"plane:", "plane-per-component", "normals:", "random:", "meancurv:", "patch:", "labels:"})
    CHECK(contains(r.err, form));  // every supported form is listed
  CHECK(!fs::exists(out));         // nothing was created
}

TEST_CASE("cli flow: a plane that misses the mesh exits 2 and says why") {
  const std::string out = cli_scratch("flow_plane_miss");
  const RunResult r = run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
                              " --init plane:0,0,1,100 --quiet");
  CHECK(r.status == 2);
  CAPTURE(r.err);
  CHECK(contains(r.err, "misses the mesh"));
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"status\":\"error\""));
}

TEST_CASE("cli flow: each energy runs and reports its distortion") {
  for (const char* energy : {"dirichlet", "rescaled", "hencky"}) {
    CAPTURE(energy);
    const std::string out = cli_scratch(std::string("flow_") + energy);
    const RunResult r = run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
                                " --iters 3 --length 0.05 --no-flatten --quiet --energy " + energy);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const std::string report = slurp(out + "/report.json");
    CHECK(contains(report, std::string("\"energy\":\"") + energy + "\""));
    CHECK(contains(report, "\"iter\":3,"));
    CHECK(!fs::exists(fs::path(out) / "pattern.svg"));  // --no-flatten
    CHECK(contains(slurp(out + "/cut_mesh.obj"), "g region_1"));
  }
}

TEST_CASE("cli flow: normals:6 runs the multi-region flow and reports patches and triple points") {
  const std::string out = cli_scratch("flow_normals");
  const RunResult r =
      run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
              " --init normals:6 --iters 3 --quiet --seam-allowance 0.01 --svg-scale 100");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  const std::string report = slurp(out + "/report.json");
  for (const char* key : {"\"regions_mode\":\"multi\"", "\"patches\"", "\"triple_points\"",
                          "\"topology_events\"", "\"iter\":3,", "\"charts\""})
    CHECK_MESSAGE(contains(report, key), key);
  CHECK(contains(slurp(out + "/fields.ply"), "property double region\n"));
  const std::string svg = slurp(out + "/pattern.svg");
  CHECK(contains(svg, "allowance"));
  CHECK(is_well_formed_xml(out + "/pattern.svg"));
}

TEST_CASE("cli flatten: flattens a labelled cut without running the flow") {
  // Label each vertex by the sign of y − 0.1, read from spot's own vertex lines.
  std::ifstream in(spot());
  const std::string labels = cli_scratch("spot_labels.txt");
  std::ofstream lab(labels);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("v ", 0) == 0) {
      double x, y, z;
      std::sscanf(line.c_str(), "v %lf %lf %lf", &x, &y, &z);
      lab << (y > 0.1 ? 1 : 0) << "\n";
    }
  lab.close();
  const std::string out = cli_scratch("flatten_labels");
  const RunResult r = run_cli("flatten " + shell_quote(spot()) + " --labels " +
                              shell_quote(labels) + " -o " + shell_quote(out) + " --quiet");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"max_iterations\":0"));
  CHECK(contains(report, "\"flipped_triangles\":0"));
  CHECK(is_well_formed_xml(out + "/pattern.svg"));
  CHECK(run_cli("flatten " + shell_quote(spot()) + " -o " + shell_quote(out)).status ==
        2);  // no --labels
}

// Issue 21: --remesh auto is the default. A clean mesh (spot) is left as it is; a CAD-style
// triangulation of slivers is remeshed, its outputs carried back onto it; --remesh none keeps it.
TEST_CASE("cli flow: at the defaults spot is not remeshed, a mesh of slivers is") {
  const std::string out = cli_scratch("flow_default_remesh_spot");
  const RunResult r = run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
                              " --iters 0 --no-flatten");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"remesh\":\"auto\""));  // options.preprocessing
  CHECK(contains(report,
                 "\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":false,\"slivers\":0,"
                 "\"faces\":5856,"));
  CHECK(!contains(report, "\"remeshed\":{"));
  CHECK(contains(slurp(out + "/fields.ply"), "element vertex 2930\n"));
  // Its edge-length warning does not advise what the run already did.
  CHECK(contains(r.err,
                 "--remesh auto keeps it (0.00% slivers, at most 1%); consider --remesh "
                 "adaptive"));
  CHECK(!contains(report, "consider --remesh\""));

  // A 40 x 1 x 1 box, two triangles per side: the 8 long faces (aspect ratio ~40) are slivers.
  const std::string box = cli_scratch("long_box.obj");
  {
    std::ofstream f(box);
    for (int k = 0; k < 8; ++k)
      f << "v " << 40 * (k & 1) << " " << ((k >> 1) & 1) << " " << ((k >> 2) & 1) << "\n";
    f << "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\n"
         "f 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  }
  const std::string remeshed = cli_scratch("flow_default_remesh_box");
  const RunResult b = run_cli("flow " + shell_quote(box) + " -o " + shell_quote(remeshed) +
                              " --iters 0 --no-flatten");
  CAPTURE(b.err);
  REQUIRE(b.status == 0);
  CHECK(contains(b.err, "--remesh auto: remeshed adaptively: 8 of 12 faces"));
  report = slurp(remeshed + "/report.json");
  CHECK(contains(report, "\"remesh_decision\":{\"mode\":\"auto\",\"remeshed\":true"));
  CHECK(contains(report, "\"remeshed\":{"));
  CHECK(contains(report, "\"output_on\":\"input\""));  // the outputs are back on the box
  CHECK(contains(slurp(remeshed + "/cut_mesh.obj"), "v 40 1 1\n"));

  const std::string kept = cli_scratch("flow_default_remesh_none");
  REQUIRE(run_cli("flow " + shell_quote(box) + " -o " + shell_quote(kept) +
                  " --iters 0 --no-flatten --remesh none --quiet")
              .status == 0);
  report = slurp(kept + "/report.json");
  CHECK(!contains(report, "\"remesh_decision\""));
  CHECK(!contains(report, "\"remeshed\":{"));
  CHECK(contains(slurp(kept + "/fields.ply"), "element vertex 8\n"));
}
