// MeshReport: topology per component (χ, boundary loops, genus), geometry summary, and its
// JSON / text renderings.

#include "cutflow/mesh/load_mesh.h"

#include "cutflow/core/json_writer.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace cutflow {

namespace {

std::string json_string(const std::string& s) { return JsonWriter::escape(s); }

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";  // JSON has no NaN/inf
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

template <class T>
std::string json_array(const std::vector<T>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ",";
    if constexpr (std::is_same_v<T, std::string>)
      out += json_string(v[i]);
    else
      out += std::to_string(v[i]);
  }
  return out + "]";
}

}  // namespace

long MeshReport::total_repairs() const {
  long n = 0;
  for (const auto& [name, count] : repairs) n += count;
  return n;
}

void fill_mesh_report(const Mesh& mesh, MeshReport& report) {
  report.vertices = static_cast<long>(mesh.number_of_vertices());
  report.faces = static_cast<long>(mesh.number_of_faces());
  report.edges = static_cast<long>(mesh.number_of_edges());
  report.euler_characteristic = static_cast<int>(report.vertices - report.edges + report.faces);

  // Components by flood fill over vertices (an isolated vertex is its own component).
  const std::size_t nv = mesh.num_vertices();  // includes removed slots if garbage exists
  std::vector<int> comp(nv, -1);
  int ncomp = 0;
  std::vector<VertexIndex> stack;
  for (VertexIndex seed : mesh.vertices()) {
    if (comp[seed.idx()] >= 0) continue;
    comp[seed.idx()] = ncomp;
    stack.push_back(seed);
    while (!stack.empty()) {
      VertexIndex v = stack.back();
      stack.pop_back();
      if (mesh.is_isolated(v)) continue;
      for (VertexIndex w : CGAL::vertices_around_target(mesh.halfedge(v), mesh))
        if (comp[w.idx()] < 0) {
          comp[w.idx()] = ncomp;
          stack.push_back(w);
        }
    }
    ++ncomp;
  }
  report.components = ncomp;
  std::vector<long> cv(ncomp, 0), ce(ncomp, 0), cf(ncomp, 0);
  std::vector<int> cb(ncomp, 0);
  for (VertexIndex v : mesh.vertices()) ++cv[comp[v.idx()]];
  for (EdgeIndex e : mesh.edges()) ++ce[comp[mesh.vertex(e, 0).idx()]];
  for (FaceIndex f : mesh.faces()) ++cf[comp[mesh.target(mesh.halfedge(f)).idx()]];

  // Boundary loops: walk each unvisited border halfedge cycle once.
  std::vector<char> seen(mesh.num_halfedges(), 0);
  report.boundary_loops = 0;
  for (HalfedgeIndex h : mesh.halfedges()) {
    if (!mesh.is_border(h) || seen[h.idx()]) continue;
    HalfedgeIndex g = h;
    // A border cycle on a valid mesh closes; the size bound only guards against corruption.
    for (std::size_t steps = 0; !seen[g.idx()] && steps <= mesh.num_halfedges(); ++steps) {
      seen[g.idx()] = 1;
      g = mesh.next(g);
    }
    ++cb[comp[mesh.target(h).idx()]];
    ++report.boundary_loops;
  }

  report.genus_per_component.assign(ncomp, 0);
  report.boundary_loops_per_component.assign(cb.begin(), cb.end());
  for (int c = 0; c < ncomp; ++c) {
    const long chi = cv[c] - ce[c] + cf[c];
    const long twice_genus = 2 - chi - cb[c];
    if (twice_genus % 2 != 0 || twice_genus < 0)
      report.warnings.push_back("component " + std::to_string(c) +
                                " has an inconsistent Euler characteristic " + std::to_string(chi));
    report.genus_per_component[c] = static_cast<int>(twice_genus / 2);
  }

  // Geometry summary.
  bool first = true;
  for (VertexIndex v : mesh.vertices()) {
    const Point3& p = mesh.point(v);
    for (int d = 0; d < 3; ++d) {
      if (first || p[d] < report.bbox_min[d]) report.bbox_min[d] = p[d];
      if (first || p[d] > report.bbox_max[d]) report.bbox_max[d] = p[d];
    }
    first = false;
  }
  double total = 0;
  for (EdgeIndex e : mesh.edges())
    total += std::sqrt(
        CGAL::squared_distance(mesh.point(mesh.vertex(e, 0)), mesh.point(mesh.vertex(e, 1))));
  report.mean_edge_length = report.edges > 0 ? total / static_cast<double>(report.edges) : 0.0;
}

std::string MeshReport::to_json() const {
  std::ostringstream os;
  os << "{\"path\":" << json_string(path) << ",\"format\":" << json_string(format)
     << ",\"input_vertices\":" << input_vertices << ",\"input_faces\":" << input_faces
     << ",\"triangulated_polygons\":" << triangulated_polygons << ",\"vertices\":" << vertices
     << ",\"faces\":" << faces << ",\"edges\":" << edges << ",\"components\":" << components
     << ",\"boundary_loops\":" << boundary_loops
     << ",\"euler_characteristic\":" << euler_characteristic
     << ",\"genus_per_component\":" << json_array(genus_per_component)
     << ",\"boundary_loops_per_component\":" << json_array(boundary_loops_per_component)
     << ",\"repairs\":{";
  bool first = true;
  for (const auto& [name, count] : repairs) {
    os << (first ? "" : ",") << json_string(name) << ":" << count;
    first = false;
  }
  os << "},\"total_repairs\":" << total_repairs() << ",\"bbox_min\":[" << json_number(bbox_min[0])
     << "," << json_number(bbox_min[1]) << "," << json_number(bbox_min[2]) << "],\"bbox_max\":["
     << json_number(bbox_max[0]) << "," << json_number(bbox_max[1]) << ","
     << json_number(bbox_max[2]) << "],\"mean_edge_length\":" << json_number(mean_edge_length)
     << ",\"warnings\":" << json_array(warnings) << "}";
  return os.str();
}

std::string MeshReport::to_text() const {
  std::ostringstream os;
  os << "mesh:            " << path << " (" << format << ")\n";
  os << "input:           " << input_vertices << " vertices, " << input_faces << " faces";
  if (triangulated_polygons > 0) os << " (" << triangulated_polygons << " polygons triangulated)";
  os << "\n";
  os << "final:           " << vertices << " vertices, " << faces << " faces, " << edges
     << " edges\n";
  os << "components:      " << components << "\n";
  os << "boundary loops:  " << boundary_loops << "\n";
  os << "euler char.:     " << euler_characteristic << "\n";
  os << "genus:           ";
  const std::size_t shown = std::min<std::size_t>(genus_per_component.size(), 20);
  for (std::size_t c = 0; c < shown; ++c) {
    os << (c ? ", " : "") << genus_per_component[c];
    if (c < boundary_loops_per_component.size() && boundary_loops_per_component[c] > 0)
      os << " (" << boundary_loops_per_component[c] << " boundary)";
  }
  if (genus_per_component.size() > shown)
    os << ", ... (" << genus_per_component.size() - shown << " more)";
  os << "\n";
  os << "bbox:            [" << bbox_min[0] << ", " << bbox_min[1] << ", " << bbox_min[2]
     << "] .. [" << bbox_max[0] << ", " << bbox_max[1] << ", " << bbox_max[2] << "]\n";
  os << "mean edge len.:  " << mean_edge_length << "\n";
  if (repairs.empty())
    os << "repairs:         none\n";
  else
    os << "repairs:         " << total_repairs() << " in total\n";
  for (const auto& [name, count] : repairs) os << "  " << name << ": " << count << "\n";
  for (const auto& w : warnings) os << "warning: " << w << "\n";
  return os.str();
}

}  // namespace cutflow
