#include <string>

#include "cutflow/core/errors.h"
#include "cutflow/cut/cut_surface_mesh.h"

namespace cutflow {

// Built directly (not through to_surface_mesh) so that face f of the Surface_mesh is guaranteed
// to be face f of cut.tm, which the "f:" property maps rely on.
Mesh cut_surface_mesh(const CutMesh& cut) {
  Mesh mesh;
  const int nv = cut.tm.num_vertices();
  const int nf = cut.tm.num_faces();
  mesh.reserve(nv, 3 * nf / 2 + nv, nf);
  for (int i = 0; i < nv; ++i)
    mesh.add_vertex(Point3(cut.tm.V(i, 0), cut.tm.V(i, 1), cut.tm.V(i, 2)));
  auto side = mesh.add_property_map<FaceIndex, int>("f:region", 0).first;
  auto parent = mesh.add_property_map<FaceIndex, int>("f:parent", -1).first;
  auto is_cut = mesh.add_property_map<VertexIndex, bool>("v:is_cut", false).first;
  for (int i = cut.num_parent_vertices; i < nv; ++i) is_cut[VertexIndex(i)] = true;
  for (int f = 0; f < nf; ++f) {
    const FaceIndex fi = mesh.add_face(VertexIndex(cut.tm.F(f, 0)), VertexIndex(cut.tm.F(f, 1)),
                                       VertexIndex(cut.tm.F(f, 2)));
    if (fi == Mesh::null_face())
      throw TopologyError("cut_surface_mesh: CGAL refused face " + std::to_string(f) + " of " +
                          std::to_string(nf) + " (parent face " +
                          std::to_string(cut.face_parent[f]) + "): non-manifold or inconsistent");
    side[fi] = cut.face_side[f];
    parent[fi] = cut.face_parent[f];
  }
  return mesh;
}

}  // namespace cutflow
