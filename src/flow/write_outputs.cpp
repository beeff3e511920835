#include "cutflow/flow/write_outputs.h"

#include "cutflow/core/errors.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace cutflow {

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(path + ": cannot open for writing");
    out << text;
    out.flush();
    if (!out) throw IoError(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot rename temporary file into place");
  }
}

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

void write_cut_mesh_obj(const std::string& path, const CutMesh& cut, const TriangleMesh& positions) {
  std::ostringstream os;
  os << "# cutflow cut mesh: " << positions.num_vertices() << " vertices, "
     << positions.num_faces() << " faces, grouped by region\n";
  for (int i = 0; i < positions.num_vertices(); ++i) put_vertex(os, positions.V.row(i));
  for (int s = 0; s < 2; ++s) {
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
                      const Eigen::VectorXd& phi, const Eigen::VectorXd& u) {
  std::ostringstream os;
  os << "ply\nformat ascii 1.0\ncomment cutflow fields: phi (level set), u (log scale factor)\n"
     << "element vertex " << parent.num_vertices() << "\n"
     << "property double x\nproperty double y\nproperty double z\n"
     << "property double phi\nproperty double u\n"
     << "element face " << parent.num_faces() << "\nproperty list uchar int vertex_indices\n"
     << "end_header\n";
  char buf[160];
  for (int i = 0; i < parent.num_vertices(); ++i) {
    std::snprintf(buf, sizeof buf, "%.10g %.10g %.10g %.10g %.10g\n", parent.V(i, 0), parent.V(i, 1),
                  parent.V(i, 2), phi[i], u[i]);
    os << buf;
  }
  for (int f = 0; f < parent.num_faces(); ++f)
    os << "3 " << parent.F(f, 0) << ' ' << parent.F(f, 1) << ' ' << parent.F(f, 2) << "\n";
  write_file_atomically(path, os.str());
}

}  // namespace cutflow
