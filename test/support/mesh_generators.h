#pragma once
/// \file mesh_generators.h
/// \brief Synthetic test meshes built in code (pmp style).

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow::test {

/// Unit icosphere: the icosahedron subdivided `levels` times, vertices projected to the sphere.
/// levels=0: 12 vertices; each level multiplies faces by 4 (level 5: 10242 vertices).
TriangleMesh icosphere(int levels);
/// Flat unit disk in the z=0 plane: `rings` concentric rings, about equilateral triangles,
/// boundary vertices exactly on the unit circle.
TriangleMesh flat_disk(int rings);
/// `tm` with every face split into four at its edge midpoints, `levels` times: the same surface,
/// finer, with the vertices of `tm` first and in order.
TriangleMesh midpoint_subdivided(TriangleMesh tm, int levels);
/// Regular tetrahedron, octahedron.
TriangleMesh tetrahedron();
TriangleMesh octahedron();
/// Torus with radii R, r, n×m quads split into triangles.
TriangleMesh torus(double R, double r, int n, int m);
/// Open cylinder of radius 1, height h, n around, m along.
TriangleMesh open_cylinder(double h, int n, int m);
/// Three-region level set: φ_k = −d_k·(x − c) for three directions d_k 120° apart around the z
/// axis, c = (0.05, 0.03, 0), so region k is where d_k·(x − c) is largest; on a sphere the
/// sectors meet near both poles, and the offset keeps the junction off the pole vertices (no
/// exact ties). #V×3.
Eigen::MatrixXd three_sectors(const TriangleMesh& tm);
/// A deterministic, non-trivial n×cols right-hand side: sin(0.37 i + 1.3 j) + 0.1 j.
Eigen::MatrixXd wavy_columns(int n, int cols);
/// Grid of (nt+1)×(nz+1) vertices over (t, z) ∈ [0,1]², two triangles per cell, counter-clockwise
/// in the (t, z) plane; `place(t, z)` gives each vertex its 3D position (an Eigen::Vector3d).
template <class Place>
TriangleMesh grid_mesh(int nt, int nz, Place place) {
  TriangleMesh tm;
  tm.V.resize((nt + 1) * (nz + 1), 3);
  for (int i = 0; i <= nt; ++i)
    for (int j = 0; j <= nz; ++j)
      tm.V.row(i * (nz + 1) + j) = place(double(i) / nt, double(j) / nz).transpose();
  tm.F.resize(2 * nt * nz, 3);
  int f = 0;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < nz; ++j) {
      const int a = i * (nz + 1) + j, b = (i + 1) * (nz + 1) + j;
      tm.F.row(f++) << a, b, b + 1;
      tm.F.row(f++) << a, b + 1, a + 1;
    }
  return tm;
}
/// A sheet rolled into a scroll of 1.5 turns: the spiral r = 1 + 0.15 θ extruded 1.5 along z,
/// an nt×8 grid. Every grid quad is a planar rectangle, so the triangulated surface is exactly
/// developable: its isometric map has symmetric Dirichlet 4.
TriangleMesh rolled_sheet(int nt);
/// Writes an OFF file (for loader and CLI tests).
void write_off(const TriangleMesh& tm, const std::string& path);

}  // namespace cutflow::test
