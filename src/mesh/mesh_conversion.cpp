// Surface_mesh ↔ flat arrays. Vertex rows follow the mesh's vertex order so indices agree
// between the two representations when the mesh has no garbage.

#include "cutflow/mesh/mesh_conversion.h"

#include "cutflow/core/errors.h"

#include <vector>

namespace cutflow {

TriangleMesh to_triangle_mesh(const Mesh& mesh) {
  TriangleMesh tm;
  tm.V.resize(static_cast<Eigen::Index>(mesh.number_of_vertices()), 3);
  // Map through a table so a mesh with garbage still converts consistently.
  std::vector<int> row(mesh.num_vertices(), -1);
  int r = 0;
  for (VertexIndex v : mesh.vertices()) {
    const Point3& p = mesh.point(v);
    tm.V.row(r) << p.x(), p.y(), p.z();
    row[v.idx()] = r++;
  }
  tm.F.resize(static_cast<Eigen::Index>(mesh.number_of_faces()), 3);
  int f = 0;
  for (FaceIndex fi : mesh.faces()) {
    int k = 0;
    for (VertexIndex v : CGAL::vertices_around_face(mesh.halfedge(fi), mesh)) {
      if (k == 3) break;
      tm.F(f, k++) = row[v.idx()];
    }
    if (k != 3 || mesh.degree(fi) != 3)
      throw InvalidInputError("to_triangle_mesh: face " + std::to_string(fi.idx()) + " has " +
                              std::to_string(mesh.degree(fi)) + " corners, not 3");
    ++f;
  }
  return tm;
}

Mesh to_surface_mesh(const TriangleMesh& tm) {
  Mesh mesh;
  const int nv = tm.num_vertices();
  mesh.reserve(static_cast<Mesh::size_type>(nv), static_cast<Mesh::size_type>(3 * tm.num_faces()),
               static_cast<Mesh::size_type>(tm.num_faces()));
  std::vector<VertexIndex> vs(static_cast<std::size_t>(nv));
  for (int i = 0; i < nv; ++i) vs[i] = mesh.add_vertex(Point3(tm.V(i, 0), tm.V(i, 1), tm.V(i, 2)));
  for (int f = 0; f < tm.num_faces(); ++f) {
    const int a = tm.F(f, 0), b = tm.F(f, 1), c = tm.F(f, 2);
    CUTFLOW_CHECK(a >= 0 && a < nv && b >= 0 && b < nv && c >= 0 && c < nv,
                  "to_surface_mesh: face " + std::to_string(f) + " has an index out of range [0, " +
                      std::to_string(nv) + ")");
    if (mesh.add_face(vs[a], vs[b], vs[c]) == Mesh::null_face())
      throw TopologyError("to_surface_mesh: face " + std::to_string(f) + " (" + std::to_string(a) +
                          ", " + std::to_string(b) + ", " + std::to_string(c) +
                          ") is non-manifold or inconsistently oriented");
  }
  return mesh;
}

}  // namespace cutflow
