#include "cutflow/flow/write_outputs.h"

#include "cutflow/core/errors.h"
#include "cutflow/cut/extract_multi_cut_mesh.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace cutflow {

namespace {

void put_vertex(std::ostringstream& os, const Eigen::RowVector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "v %.10g %.10g %.10g\n", p[0], p[1], p[2]);
  os << buf;
}

}  // namespace

void write_cut_polylines_obj(const std::string& path, const CutMesh& cut,
                             const TriangleMesh& positions) {
  std::ostringstream os;
  os << "# cutflow cut: " << cut.num_crossings() << " vertices\n";
  const int n0 = cut.num_parent_vertices;
  for (int k = 0; k < cut.num_crossings(); ++k) put_vertex(os, positions.V.row(n0 + k));
  for (const auto& line : cut_polylines(cut)) {
    os << "l";
    for (int v : line) os << ' ' << (v - n0 + 1);
    os << "\n";
  }
  write_file_atomically(path, os.str());
}

void write_cut_mesh_obj(const std::string& path, const CutMesh& cut,
                        const TriangleMesh& positions) {
  std::ostringstream os;
  os << "# cutflow cut mesh: " << positions.num_vertices() << " vertices, " << positions.num_faces()
     << " faces, grouped by region\n";
  for (int i = 0; i < positions.num_vertices(); ++i) put_vertex(os, positions.V.row(i));
  const int regions =
      cut.face_side.empty() ? 0 : *std::max_element(cut.face_side.begin(), cut.face_side.end()) + 1;
  for (int s = 0; s < regions; ++s) {
    bool any = false;
    for (int f = 0; f < positions.num_faces(); ++f) {
      if (cut.face_side[f] != s) continue;
      if (!any) os << "g region_" << s << "\n";
      any = true;
      os << "f " << positions.F(f, 0) + 1 << ' ' << positions.F(f, 1) + 1 << ' '
         << positions.F(f, 2) + 1 << "\n";
    }
  }
  write_file_atomically(path, os.str());
}

void write_fields_ply(const std::string& path, const TriangleMesh& parent,
                      const std::vector<std::pair<std::string, Eigen::VectorXd>>& fields) {
  std::ostringstream os;
  os << "ply\nformat ascii 1.0\ncomment cutflow per-vertex fields\n"
     << "element vertex " << parent.num_vertices() << "\n"
     << "property double x\nproperty double y\nproperty double z\n";
  for (const auto& [name, values] : fields) {
    if (values.size() != parent.num_vertices())
      throw Error("fields.ply: field '" + name + "' has the wrong size");
    os << "property double " << name << "\n";
  }
  os << "element face " << parent.num_faces() << "\nproperty list uchar int vertex_indices\n"
     << "end_header\n";
  char buf[48];
  for (int i = 0; i < parent.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) {
      std::snprintf(buf, sizeof buf, c ? " %.10g" : "%.10g", parent.V(i, c));
      os << buf;
    }
    for (const auto& field : fields) {
      std::snprintf(buf, sizeof buf, " %.10g", field.second[i]);
      os << buf;
    }
    os << "\n";
  }
  for (int f = 0; f < parent.num_faces(); ++f)
    os << "3 " << parent.F(f, 0) << ' ' << parent.F(f, 1) << ' ' << parent.F(f, 2) << "\n";
  write_file_atomically(path, os.str());
}

void write_cut_segments_obj(const std::string& path, int num_parent_vertices,
                            const std::vector<std::array<int, 2>>& segments,
                            const TriangleMesh& positions) {
  std::ostringstream os;
  const int n0 = num_parent_vertices;
  const std::vector<std::vector<int>> lines = chain_cut_segments(segments);
  os << "# cutflow cut network: " << positions.num_vertices() - n0 << " vertices, "
     << segments.size() << " segments in " << lines.size() << " polylines\n";
  for (int v = n0; v < positions.num_vertices(); ++v) put_vertex(os, positions.V.row(v));
  for (const auto& line : lines) {
    os << "l";
    for (int v : line) os << ' ' << (v - n0 + 1);
    os << "\n";
  }
  write_file_atomically(path, os.str());
}

}  // namespace cutflow
