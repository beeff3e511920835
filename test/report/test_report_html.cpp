// report.html's content, read back from the page: the static summary, plots, options and pattern,
// and the 3D view's packed mesh decoded as the viewer script decodes it.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_cut_mesh.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flatten/write_pattern_pdf.h"
#include "cutflow/report/write_report_html.h"

#include <boost/property_tree/json_parser.hpp>
#include <boost/property_tree/ptree.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

using namespace cutflow;
namespace fs = std::filesystem;
namespace pt = boost::property_tree;

namespace {

FlattenResult torus_charts() {
  const TriangleMesh tm = test::torus(1.0, 0.4, 48, 20);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.1;
  return flatten_cut(extract_cut_mesh(tm, phi));
}

std::string pattern_svg_of(const FlattenResult& fr, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cutflow_test_report_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_pattern_files(dir.string(), fr, PatternSvgOptions{});
  std::ifstream in(dir / "pattern.svg");
  std::stringstream ss;
  ss << in.rdbuf();
  fs::remove_all(dir);
  return ss.str();
}

// A report.json as the flow writes it, cut down to what the page reads.
const char* kReport = R"({
  "summary":{"status":"warning","warnings":["chart 3 <tutte> fell back"],"charts":2,
             "flatten_fallbacks":1,"seam_length":12.5,"seconds":1.25,"units":null},
  "status":"warning",
  "input":{"path":"torus.obj","vertices":960,"faces":1920},
  "options":{"energy":"dirichlet","length_weight":1,"line_search":{"max_move":2}},
  "final":{"iter":2,"flatten_seconds":0.031},
  "total_seconds":1.25,
  "iterations":[
    {"iter":0,"E_total":3.5,"E_distortion":1.5,"cut_length":9,"stages":{"yamabe":0.1,"redistance":0.01}},
    {"iter":1,"E_total":3.0,"E_distortion":1.25,"cut_length":8.5,"stages":{"yamabe":0.1,"redistance":0.02}},
    {"iter":2,"E_total":2.75,"E_distortion":1.0,"cut_length":8.25,"stages":{"yamabe":0.1,"redistance":0.01}}]
})";

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string base64_decode(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = val(c);
    if (v < 0) break;  // '=' padding
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

std::uint32_t u32(const std::string& b, size_t i) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b[4 * i + k]);
  return v;
}

pt::ptree mesh_data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"mesh-data\">";
  const size_t a = html.find(open);
  REQUIRE(a != std::string::npos);
  const size_t b = html.find("</script>", a);
  std::istringstream in(html.substr(a + open.size(), b - a - open.size()));
  pt::ptree tree;
  pt::read_json(in, tree);
  return tree;
}

}  // namespace

TEST_CASE("report.html: self-contained page with summary, plots, options, stages and the pattern") {
  const FlattenResult fr = torus_charts();
  REQUIRE(fr.charts.size() >= 2);
  ReportHtmlInput in;
  in.title = "torus <test>";
  in.report_json = kReport;
  in.flat = &fr;
  in.pattern_svg = pattern_svg_of(fr, "page");
  ReportHtmlSummary s;
  const std::string html = report_html(in, {}, &s);
  CHECK(s.bytes == html.size());
  CHECK(html.rfind("<!DOCTYPE html>", 0) == 0);
  CHECK(html.find("<title>cutflow report: torus &lt;test&gt;</title>") != std::string::npos);
  // Offline: no external script, style sheet, image or module import.
  CHECK(html.find("<script src") == std::string::npos);
  CHECK(html.find("<link") == std::string::npos);
  CHECK(html.find("<img") == std::string::npos);
  CHECK(html.find("type=\"module\"") == std::string::npos);
  // The viewer is built in (this build has three.js) and inlined as classic scripts.
  REQUIRE(report_viewer_built_in());
  CHECK(s.viewer_built_in);
  CHECK(html.find("data-viewer=\"three.js 0.147.0\"") != std::string::npos);
  CHECK(html.find("THREE.OrbitControls = OrbitControls") != std::string::npos);
  CHECK(html.find("data-status=\"loading\"") != std::string::npos);
  CHECK(html.find("data-console-errors=\"0\"") != std::string::npos);
  // Static summary: status, the warning (escaped), metrics with units, input.
  CHECK(html.find("class=\"cf-badge cf-badge-warning\">warning</span>") != std::string::npos);
  CHECK(html.find("<li class=\"cf-warning\">chart 3 &lt;tutte&gt; fell back</li>") !=
        std::string::npos);
  CHECK(html.find("<tr><th>flatten_fallbacks</th><td>1</td>") != std::string::npos);
  CHECK(html.find("<tr><th>seam_length</th><td>12.5</td><td>input units</td></tr>") !=
        std::string::npos);
  CHECK(html.find("<tr><th>input.faces</th><td>1920</td>") != std::string::npos);
  // Plots over the three iterations.
  for (const char* id : {"plot-E_total", "plot-E_distortion", "plot-cut_length"})
    CHECK_MESSAGE(
        html.find(std::string("id=\"") + id + "\" data-points=\"3\"") != std::string::npos, id);
  CHECK(count(html, "<polyline class=\"cf-plot-line\"") == 3);
  // Options, nested as a.b; time per stage summed over iterations.
  CHECK(html.find("<tr><th>energy</th><td>dirichlet</td>") != std::string::npos);
  CHECK(html.find("<tr><th>line_search.max_move</th><td>2</td>") != std::string::npos);
  CHECK(html.find("<tr><th>flow: yamabe</th><td>0.3</td><td>s</td></tr>") != std::string::npos);
  CHECK(html.find("<tr><th>flow: redistance</th><td>0.04</td><td>s</td></tr>") !=
        std::string::npos);
  CHECK(html.find("<tr><th>flattening</th><td>0.031</td><td>s</td></tr>") != std::string::npos);
  // The pattern is inlined (no XML prolog), each panel filled in its chart's colour.
  CHECK(html.find("<?xml") == std::string::npos);
  for (size_t c = 0; c < fr.charts.size(); ++c) {
    const std::string id = "panel_" + std::to_string(c);
    CHECK_MESSAGE(html.find("<g id=\"" + id + "\"") != std::string::npos, id);
    CHECK_MESSAGE(html.find("#" + id + " .outline { fill: #") != std::string::npos, id);
  }
  CHECK(!s.decimated);
  CHECK(s.faces == s.faces_shown);
  CHECK(s.warnings.empty());
}

TEST_CASE("report.html: the 3D view's mesh decodes to the charts' faces, colours and cut edges") {
  const FlattenResult fr = torus_charts();
  ReportHtmlInput in;
  in.report_json = kReport;
  in.flat = &fr;
  const std::string html = report_html(in);
  const pt::ptree data = mesh_data(html);
  long faces = 0;
  for (const Chart& c : fr.charts) faces += c.disk.num_faces();
  CHECK(data.get<long>("faces") == faces);
  CHECK(data.get<long>("faces_shown") == faces);
  const std::string pos = base64_decode(data.get<std::string>("positions_u16"));
  const std::string idx = base64_decode(data.get<std::string>("faces_u32"));
  const std::string cut = base64_decode(data.get<std::string>("cut_edges_u32"));
  const std::string la = base64_decode(data.get<std::string>("log_area_i8_per_50"));
  REQUIRE(pos.size() % 6 == 0);
  const size_t nv = pos.size() / 6;
  CHECK(idx.size() == 12u * static_cast<size_t>(faces));
  CHECK(la.size() == static_cast<size_t>(faces));
  size_t charts = 0, vertices = 0, edges = 0;
  for (const auto& [key, c] : data.get_child("charts")) {
    const Chart& ch = fr.charts[charts];
    CHECK(c.get<long>("nf") == ch.disk.num_faces());
    CHECK(c.get<long>("nv") == ch.disk.num_vertices());
    CHECK(c.get<long>("ne") == static_cast<long>(ch.boundary.size()));
    CHECK(c.get<std::string>("color").size() == 7);
    // This chart's faces index only its own vertices.
    const long v0 = c.get<long>("v0"), v1 = v0 + c.get<long>("nv");
    int outside = 0;
    for (long f = c.get<long>("f0"); f < c.get<long>("f0") + c.get<long>("nf"); ++f)
      for (int k = 0; k < 3; ++k) {
        const long v = u32(idx, static_cast<size_t>(3 * f + k));
        outside += v < v0 || v >= v1;
      }
    CHECK(outside == 0);
    vertices += static_cast<size_t>(c.get<long>("nv"));
    edges += static_cast<size_t>(c.get<long>("ne"));
    ++charts;
  }
  CHECK(charts == fr.charts.size());
  CHECK(vertices == nv);
  CHECK(cut.size() == 8 * edges);
  size_t bad_edges = 0;
  for (size_t i = 0; i < 2 * edges; ++i) bad_edges += u32(cut, i) >= nv;
  CHECK(bad_edges == 0);
  // A conformal map of a torus half: area distortion is not zero everywhere.
  int nonzero = 0;
  for (char c : la) nonzero += c != 0;
  CHECK(nonzero > faces / 4);
}

TEST_CASE("report.html: a large mesh is decimated for display, and the page says so") {
  const FlattenResult fr = torus_charts();
  ReportHtmlInput in;
  in.report_json = kReport;
  in.flat = &fr;
  ReportHtmlOptions small;
  small.max_display_faces = 400;
  ReportHtmlSummary s;
  const std::string html = report_html(in, small, &s);
  CHECK(s.decimated);
  CHECK(s.faces_shown <= 400);
  CHECK(s.faces_shown > 100);
  CHECK(html.find("data-decimated=\"true\"") != std::string::npos);
  CHECK(html.find("Decimated for display: " + std::to_string(s.faces_shown) + " of " +
                  std::to_string(s.faces)) != std::string::npos);
  REQUIRE(s.warnings.size() == 1);
  CHECK(html.find(s.warnings[0]) != std::string::npos);  // in the page's warning list too
  const pt::ptree data = mesh_data(html);
  CHECK(data.get<long>("faces_shown") == s.faces_shown);
  CHECK(base64_decode(data.get<std::string>("faces_u32")).size() ==
        12u * static_cast<size_t>(s.faces_shown));
  // Smaller than the full page by the faces left out.
  const std::string full = report_html(in);
  CHECK(html.size() < full.size());
}

TEST_CASE("report.html: without charts the page still has the summary, and bad JSON is an error") {
  ReportHtmlInput in;
  in.report_json = kReport;
  const std::string html = report_html(in);
  CHECK(html.find("id=\"mesh-data\"") == std::string::npos);
  CHECK(html.find("no 3D view") != std::string::npos);
  CHECK(html.find("id=\"summary\"") != std::string::npos);
  CHECK(html.find("data-status', 'ready'") != std::string::npos);
  in.report_json = "{\"summary\":{\"status\":\"ok\"";
  CHECK_THROWS_AS(report_html(in), InvalidInputError);
  in.report_json = "{\"summary\":{\"status\":\"ok\"}} trailing";
  CHECK_THROWS_AS(report_html(in), InvalidInputError);
}

TEST_CASE("cli report.html: written beside report.json and listed among its files") {
  const std::string mesh = std::string(CUTFLOW_EXAMPLES_DATA_DIR) + "/spot.obj";
  const std::string out = test::cli_scratch("report_html_spot");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --init normals:4 --iters 2 --length 1 --quiet");  // one flow
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const std::string html = test::slurp(out + "/report.html");
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.find("\"report.html\"]") != std::string::npos);
  CHECK(html.find("<title>cutflow report: spot.obj</title>") != std::string::npos);
  CHECK(html.find("id=\"mesh-data\"") != std::string::npos);
  CHECK(html.find("<g id=\"panel_0\"") != std::string::npos);
  CHECK(html.find("data-points=\"3\"") != std::string::npos);  // iterations 0, 1, 2
  // The status in the page is report.json's.
  const size_t at = report.find("\"status\":\"");
  REQUIRE(at != std::string::npos);
  const std::string status = report.substr(at + 10, report.find('"', at + 10) - at - 10);
  CHECK(html.find("data-report-status=\"" + status + "\"") != std::string::npos);
  // pattern.pdf: a page per sheet, A4 in points.
  REQUIRE(pattern_pdf_available());
  const std::string pdf = test::slurp(out + "/pattern.pdf");
  CHECK(pdf.rfind("%PDF-", 0) == 0);
  CHECK(report.find("\"pattern.pdf\"") != std::string::npos);
  const std::regex page(R"(/Type\s*/Page[^s])"),
      a4(R"(/MediaBox\s*\[\s*0\s+0\s+595\.2\d*\s+841\.8\d*\s*\])");
  const auto pages =
      std::distance(std::sregex_iterator(pdf.begin(), pdf.end(), page), std::sregex_iterator());
  const size_t sheets_at = report.find("\"sheets\":");
  REQUIRE(sheets_at != std::string::npos);
  CHECK(pages == std::stol(report.substr(sheets_at + 9)));
  CHECK(std::regex_search(pdf, a4));
}

TEST_CASE("cli report.html: a 100k-face mesh (kitten) stays under 5 MB" *
          doctest::test_suite("slow")) {
  const std::string mesh = std::string(CUTFLOW_SHARED_DIR) + "/meshes/kitten.obj";
  const std::string out = test::cli_scratch("report_html_kitten");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --iters 0 --quiet --init plane-per-component");
  // (A plane's cut: the default normals:8 start's jagged cut splits kitten into 120,600 faces,
  // over max_display_faces, and the view is decimated; that case is tested on its own.)
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const auto bytes = fs::file_size(out + "/report.html");
  MESSAGE("kitten report.html: ", bytes, " bytes");
  CHECK(bytes < 5u * 1000 * 1000);
  const std::string html = test::slurp(out + "/report.html");
  CHECK(html.find("data-faces=\"10") != std::string::npos);  // about 106k faces, all shown
  CHECK(html.find("data-decimated=\"false\"") != std::string::npos);
}
