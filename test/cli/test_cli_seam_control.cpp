// Seam control through the built binary (issue 19): --penalty (text file or PLY property),
// --hide-from (repeatable), --hide-weight, --penalty-form, --symmetry and --symmetry-tolerance.
// Bad values exit 2 (arguments) or 3 (input) with one stderr line naming the file or option and
// the defect. Every run here is --iters 0 or 1 on the bundled spot: fast.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/test_paths.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace cutflow::test;
namespace fs = std::filesystem;

namespace {

std::string spot() { return bundled_spot(); }

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

int lines_of(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// spot's vertex lines ("x y z"), in the file's order.
std::vector<std::string> spot_vertices() {
  std::ifstream in(spot());
  std::vector<std::string> v;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("v ", 0) == 0) v.push_back(line.substr(2));
  return v;
}

// A file of `count` lines "value", with line `bad_line` (1-based, 0: none) replaced by `bad`.
std::string penalty_file(const std::string& name, size_t count, int bad_line = 0,
                         const std::string& bad = "") {
  const std::string path = cli_scratch(name);
  std::ofstream out(path);
  for (size_t i = 1; i <= count; ++i) out << (static_cast<int>(i) == bad_line ? bad : "1") << "\n";
  return path;
}

// spot as an ascii PLY with a vertex property "quality" = 2 where x > 0 (value `first` at vertex
// 0).
std::string spot_ply(const std::string& name, const std::string& first = "2") {
  std::ifstream in(spot());
  std::vector<std::string> verts, faces;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("v ", 0) == 0) verts.push_back(line.substr(2));
    if (line.rfind("f ", 0) == 0) {
      std::istringstream s(line.substr(2));
      std::string a, out = "3";
      for (int k = 0; k < 3 && s >> a; ++k) out += " " + std::to_string(std::stol(a) - 1);
      faces.push_back(out);
    }
  }
  const std::string path = cli_scratch(name);
  std::ofstream out(path);
  out << "ply\nformat ascii 1.0\nelement vertex " << verts.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nproperty float quality\n"
      << "element face " << faces.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < verts.size(); ++i)
    out << verts[i] << " " << (i == 0 ? first : std::stod(verts[i]) > 0 ? "2" : "0") << "\n";
  for (const auto& f : faces) out << f << "\n";
  return path;
}

RunResult flow(const std::string& mesh, const std::string& out, const std::string& args) {
  return run_cli("flow " + shell_quote(mesh) + " -o " + shell_quote(cli_scratch(out)) +
                 " --quiet --iters 0 " + args);
}

}  // namespace

TEST_CASE("cli seam control: a bad penalty file exits 3 with one line naming the file and line") {
  const size_t n = spot_vertices().size();
  REQUIRE(n > 100);
  struct Case {
    std::string file, expect;
  };
  const std::vector<Case> cases = {
      {penalty_file("pen_short.txt", n - 1), "(the last on line " + std::to_string(n - 1) + ")"},
      {penalty_file("pen_long.txt", n + 1), "line " + std::to_string(n + 1) + ": one value more"},
      {penalty_file("pen_negative.txt", n, 7, "-2"), "line 7: '-2' is negative"},
      {penalty_file("pen_nan.txt", n, 8, "nan"), "line 8: 'nan' is not finite"},
      {penalty_file("pen_text.txt", n, 9, "high"), "line 9: 'high' is not one number"},
  };
  for (const Case& c : cases) {
    const RunResult r = flow(spot(), "pen_out", "--penalty " + shell_quote(c.file));
    CAPTURE(r.err);
    CHECK(r.status == 3);
    CHECK(lines_of(r.err) == 1);
    CHECK(contains(r.err, "penalty file " + c.file + ": "));
    CHECK(contains(r.err, c.expect));
  }
  const RunResult missing =
      flow(spot(), "pen_out", "--penalty " + shell_quote(cli_scratch("no_such.txt")));
  CAPTURE(missing.err);
  CHECK(missing.status == 3);
  CHECK(lines_of(missing.err) == 1);
  CHECK(contains(missing.err, "no_such.txt"));
  // A good file runs, and report.json names it.
  const RunResult ok =
      flow(spot(), "pen_ok", "--penalty " + shell_quote(penalty_file("pen_ok.txt", n)));
  CAPTURE(ok.err);
  CHECK(ok.status == 0);
  CHECK(contains(slurp(cli_scratch("pen_ok") + "/report.json"), "pen_ok.txt\""));
}

TEST_CASE("cli seam control: --penalty MESH.ply:NAME reads a vertex property of the input PLY") {
  const std::string ply = spot_ply("spot_painted.ply");
  const RunResult ok =
      run_cli("flow " + shell_quote(ply) + " -o " + shell_quote(cli_scratch("ply_ok")) +
              " --iters 1 --length 1 --penalty " + shell_quote(ply + ":quality"));
  CAPTURE(ok.err);
  CHECK(ok.status == 0);
  CHECK(contains(ok.err, "eta in [0, 2]"));  // the property's range reached the flow
  CHECK(contains(slurp(cli_scratch("ply_ok") + "/report.json"), "\"E_penalty\":"));
  // The OBJ input takes the property from a PLY with the same vertices in the same order.
  CHECK(flow(spot(), "ply_obj", "--penalty " + shell_quote(ply + ":quality")).status == 0);
  const RunResult absent = flow(ply, "ply_bad", "--penalty " + shell_quote(ply + ":confidence"));
  CAPTURE(absent.err);
  CHECK(absent.status == 3);
  CHECK(lines_of(absent.err) == 1);
  CHECK(contains(absent.err, "no scalar property 'confidence' (it has x, y, z, quality)"));
  const std::string negative = spot_ply("spot_negative.ply", "-1");
  const RunResult neg =
      flow(negative, "ply_neg", "--penalty " + shell_quote(negative + ":quality"));
  CAPTURE(neg.err);
  CHECK(neg.status == 3);
  CHECK(lines_of(neg.err) == 1);
  CHECK(contains(neg.err, negative + ":quality: vertex 0: value -1"));
}

TEST_CASE("cli seam control: malformed seam options exit 2 with one line naming the option") {
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"--hide-from 1,2", "--hide-from"},
      {"--hide-from 1,2,x", "--hide-from"},
      {"--hide-from views:0", "views:K"},
      {"--hide-from 3,0,0 --hide-from views:2.5", "views:K"},  // every value is checked
      {"--hide-from 3,0,0 --hide-weight -1", "--hide-weight"},
      {"--hide-from 3,0,0 --hide-weight nan", "--hide-weight"},
      {"--penalty-form sideways", "--penalty-form"},
      {"--symmetry plane:0,0,0,0", "--symmetry"},
      {"--symmetry rotation:0,0,1,1", "--symmetry"},
      {"--symmetry mirror", "--symmetry"},
      {"--symmetry auto --symmetry-tolerance 0", "--symmetry-tolerance"},
      // Options that are not repeatable are refused when given twice.
      {"--hide-weight 5 --hide-weight 6", "--hide-weight given more than once"},
      {"--penalty a.txt --penalty b.txt", "--penalty given more than once"},
      {"--symmetry auto --symmetry auto", "--symmetry given more than once"},
  };
  for (const Case& c : cases) {
    const RunResult r = flow(spot(), "bad_opts", c.args);
    CAPTURE(c.args);
    CAPTURE(r.err);
    CHECK(r.status == 2);
    CHECK(lines_of(r.err) == 1);
    CHECK(r.err.rfind("cutflow: error: ", 0) == 0);
    CHECK(contains(r.err, c.expect));
  }
}

TEST_CASE("cli seam control: --hide-from repeats, every camera reaches the run and report.json") {
  const std::string out = cli_scratch("hide_two");
  const RunResult r =
      run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
              " --iters 0 --hide-from 3,0.5,2 --hide-from -3,0,-2 --hide-from views:2");
  CAPTURE(r.err);
  REQUIRE(r.status == 0);
  CHECK(contains(r.err, "hide_from: 4 camera(s)"));
  CHECK(
      contains(slurp(out + "/report.json"), "\"hide_from\":[\"3,0.5,2\",\"-3,0,-2\",\"views:2\"]"));
}

TEST_CASE("cli seam control: a camera inside the mesh warns, one seeing nothing exits 3") {
  // Inside a convex octahedron no vertex faces the camera: nothing is visible.
  const std::string octa = cli_scratch("octahedron.obj");
  std::ofstream(octa) << "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
                         "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
  const RunResult alone = flow(octa, "hide_inside", "--hide-from 0.1,0.05,0.02");
  CAPTURE(alone.err);
  CHECK(alone.status == 3);
  CHECK(lines_of(alone.err) == 1);
  CHECK(contains(alone.err, "no vertex is visible from any of the 1 camera(s)"));
  CHECK(contains(alone.err, "is inside the mesh"));
  // spot's vertex centroid lies inside its body: with it the run goes on, status warning.
  double c[3] = {0, 0, 0};
  const std::vector<std::string> verts = spot_vertices();
  for (const auto& v : verts) {
    std::istringstream s(v);
    double x, y, z;
    s >> x >> y >> z;
    c[0] += x / verts.size(), c[1] += y / verts.size(), c[2] += z / verts.size();
  }
  std::ostringstream inside;
  inside.precision(9);
  inside << c[0] << "," << c[1] << "," << c[2];
  const std::string out = cli_scratch("hide_inside_ok");
  const RunResult both =
      run_cli("flow " + shell_quote(spot()) + " -o " + shell_quote(out) +
              " --quiet --iters 0 --hide-from 3,0,0 --hide-from " + inside.str());
  CAPTURE(both.err);
  CHECK(both.status == 0);
  const std::string report = slurp(out + "/report.json");
  CHECK(contains(report, "\"status\":\"warning\""));
  CHECK(contains(report, "is inside the mesh"));
}

TEST_CASE(
    "cli seam control: --symmetry auto refuses an asymmetric fit with exit 3 and the residual") {
  // bob_torus's best mirror plane has a residual of 0.08 mean edge lengths: accepted at the
  // default tolerance, refused at 0.01.
  CHECK(flow(bundled_mesh("bob_torus.ply"), "sym_ok", "--symmetry auto").status == 0);
  const RunResult r =
      flow(bundled_mesh("bob_torus.ply"), "sym_tight", "--symmetry auto --symmetry-tolerance 0.01");
  CAPTURE(r.err);
  CHECK(r.status == 3);
  CHECK(lines_of(r.err) == 1);
  CHECK(contains(r.err, "residual"));
  CHECK(contains(r.err, "--symmetry-tolerance"));
}
