#include "cutflow/flatten/write_pattern.h"

#include "cutflow/core/errors.h"
#include "cutflow/core/json_writer.h"
#include "cutflow/flow/write_outputs.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <unordered_map>

namespace cutflow {

namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
}

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", x);
  return buf;
}

// Escapes the five XML special characters.
std::string xml_escape(const std::string& in) {
  std::string out;
  for (char c : in) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

// A boundary edge occurrence: chart and position in its boundary loop.
struct Occ {
  int chart = -1, pos = -1;
};

}  // namespace

std::vector<SeamLabel> pattern_seams(const FlattenResult& result) {
  const int nc = static_cast<int>(result.charts.size());
  // Every boundary edge, keyed by its cut-mesh vertex pair: a seam edge occurs twice (both
  // panels, or both sides of an extra cut), a mesh-boundary edge once.
  std::unordered_map<std::uint64_t, std::vector<Occ>> occ;
  for (int c = 0; c < nc; ++c) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    for (int j = 0; j < nb; ++j)
      occ[edge_key(ch.vertex_to_cut[ch.boundary[j]], ch.vertex_to_cut[ch.boundary[(j + 1) % nb]])]
          .push_back({c, j});
  }
  std::vector<std::vector<Occ>> mate(nc);
  for (int c = 0; c < nc; ++c) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    mate[c].resize(nb);
    for (int j = 0; j < nb; ++j) {
      const auto& list = occ[edge_key(ch.vertex_to_cut[ch.boundary[j]], ch.vertex_to_cut[ch.boundary[(j + 1) % nb]])];
      for (const Occ& o : list)
        if (o.chart != c || o.pos != j) mate[c][j] = o;
    }
  }
  // Runs: maximal chains of consecutive edges whose mates are consecutive (in reverse, since the
  // mating panel walks the seam the other way) on one chart. run[c][j] numbers them per chart.
  auto continues = [&](int c, int j) {  // does edge j continue the run of edge j−1?
    const int nb = static_cast<int>(mate[c].size());
    const Occ a = mate[c][(j + nb - 1) % nb], b = mate[c][j];
    if (a.chart < 0 || b.chart < 0) return a.chart < 0 && b.chart < 0;
    if (b.chart == c && b.pos == (j + nb - 1) % nb) return false;  // the tip of a slit
    const int nm = static_cast<int>(mate[b.chart].size());
    return a.chart == b.chart && (b.pos + 1) % nm == a.pos;
  };
  std::vector<std::vector<int>> run(nc);
  std::vector<std::vector<std::vector<int>>> runs(nc);  // per chart, per run: edge positions
  for (int c = 0; c < nc; ++c) {
    const int nb = static_cast<int>(mate[c].size());
    run[c].assign(nb, -1);
    int start = 0;
    while (start < nb && continues(c, start)) ++start;
    if (start == nb) start = 0;  // one run around the whole loop
    for (int i = 0; i < nb; ++i) {
      const int j = (start + i) % nb;
      if (i == 0 || !continues(c, j)) runs[c].emplace_back();
      run[c][j] = static_cast<int>(runs[c].size()) - 1;
      runs[c].back().push_back(j);
    }
  }
  // Label each run with a mate, and the mate's run with the same label.
  std::vector<SeamLabel> seams;
  std::map<std::pair<int, int>, bool> labelled;
  // The anchor of both labels is the same seam edge (the run's middle edge and its mate), so the
  // two labels mark matching points of the seam.
  auto anchor = [&](int c, int j, Eigen::Vector2d& pos, Eigen::Vector2d& inward) {
    const Chart& ch = result.charts[c];
    const int nb = static_cast<int>(ch.boundary.size());
    const Eigen::Vector2d p = ch.uv.row(ch.boundary[j]).transpose(), q = ch.uv.row(ch.boundary[(j + 1) % nb]).transpose();
    pos = 0.5 * (p + q);
    const Eigen::Vector2d d = q - p;
    inward = d.norm() > 0 ? Eigen::Vector2d(-d.y(), d.x()) / d.norm() : Eigen::Vector2d(0, 0);
  };
  for (int c = 0; c < nc; ++c)
    for (size_t r = 0; r < runs[c].size(); ++r) {
      const std::vector<int>& edges = runs[c][r];
      const Occ m = mate[c][edges[edges.size() / 2]];
      if (m.chart < 0 || labelled[{c, static_cast<int>(r)}]) continue;
      const int mr = run[m.chart][m.pos];
      labelled[{c, static_cast<int>(r)}] = labelled[{m.chart, mr}] = true;
      SeamLabel s;
      s.label = "A" + std::to_string(seams.size() + 1);
      s.chart[0] = c;
      s.chart[1] = m.chart;
      anchor(c, edges[edges.size() / 2], s.position[0], s.inward[0]);
      anchor(m.chart, m.pos, s.position[1], s.inward[1]);
      const Chart& ch = result.charts[c];
      const int nb = static_cast<int>(ch.boundary.size());
      for (int j : edges) s.length += (ch.disk.V.row(ch.boundary[j]) - ch.disk.V.row(ch.boundary[(j + 1) % nb])).norm();
      seams.push_back(s);
    }
  return seams;
}

Eigen::MatrixX2d offset_polygon(const Eigen::MatrixX2d& polygon, double d) {
  // Drop repeated points so that every edge has a direction.
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < polygon.rows(); ++i) {
    const Eigen::Vector2d x = polygon.row(i).transpose();
    if (p.empty() || (x - p.back()).norm() > 1e-14) p.push_back(x);
  }
  while (p.size() > 1 && (p.front() - p.back()).norm() <= 1e-14) p.pop_back();
  const int n = static_cast<int>(p.size());
  if (n < 3) return polygon;
  std::vector<Eigen::Vector2d> normal(n);  // outward (right of the edge for a CCW polygon)
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d e = (p[(i + 1) % n] - p[i]).normalized();
    normal[i] = Eigen::Vector2d(e.y(), -e.x());
  }
  std::vector<Eigen::Vector2d> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& n0 = normal[(i + n - 1) % n];
    const Eigen::Vector2d& n1 = normal[i];
    const Eigen::Vector2d m = n0 + n1;
    const double c = m.norm() > 1e-12 ? m.normalized().dot(n1) : 0.0;
    if (c >= 0.25) {
      out.push_back(p[i] + d / c * m.normalized());  // miter: length d / cos(half turn)
    } else {
      out.push_back(p[i] + d * n0);  // bevel instead of a miter longer than 4d
      out.push_back(p[i] + d * n1);
    }
  }
  Eigen::MatrixX2d r(static_cast<Eigen::Index>(out.size()), 2);
  for (size_t i = 0; i < out.size(); ++i) r.row(static_cast<Eigen::Index>(i)) = out[i].transpose();
  return r;
}

void write_pattern_obj(const std::string& path, const FlattenResult& result, const TriangleMesh& positions) {
  std::ostringstream os;
  os << "# cutflow flat pattern: " << result.charts.size() << " charts\n";
  char buf[128];
  for (int i = 0; i < positions.num_vertices(); ++i) {
    std::snprintf(buf, sizeof buf, "v %.10g %.10g %.10g\n", positions.V(i, 0), positions.V(i, 1), positions.V(i, 2));
    os << buf;
  }
  // One vt per face corner, in chart order, so that the faces of a group are contiguous.
  long vt = 0;
  std::ostringstream faces;
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    faces << "g chart_" << c << "\n";
    for (int f = 0; f < ch.disk.num_faces(); ++f) {
      faces << "f";
      for (int k = 0; k < 3; ++k) {
        const Eigen::RowVector2d t = ch.uv.row(ch.disk.F(f, k));
        std::snprintf(buf, sizeof buf, "vt %.10g %.10g\n", t[0], t[1]);
        os << buf;
        faces << ' ' << ch.vertex_to_cut[ch.disk.F(f, k)] + 1 << '/' << ++vt;
      }
      faces << "\n";
    }
  }
  // Faces of skipped patches keep their place in the mesh, without texture coordinates.
  bool any_skipped = false;
  for (int f = 0; f < positions.num_faces(); ++f) {
    if (f < static_cast<int>(result.face_chart.size()) && result.face_chart[f] >= 0) continue;
    if (!any_skipped) faces << "g unflattened\n";
    any_skipped = true;
    faces << "f " << positions.F(f, 0) + 1 << ' ' << positions.F(f, 1) + 1 << ' ' << positions.F(f, 2) + 1 << "\n";
  }
  os << faces.str();
  write_file_atomically(path, os.str());
}

std::string pattern_svg(const FlattenResult& result, const PatternSvgOptions& o) {
  const double s = o.mm_per_unit;
  const double pad = o.margin + std::max(o.seam_allowance, 0.0);
  const double width = result.sheet_size.x() * s + 2 * pad, height = result.sheet_size.y() * s + 2 * pad;
  // Plane → sheet: millimetres, y pointing down (so a counter-clockwise panel stays so on screen).
  auto X = [&](double x) { return pad + x * s; };
  auto Y = [&](double y) { return height - pad - y * s; };
  auto path_d = [&](const Eigen::MatrixX2d& poly) {
    std::string d;
    for (int i = 0; i < poly.rows(); ++i) d += (i ? " L " : "M ") + fmt(X(poly(i, 0))) + " " + fmt(Y(poly(i, 1)));
    return d + " Z";
  };
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << fmt(width) << "mm\" height=\"" << fmt(height)
     << "mm\" viewBox=\"0 0 " << fmt(width) << " " << fmt(height) << "\">\n"
     << "<!-- cutflow sewing pattern: " << result.charts.size() << " panels at true scale, " << fmt(s)
     << " mm per unit -->\n";
  for (size_t c = 0; c < result.charts.size(); ++c) {
    const Chart& ch = result.charts[c];
    Eigen::MatrixX2d poly(static_cast<Eigen::Index>(ch.boundary.size()), 2);
    for (size_t i = 0; i < ch.boundary.size(); ++i) poly.row(static_cast<Eigen::Index>(i)) = ch.uv.row(ch.boundary[i]);
    os << "<g id=\"panel_" << c << "\">\n"
       << "<path class=\"outline\" d=\"" << path_d(poly) << "\" fill=\"none\" stroke=\"black\" stroke-width=\"0.3\"/>\n";
    if (o.seam_allowance > 0)
      os << "<path class=\"allowance\" d=\"" << path_d(offset_polygon(poly, o.seam_allowance / s))
         << "\" fill=\"none\" stroke=\"gray\" stroke-width=\"0.2\" stroke-dasharray=\"2,1\"/>\n";
    os << "</g>\n";
  }
  if (o.seam_labels)
    for (const SeamLabel& l : pattern_seams(result))
      for (int side = 0; side < 2; ++side) {
        // Just inside the panel, so the two labels of a seam do not sit on top of the outline.
        const Eigen::Vector2d p = l.position[side] + l.inward[side] * (o.label_size / s);
        os << "<text class=\"seam-label\" x=\"" << fmt(X(p.x())) << "\" y=\"" << fmt(Y(p.y()))
           << "\" font-size=\"" << fmt(o.label_size) << "\" text-anchor=\"middle\">"
           << xml_escape(l.label) << "</text>\n";
      }
  os << "</svg>\n";
  return os.str();
}

void write_pattern_svg(const std::string& path, const FlattenResult& result, const PatternSvgOptions& options) {
  write_file_atomically(path, pattern_svg(result, options));
}

void write_flatten_outputs(const std::string& outdir, const FlattenResult& result,
                           const TriangleMesh& positions, const PatternSvgOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw IoError(outdir + ": cannot create directory (" + ec.message() + ")");
  write_pattern_obj(outdir + "/pattern.obj", result, positions);
  write_pattern_svg(outdir + "/pattern.svg", result, options);
  const DistortionMetrics& m = result.metrics;
  JsonWriter j;
  j.begin_object()
      .field("charts", static_cast<int>(result.charts.size()))
      .field("skipped_patches", result.skipped_patches)
      .field("fallbacks", result.fallbacks)
      .field("harmonic_flipped_triangles", result.harmonic_flipped_triangles)
      .field("self_overlapping_boundaries", result.self_overlapping_boundaries)
      .field("cut_length", result.cut_length)
      .field("extra_cut_length", result.extra_cut_length)
      .field("seam_length", m.seam_length)
      .field("flipped_triangles", m.flipped_triangles)
      .field("area_distortion_mean_abs_log", m.area_distortion_mean_abs_log)
      .field("area_distortion_max_abs_log", m.area_distortion_max_abs_log)
      .field("quasi_conformal_mean", m.quasi_conformal_mean)
      .field("quasi_conformal_max", m.quasi_conformal_max)
      .field("symmetric_dirichlet_mean", m.symmetric_dirichlet_mean)
      .field("area_3d", m.area_3d)
      .field("area_2d", m.area_2d);
  j.key("sheet_size").begin_array().value(result.sheet_size.x()).value(result.sheet_size.y()).end_array();
  j.key("report").begin_array();
  for (const std::string& line : result.report) j.value(line);
  j.end_array().end_object();
  write_file_atomically(outdir + "/flatten_report.json", j.str() + "\n");
}

}  // namespace cutflow
