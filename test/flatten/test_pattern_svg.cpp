// The printed pattern, read back from the files as a person's software would: pattern.svg is
// parsed as XML (Boost.PropertyTree), every text's box is rebuilt from its attributes, and the
// outlines' areas are measured on the page.

#include <doctest/doctest.h>

#include "support/cli_runner.h"
#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/flatten/write_pattern.h"
#include "cutflow/flatten/write_preview.h"

#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

using namespace cutflow;
namespace pt = boost::property_tree;
namespace fs = std::filesystem;

namespace {

struct Box {
  std::array<Eigen::Vector2d, 4> c;  // corners on the page
  std::string text, css;
};

struct Svg {
  double width_mm = 0, height_mm = 0;
  std::vector<Box> texts;
  std::map<std::string, std::vector<std::vector<Eigen::Vector2d>>>
      outlines;                          // panel id → outline loops
  std::map<std::string, int> panel_ids;  // panel id → panel-id texts inside its group
  std::map<std::string, Eigen::Vector2d> panel_id_at;  // centre of the panel-id text
  bool scale_bar = false;
  double bar_length = 0;
  std::string bar_text;
};

std::string attr(const pt::ptree& node, const std::string& name) {
  return node.get<std::string>("<xmlattr>." + name, "");
}

std::vector<Eigen::Vector2d> parse_path(const std::string& d) {
  std::vector<Eigen::Vector2d> loop;
  std::istringstream in(d);
  std::string tok;
  while (in >> tok) {
    if (tok == "M" || tok == "L") {
      double x = 0, y = 0;
      in >> x >> y;
      loop.emplace_back(x, y);
    }
  }
  return loop;
}

// A text's box as documented in write_pattern.h: textLength wide, font-size tall from 0.86 em
// above the baseline, centred on x, turned by rotate(a cx cy).
Box text_box(const pt::ptree& node) {
  const double x = std::stod(attr(node, "x")), y = std::stod(attr(node, "y"));
  const double h = std::stod(attr(node, "font-size")), w = std::stod(attr(node, "textLength"));
  CHECK(attr(node, "text-anchor") == "middle");
  double a = 0, cx = 0, cy = 0;
  const std::string tr = attr(node, "transform");
  if (!tr.empty()) {
    REQUIRE(tr.rfind("rotate(", 0) == 0);
    std::istringstream in(tr.substr(7));
    in >> a >> cx >> cy;
  }
  const double r = a * M_PI / 180;
  Box b;
  const Eigen::Vector2d local[4] = {{x - w / 2, y - 0.86 * h},
                                    {x + w / 2, y - 0.86 * h},
                                    {x + w / 2, y + 0.14 * h},
                                    {x - w / 2, y + 0.14 * h}};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d q = local[k] - Eigen::Vector2d(cx, cy);
    b.c[k] = Eigen::Vector2d(cx + std::cos(r) * q.x() - std::sin(r) * q.y(),
                             cy + std::sin(r) * q.x() + std::cos(r) * q.y());
  }
  b.text = node.get_value<std::string>();
  b.css = attr(node, "class");
  return b;
}

void walk(const pt::ptree& node, const std::string& panel, Svg& svg) {
  for (const auto& [name, child] : node) {
    if (name == "<xmlattr>" || name == "<xmlcomment>") continue;
    std::string here = panel;
    if (name == "g") {
      const std::string id = attr(child, "id");
      if (id.rfind("panel_", 0) == 0) here = id;
      if (id == "scale-bar") {
        svg.scale_bar = true;
        svg.bar_length = std::stod(attr(child, "data-length-mm"));
      }
    }
    if (name == "text") {
      svg.texts.push_back(text_box(child));
      if (svg.texts.back().css == "panel-id" && !here.empty()) {
        ++svg.panel_ids[here];
        const Box& b = svg.texts.back();
        svg.panel_id_at[here] = 0.25 * (b.c[0] + b.c[1] + b.c[2] + b.c[3]);
      }
      if (svg.texts.back().css == "scale-text") svg.bar_text = svg.texts.back().text;
    }
    if (name == "path" && attr(child, "class") == "outline" && !here.empty())
      svg.outlines[here].push_back(parse_path(attr(child, "d")));
    walk(child, here, svg);
  }
}

Svg read_svg(const std::string& path) {
  pt::ptree tree;
  pt::read_xml(path, tree);
  const pt::ptree& root = tree.get_child("svg");
  Svg svg;
  svg.width_mm = std::stod(attr(root, "width"));  // "210.000mm": stod stops at "mm"
  svg.height_mm = std::stod(attr(root, "height"));
  CHECK(attr(root, "width").find("mm") != std::string::npos);
  walk(root, "", svg);
  // The outlines are stroked from the style block, not filled.
  const std::string style = root.get<std::string>("style", "");
  CHECK(style.find(".outline") != std::string::npos);
  CHECK(style.find("fill: none") != std::string::npos);
  return svg;
}

// Separating axes: do the two convex quadrilaterals overlap (touching does not count)?
bool overlap(const Box& a, const Box& b) {
  for (const Box* p : {&a, &b})
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d e = p->c[(k + 1) % 4] - p->c[k];
      const Eigen::Vector2d n(-e.y(), e.x());
      double lo_a = 1e300, hi_a = -1e300, lo_b = 1e300, hi_b = -1e300;
      for (const auto& q : a.c) lo_a = std::min(lo_a, n.dot(q)), hi_a = std::max(hi_a, n.dot(q));
      for (const auto& q : b.c) lo_b = std::min(lo_b, n.dot(q)), hi_b = std::max(hi_b, n.dot(q));
      if (hi_a <= lo_b + 1e-9 || hi_b <= lo_a + 1e-9) return false;
    }
  return true;
}

int overlapping_pairs(const Svg& svg) {
  int n = 0;
  for (size_t i = 0; i < svg.texts.size(); ++i)
    for (size_t j = i + 1; j < svg.texts.size(); ++j)
      if (overlap(svg.texts[i], svg.texts[j])) {
        if (n < 5)
          MESSAGE("overlap: '" << svg.texts[i].text << "' and '" << svg.texts[j].text << "'");
        ++n;
      }
  return n;
}

double loop_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i)
    a += p[i].x() * p[(i + 1) % p.size()].y() - p[i].y() * p[(i + 1) % p.size()].x();
  return std::abs(0.5 * a);
}

bool point_in(const std::vector<Eigen::Vector2d>& loop, const Eigen::Vector2d& p) {
  bool in = false;
  for (size_t i = 0, j = loop.size() - 1; i < loop.size(); j = i++)
    if ((loop[i].y() > p.y()) != (loop[j].y() > p.y()) &&
        p.x() < (loop[j].x() - loop[i].x()) * (p.y() - loop[i].y()) / (loop[j].y() - loop[i].y()) +
                    loop[i].x())
      in = !in;
  return in;
}

double uv_area(const FlattenResult& fr) {
  double a = 0;
  for (const Chart& c : fr.charts)
    for (int f = 0; f < c.disk.num_faces(); ++f) {
      const Eigen::Vector2d p = c.uv.row(c.disk.F(f, 0)).transpose(),
                            q = c.uv.row(c.disk.F(f, 1)).transpose(),
                            r = c.uv.row(c.disk.F(f, 2)).transpose();
      a += 0.5 * ((q - p).x() * (r - p).y() - (q - p).y() * (r - p).x());
    }
  return a;
}

// A torus (in mm when R is), cut by a horizontal plane into two annuli, flattened.
FlattenResult torus_pattern(double R) {
  const TriangleMesh tm = test::torus(R, 0.4 * R, 48, 20);
  const Eigen::VectorXd phi = tm.V.col(2).array() - 0.1 * R;
  return flatten_cut(extract_cut_mesh(tm, phi));
}

std::string scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cutflow_test_pattern_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("pattern: sheet sizes and units are parsed, bad ones name the choices") {
  CHECK(parse_sheet_size("A4").width == 210);
  CHECK(parse_sheet_size("a3").height == 420);
  CHECK(parse_sheet_size("letter").width == doctest::Approx(215.9));
  const SheetSize s = parse_sheet_size("300x450mm");
  CHECK(s.width == 300);
  CHECK(s.height == 450);
  for (const char* bad : {"0x0", "0x0mm", "A5", "300x", "-300x400mm", "300x400", "nanxnanmm"}) {
    CHECK_THROWS_AS(parse_sheet_size(bad), ArgumentError);
    try {
      parse_sheet_size(bad);
    } catch (const ArgumentError& e) {
      CHECK(std::string(e.what()).find("A4, A3, A2, A1, A0, letter, WxHmm") != std::string::npos);
    }
  }
  CHECK(parse_length_unit("mm") == 1);
  CHECK(parse_length_unit("cm") == 10);
  CHECK(parse_length_unit("m") == 1000);
  CHECK(parse_length_unit("in") == doctest::Approx(25.4));
  CHECK_THROWS_WITH_AS(parse_length_unit("parsec"), doctest::Contains("mm, cm, m, in"),
                       ArgumentError);
}

TEST_CASE("pattern: pretty JSON keeps values and order, one member a line") {
  const std::string compact =
      R"({"a":1,"b":[1,2,"x,]"],"c":{"d":"e\"}"},"r":[{"i":0},{"i":1}],"e":{},"f":[]})";
  const std::string pretty = pretty_json(compact);
  CHECK(pretty ==
        "{\n  \"a\":1,\n  \"b\":[1,2,\"x,]\"],\n  \"c\":{\n    \"d\":\"e\\\"}\"\n  },\n"
        "  \"r\":[{\"i\":0},\n    {\"i\":1}],\n  \"e\":{},\n  \"f\":[]\n}");
  std::string back;
  bool in_string = false;
  for (size_t i = 0; i < pretty.size(); ++i) {
    const char c = pretty[i];
    if (c == '"' && (i == 0 || pretty[i - 1] != '\\')) in_string = !in_string;
    if (in_string || (c != ' ' && c != '\n')) back += c;
  }
  CHECK(back == compact);
  // Deeper containers and the given keys stay compact.
  CHECK(pretty_json(compact, 2, 1, {}) ==
        "{\n  \"a\":1,\n  \"b\":[1,2,\"x,]\"],\n  \"c\":{\"d\":\"e\\\"}\"},\n  "
        "\"r\":[{\"i\":0},{\"i\":1}],\n"
        "  \"e\":{},\n  \"f\":[]\n}");
  CHECK(pretty_json(compact, 2, 100, {"c", "r"})
            .find("\"c\":{\"d\":\"e\\\"}\"},\n  \"r\":[{\"i\":0},{\"i\":1}],") !=
        std::string::npos);
}

TEST_CASE(
    "pattern: true size in mm: areas on the page, ids in every panel, no overlapping labels") {
  const FlattenResult fr = torus_pattern(40);  // a torus 112 mm across
  PatternSvgOptions o;
  o.unit = "mm";
  o.unit_mm = 1;
  o.mm_per_unit = 1;
  o.seam_allowance_units = 3;
  const std::string dir = scratch("mm");
  const PatternSummary sum = write_pattern_files(dir, fr, o);
  CHECK(sum.mm_per_unit == 1);
  CHECK(sum.scale_text == "1:1");
  CHECK(sum.labels_skipped == 0);
  const Svg svg = read_svg(dir + "/pattern.svg");
  CHECK(svg.scale_bar);
  CHECK(svg.bar_text.find("1:1") != std::string::npos);
  CHECK(svg.bar_text.find(std::to_string(static_cast<int>(svg.bar_length)) + " mm") !=
        std::string::npos);
  CHECK(overlapping_pairs(svg) == 0);
  REQUIRE(svg.outlines.size() == fr.charts.size());
  double page_area = 0;
  for (size_t c = 0; c < fr.charts.size(); ++c) {
    const std::string id = "panel_" + std::to_string(c);
    REQUIRE(svg.outlines.count(id) == 1);
    CHECK(svg.panel_ids.count(id) == 1);
    CHECK(svg.panel_ids.at(id) == 1);
    CHECK(point_in(svg.outlines.at(id)[0], svg.panel_id_at.at(id)));
    page_area += loop_area(svg.outlines.at(id)[0]);
  }
  // Input in mm at 1:1: the panels' area on the page is the UV area in mm².
  CHECK(page_area == doctest::Approx(uv_area(fr)).epsilon(0.01));
  // Each seam label appears on both partners (repeated on long seams) with as many notches.
  const std::vector<SeamLabel> seams = pattern_seams(fr);
  const std::string text = read(dir + "/pattern.svg");
  for (const SeamLabel& s : seams) {
    const int n = count(text, ">" + s.label + "<");
    CHECK(n >= 2);
    CHECK(n % 2 == 0);
  }
  CHECK(sum.notches == sum.labels_placed);
  // seams.json: every seam with both sides.
  const std::string js = read(dir + "/seams.json");
  CHECK(count(js, "\"label\":") == static_cast<int>(seams.size()));
  CHECK(count(js, "\"boundary_start\":") == 2 * static_cast<int>(seams.size()));
  CHECK(js.find("\"input_unit\":\"mm\"") != std::string::npos);
  // pattern.dxf: the same outlines, notches and texts, in mm.
  const std::string dxf = read(dir + "/pattern.dxf");
  CHECK(dxf.find("AC1009") != std::string::npos);
  CHECK(count(dxf, "POLYLINE\n8\nOUTLINE\n") == static_cast<int>(fr.charts.size()));
  CHECK(count(dxf, "POLYLINE\n8\nALLOWANCE\n") == static_cast<int>(fr.charts.size()));
  CHECK(count(dxf, "\nLINE\n8\nNOTCH\n") == sum.notches);
  CHECK(count(dxf, "\nTEXT\n8\nLABEL\n") == sum.labels_placed + static_cast<int>(fr.charts.size()));
  REQUIRE(dxf.size() >= 6);
  CHECK(dxf.compare(dxf.size() - 6, 6, "0\nEOF\n") == 0);
  fs::remove_all(dir);
}

TEST_CASE("pattern: without units the layout fills one sheet and the bar states the scale") {
  const FlattenResult fr = torus_pattern(1);  // unitless, 2.8 across
  PatternSvgOptions o;
  o.mm_per_unit = 0;  // fit
  const std::string dir = scratch("fit");
  const PatternSummary sum = write_pattern_files(dir, fr, o);
  CHECK(sum.pages == 1);
  CHECK(!fs::exists(dir + "/pattern-1.svg"));
  CHECK(sum.mm_per_unit > 20);  // far larger than the old 1 mm per unit
  const Svg svg = read_svg(dir + "/pattern.svg");
  CHECK(svg.width_mm == doctest::Approx(210));
  CHECK(svg.height_mm == doctest::Approx(297));
  CHECK(svg.scale_bar);
  CHECK(svg.bar_text.find("1 unit = ") != std::string::npos);
  CHECK(overlapping_pairs(svg) == 0);
  // Every outline point lies on the sheet inside the margins.
  for (const auto& [id, loops] : svg.outlines)
    for (const auto& p : loops[0]) {
      CHECK(p.x() >= o.margin - 1e-6);
      CHECK(p.x() <= 210 - o.margin + 1e-6);
      CHECK(p.y() >= o.margin - 1e-6);
      CHECK(p.y() <= 297 - o.margin + 1e-6);
    }
  fs::remove_all(dir);
}

TEST_CASE("pattern: several sheets: pattern-N.svg per sheet, panels inside and apart") {
  const FlattenResult fr = torus_pattern(40);
  PatternSvgOptions o;
  o.mm_per_unit = 2.5;  // 280 mm across: more than one A4 sheet
  const std::string dir = scratch("pages");
  const PatternSummary sum = write_pattern_files(dir, fr, o);
  REQUIRE(sum.pages >= 2);
  int panels_seen = 0;
  for (int k = 1; k <= sum.pages; ++k) {
    const std::string page = dir + "/pattern-" + std::to_string(k) + ".svg";
    REQUIRE(fs::exists(page));
    const Svg svg = read_svg(page);
    CHECK(svg.width_mm == doctest::Approx(210));
    CHECK(svg.scale_bar);
    CHECK(overlapping_pairs(svg) == 0);
    panels_seen += static_cast<int>(svg.outlines.size());
  }
  CHECK(panels_seen >= static_cast<int>(fr.charts.size()));
  CHECK(!fs::exists(dir + "/pattern-" + std::to_string(sum.pages + 1) + ".svg"));
  const Svg whole = read_svg(dir + "/pattern.svg");
  CHECK(whole.outlines.size() == fr.charts.size());
  CHECK(overlapping_pairs(whole) == 0);
  // Panels never overlap: their outlines' bounding boxes on the whole layout are disjoint.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> boxes;
  for (const auto& [id, loops] : whole.outlines) {
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const auto& p : loops[0]) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    boxes.emplace_back(lo, hi);
  }
  for (size_t i = 0; i < boxes.size(); ++i)
    for (size_t j = i + 1; j < boxes.size(); ++j)
      CHECK((boxes[i].second.x() < boxes[j].first.x() || boxes[j].second.x() < boxes[i].first.x() ||
             boxes[i].second.y() < boxes[j].first.y() || boxes[j].second.y() < boxes[i].first.y()));
  fs::remove_all(dir);
}

TEST_CASE("cli pattern: bad --units and --sheet exit 2 naming the choices") {
  const std::string mesh = std::string(CUTFLOW_SHARED_DIR) + "/meshes/spot.obj";
  const std::string out = test::cli_scratch("pattern_bad");
  const test::RunResult u = test::run_cli("flow " + test::shell_quote(mesh) + " -o " +
                                          test::shell_quote(out) + " --units parsec --quiet");
  CHECK(u.status == 2);
  CHECK(u.err.find("mm, cm, m, in") != std::string::npos);
  const test::RunResult s = test::run_cli("flow " + test::shell_quote(mesh) + " -o " +
                                          test::shell_quote(out) + " --sheet 0x0 --quiet");
  CHECK(s.status == 2);
  CHECK(s.err.find("A4, A3, A2, A1, A0, letter, WxHmm") != std::string::npos);
}

TEST_CASE("cli pattern: spot, eight regions: readable pattern, seams.json, report summary first" *
          doctest::test_suite("slow")) {
  const std::string mesh = std::string(CUTFLOW_SHARED_DIR) + "/meshes/spot.obj";
  const std::string out = test::cli_scratch("pattern_spot");
  const test::RunResult r =
      test::run_cli("flow " + test::shell_quote(mesh) + " -o " + test::shell_quote(out) +
                    " --init normals:8 --iters 5 --quiet");
  REQUIRE(r.status == 0);
  const Svg svg = read_svg(out + "/pattern.svg");
  CHECK(overlapping_pairs(svg) == 0);
  CHECK(svg.scale_bar);
  for (const auto& [id, loops] : svg.outlines)
    CHECK_MESSAGE((svg.panel_ids.count(id) && svg.panel_ids.at(id) == 1), id);
  CHECK(fs::exists(out + "/seams.json"));
  const std::string report = test::slurp(out + "/report.json");
  CHECK(report.rfind("{\n  \"summary\":{\n    \"status\":\"", 0) == 0);
  CHECK(report.find("\n  \"iterations\":[{\"iter\":0,") !=
        std::string::npos);  // last, one record a line
  for (const char* key : {"\"svg_scale\":", "\"seam_allowance\":", "\"remesh\":", "\"threads\":",
                          "\"flatten\":", "\"units\":", "\"sheet\":\"A4\""})
    CHECK_MESSAGE(report.find(key) != std::string::npos, key);
}

TEST_CASE("preview: the mesh on the left and the pattern on the right, as a PNG") {
  const FlattenResult fr = torus_pattern(1);
  const RgbImage img = render_preview(fr, 1024, 512);
  REQUIRE(img.rgb.size() == 1024u * 512u * 3u);
  // Each half is drawn (not blank) and has several colours: pixel variance well above zero.
  for (int half = 0; half < 2; ++half) {
    double sum = 0, sum2 = 0, n = 0;
    int ink = 0;
    for (int y = 0; y < 512; ++y)
      for (int x = half * 512; x < half * 512 + 512; ++x)
        for (int k = 0; k < 3; ++k) {
          const double v = img.rgb[3 * (static_cast<size_t>(y) * 1024 + x) + k];
          sum += v;
          sum2 += v * v;
          n += 1;
          ink += k == 0 && v < 250;
        }
    const double var = sum2 / n - (sum / n) * (sum / n);
    CHECK(var > 500);
    CHECK(ink > 512 * 512 / 20);
  }
  const std::string dir = scratch("png");
  write_png(dir + "/p.png", img);
  const std::string png = read(dir + "/p.png");
  REQUIRE(png.size() > 33);
  CHECK(png.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  CHECK(png.substr(12, 4) == "IHDR");
  const auto u8 = [&](size_t i) {
    return static_cast<unsigned>(static_cast<unsigned char>(png[i]));
  };
  CHECK(((u8(16) << 24) | (u8(17) << 16) | (u8(18) << 8) | u8(19)) == 1024u);
  CHECK(((u8(20) << 24) | (u8(21) << 16) | (u8(22) << 8) | u8(23)) == 512u);
  CHECK(png.substr(png.size() - 8, 4) == "IEND");
  fs::remove_all(dir);
}

TEST_CASE("cut_mesh.obj: a thin triangle far from the origin reads back with positive area") {
  // A sliver of area 2e-12 at y = 16 (artdemo --remesh auto: three such, area ~1e-11, read back
  // from 10-digit vt records with a negative area, flips for uvcheck.py that the report, which
  // tests the doubles, did not count). Written to round-trip, the file's area is the report's.
  FlattenResult result;
  Chart chart;
  chart.disk.V.resize(3, 3);
  chart.disk.V << 0, 0, 0, 0.01, 0, 0, 0.005, 4e-10, 0;
  chart.disk.F.resize(1, 3);
  chart.disk.F << 0, 1, 2;
  chart.uv.resize(3, 2);
  chart.uv << 3.25, 16, 3.26, 16, 3.255, 16.0000000004;
  chart.vertex_to_cut = {0, 1, 2};
  chart.face_to_cut = {0};
  chart.boundary = {0, 1, 2};
  result.charts.push_back(chart);
  result.face_chart = {0};
  const double area = 0.5 * ((chart.uv(1, 0) - chart.uv(0, 0)) * (chart.uv(2, 1) - chart.uv(0, 1)) -
                             (chart.uv(2, 0) - chart.uv(0, 0)) * (chart.uv(1, 1) - chart.uv(0, 1)));
  REQUIRE(area > 0);
  const std::string dir = scratch("obj_precision");
  write_pattern_obj(dir + "/cut_mesh.obj", result, chart.disk);
  std::istringstream in(read(dir + "/cut_mesh.obj"));
  std::vector<Eigen::Vector2d> vt;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("vt ", 0) == 0) {
      std::istringstream l(line.substr(3));
      Eigen::Vector2d t;
      l >> t.x() >> t.y();
      vt.push_back(t);
    }
  REQUIRE(vt.size() == 3);
  const double read_back =
      0.5 * ((vt[1].x() - vt[0].x()) * (vt[2].y() - vt[0].y()) -
             (vt[2].x() - vt[0].x()) * (vt[1].y() - vt[0].y()));
  CHECK(read_back == area);
  fs::remove_all(dir);
}
